"""``autograder collect``: import submissions into nbgrader's ``submitted/``, validating all.

Input is a folder or a zip in one of the layouts of :mod:`autograder.intake.layouts` (nbgrader's
``STUDENT_ID/ASSIGNMENT/*.ipynb`` under at most one wrapping folder, Canvas, Moodle, GitHub
Classroom, flat ``STUDENT_ID.ipynb``). Every file is reported with what was done with it and
why; a student's submission is imported whole or not at all; nothing already collected is
lost (a replaced submission whose notebooks changed is moved to ``.autograder/replaced/``).
:attr:`Report.ok` is the exit status's rule: every file imported or ignored for a reason that
is not an error, and at least one submission imported.

Resubmissions in one download (Canvas's ``-1`` copies, a participant's Moodle files in two
merged downloads): the latest of a student's files for one notebook is taken, by the LMS's
record of time (the file's time in a Canvas or Moodle zip, :mod:`autograder.intake.lateness` says
why it is trusted) and then by Canvas's numbering; the earlier ones are kept in
``.autograder/superseded/ASSIGNMENT/STUDENT/`` (:func:`superseded`, listed by
``autograder status``), and the summary names the file taken. Where nothing the LMS recorded
orders them (two clones of one GitHub user, two nbgrader folders), none is guessed: none is
imported, and the reason says to collect them one at a time.
"""

from __future__ import annotations

import datetime as dt
import hashlib
import json
import os
import shutil
import stat
import uuid
import zipfile
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath

import nbformat
from tqdm import tqdm

from autograder.course.directory import (
    Course,
    CourseError,
    atomic_write,
    grade_id_of,
    valid_student_id,
)
from autograder.gradebook.writer import GradebookWriter, SchemaError, check_schema
from autograder.grading.notebooks import MAX_NOTEBOOK_BYTES, BadNotebook, read_student_notebook
from autograder.intake.lateness import rules_from_config
from autograder.intake.layouts import place
from autograder.intake.roster import load_roster
from autograder.intake.stamps import _parse_stamp, read_attempt, stamp_path
from autograder.protocol import clean_text
from autograder.tables import Column, format_rows

__all__ = ["collect", "Report", "stamp_path", "collection_time", "superseded"]

MAX_ENTRIES = 20_000
MAX_TOTAL_BYTES = 1024**3
MAX_RATIO = 200


@dataclass
class Report:
    """What collect did: one row per accepted submission and per rejected file."""

    rows: list = field(default_factory=list)

    def add(self, who, outcome, reason):
        """Add a row (file names from an upload may hold anything: made safe to print)."""
        self.rows.append({"who": clean_text(who, 300), "outcome": outcome,
                          "reason": clean_text(reason, 500)})

    @property
    def accepted(self):
        """Students whose submission was imported."""
        return [r["who"] for r in self.rows if r["outcome"] == "accepted"]

    @property
    def rejected(self):
        """Rows of rejected files or submissions."""
        return [r for r in self.rows if r["outcome"] == "rejected"]

    @property
    def ok(self) -> bool:
        """Whether nothing was rejected and something was imported (exit status 0)."""
        return bool(self.accepted) and not self.rejected

    def table(self) -> str:
        """Return a readable table of the rows."""
        return format_rows([Column("who"), Column("outcome", width=10), Column("reason")],
                           [(r["who"], r["outcome"], r["reason"]) for r in self.rows], rule=32)


def _safe_parts(name: str):
    """Split an archive member name; None if it could escape the archive's root."""
    if "\\" in name or name.startswith("/") or "\0" in name:
        return None
    parts = PurePosixPath(name).parts
    if not parts or any(p in ("..", "") for p in parts) or ":" in parts[0]:
        return None
    return [p for p in parts if p != "."]


def _iter_zip(path: Path, report: Report):
    """Yield ``(parts, read)`` for each regular file of a zip, refusing bombs and escapes."""
    try:
        archive = zipfile.ZipFile(path)
    except (zipfile.BadZipFile, OSError) as exc:
        raise CourseError(f"{path} is not a readable zip file: {exc}") from None
    with archive:
        infos = archive.infolist()
        if len(infos) > MAX_ENTRIES:
            raise CourseError(f"{path} holds {len(infos)} entries, over the {MAX_ENTRIES} limit")
        budget = [MAX_TOTAL_BYTES]
        for info in infos:
            if info.is_dir():
                continue
            parts = _safe_parts(info.filename)
            if parts is None:
                report.add(info.filename, "rejected", "path outside the archive's root")
                continue
            if stat.S_ISLNK(info.external_attr >> 16):
                report.add(info.filename, "rejected", "symbolic link in the archive")
                continue
            if info.file_size > MAX_NOTEBOOK_BYTES or (
                info.compress_size and info.file_size / info.compress_size > MAX_RATIO
                and info.file_size > 1024**2
            ):
                report.add(info.filename, "rejected",
                           f"entry too large or too compressed ({info.file_size} bytes)")
                continue

            def read(info=info):
                # The header may lie about sizes: read at most one byte past the limit.
                with archive.open(info) as handle:
                    data = handle.read(MAX_NOTEBOOK_BYTES + 1)
                budget[0] -= len(data)
                if budget[0] < 0:
                    raise CourseError("the archive expands beyond the total size limit")
                return data

            yield parts, read, _member_time(info)


def _iter_folder(path: Path, report: Report):
    """Yield ``(parts, read)`` for each regular file below ``path`` (links not followed)."""
    for dirpath, dirnames, filenames in os.walk(path, followlinks=False):
        dirnames.sort()
        for name in sorted(filenames):
            full = Path(dirpath) / name
            rel = full.relative_to(path).parts
            if full.is_symlink() or not full.is_file():
                report.add("/".join(rel), "rejected", "not a regular file (symbolic link?)")
                continue

            def read(full=full):
                with open(full, "rb") as handle:
                    return handle.read(MAX_NOTEBOOK_BYTES + 1)

            # A file's time in a folder is whoever copied it last: never a submission time.
            yield list(rel), read, None


def _member_time(info):
    """Return a zip member's recorded time (naive, the zip writer's clock), None if invalid."""
    try:
        return dt.datetime(*info.date_time)
    except (TypeError, ValueError):
        return None


def collection_time(student: str, assignment: str):
    """Return the default stamp, now (naive UTC); an LMS importer passes its own ``stamps``."""
    return dt.datetime.now(dt.UTC).replace(tzinfo=None)


def collect(course: Course, assignment: str, source, progress: bool = True,
            stamps=None) -> Report:
    """Import the submissions of ``assignment`` from a folder or a zip.

    Parameters
    ----------
    course : Course
        The course to import into.
    assignment : str
        The assignment id.
    source : path-like
        Folder or zip laid out ``STUDENT_ID/ASSIGNMENT/*.ipynb``.
    progress : bool
        Show a progress bar.
    stamps : callable, optional
        ``stamps(student, assignment) -> datetime (naive UTC) or None``: the submission time
        from an LMS's own metadata. Default (and for None): the time of collection (kept
        from the first collection when the same notebooks are collected again). A
        ``timestamp.txt`` inside the upload is never read.

    Returns
    -------
    report : Report

    Notes
    -----
    Takes the course lock (the same as ``autograder grade``), and refuses a gradebook whose
    schema is not nbgrader's (:func:`autograder.gradebook.writer.check_schema`).

    """
    course.check_assignment(assignment)
    source = Path(source)
    if not source.exists():
        raise CourseError(f"{source} does not exist")
    expected = {}
    for nb_path in sorted(course.step("source", None, assignment).glob("*.ipynb")):
        nb = nbformat.read(nb_path, as_version=4)
        expected[nb_path.stem] = {grade_id_of(c) for c in nb.cells} - {None}
    with course.lock("collect"):
        try:
            check_schema(course.db_url)
        except SchemaError as exc:
            raise CourseError(str(exc)) from None
        # Bad deadline settings are refused before anything is imported (the LMS's zip times
        # are read in c.Course.lms_time_zone).
        rules = rules_from_config(course.config(), course.assignments())
        return _collect(course, assignment, source, progress, stamps or collection_time,
                        expected, rules)


@dataclass
class _Candidate:
    """One file of a download for one notebook of one student."""

    where: str
    data: bytes
    nb: object
    placed: object
    lms_time: dt.datetime | None  # the LMS's record (aware), None where not trusted

    def key(self):
        """Return the LMS's order: its time, then its numbering (Canvas's -N, submission id)."""
        return (self.lms_time or dt.datetime.min.replace(tzinfo=dt.UTC), self.placed.order)


def _collect(course, assignment, source, progress, stamps, expected, rules):
    report = Report()
    entries = (_iter_zip(source, report) if source.is_file()
               else _iter_folder(source, report))
    if source.is_file() and not zipfile.is_zipfile(source):
        raise CourseError(f"{source} is not a zip file (collect reads a folder or a zip)")
    staging_root = course.state / "tmp" / f"collect-{uuid.uuid4().hex}"
    students = {}
    try:
        roster = load_roster(course)
        for parts, read, when in _progress(entries, progress):
            where = "/".join(parts)
            placed = place(parts, assignment, expected, roster)
            if placed.student is None:
                report.add(where, placed.outcome, placed.reason)
                continue
            student, rest = placed.student, placed.rest
            reason = valid_student_id(student)
            if reason:
                report.add(where, "rejected", f"bad student id {student!r}: {reason}")
                continue
            entry = students.setdefault(student, {"notebooks": {}, "notes": set()})
            if placed.note not in ("", "nbgrader", "flat"):
                entry["notes"].add(placed.note)
            if len(rest) == 1 and rest[0] == "timestamp.txt":
                # The submission time is the collector's (or the LMS's), never the student's.
                report.add(where, "ignored", "a timestamp inside the upload is not used; the "
                           "time of collection is")
                continue
            if len(rest) != 1 or not rest[0].endswith(".ipynb"):
                if placed.note in ("nbgrader", "GitHub Classroom"):
                    report.add(where, "ignored", "not a notebook of the assignment's folder")
                else:  # what a student handed in to an LMS: not a notebook is their mistake
                    report.add(where, "rejected", f"{rest[-1]!r} is not a notebook "
                               f"(expected: {', '.join(n + '.ipynb' for n in expected)})")
                continue
            data = read()
            try:
                nb = read_student_notebook(data)
            except BadNotebook as exc:
                report.add(where, "rejected", str(exc))
                continue
            name = rest[0][: -len(".ipynb")]
            lms_time = None
            if when is not None and placed.lms_times_trusted:
                lms_time = when.replace(tzinfo=rules.lms_zone).astimezone(dt.UTC)
            entry["notebooks"].setdefault(name, []).append(
                _Candidate(where, data, nb, placed, lms_time))
        for student in sorted(students):
            _finish(course, assignment, student, students[student], expected, report,
                    staging_root, stamps)
        if report.accepted:
            writer = GradebookWriter(course)
            try:
                for student in report.accepted:
                    writer.ensure_student(student)  # a student nbgrader does not know yet
            finally:
                writer.close()
    finally:
        shutil.rmtree(staging_root, ignore_errors=True)
    _log(course, assignment, report)
    return report


def _latest(student, candidates_by_name, report):
    """Return ({name: latest candidate}, [earlier candidates], notes), or None if unordered.

    Several files for one notebook are ordered by what the LMS recorded only; where that does
    not order them, which one counts is not ours to guess: every file is rejected.
    """
    found, earlier, notes, unordered = {}, [], [], False
    for name, candidates in candidates_by_name.items():
        ranked = sorted(candidates, key=_Candidate.key, reverse=True)
        if len(ranked) > 1 and ranked[0].key() == ranked[1].key():
            unordered = True
            for candidate in candidates:
                report.add(candidate.where, "rejected", f"{len(candidates)} files for "
                           f"{student}'s {name}.ipynb in one download and nothing the LMS "
                           "recorded says which is later; none of them imported (collect "
                           "them one at a time: the later collect is the resubmission)")
            continue
        found[name] = ranked[0]
        if len(ranked) > 1:
            basis = "the LMS's time" if ranked[0].lms_time != ranked[1].lms_time else (
                "Canvas's numbering")
            notes.append(f"latest of {len(ranked)} files for {name}.ipynb taken, by {basis}: "
                         f"{ranked[0].where}")
            for candidate in ranked[1:]:
                earlier.append(candidate)
                report.add(candidate.where, "superseded", f"an earlier submission of "
                           f"{student}'s {name}.ipynb than {ranked[0].where} (by {basis}); "
                           "kept in .autograder/superseded/")
    if unordered:
        report.add(student, "rejected", "several files for one notebook in no order the LMS "
                   "recorded; nothing imported")
        return None
    return found, earlier, notes


def _match_names(found: dict, expected: dict, assignment: str, report) -> tuple:
    """Sort a student's notebooks into those of the assignment and the extra ones.

    Parameters
    ----------
    found : dict
        ``{name: (where, data, nb)}``: the latest file of each notebook name.
    expected : dict
        ``{name: set of grade ids}``: the assignment's notebooks.
    assignment : str
        The assignment id, for the report.
    report : Report
        Where a renamed or rejected notebook is told.

    Returns
    -------
    accepted : dict
        ``{expected name: (where, data, nb)}``.
    missing : list of str
        The expected names no notebook was taken for.

    """
    accepted = {}
    unknown = []
    for name, item in found.items():
        if name in expected:
            accepted[name] = item
        else:
            unknown.append((name, item))
    missing = [n for n in expected if n not in accepted]
    for _name, (where, data, nb) in unknown:
        ids = {grade_id_of(c) for c in nb.cells} - {None}
        # Only one notebook missing and one extra whose cells match it is taken as a
        # renamed copy; with more of either, which is which would be a guess.
        if len(missing) == 1 and len(unknown) == 1 and ids & expected[missing[0]]:
            report.add(where, "renamed", f"taken as {missing[0]}.ipynb (its cells match)")
            accepted[missing[0]] = (where, data, nb)
            missing = []
        else:
            report.add(where, "rejected", "extra notebook, not part of "
                       f"{assignment} (expected: {', '.join(n + '.ipynb' for n in expected)})")
    return accepted, missing


def _submission_time(chosen: list, stamps, student: str, assignment: str, path: Path,
                     unchanged: bool) -> tuple:
    """Decide a submission's time, where it comes from, and the LMS's late flag.

    Parameters
    ----------
    chosen : list
        The candidates imported (not a rejected extra notebook).
    stamps : callable
        ``stamps(student, assignment)``: the time an LMS's metadata gives, or None.
    student, assignment : str
        Whose submission.
    path : Path
        The stamp file of an earlier collection.
    unchanged : bool
        Whether the same notebooks were collected before.

    Returns
    -------
    stamp : str
        The time, as the stamp file and ``timestamp.txt`` write it.
    source : str
        Where the time comes from, in words.
    lms_late : bool or None
        The LMS's own late verdict, None if it gave none.

    """
    lms_times = [c.lms_time for c in chosen if c.lms_time is not None]
    lms_time = max(lms_times).replace(tzinfo=None) if lms_times else None
    verdicts = [c.placed.lms_late for c in chosen if c.placed.lms_late is not None]
    lms_late = any(verdicts) if verdicts else None
    given = stamps(student, assignment)
    # The time of collection of the same notebooks again is not a new submission time.
    old = _old_time(path) if unchanged and stamps is collection_time else None
    when = lms_time or old or given or collection_time(student, assignment)
    source = (f"{chosen[0].placed.note.split(',')[0]} download's time" if lms_time
              else "time of collection" if not given or stamps is collection_time
              else getattr(stamps, "__name__", "the LMS"))
    return when.strftime("%Y-%m-%d %H:%M:%S.%f UTC"), source, lms_late


def _accepted_note(entry: dict, missing: list, choices: list, unchanged: bool,
                   attempt: int) -> str:
    """Return the report's note for an accepted submission.

    Parameters
    ----------
    entry : dict
        The student's entry in the download (its ``notes``).
    missing : list of str
        The expected notebooks not found.
    choices : list of str
        How the latest of several files for one notebook was chosen.
    unchanged : bool
        Whether the same notebooks were collected before.
    attempt : int
        The attempt number given.

    Returns
    -------
    note : str

    """
    note = "ok" if not missing else f"missing {', '.join(m + '.ipynb' for m in missing)}"
    if entry.get("notes"):
        note += f" ({', '.join(sorted(entry['notes']))})"
    for choice in choices:
        note += f"; {choice}"
    if unchanged:
        note += f"; the same notebooks as collected before (attempt {attempt} kept)"
    elif attempt:
        note += f"; resubmission: attempt {attempt}"
    return note


def _finish(course, assignment, student, entry, expected, report, staging_root, stamps):
    """Take the latest files, match names, then move the notebooks into submitted/."""
    latest = _latest(student, entry["notebooks"], report)
    if latest is None:
        return
    found, earlier, choices = latest
    candidates = {c.where: c for c in found.values()}
    found = {name: (c.where, c.data, c.nb) for name, c in found.items()}
    accepted, missing = _match_names(found, expected, assignment, report)
    if not accepted:
        report.add(student, "rejected", "no usable notebook; nothing imported")
        return
    staging = staging_root / student
    staging.mkdir(parents=True)
    for name, (_, data, _) in accepted.items():
        (staging / f"{name}.ipynb").write_bytes(data)
    target = course.step("submitted", student, assignment)
    path = stamp_path(course, assignment, student)
    attempt, unchanged = 0, target.exists() and _same_notebooks(staging, target)
    if target.exists():
        # A resubmission draws new hidden cases (the next attempt); the same notebooks
        # collected again (the same download twice) keep their attempt and their cases.
        attempt = read_attempt(course, assignment, student)
        attempt += 0 if unchanged else 1
    # What the LMS recorded of the files imported (not of a rejected extra notebook).
    chosen = [candidates[where] for where, _, _ in accepted.values()]
    stamp, source, lms_late = _submission_time(chosen, stamps, student, assignment, path,
                                               unchanged)
    # nbgrader's own tools read timestamp.txt; the autograder reads only the stamp file below,
    # which lives in the course's state, where no upload can put anything.
    (staging / "timestamp.txt").write_text(stamp + "\n", encoding="utf-8")
    now = dt.datetime.now(dt.UTC).strftime("%Y%m%dT%H%M%S%f")
    if target.exists():
        # Only a submission whose notebooks changed is worth keeping; the same notebooks
        # again (with a new timestamp.txt) are set aside and dropped.
        keep = (course.state / ("replaced" if not unchanged else "tmp") / now / student)
        keep.parent.mkdir(parents=True, exist_ok=True)
        os.replace(target, keep)
        if unchanged:
            shutil.rmtree(keep.parent, ignore_errors=True)
    target.parent.mkdir(parents=True, exist_ok=True)
    os.replace(staging, target)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(json.dumps({"timestamp": stamp, "source": getattr(stamps, "__name__", ""),
                               "time_source": source, "lms_late": lms_late,
                               "attempt": attempt}), encoding="utf-8")
    os.replace(tmp, path)
    if earlier:
        _keep_superseded(course, assignment, student, earlier, now)
    report.add(student, "accepted", _accepted_note(entry, missing, choices, unchanged, attempt))


def _old_time(path: Path):
    """Return the time of the stamp already collected (None if it cannot be read)."""
    try:
        return _parse_stamp(json.loads(path.read_text(encoding="utf-8"))["timestamp"])
    except (OSError, ValueError, KeyError, TypeError):
        return None


def _digests(folder: Path) -> dict:
    """Return {notebook file name: SHA-256 of its bytes} of a submission folder."""
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in folder.glob("*.ipynb")}


def _same_notebooks(staging: Path, target: Path) -> bool:
    """Whether the staged notebooks have the same content (hashes) as those in submitted/."""
    try:
        return _digests(staging) == _digests(target)
    except OSError:
        return False


def superseded_root(course, assignment: str, student: str) -> Path:
    """Where the earlier files of a student's resubmissions are kept (the course's state)."""
    return course.state / "superseded" / assignment / student


def _keep_superseded(course, assignment, student, earlier, now):
    """Keep the earlier files of one download under ``superseded/``, with an index.

    The files are stored under numbered names (a download's names are hostile); the index
    holds each one's name in the download, cleaned, and the LMS's time if it recorded one.
    """
    root = superseded_root(course, assignment, student)
    # The same download collected again supersedes the same files: each content is kept once.
    kept = {hashlib.sha256(p.read_bytes()).hexdigest() for p in root.glob("*/*.ipynb")}
    earlier = [c for c in earlier if hashlib.sha256(c.data).hexdigest() not in kept]
    if not earlier:
        return
    folder = root / now
    folder.mkdir(parents=True, exist_ok=True)
    index = []
    for number, candidate in enumerate(earlier, start=1):
        (folder / f"{number}.ipynb").write_bytes(candidate.data)
        index.append({"file": f"{number}.ipynb", "from": clean_text(candidate.where, 300),
                      "lms_time": (candidate.lms_time.isoformat() if candidate.lms_time
                                   else None)})
    atomic_write(folder / "index.json", json.dumps(index, indent=1).encode("utf-8"))


def superseded(course, assignment: str) -> dict:
    """Return every earlier file kept, per student, oldest collect first.

    Returns
    -------
    dict
        ``{student: [{"from": name in the download, "lms_time": ISO or None, "kept": path}]}``
        (an unreadable index is skipped).

    """
    found = {}
    root = course.state / "superseded" / assignment
    for student_dir in sorted(root.iterdir()) if root.is_dir() else ():
        for folder in sorted(student_dir.iterdir()):
            try:
                index = json.loads((folder / "index.json").read_text(encoding="utf-8"))
            except (OSError, ValueError):
                continue
            for item in index if isinstance(index, list) else ():
                if isinstance(item, dict) and isinstance(item.get("file"), str):
                    found.setdefault(student_dir.name, []).append(
                        {"from": str(item.get("from", "")), "lms_time": item.get("lms_time"),
                         "kept": str(folder / item["file"])})
    return found


def _log(course, assignment, report):
    course.state.mkdir(parents=True, exist_ok=True)
    with open(course.state / f"collect-{assignment}.jsonl", "a", encoding="utf-8") as handle:
        for row in report.rows:
            handle.write(json.dumps({"at": dt.datetime.now(dt.UTC).isoformat(), **row}) + "\n")


def _progress(iterable, enabled):
    if not enabled:
        return iterable
    return tqdm(iterable, unit="file", desc="collecting", leave=False)
