"""A tiny nbgrader course and synthetic submissions, for the tests and the benchmark.

The course has one assignment, ``ps1_homogeneous``, with one notebook whose two test cells
are real coursecheck parts (``ps1_to_homogeneous``, 2 points; ``ps1_from_homogeneous``,
3 points) and one manually graded written answer (1 point).
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import nbformat

ASSIGNMENT = "ps1_homogeneous"
NOTEBOOK = "homogeneous"

CORRECT = {
    "to_homogeneous_answer": (
        "def to_homogeneous(points):\n"
        "    points = np.asarray(points, dtype=float)\n"
        "    return np.hstack([points, np.ones((len(points), 1))])\n"
    ),
    "from_homogeneous_answer": (
        "def from_homogeneous(points):\n"
        "    points = np.asarray(points, dtype=float)\n"
        "    return points[:, :-1] / points[:, -1:]\n"
    ),
    "written_answer": "A point at infinity has w = 0.",
}

MISTAKE_DROP_W = (
    "def from_homogeneous(points):\n"
    "    points = np.asarray(points, dtype=float)\n"
    "    return points[:, :-1]\n"
)


def _cell(kind, source, **nbgrader):
    maker = nbformat.v4.new_code_cell if kind == "code" else nbformat.v4.new_markdown_cell
    cell = maker(source)
    if nbgrader:
        meta = {"grade": False, "locked": False, "solution": False, "schema_version": 3}
        meta.update(nbgrader)
        cell.metadata["nbgrader"] = meta
    return cell


def source_notebook():
    """Return the instructor's notebook (solutions and hidden tests included)."""
    nb = nbformat.v4.new_notebook()
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3",
                                 "language": "python"}
    nb.cells = [
        _cell("markdown", "# Homogeneous coordinates\n\nImplement two functions."),
        _cell("code", "import numpy as np\nfrom coursecheck import check",
              grade_id="setup", locked=True),
        _cell("code", "def to_homogeneous(points):\n    ### BEGIN SOLUTION\n"
              "    points = np.asarray(points, dtype=float)\n"
              "    return np.hstack([points, np.ones((len(points), 1))])\n"
              "    ### END SOLUTION\n", grade_id="to_homogeneous_answer", solution=True),
        _cell("code", "assert callable(to_homogeneous)\n### BEGIN HIDDEN TESTS\n"
              "check(\"ps1_to_homogeneous\", to_homogeneous, points=2)\n"
              "### END HIDDEN TESTS", grade_id="ps1_to_homogeneous", grade=True, locked=True,
              points=2),
        _cell("code", "def from_homogeneous(points):\n    ### BEGIN SOLUTION\n"
              "    points = np.asarray(points, dtype=float)\n"
              "    return points[:, :-1] / points[:, -1:]\n    ### END SOLUTION\n",
              grade_id="from_homogeneous_answer", solution=True),
        _cell("code", "assert callable(from_homogeneous)\n### BEGIN HIDDEN TESTS\n"
              "check(\"ps1_from_homogeneous\", from_homogeneous, points=3)\n"
              "### END HIDDEN TESTS", grade_id="ps1_from_homogeneous", grade=True, locked=True,
              points=3),
        _cell("markdown", "What is a point at infinity?"),
        _cell("markdown", "YOUR ANSWER HERE", grade_id="written_answer", grade=True,
              solution=True, points=1),
    ]
    return nb


def make_course(root) -> Path:
    """Write the course (config and source) under ``root``; return its directory."""
    root = Path(root)
    (root / "source" / ASSIGNMENT).mkdir(parents=True, exist_ok=True)
    (root / "nbgrader_config.py").write_text(
        "c = get_config()\nc.CourseDirectory.course_id = 'testcourse'\n"
        "c.Autograder.checker = 'coursecheck.grading:CHECKER'\n", encoding="utf-8")
    nbformat.write(source_notebook(), root / "source" / ASSIGNMENT / f"{NOTEBOOK}.ipynb")
    (root / "source" / ASSIGNMENT / "data.txt").write_text("1 2 3\n", encoding="utf-8")
    return root


def released_course(root, template) -> Path:
    """Copy a released tiny course to ``root``; return its directory.

    A test that would make the course and release it unchanged gets the same folder this way
    without running nbgrader's generate_assignment again (about 5 s of CPU): the release writes
    no absolute path of the course anywhere (not in ``release/``, the handout zip or the
    gradebook), so a copy is a course released at ``root``.

    Parameters
    ----------
    root : path-like
        The course folder to create (it must not exist).
    template : path-like
        A course made by :func:`make_course` and released by ``autograder release
        ps1_homogeneous`` (the ``tiny_released`` fixture of ``tests/conftest.py``).

    Returns
    -------
    Path
        ``root``.

    """
    root = Path(root)
    # copytree's copy2 keeps the files' times, so source/ stays no newer than release/.
    shutil.copytree(template, root, symlinks=True)
    return root


def student_notebook(release_nb, answers=None, extra=(), mutate=None):
    """Return a student's notebook: the release with some answer cells filled in.

    Parameters
    ----------
    release_nb : nbformat.NotebookNode
        The release version of the notebook.
    answers : dict, optional
        grade_id -> new source of that answer cell.
    extra : sequence of (grade_id, source)
        Unmarked code cells inserted after the cell with that grade_id.
    mutate : callable, optional
        ``mutate(nb)`` edits the notebook further (attacks on its structure).

    """
    nb = nbformat.from_dict(json.loads(json.dumps(release_nb)))
    answers = answers or {}
    cells = []
    for cell in nb.cells:
        gid = cell.metadata.get("nbgrader", {}).get("grade_id")
        if gid in answers:
            cell.source = answers[gid]
        cells.append(cell)
        for after, source in extra:
            if after == gid:
                cells.append(nbformat.v4.new_code_cell(source))
    nb.cells = cells
    if mutate:
        mutate(nb)
    return nb


def write_submission(folder, student, nb, assignment=ASSIGNMENT, name=NOTEBOOK):
    """Write ``nb`` as ``folder/student/assignment/name.ipynb``; return the path."""
    target = Path(folder) / student / assignment
    target.mkdir(parents=True, exist_ok=True)
    path = target / f"{name}.ipynb"
    if isinstance(nb, bytes):
        path.write_bytes(nb)
    else:
        nbformat.write(nb, path)
    return path
