"""A synthetic class of submissions for an assignment, built from its source and release.

``make_class(course_dir, assignment)`` writes
``submitted/<student>/<assignment>/<assignment>.ipynb`` for

* ``correct``: the release with every solution cell replaced by the source's solution;
* ``blank``: the release notebook, unchanged;
* ``mistake-<name>``: the correct submission with the solution cell of one function replaced by a
  catalogued wrong variant (``MISTAKE_VARIANTS``; ``<name>`` is a key of
  ``projective_camera.mistakes.MISTAKES``),
* ``partial-<name>``: a variant right on only some hidden cases (``PARTIAL_VARIANTS``), which
  must get partial credit,

and returns, per student, the expected points of every autograded part. The expectation is
computed from the parts registry, not hard-coded: a mistake in function ``F`` loses exactly the
points of the parts whose ``Part.uses`` contain ``F``.

The course directory must hold ``source/<assignment>/`` and ``release/<assignment>/`` (run
``nbgrader generate_assignment`` first). Reused by the autograder's tests.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import nbformat
from coursecheck.parts import PARTS, parts_of

__all__ = ["MISTAKE_VARIANTS", "PARTIAL_VARIANTS", "Expected", "make_class", "part_points",
           "solution_cells"]

_SOLUTION_MARK = re.compile(r"^\s*### (BEGIN|END) SOLUTION\s*$")

#: assignment -> mistake name -> (function whose solution cell is replaced, the wrong cell).
MISTAKE_VARIANTS: dict[str, dict[str, tuple[str, str]]] = {
    "ps1_homogeneous": {
        "drop_w_without_dividing": ("from_homogeneous", '''
def from_homogeneous(points):
    points = np.asarray(points, dtype=float)
    return points[:, :-1]
'''),
    },
    "ps2_transformations": {
        "row_vs_column": ("apply_transform", '''
def apply_transform(M, points):
    points = np.asarray(points, dtype=float)
    X = np.hstack([points, np.ones((points.shape[0], 1))])
    Y = X @ np.asarray(M, dtype=float)
    return Y[:, :-1] / Y[:, -1:]
'''),
        "drop_w_without_dividing": ("apply_transform", '''
def apply_transform(M, points):
    points = np.asarray(points, dtype=float)
    X = np.hstack([points, np.ones((points.shape[0], 1))])
    return (X @ np.asarray(M, dtype=float).T)[:, :-1]
'''),
    },
    "ps3_rotations_extrinsics": {
        "axes_as_columns": ("rotation_from_axes", '''
def rotation_from_axes(u, v, n):
    return np.column_stack([u, v, n])
'''),
        "plus_RC": ("world_to_camera", '''
def world_to_camera(R, C):
    E = np.eye(4)
    E[:3, :3] = R
    E[:3, 3] = R @ C
    return E
'''),
        "translate_then_rotate_wrong_order": ("world_to_camera", '''
def world_to_camera(R, C):
    E = np.eye(4)
    E[:3, :3] = R
    E[:3, 3] = -C
    return E
'''),
        "R_instead_of_R_transpose": ("camera_to_world", '''
def camera_to_world(R, C):
    d = -R @ C                  # the translation of world_to_camera
    G = np.eye(4)
    G[:3, :3] = R               # should be R.T ...
    G[:3, 3] = -R @ d           # ... and -R.T @ d
    return G
'''),
    },
    "ps4_projection_matrix": {
        "no_perspective_divide": ("project", '''
def project(P, X):
    X = np.asarray(X, dtype=float)
    x = np.hstack([X, np.ones((X.shape[0], 1))]) @ np.asarray(P, dtype=float).T
    return x[:, :2]
'''),
    },
    "ps5_camera": {
        "swapped_principal_point": ("calibration_matrix", '''
def calibration_matrix(f, m_x, m_y, p_x, p_y, s):
    return np.array([[f * m_x, s, p_y], [0.0, f * m_y, p_x], [0.0, 0.0, 1.0]], dtype=float)
'''),
        "skew_wrong_entry": ("calibration_matrix", '''
def calibration_matrix(f, m_x, m_y, p_x, p_y, s):
    return np.array([[f * m_x, 0.0, p_x], [s, f * m_y, p_y], [0.0, 0.0, 1.0]], dtype=float)
'''),
        "plus_RC": ("projection_matrix", '''
def projection_matrix(K, R, C):
    return K @ R @ np.hstack([np.eye(3), np.reshape(C, (3, 1))])
'''),
        "minus_C_not_rotated": ("projection_matrix", '''
def projection_matrix(K, R, C):
    return K @ np.hstack([R, -np.reshape(C, (3, 1))])
'''),
        "K_instead_of_K_inverse": ("canonical_coordinates", '''
def canonical_coordinates(K, pixels):
    xi = np.asarray(pixels, dtype=float)
    x = np.hstack([xi, np.ones((len(xi), 1))]) @ np.asarray(K, dtype=float).T
    return x[:, :2] / x[:, 2:]
'''),
    },
}


#: assignment -> student -> (function, code) of a variant that is right on only some hidden
#: cases; its expected points are computed by scoring it in this process on the student's cases.
PARTIAL_VARIANTS: dict[str, dict[str, tuple[str, str]]] = {
    "ps1_homogeneous": {
        "partial-divide_by_w": ("are_projectively_equal", '''
def are_projectively_equal(a, b):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    # right for finite points; at infinity this divides by zero (nan: never equal)
    return bool(np.allclose(a / a[-1], b / b[-1]))
'''),
    },
}


def _partial_points(student: str, assignment: str, function: str, code: str, points: dict):
    import numpy as np
    from coursecheck.kernel import evaluate
    from coursecheck.scoring import cases_for, score
    from coursecheck.seeding import seed_for

    namespace = {"np": np}
    exec(compile(code, f"<{student}>", "exec"), namespace)  # noqa: S102 - our own test code
    out = {}
    for pid, pts in points.items():
        if function in PARTS[pid].uses:
            if PARTS[pid].call != function:
                raise ValueError(f"{pid}: partial variants must be the part's answer itself")
            seed = seed_for(student, assignment, pid)
            results = evaluate(namespace[function], cases_for(pid, seed))
            out[pid] = round(pts * score(pid, seed, results).fraction, 4)
        else:
            out[pid] = pts
    return out


@dataclass
class Expected:
    """What grading one synthetic submission must give.

    Attributes
    ----------
    parts : dict
        Autograded part id -> expected points.
    mistake : str or None
        The catalogued mistake the submission contains.
    broken : list of str
        The parts the mistake breaks (they must score 0 and, for at least one of them, the
        feedback must name the mistake).
    """

    parts: dict = field(default_factory=dict)
    mistake: str | None = None
    broken: list = field(default_factory=list)

    @property
    def total(self) -> float:
        """The expected score of the autograded parts."""
        return float(sum(self.parts.values()))


def _notebook(course_dir: Path, step: str, assignment: str):
    path = Path(course_dir) / step / assignment / f"{assignment}.ipynb"
    if not path.exists():
        raise FileNotFoundError(f"{path} is missing (run nbgrader generate_assignment first)")
    return nbformat.read(path, as_version=4)


def part_points(nb) -> dict:
    """Return autograded part id -> points, read from a notebook's nbgrader metadata."""
    out = {}
    for cell in nb.cells:
        meta = cell.metadata.get("nbgrader", {})
        if cell.cell_type == "code" and meta.get("grade") and not meta.get("solution"):
            out[meta["grade_id"]] = float(meta["points"])
    return out


def solution_cells(nb) -> dict:
    """Return grade id -> source (solution markers removed) of a source notebook's solutions."""
    out = {}
    for cell in nb.cells:
        meta = cell.metadata.get("nbgrader", {})
        if meta.get("solution"):
            lines = [ln for ln in cell.source.splitlines() if not _SOLUTION_MARK.match(ln)]
            out[meta["grade_id"]] = "\n".join(lines)
    return out


def _fill(release, solutions: dict, replace: dict | None = None):
    nb = nbformat.from_dict(release)
    for cell in nb.cells:
        meta = cell.metadata.get("nbgrader", {})
        if meta.get("solution"):
            grade_id = meta["grade_id"]
            cell.source = (replace or {}).get(grade_id, solutions[grade_id])
    return nb


def _write(course_dir: Path, student: str, assignment: str, nb) -> None:
    target = Path(course_dir) / "submitted" / student / assignment
    target.mkdir(parents=True, exist_ok=True)
    nbformat.write(nb, target / f"{assignment}.ipynb")


def make_class(course_dir, assignment: str) -> dict:
    """Write the synthetic submissions of one assignment and return what grading must give.

    Parameters
    ----------
    course_dir : path-like
        An nbgrader course directory with ``source/<assignment>`` and ``release/<assignment>``.
    assignment : str
        The assignment id.

    Returns
    -------
    expected : dict
        Student id -> :class:`Expected` (per-part points, the mistake, the broken parts).
    """
    course_dir = Path(course_dir)
    source = _notebook(course_dir, "source", assignment)
    release = _notebook(course_dir, "release", assignment)
    points = part_points(source)
    registered = parts_of(assignment)
    if set(points) != set(registered):
        raise ValueError(f"{assignment}: notebook parts {sorted(points)} differ from the "
                         f"registry {sorted(registered)}")
    solutions = solution_cells(source)

    expected = {}
    _write(course_dir, "correct", assignment, _fill(release, solutions))
    expected["correct"] = Expected(parts=dict(points))
    _write(course_dir, "blank", assignment, nbformat.from_dict(release))
    expected["blank"] = Expected(parts={pid: 0.0 for pid in points})

    for mistake, (function, code) in MISTAKE_VARIANTS.get(assignment, {}).items():
        cell_id = f"{function}_code"
        if cell_id not in solutions:
            raise KeyError(f"{assignment}: no solution cell {cell_id}")
        nb = _fill(release, solutions, {cell_id: code.strip("\n")})
        student = f"mistake-{mistake}"
        _write(course_dir, student, assignment, nb)
        broken = [pid for pid in points if function in PARTS[pid].uses]
        expected[student] = Expected(
            parts={pid: (0.0 if pid in broken else pts) for pid, pts in points.items()},
            mistake=mistake, broken=broken,
        )
    for student, (function, code) in PARTIAL_VARIANTS.get(assignment, {}).items():
        nb = _fill(release, solutions, {f"{function}_code": code.strip("\n")})
        _write(course_dir, student, assignment, nb)
        parts = _partial_points(student, assignment, function, code, points)
        broken = [pid for pid in points if function in PARTS[pid].uses]
        expected[student] = Expected(parts=parts, broken=broken)
    return expected
