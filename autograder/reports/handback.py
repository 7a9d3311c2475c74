"""``autograder handback``: feedback back to students, per student and as the LMS's upload.

From the pages ``autograder feedback`` wrote and the grades in the gradebook, this writes

* ``handback/ASSIGNMENT/students/STUDENT.zip`` for every student with a feedback page:
  ``STUDENT/ASSIGNMENT/grade.txt`` (the grade, the late penalty and lateness when known,
  written answers not graded yet), the feedback pages and ``_static/mathjax``, so the pages
  typeset their math offline once unzipped (``--lms zip`` writes only these);
* ``--lms canvas``: ``handback/ASSIGNMENT/ASSIGNMENT-canvas.zip`` for Canvas's "Re-Upload
  Submissions", flat files named as Canvas's own download names them,
  ``<name>_<user id>_<file id>_<file>``: Canvas matches a file back to its student by the user
  id and the id of the file that student submitted, which only the download holds, so the
  download collected is given with ``--from``;
* ``--lms moodle``: ``handback/ASSIGNMENT/ASSIGNMENT-moodle.zip`` for Moodle's "Upload multiple
  feedback files in a zip": one folder per participant,
  ``<Full Name>_<participant id>_assignsubmission_file_``, as Moodle's download names them
  (the participant id from the roster's ``moodle id`` column).

In the LMS bundles the pages are the same files; there MathJax (which they load only from
beside themselves) is absent, so formulas show as their TeX source. ``dry_run`` says what
would go to whom and writes nothing. Every name written is built from the roster's ids and
names made safe (:func:`safe_component`), never from a name in a download.
"""

from __future__ import annotations

import os
import re
import unicodedata
import zipfile
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath

from autograder.course.directory import Course, CourseError, valid_student_id
from autograder.intake.layouts import CANVAS
from autograder.intake.roster import load_roster
from autograder.protocol import clean_text
from autograder.reports.export import grade_rows

__all__ = ["LMS_FORMATS", "Parcel", "safe_component", "grade_text", "parcels", "handback",
           "format_plan"]

LMS_FORMATS = ("zip", "canvas", "moodle")

#: Moodle's folder suffix for a participant's files (its download's, and its import's).
MOODLE_SUFFIX = "_assignsubmission_file_"

#: Characters kept in a name written into a bundle: letters and digits of any script, space,
#: and . - ' (no path separator; no underscore in a name or id part, since both LMSs split
#: their names on "_").
_UNSAFE = re.compile(r"[^\w .'-]|_", re.UNICODE)
_UNSAFE_IN_FILE = re.compile(r"[^\w .'-]", re.UNICODE)


@dataclass
class Parcel:
    """What goes back to one student."""

    student: str
    pages: list = field(default_factory=list)  # feedback pages (Path)
    grade: str = ""  # the text of grade.txt
    to: str = ""  # whom it goes to, as --dry-run says it
    prefix: str = ""  # Canvas: "<name>_<user id>_<file id>_"; Moodle: the participant folder
    skipped: str = ""  # why this student gets nothing in the LMS bundle ("" if they do)


def safe_component(text: str, fallback: str, limit: int = 80, underscores: bool = False) -> str:
    """Return ``text`` as one safe path component (never empty, '.', '..' or hidden).

    Student-typed names (the roster's, from the LMS) may hold separators, controls, bidi
    overrides or ``..``: only letters, digits, space and ``. - '`` (and ``_`` if
    ``underscores``) are kept, runs of dots become one, the result is NFC-normalised, stripped
    of leading dots and cut at ``limit`` characters.
    """
    cleaned = unicodedata.normalize("NFC", clean_text(str(text), 4 * limit))
    unsafe = _UNSAFE_IN_FILE if underscores else _UNSAFE
    cleaned = re.sub(r"\.{2,}", ".", unsafe.sub("", cleaned))  # no ".." anywhere in a name
    cleaned = cleaned.strip().lstrip(".").strip()[:limit].strip()
    return cleaned if cleaned and cleaned not in (".", "..") else fallback


def _number(value) -> str:
    return f"{float(value):g}"


def grade_text(row: dict, assignment: str) -> str:
    """Return grade.txt: the score, the penalty and lateness, and what is not graded yet."""
    lines = [f"{assignment}: {_number(row['score'])} / {_number(row['max_score'])}"]
    penalty = float(row.get("late_submission_penalty") or 0.0)
    if penalty:
        lines.append(f"raw score {_number(row['raw_score'])}, late penalty {_number(penalty)}")
    lines.append(f"lateness: {lateness_of(row)}")
    if row.get("waiting"):
        lines.append("written answers not graded yet (the score so far does not count them): "
                     + ", ".join(clean_text(w, 100) for w in row["waiting"]))
    return "\n".join(lines) + "\n"


def lateness_of(row: dict) -> str:
    """Return the row's lateness as :mod:`autograder.intake.lateness` states it.

    The hook for lateness: :func:`autograder.reports.export.grade_rows` puts the text in
    ``lateness``
    (from the course's due dates, extensions and the LMS's record); a course without due dates
    says "no due date".
    """
    return clean_text(row.get("lateness") or "not known", 200)


def _canvas_ids(download, roster) -> dict:
    """Student -> (user id, file id) from the names in a Canvas download (zip or folder).

    Only the names are read (with the layout reader's own pattern), never a file's content;
    a name whose user id the roster does not hold is passed over. Of several files of one
    student, the highest file id (the latest upload) is taken.
    """
    download = Path(download)
    if zipfile.is_zipfile(download):
        with zipfile.ZipFile(download) as archive:
            names = archive.namelist()
    elif download.is_dir():
        names = [p.relative_to(download).as_posix() for p in download.rglob("*") if p.is_file()]
    else:
        raise CourseError(f"--from {download}: expected the Canvas download collected (a zip "
                          "or its unzipped folder), found neither")
    found = {}
    for name in names:
        parts = PurePosixPath(name).parts
        match = CANVAS.match(parts[-1]) if 1 <= len(parts) <= 2 else None
        if not match or len(match["uid"]) > 20 or len(match["sid"]) > 20:
            continue
        student = roster.find("canvas_id", match["uid"])
        if student is None:
            continue
        ids = (match["uid"], match["sid"])
        if student not in found or int(ids[1]) > int(found[student][1]):
            found[student] = ids
    return found


def _roster_row(roster, student):
    return next((row for row in roster.rows if row.get("id") == student), {})


def parcels(course: Course, assignment: str, lms: str = "zip", download=None,
            final: bool = False) -> list:
    """Return one :class:`Parcel` per student with a feedback page, in student order.

    Raises
    ------
    CourseError
        Unknown ``lms``, no feedback pages (run ``autograder feedback`` first), or Canvas
        without ``download``.

    """
    if lms not in LMS_FORMATS:
        raise CourseError(f"--lms must be one of {', '.join(LMS_FORMATS)}, not {lms!r}")
    course.check_assignment(assignment)
    if lms == "canvas" and download is None:
        raise CourseError("Canvas matches a re-uploaded file to its student by the user id "
                          "and the submitted file's id in its download's names: give the "
                          "download you collected with --from")
    roster = load_roster(course)
    canvas = _canvas_ids(download, roster) if lms == "canvas" else {}
    rows, _ = grade_rows(course, assignment, final=final)
    feedback_root = course.root / "feedback"
    found = []
    for row in sorted(rows, key=lambda r: r["student_id"]):
        student = row["student_id"]
        if valid_student_id(student):
            continue  # no folder of feedback/ can be named by it (nbgrader's own ids)
        pages = sorted((feedback_root / student / assignment).glob("*.html"))
        if not pages:
            continue
        parcel = Parcel(student, pages, grade_text(row, assignment))
        name = roster.name_of(student)
        if lms == "canvas":
            if student in canvas:
                uid, sid = canvas[student]
                slug = safe_component(name.lower().replace(" ", ""), "student").replace(" ", "")
                parcel.prefix = f"{slug}_{uid}_{sid}_"
                parcel.to = f"Canvas user {uid} (file {sid})"
            else:
                parcel.skipped = "not in the Canvas download given with --from"
        elif lms == "moodle":
            participant = str(_roster_row(roster, student).get("moodle_id") or "")
            if participant.isdigit() and len(participant) <= 20:
                parcel.prefix = (f"{safe_component(name, 'Participant')}_{participant}"
                                 f"{MOODLE_SUFFIX}")
                parcel.to = f"Moodle participant {participant}"
            else:
                parcel.skipped = "no Moodle participant id in the roster's moodle id column"
        found.append(parcel)
    if not found:
        raise CourseError(f"no feedback pages for {assignment} in {feedback_root}: run "
                          f"`autograder feedback {assignment}` first")
    return found


def _bundle_entries(parcel: Parcel, assignment: str, lms: str) -> list:
    """(name in the LMS bundle, bytes) of one student's files."""
    # Canvas: flat files after the "<name>_<user id>_<file id>_" prefix; Moodle: files in the
    # participant's folder.
    start = parcel.prefix if lms == "canvas" else f"{parcel.prefix}/"
    stem = safe_component(assignment, "assignment", underscores=True)
    entries = [(f"{start}{stem}-grade.txt", parcel.grade.encode("utf-8"))]
    entries += [(f"{start}{stem}-{safe_component(p.stem, 'notebook', underscores=True)}"
                 "-feedback.html", p.read_bytes()) for p in parcel.pages]
    return entries


def _checked(name: str) -> str:
    """Refuse a zip entry name that could leave the folder it is unzipped into."""
    path = PurePosixPath(name)
    if path.is_absolute() or any(p in ("", ".", "..") for p in path.parts) or "\\" in name:
        raise CourseError(f"refusing to write the zip entry {name!r}")  # cannot happen
    return name


def _write_zip(target: Path, entries):
    """Write ``entries`` ((name, bytes or Path)) to ``target`` atomically."""
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_name(f".{target.name}.tmp")
    try:
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as archive:
            for name, data in entries:
                if isinstance(data, Path):
                    archive.write(data, _checked(name))
                else:
                    archive.writestr(_checked(name), data)
        os.replace(tmp, target)
    finally:
        tmp.unlink(missing_ok=True)


def _student_zip_entries(course, parcel, assignment):
    # A student id is nbgrader's (valid_student_id: no separator, no leading dot, no "..").
    folder = f"{parcel.student}/{safe_component(assignment, 'assignment', underscores=True)}"
    entries = [(f"{folder}/grade.txt", parcel.grade.encode("utf-8"))]
    entries += [(f"{folder}/{safe_component(p.name, 'feedback.html', underscores=True)}", p)
                for p in parcel.pages]
    static = course.root / "feedback" / "_static"
    if static.is_dir():
        # MathJax's files, not feedback's own bookkeeping (.source names the install path)
        entries += [(f"_static/{p.relative_to(static).as_posix()}", p)
                    for p in sorted(static.rglob("*")) if p.is_file() and not p.is_symlink()
                    and not any(part.startswith(".") for part in p.relative_to(static).parts)]
    return entries


def format_plan(found, assignment: str, lms: str) -> str:
    """Return what goes to whom: one line per student, then the students left out."""
    lines = []
    for parcel in found:
        score = parcel.grade.splitlines()[0].split(": ", 1)[1]
        lateness = next(line for line in parcel.grade.splitlines()
                        if line.startswith("lateness: "))[len("lateness: "):]
        files = ", ".join(p.name for p in parcel.pages)
        where = f" -> {parcel.to}" if parcel.to else ""
        left = f" [not in the {lms} bundle: {parcel.skipped}]" if parcel.skipped else ""
        waits = "; written answers not graded yet" if "not graded yet" in parcel.grade else ""
        lines.append(f"{parcel.student}{where}: {assignment} {score}, {lateness}{waits}; "
                     f"{files}{left}")
    return "\n".join(lines)


def handback(course: Course, assignment: str, lms: str = "zip", download=None,
             output: Path | None = None, dry_run: bool = False, final: bool = False):
    """Write the per-student zips and the LMS's bundle (nothing when ``dry_run``).

    Parameters
    ----------
    course : Course
        The course.
    assignment : str
        The assignment whose feedback goes back.
    lms : {"zip", "canvas", "moodle"}
        Which bundle besides the per-student zips.
    download : Path, optional
        Canvas: the download collected (its names hold the ids Canvas matches on).
    output : Path, optional
        The folder to write into (default ``handback/ASSIGNMENT``).
    dry_run : bool
        Only say what would be sent to whom.
    final : bool
        Count written answers nobody graded yet as 0 (as ``export --final``).

    Returns
    -------
    (plan, written) : (str, list of Path)
        What goes to whom (:func:`format_plan`) and the files written (none for a dry run).

    """
    found = parcels(course, assignment, lms, download, final)
    plan = format_plan(found, assignment, lms)
    if dry_run:
        return plan, []
    folder = Path(output) if output else course.root / "handback" / assignment
    # Everything is read before anything is written: a page that cannot be read stops the
    # command before it leaves a bundle without that student.
    bundle = [entry for parcel in found if parcel.prefix
              for entry in _bundle_entries(parcel, assignment, lms)]
    written = []
    for parcel in found:
        target = folder / "students" / f"{parcel.student}.zip"
        _write_zip(target, _student_zip_entries(course, parcel, assignment))
        written.append(target)
    if lms != "zip":
        target = folder / f"{safe_component(assignment, 'assignment', underscores=True)}-{lms}.zip"
        _write_zip(target, bundle)
        written.append(target)
    return plan, written
