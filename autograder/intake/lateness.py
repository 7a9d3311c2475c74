"""Deadlines, extensions and late penalties: every rule of lateness in one small module.

The course sets them in ``nbgrader_config.py``, next to nbgrader's own options::

    c.Course.due = {"ps1_homogeneous": "2027-01-15T23:59:00+01:00"}  # or "... Europe/Berlin"
    c.Course.extensions = {"alice": {"ps1_homogeneous": "48h"}}     # d, h, m: "1d12h"
    c.Course.late_policy = "percent_per_day"  # none, percent_per_day, zero_after_cutoff, nbgrader
    c.Course.late_percent_per_day = 10.0      # of the assignment's points, per day or part-day
    c.Course.late_cap_percent = 50.0          # the most percent_per_day takes away
    c.Course.late_cutoff = "7d"               # later than this after the deadline: zero
    c.Course.lms_time_zone = "UTC"            # the zone of the times in an LMS's zip

An assignment without ``c.Course.due`` takes nbgrader's own ``duedate`` (UTC) if it has one;
without either, nothing is late. A due date must carry its time zone: an offset
(``+01:00``, ``Z``) or an IANA zone name after the time (``2027-01-15T23:59 Europe/Berlin``,
which follows daylight saving time).

**Days.** A day late is a calendar day in the due date's own zone: day 1 ends at the same wall
time the day after the deadline (23 or 25 hours later across a change of daylight saving
time), and any part of a day counts as a whole day. An extension moves the deadline by its
length on the same wall clock.

**Policies.**

* ``none``: no penalty (lateness is still shown).
* ``percent_per_day``: ``late_percent_per_day`` percent of the assignment's points for each
  day or part-day late, at most ``late_cap_percent``; past ``late_cutoff`` (if set) the score
  is 0. Canvas's own late policy works the same way (a share of the points possible).
* ``zero_after_cutoff``: no penalty up to ``late_cutoff`` after the deadline (default 0: any
  lateness), then the score is 0.
* ``nbgrader``: nbgrader's late-submission plugin, with nbgrader's own configuration
  (``c.AssignLatePenalties.plugin_class``, default ``LateSubmissionPlugin`` with
  ``c.LateSubmissionPlugin.penalty_method`` ``none`` or ``zero``): called per notebook with
  the notebook's score and the seconds late, its penalty clipped to between 0 and that score,
  as ``nbgrader autograde`` does.

No penalty takes a score below 0.

**Which times are trusted.** The submission time is the collector's stamp
(``.autograder/stamps/``), which holds the LMS's own record where the download carries one,
else the time of collection: Canvas's ``late_`` flag in a file name (Canvas's verdict, which
knows its own overrides: without the flag a Canvas submission is on time; with it, it is late
by at least a part-day) and the time of a file in a Canvas or Moodle zip (the LMS writes the
zip; a browser upload carries no time of the student's). Never trusted: anything inside a
notebook, a ``timestamp.txt`` in an upload, a file's time in a folder (any copy changes it) or
in a zip of another layout, and git's commit times in a GitHub Classroom clone (the student's
machine writes them); for those the time of collection is used.
"""

from __future__ import annotations

import datetime as dt
import math
import re
from dataclasses import dataclass, field
from zoneinfo import ZoneInfo, ZoneInfoNotFoundError

from nbgrader import api
from nbgrader.plugins import LateSubmissionPlugin
from traitlets import import_item
from traitlets.config import Config

from autograder.course.directory import CourseError
from autograder.gradebook.writer import course_id_of
from autograder.intake.roster import load_roster
from autograder.intake.stamps import _read, read_stamp

__all__ = ["POLICIES", "LateRules", "Lateness", "late_penalty", "lateness", "parse_deadline",
           "parse_duration", "rules_from_config", "course_rules", "submission_lateness",
           "describe_lateness"]

POLICIES = ("none", "percent_per_day", "zero_after_cutoff", "nbgrader")
UTC = dt.UTC
_DURATION = re.compile(r"(\d+(?:\.\d+)?)\s*([dhm])")
_ZONE_NAME = re.compile(r"^(?P<time>\S+)\s+(?P<zone>[A-Za-z_]+(?:/[A-Za-z0-9_+\-]+)*)$")


def parse_duration(text, what: str = "a duration") -> dt.timedelta:
    """Return the duration ``text`` ("48h", "2d", "1d12h", "90m") as a timedelta.

    Raises
    ------
    CourseError
        Naming ``what`` and the text that came.

    Examples
    --------
    >>> parse_duration("1d12h")
    datetime.timedelta(days=1, seconds=43200)

    """
    if isinstance(text, dt.timedelta):
        return text
    cleaned = str(text).strip().lower().replace(" ", "")
    if not isinstance(text, str) or not cleaned or _DURATION.sub("", cleaned):
        raise CourseError(f"{what}: expected a duration such as '48h', '2d', '1d12h' or '90m', "
                          f"got {text!r}")
    units = {"d": 86400.0, "h": 3600.0, "m": 60.0}
    return dt.timedelta(seconds=sum(float(n) * units[u] for n, u in _DURATION.findall(cleaned)))


def parse_deadline(text, what: str = "a due date") -> dt.datetime:
    """Return the aware datetime of ``text``: ISO 8601 with an offset, or with a zone name.

    Raises
    ------
    CourseError
        For a time without a time zone, an unknown zone or a text that is no date.

    Examples
    --------
    >>> parse_deadline("2027-01-15T23:59:00+01:00").utcoffset()
    datetime.timedelta(seconds=3600)
    >>> parse_deadline("2027-07-15T23:59 Europe/Berlin").utcoffset()
    datetime.timedelta(seconds=7200)

    """
    expected = ("expected ISO 8601 with a time zone, such as '2027-01-15T23:59:00+01:00' or "
                "'2027-01-15T23:59 Europe/Berlin'")
    if isinstance(text, dt.datetime):
        when = text
    elif isinstance(text, str):
        zone = None
        match = _ZONE_NAME.match(text.strip())
        stamp = match["time"] if match else text.strip()
        try:
            when = dt.datetime.fromisoformat(stamp)
        except ValueError:
            raise CourseError(f"{what}: {expected}, got {text!r}") from None
        if match:
            try:
                zone = ZoneInfo(match["zone"])
            except (ZoneInfoNotFoundError, ValueError):
                raise CourseError(f"{what}: unknown time zone {match['zone']!r} in {text!r}; "
                                  f"{expected}") from None
        if zone is not None:
            if when.tzinfo is not None:
                raise CourseError(f"{what}: both an offset and a zone name in {text!r}; "
                                  f"{expected}")
            when = when.replace(tzinfo=zone)
    else:
        raise CourseError(f"{what}: {expected}, got {text!r}")
    if when.tzinfo is None or when.utcoffset() is None:
        raise CourseError(f"{what}: {text!r} has no time zone; {expected}")
    return when


@dataclass(frozen=True)
class Lateness:
    """How late one submission is.

    ``deadline`` is the student's (extension included) in the due date's zone, ``submitted``
    the trusted submission time (UTC), ``seconds`` past the deadline, ``days`` the calendar
    days or part-days late, ``lms_late`` the LMS's own verdict if it gave one.
    """

    deadline: dt.datetime | None
    submitted: dt.datetime | None
    seconds: float = 0.0
    days: int = 0
    lms_late: bool | None = None
    source: str = ""

    @property
    def late(self) -> bool:
        """Whether the submission counts as late."""
        return self.seconds > 0

    def text(self) -> str:
        """Return 'on time', 'late: 2 day(s) (1 d 3 h 5 min)' or 'no due date'."""
        if self.deadline is None:
            return "no due date" + (" (the LMS marked it late)" if self.lms_late else "")
        if not self.late:
            return "on time"
        minutes = math.ceil(self.seconds / 60)
        days, rest = divmod(minutes, 24 * 60)
        amount = " ".join(f"{n} {unit}" for n, unit in
                          ((days, "d"), (rest // 60, "h"), (rest % 60, "min")) if n) or "0 min"
        return f"late: {self.days} day(s) ({amount})"


def _days_late(deadline: dt.datetime, submitted: dt.datetime) -> int:
    """Calendar days or part-days from ``deadline`` (its own zone's wall clock) to ``submitted``.

    Aware datetimes that share a tzinfo compare by wall time, so every comparison is in UTC.
    """
    submitted = submitted.astimezone(UTC)
    if submitted <= deadline.astimezone(UTC):
        return 0
    days = max(1, math.ceil((submitted - deadline.astimezone(UTC)).total_seconds() / 86400))
    # A day boundary is 23 to 25 hours apart across daylight saving time: step to the right one.
    while days > 1 and (deadline + dt.timedelta(days=days - 1)).astimezone(UTC) >= submitted:
        days -= 1
    while (deadline + dt.timedelta(days=days)).astimezone(UTC) < submitted:
        days += 1
    return days


def lateness(deadline: dt.datetime | None, submitted: dt.datetime | None,
             lms_late: bool | None = None, source: str = "") -> Lateness:
    """Return how late a submission at ``submitted`` is for ``deadline``.

    ``lms_late`` is the LMS's own verdict (Canvas's ``late_`` flag): False makes it on time
    whatever the times say; True makes it late by at least a part-day.
    """
    if deadline is None or submitted is None:
        return Lateness(deadline, submitted, lms_late=lms_late, source=source)
    seconds = max(0.0, (submitted.astimezone(UTC) - deadline.astimezone(UTC)).total_seconds())
    days = _days_late(deadline, submitted)
    if lms_late is False:
        seconds, days = 0.0, 0
    elif lms_late and not seconds:
        seconds, days = 1.0, 1
    return Lateness(deadline, submitted, seconds, days, lms_late, source)


@dataclass(frozen=True)
class LateRules:
    """A course's due dates, extensions and late policy (see :func:`rules_from_config`)."""

    due: dict = field(default_factory=dict)
    extensions: dict = field(default_factory=dict)
    policy: str = "none"
    percent_per_day: float = 0.0
    cap_percent: float = 100.0
    cutoff: dt.timedelta | None = None
    lms_zone: dt.tzinfo = UTC
    nbgrader_config: object = None

    def deadline(self, assignment: str, student: str, fallback: dt.datetime | None = None):
        """Return the student's deadline (extension included) or None without a due date.

        ``fallback`` is nbgrader's own duedate (naive UTC) for an assignment without
        ``c.Course.due``.
        """
        due = self.due.get(assignment)
        if due is None and fallback is not None:
            due = fallback.replace(tzinfo=UTC) if fallback.tzinfo is None else fallback
        if due is None:
            return None
        return due + self.extensions.get(student, {}).get(assignment, dt.timedelta(0))


def late_penalty(rules: LateRules, late: Lateness, raw_score: float, max_score: float,
                 notebook_scores=None, student: str = "") -> float:
    """Return the points ``rules`` take from ``raw_score`` for ``late``: 0 to ``raw_score``.

    ``notebook_scores`` ({notebook: score}) is what the ``nbgrader`` policy's plugin sees.
    """
    raw_score = max(0.0, float(raw_score or 0.0))
    if not late.late or rules.policy == "none":
        return 0.0
    past_cutoff = rules.cutoff is not None and late.seconds > rules.cutoff.total_seconds()
    if rules.policy == "zero_after_cutoff":
        return raw_score if (past_cutoff or rules.cutoff is None) else 0.0
    if rules.policy == "percent_per_day":
        if past_cutoff:
            return raw_score
        percent = min(late.days * rules.percent_per_day, rules.cap_percent)
        return min(raw_score, percent / 100.0 * float(max_score))
    plugin = _nbgrader_plugin(rules.nbgrader_config)
    total = 0.0
    for score in (notebook_scores or {"": raw_score}).values():
        penalty = plugin.late_submission_penalty(student, score, late.seconds)
        if penalty is not None:  # nbgrader's AssignLatePenalties clips to [0, score]
            total += min(max(float(penalty), 0.0), float(score))
    return min(total, raw_score)


def _nbgrader_plugin(config):
    config = config if config is not None else Config()
    plugin_class = config.AssignLatePenalties.get("plugin_class", LateSubmissionPlugin)
    if isinstance(plugin_class, str):
        try:
            plugin_class = import_item(plugin_class)
        except Exception as exc:  # noqa: BLE001 - any failure is the config's: say so
            raise CourseError(f"c.AssignLatePenalties.plugin_class: cannot import "
                              f"{plugin_class!r} ({exc})") from None
    return plugin_class(config=config)


def _number(value, what, low, high):
    if isinstance(value, bool) or not isinstance(value, int | float) or not (
            low <= value <= high):
        raise CourseError(f"{what}: expected a number from {low:g} to {high:g}, got {value!r}")
    return float(value)


def rules_from_config(config, assignments=None, students=None) -> LateRules:
    """Return the course's :class:`LateRules` from its traitlets config, every value checked.

    Parameters
    ----------
    config : traitlets.config.Config
        The whole config of ``nbgrader_config.py``; its ``Course`` section is read.
    assignments : collection of str, optional
        The course's assignments: a due date or an extension for another is refused.
    students : collection of str, optional
        The known students (roster, gradebook, submitted/): an extension for another is
        refused.

    Raises
    ------
    CourseError
        Naming the option, what was expected and what came.

    """
    section = config.Course if "Course" in config else {}
    due_setting = section.get("due", {}) or {}
    if not isinstance(due_setting, dict):
        raise CourseError(f"c.Course.due: expected a dict {{assignment: due date}}, got "
                          f"{due_setting!r}")

    def known(assignment, what):
        if assignments is not None and assignment not in assignments:
            raise CourseError(f"{what}: unknown assignment {assignment!r} (known: "
                              f"{', '.join(sorted(assignments)) or 'none'})")

    due = {}
    for assignment, text in due_setting.items():
        known(assignment, "c.Course.due")
        due[assignment] = parse_deadline(text, f"c.Course.due[{assignment!r}]")
    ext_setting = section.get("extensions", {}) or {}
    if not isinstance(ext_setting, dict):
        raise CourseError(f"c.Course.extensions: expected a dict {{student: {{assignment: "
                          f"'48h'}}}}, got {ext_setting!r}")
    extensions = {}
    for student, given in ext_setting.items():
        what = f"c.Course.extensions[{student!r}]"
        if students is not None and student not in students:
            raise CourseError(f"{what}: unknown student {student!r} (not in the roster, the "
                              "gradebook or submitted/)")
        if not isinstance(given, dict):
            raise CourseError(f"{what}: expected a dict {{assignment: '48h'}}, got {given!r}")
        extensions[student] = {}
        for assignment, length in given.items():
            known(assignment, what)
            extensions[student][assignment] = parse_duration(length, f"{what}[{assignment!r}]")
    policy = section.get("late_policy", "none")
    if policy not in POLICIES:
        raise CourseError(f"c.Course.late_policy: expected one of {', '.join(POLICIES)}, got "
                          f"{policy!r}")
    percent = _number(section.get("late_percent_per_day", 10.0),
                      "c.Course.late_percent_per_day", 0, 100)
    cap = _number(section.get("late_cap_percent", 100.0), "c.Course.late_cap_percent", 0, 100)
    cutoff = section.get("late_cutoff", None)
    cutoff = None if cutoff in (None, "") else parse_duration(cutoff, "c.Course.late_cutoff")
    zone_name = section.get("lms_time_zone", "UTC")
    try:
        zone = ZoneInfo(zone_name) if isinstance(zone_name, str) else None
    except (ZoneInfoNotFoundError, ValueError):
        zone = None
    if zone is None:
        raise CourseError(f"c.Course.lms_time_zone: expected an IANA zone name such as 'UTC' "
                          f"or 'Europe/Berlin', got {zone_name!r}")
    rules = LateRules(due, extensions, policy, percent, cap, cutoff, zone, config)
    if policy == "nbgrader":
        _nbgrader_plugin(config)  # a plugin that cannot be loaded is refused now, not later
    return rules


def course_rules(course) -> LateRules:
    """Return ``course``'s :class:`LateRules`, checked against its assignments and students."""
    students = {row["id"] for row in load_roster(course).rows}
    submitted = course.root / "submitted"
    if submitted.is_dir():
        students |= {p.name for p in submitted.iterdir() if p.is_dir()}
    if course.db_path is None or course.db_path.exists():
        with api.Gradebook(course.db_url, course_id=course_id_of(course)) as gb:
            students |= {s.id for s in gb.students}
    return rules_from_config(course.config(), course.assignments(), students)


def submission_lateness(course, rules: LateRules, assignment: str, student: str,
                        fallback_due: dt.datetime | None = None) -> Lateness:
    """Return the lateness of ``student``'s collected submission, from the collector's stamp."""
    folder = course.step("submitted", student, assignment)
    if not folder.is_dir():
        return Lateness(rules.deadline(assignment, student, fallback_due), None)
    stamp, note = read_stamp(course, assignment, student, folder)
    doc = _read(course, assignment, student) or {}
    lms_late = doc.get("lms_late") if isinstance(doc.get("lms_late"), bool) else None
    source = note or str(doc.get("time_source") or "time of collection")
    submitted = stamp.replace(tzinfo=UTC) if stamp is not None else None
    return lateness(rules.deadline(assignment, student, fallback_due), submitted, lms_late,
                    source)


def describe_lateness(course, assignment: str) -> dict:
    """Return {student: "on time" / "late: ..." (and the deadline)} for every collected student.

    What ``autograder status`` and the grade table show; the penalty itself is the export's.
    """
    rules = course_rules(course)
    fallback = None
    if course.db_path is None or course.db_path.exists():
        with api.Gradebook(course.db_url, course_id=course_id_of(course)) as gb:
            try:
                fallback = gb.find_assignment(assignment).duedate
            except api.MissingEntry:
                fallback = None
    found = {}
    for student, _ in course.submissions(assignment):
        late = submission_lateness(course, rules, assignment, student, fallback)
        when = f" (deadline {late.deadline.isoformat()})" if late.deadline else ""
        found[student] = late.text() + (when if late.late else "")
    return found
