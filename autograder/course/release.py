"""``autograder release``: nbgrader's generate_assignment, plus a zip to hand out."""

from __future__ import annotations

import zipfile
from pathlib import Path

import nbformat

from autograder.course.directory import Course, run_nbgrader

#: Cell metadata for the instructor only: nbgrader's generate_assignment keeps a cell's other
#: metadata, so a release would hand it to the students. A written part's rubric is its mark
#: scheme (grading reads it from ``source/``).
PRIVATE_CELL_METADATA = ("rubric",)


def strip_private_metadata(folder: Path) -> int:
    """Remove :data:`PRIVATE_CELL_METADATA` from the notebooks in ``folder`` (a release).

    Returns
    -------
    int
        How many cells lost a key.

    """
    count = 0
    for path in sorted(Path(folder).glob("*.ipynb")):
        nb = nbformat.read(path, as_version=4)
        found = [cell for cell in nb.cells
                 if any(key in cell.get("metadata", {}) for key in PRIVATE_CELL_METADATA)]
        for cell in found:
            for key in PRIVATE_CELL_METADATA:
                cell.metadata.pop(key, None)
        if found:
            nbformat.write(nb, path)
            count += len(found)
    return count


def release(course: Course, assignment: str, output: Path | None = None) -> Path:
    """Generate the student version of ``assignment`` and zip it.

    Runs ``nbgrader generate_assignment`` (which also records the assignment's structure in
    the gradebook), takes the instructor's cell metadata (rubrics) out of the released
    notebooks and zips ``release/<assignment>/`` with ``<assignment>/`` as its root.

    Parameters
    ----------
    course : Course
        The course.
    assignment : str
        The assignment id.
    output : Path, optional
        Where to write the zip (default ``<course>/handout/<assignment>.zip``).

    Returns
    -------
    zip_path : Path

    """
    course.check_assignment(assignment)
    run_nbgrader(course, "generate_assignment", assignment, "--force")
    folder = course.step("release", None, assignment)
    strip_private_metadata(folder)
    target = Path(output) if output else course.root / "handout" / f"{assignment}.zip"
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_name(target.name + ".tmp")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as archive:
        for path in sorted(folder.rglob("*")):
            rel = path.relative_to(folder)
            if path.is_file() and not any(p.startswith(".") for p in rel.parts):
                archive.write(path, f"{assignment}/{rel.as_posix()}")
    tmp.replace(target)
    return target
