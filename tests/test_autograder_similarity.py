"""``autograder similarity`` (issue 23 item 7): pairs of submissions with suspiciously similar
code, the starter code excluded, on one offline page; an aid, never a penalty.

A synthetic class: nine independent correct solutions of two functions, each written its own
way (vectorised, loops, complex numbers, SVD, Cramer's rule...), one planted copy of one of
them (variables renamed, independent lines reordered, comments changed), two students who
kept the long starter code and wrote next to nothing, and one copy laced with hostile text.
"""

from __future__ import annotations

import html
import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import nbformat
import pytest

from autograder.course.directory import Course, CourseError
from autograder.reports.similarity import (
    release_code,
    similar_pairs,
    similarity_report,
    student_code,
)

PATH = f"{Path(sys.executable).parent}:{os.environ.get('PATH', '')}"
A, NB = "ps9_normalize", "normalize"

SETUP = "import math\nimport statistics\n\nimport numpy as np\n"
STARTER = {
    "normalize_code": '''def normalize(points):
    """Return (T, moved): the similarity T that takes the centroid of the points to the
    origin and makes their mean distance to it sqrt(2), and the points it moves there.

    points: an (N, 2) array of image points, N >= 2, not all equal.
    """
    points = np.asarray(points, dtype=float)
    if points.ndim != 2 or points.shape[1] != 2:
        raise ValueError(f"expected an (N, 2) array of points, got shape {points.shape}")
    if len(points) < 2 or np.allclose(points, points[0]):
        raise ValueError("need at least two distinct points")
''',
    "intersect_code": '''def intersect(l1, l2):
    """Return the point (x, y) where the lines l1 and l2 (a, b, c: ax + by + c = 0) meet,
    or None when they are parallel.
    """
    l1 = np.asarray(l1, dtype=float).reshape(3)
    l2 = np.asarray(l2, dtype=float).reshape(3)
''',
}
STUB = "    # YOUR CODE HERE\n    raise NotImplementedError()\n"

NORMALIZE = [
    """
    c = points.mean(axis=0)
    d = np.sqrt(((points - c) ** 2).sum(axis=1)).mean()
    s = np.sqrt(2) / d
    T = np.array([[s, 0, -s * c[0]], [0, s, -s * c[1]], [0, 0, 1]])
    h = np.column_stack([points, np.ones(len(points))])
    out = (T @ h.T).T
    return T, out[:, :2]
""", """
    n = len(points)
    cx = sum(p[0] for p in points) / n
    cy = sum(p[1] for p in points) / n
    total = 0.0
    for x, y in points:
        total += math.hypot(x - cx, y - cy)
    scale = math.sqrt(2) * n / total
    T = np.eye(3)
    T[0, 0] = T[1, 1] = scale
    T[0, 2], T[1, 2] = -scale * cx, -scale * cy
    moved = [((x - cx) * scale, (y - cy) * scale) for x, y in points]
    return T, np.array(moved)
""", """
    # the centre of mass goes to the origin first
    centre = np.mean(points, 0)
    shifted = points - centre
    mean_dist = np.mean(np.linalg.norm(shifted, axis=1))
    k = 2 ** 0.5 / mean_dist
    translate = np.eye(3)
    translate[:2, 2] = -centre
    scale = np.diag([k, k, 1.0])
    # then the uniform scaling
    T = scale @ translate
    return T, shifted * k
""", """
    hom = np.hstack((points, np.ones((points.shape[0], 1))))
    mu = hom[:, :2].mean(axis=0)
    r = np.linalg.norm(hom[:, :2] - mu, axis=1)
    factor = np.sqrt(2.0) / r.mean()
    T = np.array([[factor, 0.0, -factor * mu[0]],
                  [0.0, factor, -factor * mu[1]],
                  [0.0, 0.0, 1.0]])
    mapped = hom @ T.T
    return T, mapped[:, :2] / mapped[:, 2:]
""", """
    z = points[:, 0] + 1j * points[:, 1]
    zc = z.mean()
    s = np.sqrt(2) / np.abs(z - zc).mean()
    w = s * (z - zc)
    T = np.array([[s, 0, -s * zc.real], [0, s, -s * zc.imag], [0, 0, 1]])
    return T, np.stack([w.real, w.imag], axis=1)
""", """
    out = np.empty_like(points)
    offsets = []
    for j in range(2):
        col = points[:, j]
        offsets.append(col.sum() / col.size)
        out[:, j] = col - offsets[-1]
    spread = np.sqrt(np.einsum("ij,ij->i", out, out)).mean()
    g = math.sqrt(2) / spread
    out *= g
    T = np.identity(3)
    T[:2, :2] *= g
    T[:2, 2] = [-g * o for o in offsets]
    return T, out
""", """
    def centroid(pts):
        return pts.sum(axis=0) / len(pts)

    def average_radius(pts, middle):
        return float(np.mean(np.hypot(*(pts - middle).T)))

    middle = centroid(points)
    sigma = math.sqrt(2) / average_radius(points, middle)
    T = np.zeros((3, 3))
    T[2, 2] = 1
    np.fill_diagonal(T[:2, :2], sigma)
    T[:2, 2] = -sigma * middle
    return T, sigma * (points - middle)
""", """
    m = np.average(points, axis=0)
    deltas = points - m[None, :]
    lengths = np.sqrt(deltas[:, 0] ** 2 + deltas[:, 1] ** 2)
    alpha = np.sqrt(2) / np.average(lengths)
    T = np.block([[alpha * np.eye(2), (-alpha * m)[:, None]],
                  [np.zeros((1, 2)), np.ones((1, 1))]])
    ones = np.ones((len(points), 1))
    back = np.concatenate([points, ones], axis=1).dot(T.T)
    return T, back[:, :-1]
""", """
    xs = [float(p[0]) for p in points]
    ys = [float(p[1]) for p in points]
    mx, my = statistics.fmean(xs), statistics.fmean(ys)
    dists = [((a - mx) ** 2 + (b - my) ** 2) ** 0.5 for a, b in zip(xs, ys)]
    f = 2 ** 0.5 / statistics.fmean(dists)
    T = [[f, 0.0, -f * mx], [0.0, f, -f * my], [0.0, 0.0, 1.0]]
    return np.array(T), np.array([[f * (a - mx), f * (b - my)] for a, b in zip(xs, ys)])
"""]

INTERSECT = [
    """
    p = np.cross(l1, l2)
    if abs(p[2]) < 1e-12:
        return None
    return p[:2] / p[2]
""", """
    a1, b1, c1 = l1
    a2, b2, c2 = l2
    det = a1 * b2 - a2 * b1
    if math.isclose(det, 0.0, abs_tol=1e-12):
        return None
    return np.array([(b1 * c2 - b2 * c1) / det, (a2 * c1 - a1 * c2) / det])
""", """
    # two equations ax + by = -c
    A = np.array([l1[:2], l2[:2]], dtype=float)
    rhs = -np.array([l1[2], l2[2]], dtype=float)
    if abs(np.linalg.det(A)) < 1e-12:
        return None  # parallel
    return np.linalg.solve(A, rhs)
""", """
    x = np.cross(l1, l2)
    return None if np.isclose(x[-1], 0) else x[:-1] / x[-1]
""", """
    _, _, vt = np.linalg.svd(np.vstack([l1, l2]))
    h = vt[-1]
    if abs(h[2]) < 1e-12 * np.abs(h).max():
        return None
    return h[:2] / h[2]
""", """
    try:
        xy = np.linalg.solve(np.array([[l1[0], l1[1]], [l2[0], l2[1]]]), [-l1[2], -l2[2]])
    except np.linalg.LinAlgError:
        return None
    return xy
""", """
    u, v = l1, l2
    hx = u[1] * v[2] - u[2] * v[1]
    hy = u[2] * v[0] - u[0] * v[2]
    hw = u[0] * v[1] - u[1] * v[0]
    if hw == 0:
        return None
    return np.array([hx, hy]) / hw
""", """
    M = np.array([[l1[0], l1[1]], [l2[0], l2[1]]])
    D = np.linalg.det(M)
    if abs(D) < 1e-12:
        return None
    Dx = np.linalg.det(np.array([[-l1[2], l1[1]], [-l2[2], l2[1]]]))
    Dy = np.linalg.det(np.array([[l1[0], -l1[2]], [l2[0], -l2[2]]]))
    return np.array([Dx / D, Dy / D])
""", """
    coeffs = np.vstack([l1, l2])
    sol, _, rank, _ = np.linalg.lstsq(coeffs[:, :2], -coeffs[:, 2], rcond=None)
    return sol if rank == 2 else None
"""]

# A copy of s03's: every name changed, independent lines swapped, comments rewritten.
PLANTED = ("""
    # move the mean point onto (0, 0)
    middle_point = np.mean(points, 0)
    centred = points - middle_point
    avg = np.mean(np.linalg.norm(centred, axis=1))
    factor = 2 ** 0.5 / avg
    scaling = np.diag([factor, factor, 1.0])
    shift = np.eye(3)
    shift[:2, 2] = -middle_point
    # and scale so the mean distance is sqrt 2
    H = scaling @ shift
    return H, centred * factor
""", """
    b = -np.array([l1[2], l2[2]], dtype=float)
    # the linear system of the two lines
    M = np.array([l1[:2], l2[:2]], dtype=float)
    if abs(np.linalg.det(M)) < 1e-12:
        return None  # no intersection: same direction
    return np.linalg.solve(M, b)
""")
HOSTILE = "</pre><script>alert('x')</script><img src=x onerror=alert(1)>\x1b[31m"
# A tenth honest answer, with hostile text in a comment and a string.
MALLORY = (f"""
    # {HOSTILE}
    n = points.shape[0]
    mean = points.sum(axis=0) / n
    diffs = points - mean
    rms = np.sqrt((diffs ** 2).sum(axis=1))
    q = np.sqrt(2) / rms.mean()
    T = np.array([[q, 0, -q * mean[0]], [0, q, -q * mean[1]], [0, 0, 1]])
    label = {HOSTILE!r}
    return T, diffs * q
""", """
    stacked = np.stack([l1, l2])
    w = np.linalg.det(stacked[:, :2])
    if abs(w) < 1e-12:
        return None
    x = np.linalg.det(stacked[:, 1:]) / w
    y = -np.linalg.det(stacked[:, [0, 2]]) / w
    return np.array([x, y])
""")
HONEST = {f"s{i + 1:02d}": (n, x) for i, (n, x) in enumerate(zip(NORMALIZE, INTERSECT,
                                                                   strict=True))}
# Starter code kept whole, next to nothing of their own (under copydetect's 25 characters).
STARTERS = {"starter1": ("    return np.eye(3), points\n", "    return None\n"),
            "starter2": ("    raise RuntimeError\n", "    pass\n")}


def _cell(kind, source, **nbgrader):
    maker = nbformat.v4.new_code_cell if kind == "code" else nbformat.v4.new_markdown_cell
    cell = maker(source)
    if nbgrader:
        meta = {"grade": False, "locked": False, "solution": False, "schema_version": 3}
        meta.update(nbgrader)
        cell.metadata["nbgrader"] = meta
    return cell


def release_notebook(bodies=None):
    """The release (stubs), or a student's copy with ``bodies`` for the two answer cells."""
    nb = nbformat.v4.new_notebook()
    cells = [_cell("markdown", "# Normalising image points"),
             _cell("code", SETUP, grade_id="setup", locked=True)]
    for number, (gid, starter) in enumerate(STARTER.items()):
        body = STUB if bodies is None else textwrap.dedent(bodies[number]).strip("\n")
        if bodies is not None:
            body = textwrap.indent(body, "    ") + "\n"
        cells.append(_cell("code", starter + body, grade_id=gid, solution=True))
        cells.append(_cell("code", f"assert callable({gid.split('_')[0]})",
                           grade_id=f"ps9_{gid}_test", grade=True, locked=True, points=1))
    nb.cells = cells
    return nb


def _run(source, name):
    """Define the answer cells' functions, as a kernel would."""
    space = {}
    exec(SETUP + source, space)  # noqa: S102 - the test's own code
    return space[name]


@pytest.fixture(scope="module")
def course(tmp_path_factory):
    root = tmp_path_factory.mktemp("similarity")
    (root / "source" / A).mkdir(parents=True)
    (root / "nbgrader_config.py").write_text(
        "c = get_config()\nc.CourseDirectory.course_id = 'testcourse'\n", encoding="utf-8")
    nbformat.write(release_notebook(), root / "source" / A / f"{NB}.ipynb")
    (root / "release" / A).mkdir(parents=True)
    nbformat.write(release_notebook(), root / "release" / A / f"{NB}.ipynb")
    students = {**HONEST, "copier": PLANTED, "mallory": MALLORY, **STARTERS}
    for student, bodies in students.items():
        folder = root / "submitted" / student / A
        folder.mkdir(parents=True)
        nbformat.write(release_notebook(bodies), folder / f"{NB}.ipynb")
    return Course(root)


def test_the_honest_solutions_are_correct_and_written_differently(course):
    """The class is what it says: every honest answer and the copy compute the same thing."""
    import numpy as np

    points = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 3.0], [1.0, 5.0]])
    lines = (np.array([1.0, -1.0, 0.0]), np.array([1.0, 1.0, -2.0]))
    for student, (normalize, intersect) in {**HONEST, "copier": PLANTED,
                                            "mallory": MALLORY}.items():
        nb = release_notebook((normalize, intersect))
        T, moved = _run(nb.cells[2].source, "normalize")(points)
        T = np.asarray(T)
        centred = moved - moved.mean(axis=0)
        assert np.allclose(moved.mean(axis=0), 0) and np.allclose(centred, moved), student
        assert np.linalg.norm(moved, axis=1).mean() == pytest.approx(np.sqrt(2)), student
        assert np.allclose((np.c_[points, np.ones(4)] @ T.T)[:, :2], moved), student
        assert np.allclose(_run(nb.cells[4].source, "intersect")(*lines), [1, 1]), student
        assert _run(nb.cells[4].source, "intersect")(lines[0], 2 * lines[0] + [0, 0, 1]) \
            is None, student
    sources = [n + x for n, x in HONEST.values()]
    assert len(set(sources)) == len(sources) >= 8


def test_the_planted_pair_ranks_first_far_above_every_honest_pair(course):
    subs = student_code(course, A)
    pairs = similar_pairs(subs, release_code(course, A))
    first = pairs[0]
    assert {first.first.student, first.second.student} == {"s03", "copier"}
    honest = [p for p in pairs
              if {p.first.student, p.second.student} <= {*HONEST, "mallory"}]
    assert honest, "honest answers share idioms: some pairs must show up"
    assert pairs[1:] and pairs[1:] == [p for p in pairs if p is not first]
    assert first.similarity > 2 * max(p.similarity for p in pairs[1:]), [
        (p.first.student, p.second.student, p.similarity) for p in pairs[:3]]
    assert first.similarity > 0.8


def test_only_the_answer_cells_are_compared(course):
    code = {s.student: s.code for s in student_code(course, A)}
    assert set(code) == {*HONEST, "copier", "mallory", *STARTERS}
    assert "import statistics" not in code["s01"]  # the setup cell is the release's
    assert "assert callable" not in code["s01"]  # so are the tests
    assert "np.column_stack([points, np.ones(len(points))])" in code["s01"]


def test_identical_starter_code_alone_does_not_make_a_pair_similar(course):
    subs = student_code(course, A)
    starters = [s for s in subs if s.student in STARTERS]
    both = {s.student for s in starters}
    pairs = similar_pairs(subs, release_code(course, A))
    assert not [p for p in pairs if {p.first.student, p.second.student} & both]
    # The control: without the release's fingerprints, the starter alone would pair them,
    # as closely as the planted copy.
    unfiltered = similar_pairs(starters)
    assert unfiltered and unfiltered[0].similarity > 0.8


def test_the_page_shows_pairs_side_by_side_escaped_and_offline(course, tmp_path):
    path, pairs = similarity_report(course, A, top=3, folder=tmp_path)
    page = path.read_text(encoding="utf-8")
    assert "An aid for reading, not a verdict" in page and "changes no grade" in page
    blocks = re.findall(r'<section class="pair-block" id="pair-(\d+)">(.*?)</section>', page,
                        flags=re.S)
    assert [b[0] for b in blocks] == ["1", "2", "3"]
    first = blocks[0][1]
    assert first.count("<pre>") == 2 and "<mark>" in first
    assert "s03" in first and "copier" in first
    marked = "".join(html.unescape(m) for m in re.findall(r"<mark>(.*?)</mark>", first,
                                                          flags=re.S))
    assert "np.linalg.solve(" in marked  # a shared span, shown in the students' own code
    assert "\ue000" not in page
    # Hostile code: shown as text, never as markup; no control character.
    path, pairs = similarity_report(course, A, top=len(pairs), folder=tmp_path)
    page = path.read_text(encoding="utf-8")
    assert re.search(r"<h2>\d+\. (mallory and s\d\d|s\d\d and mallory):", page)
    assert "<script" not in page and "<img" not in page and "\x1b" not in page
    assert "&lt;script&gt;alert(" in page
    assert not re.search(r"""(?:src|href)\s*=\s*["']?\s*(?:[a-z]+:|//)""", page, flags=re.I)
    assert "<link" not in page and "<script" not in page


def test_the_command_line_and_bad_input(course, tmp_path):
    out = tmp_path / "out"
    proc = subprocess.run(
        [sys.executable, "-m", "autograder", "--course", str(course.root), "--no-progress",
         "similarity", A, "--top", "2", "--out", str(out)],
        capture_output=True, text=True, env={**os.environ, "PATH": PATH}, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert (out / "similarity.html").is_file()
    assert "copier" in proc.stdout and "s03" in proc.stdout
    page = (out / "similarity.html").read_text(encoding="utf-8")
    assert page.count('class="pair-block"') == 2
    with pytest.raises(CourseError, match="at least 1"):
        similarity_report(course, A, top=0, folder=tmp_path)
    with pytest.raises(CourseError, match="unknown assignment"):
        similarity_report(course, "nope", folder=tmp_path)
