"""``autograder release``: nbgrader's generate_assignment, plus a zip to hand out."""

from __future__ import annotations

import zipfile
from pathlib import Path

from autograder.course.directory import Course, run_nbgrader


def release(course: Course, assignment: str, output: Path | None = None) -> Path:
    """Generate the student version of ``assignment`` and zip it.

    Runs ``nbgrader generate_assignment`` (which also records the assignment's structure in
    the gradebook) and zips ``release/<assignment>/`` with ``<assignment>/`` as its root.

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
