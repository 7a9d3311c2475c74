"""How the downloads instructors get are laid out: each file to (student, path in the folder).

``autograder collect`` reads, as a folder or a zip:

* nbgrader's ``STUDENT/ASSIGNMENT/*.ipynb``, also under one wrapping folder
  (``ps1_submissions/STUDENT/ASSIGNMENT/...``);
* Canvas's "Download submissions": flat files ``<name>_[late_]<user id>_<submission id>_<file>``
  (Canvas's ``-1``, ``-2`` suffixes on a re-uploaded file name are dropped, and kept as the
  file's place in Canvas's order of uploads, with the submission id; ``late_`` is Canvas's own
  verdict, kept as :attr:`Placed.lms_late`);
* Moodle's "Download all submissions": a folder per student
  ``<Full Name>_<participant id>_assignsubmission_file_`` holding the file;
* GitHub Classroom: a folder of clones ``<assignment>-<github user>``;
* a flat folder of ``<student id>.ipynb`` (for an assignment of one notebook).

LMS ids are mapped to student ids by the imported roster (:mod:`autograder.intake.roster`) only;
a file that no roster row matches is rejected by name, never imported under a guessed id.
"""

from __future__ import annotations

import re

from autograder.course.directory import valid_student_id

__all__ = ["place"]

CANVAS = re.compile(r"^(?P<name>[^_/]+)_(?:(?P<late>late)_)?(?P<uid>\d+)_(?P<sid>\d+)_"
                    r"(?P<file>.+)$", re.IGNORECASE)
CANVAS_COPY = re.compile(r"^(?P<stem>.+?)-(?P<copy>\d{1,6})(?P<ext>\.ipynb)$")
MOODLE = re.compile(r"^(?P<name>.+)_(?P<id>\d+)_assign(?:submission|feedback)_\w*$")


class Placed:
    """Where one file of a download goes (``student`` None: rejected or ignored).

    ``lms_late`` is the LMS's verdict on lateness (Canvas's ``late_`` flag: True or False;
    None where the layout has none), ``order`` the LMS's order of uploads where its names
    give one (Canvas: the ``-N`` copy number, then the submission id), used to tell the latest
    of several files for one notebook when no LMS time does.
    """

    def __init__(self, student=None, rest=(), outcome="", reason="", note="", lms_late=None,
                 order=()):
        self.student, self.rest = student, list(rest)
        self.outcome, self.reason, self.note = outcome, reason, note
        self.lms_late, self.order = lms_late, tuple(order)

    @property
    def lms_times_trusted(self) -> bool:
        """Whether the times of this file in a zip are the LMS's record (Canvas, Moodle).

        The LMS writes those zips itself, and a browser upload carries no time of the
        student's; any other layout's zip may have been made by anyone, a clone's commit
        times by the student's machine.
        """
        return self.note.startswith(("Canvas", "Moodle"))


def _canvas_file(name: str):
    """Return the file name without Canvas's ``-N`` copy suffix, and N (0 without one)."""
    match = CANVAS_COPY.match(name)
    if not match:
        return name, 0
    return match["stem"] + match["ext"], int(match["copy"])


def _number(digits: str) -> int:
    """Return a numeral from a file name as an int (a huge one sorts last, never raises)."""
    return int(digits) if len(digits) <= 18 else 10**18


def _from_roster(roster, column: str, lms_id: str, who: str, file_name: str, note: str,
                 **lms):
    """Place the file under the student whose roster ``column`` is ``lms_id``, or reject it.

    An id that no roster row holds is never imported under a guessed student id: the reason
    names the LMS's own name for the person and the roster column to fill.
    """
    student = roster.find(column, lms_id)
    if student is None:
        return Placed(outcome="rejected", reason=f"{who} is not in the roster's {column} "
                      "column (`autograder roster import`); not imported")
    return Placed(student, [file_name], note=note, **lms)


def _github(parts, assignment):
    prefix = f"{assignment}-"
    for index, part in enumerate(parts[:-1]):
        if part.startswith(prefix) and len(part) > len(prefix):
            return index, part[len(prefix):]
    return None


def place(parts, assignment: str, notebooks, roster) -> Placed:
    """Say where the file at ``parts`` (path components in the download) goes.

    Parameters
    ----------
    parts : list of str
        The file's path in the download (a wrapping folder included).
    assignment : str
        The assignment collected.
    notebooks : collection of str
        The assignment's notebook names (without ``.ipynb``).
    roster : autograder.intake.roster.Roster
        LMS ids -> student ids.

    Returns
    -------
    Placed

    """
    name = parts[-1]
    if name.lower().endswith(".zip"):
        return Placed(outcome="rejected", reason="a zip inside the download: unzip it and "
                      "collect its folder (nested archives are not opened)")
    if any(p == ".git" for p in parts[:-1]) or name.startswith("."):
        return Placed(outcome="ignored", reason="version control or hidden file")
    for part in parts[:-1]:
        match = MOODLE.match(part)
        if match:
            return _from_roster(roster, "moodle_id", match["id"], f"Moodle participant "
                                f"{match['name']!r} (id {match['id']})", name, "Moodle")
    found = _github(parts, assignment)
    if found is not None:
        _, user = found
        placed = _from_roster(roster, "github", user, f"GitHub user {user!r}", name,
                              "GitHub Classroom")
        if placed.student is not None and not name.endswith(".ipynb"):
            return Placed(outcome="ignored", reason="not a notebook (a file of the clone)")
        return placed
    for wrap in (0, 1):
        if len(parts) >= wrap + 3 and parts[wrap + 1] == assignment:
            return Placed(parts[wrap], parts[wrap + 2:], note="nbgrader")
    if len(parts) <= 2:
        match = CANVAS.match(name)
        if match:
            note = "Canvas, marked late" if match["late"] else "Canvas"
            file_name, copy = _canvas_file(match["file"])
            return _from_roster(roster, "canvas_id", match["uid"], f"Canvas user "
                                f"{match['name']!r} (id {match['uid']})", file_name, note,
                                lms_late=bool(match["late"]),
                                order=(copy, _number(match["sid"])))
        if name.endswith(".ipynb"):
            stem = name[: -len(".ipynb")]
            if len(notebooks) == 1 and stem not in notebooks and not valid_student_id(stem):
                return Placed(stem, [f"{next(iter(notebooks))}.ipynb"], note="flat")
            return Placed(outcome="rejected", reason="a notebook outside any student's folder "
                          "(expected STUDENT/" + assignment + "/*.ipynb, an LMS download or "
                          "STUDENT_ID.ipynb)")
    if len(parts) in (3, 4) and parts[-2] != assignment:
        return Placed(outcome="ignored", reason=f"not for {assignment}")
    return Placed(outcome="rejected", reason="not in a layout collect reads (nbgrader's "
                  f"STUDENT/{assignment}/, Canvas, Moodle, GitHub Classroom or "
                  "STUDENT_ID.ipynb)")
