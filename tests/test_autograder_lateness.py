"""The lateness arithmetic (autograder.intake.lateness): part-days, caps, cutoffs, extensions, time
zones and daylight saving time, nbgrader's plugin semantics, and bad settings refused with what
was expected and what came. Every expected value is worked by hand in the comments.
"""

import datetime as dt

import pytest
from nbgrader.plugins import BasePlugin
from traitlets.config import Config

from autograder.course.directory import CourseError
from autograder.intake.lateness import (
    LateRules,
    late_penalty,
    lateness,
    parse_deadline,
    parse_duration,
    rules_from_config,
)

UTC = dt.UTC
#: 2027-01-15 23:59 at UTC+1 is 22:59 UTC.
DUE = parse_deadline("2027-01-15T23:59:00+01:00")
DUE_UTC = dt.datetime(2027, 1, 15, 22, 59, tzinfo=UTC)


def after(deadline, **elapsed):
    """The instant ``elapsed`` after ``deadline`` (elapsed time, not wall-clock time)."""
    return deadline.astimezone(UTC) + dt.timedelta(**elapsed)


def config(**course):
    c = Config()
    for name, value in course.items():
        setattr(c.Course, name, value)
    return c


def test_durations_and_deadlines_parse():
    assert parse_duration("48h") == dt.timedelta(hours=48)
    assert parse_duration("1d12h") == dt.timedelta(hours=36)
    assert parse_duration("90m") == dt.timedelta(minutes=90)
    assert DUE == DUE_UTC
    assert parse_deadline("2027-01-15T22:59Z") == DUE_UTC
    # A zone name follows daylight saving time: +1 in January, +2 in July.
    assert parse_deadline("2027-01-15T23:59 Europe/Berlin") == DUE_UTC
    assert parse_deadline("2027-07-15T23:59 Europe/Berlin") == dt.datetime(
        2027, 7, 15, 21, 59, tzinfo=UTC)


@pytest.mark.parametrize("text, says", [
    ("2027-01-15T23:59:00", "has no time zone"),
    ("2027-01-15T23:59 Mars/Olympus", "unknown time zone 'Mars/Olympus'"),
    ("2027-01-15T23:59+01:00 Europe/Berlin", "both an offset and a zone name"),
    ("next friday", "got 'next friday'"),
])
def test_a_bad_deadline_says_what_was_expected_and_what_came(text, says):
    with pytest.raises(CourseError) as caught:
        parse_deadline(text, "c.Course.due['ps1']")
    message = str(caught.value)
    assert "c.Course.due['ps1']" in message and says in message
    assert "expected ISO 8601 with a time zone" in message


@pytest.mark.parametrize("text", ["two days", "48", "", "-3h", "3x"])
def test_a_bad_duration_is_refused(text):
    with pytest.raises(CourseError, match="expected a duration such as '48h'"):
        parse_duration(text, "c.Course.late_cutoff")


def test_any_part_of_a_day_counts_as_a_day():
    assert lateness(DUE, after(DUE, seconds=0)).days == 0
    assert not lateness(DUE, after(DUE, seconds=-1)).late
    one_second = lateness(DUE, after(DUE, seconds=1))
    assert one_second.late and one_second.days == 1 and one_second.seconds == 1
    assert lateness(DUE, after(DUE, hours=24)).days == 1
    assert lateness(DUE, after(DUE, hours=24, seconds=1)).days == 2
    assert lateness(DUE, after(DUE, days=6, hours=1)).days == 7


def test_days_follow_the_deadlines_wall_clock_across_daylight_saving_time():
    # Berlin moves to +2 on 2027-03-28: day 1 after 2027-03-27 23:59 ends 23 hours later.
    spring = parse_deadline("2027-03-27T23:59 Europe/Berlin")
    assert lateness(spring, after(spring, hours=22, minutes=59)).days == 1
    assert lateness(spring, after(spring, hours=23, minutes=30)).days == 2
    # With a fixed offset a day is 24 hours.
    fixed = parse_deadline("2027-03-27T23:59+01:00")
    assert fixed == spring
    assert lateness(fixed, after(fixed, hours=23, minutes=30)).days == 1
    # Back to +1 on 2027-10-31: day 1 after 2027-10-30 23:59 is 25 hours long.
    autumn = parse_deadline("2027-10-30T23:59 Europe/Berlin")
    assert lateness(autumn, after(autumn, hours=24, minutes=30)).days == 1
    assert lateness(autumn, after(autumn, hours=25, minutes=1)).days == 2


def test_percent_per_day_up_to_a_cap_never_below_zero():
    rules = LateRules(policy="percent_per_day", percent_per_day=10.0, cap_percent=30.0)

    def penalty(raw, **elapsed):
        return late_penalty(rules, lateness(DUE, after(DUE, **elapsed)), raw, 14.0)

    assert penalty(12.0, hours=-1) == 0.0  # on time
    assert penalty(12.0, minutes=1) == pytest.approx(1.4)  # 1 part-day: 10% of 14 points
    assert penalty(12.0, hours=25) == pytest.approx(2.8)  # 2 days: 20%
    assert penalty(12.0, days=4, hours=1) == pytest.approx(4.2)  # 5 days, capped at 30%
    assert penalty(1.0, hours=25) == 1.0  # 2.8 off 1 point: the score stops at 0
    none = LateRules(policy="none")
    assert late_penalty(none, lateness(DUE, after(DUE, days=9)), 12.0, 14.0) == 0.0


def test_cutoffs():
    late = {hours: lateness(DUE, after(DUE, hours=hours)) for hours in (47, 49, 73)}
    zero = LateRules(policy="zero_after_cutoff", cutoff=dt.timedelta(hours=48))
    assert late_penalty(zero, late[47], 9.0, 14.0) == 0.0
    assert late_penalty(zero, late[49], 9.0, 14.0) == 9.0
    # Without a cutoff, any lateness scores 0 (nbgrader's "zero").
    assert late_penalty(LateRules(policy="zero_after_cutoff"), late[47], 9.0, 14.0) == 9.0
    # percent_per_day with a cutoff: 3 days (30% of 14 = 4.2) until 72 h, then 0.
    per_day = LateRules(policy="percent_per_day", percent_per_day=10.0,
                        cutoff=dt.timedelta(hours=72))
    assert late_penalty(per_day, late[49], 9.0, 14.0) == pytest.approx(4.2)
    assert late_penalty(per_day, late[73], 9.0, 14.0) == 9.0


def test_extensions_move_one_students_deadline():
    rules = rules_from_config(config(due={"ps1": "2027-01-15T23:59:00+01:00"},
                                     extensions={"alice": {"ps1": "48h"}}),
                              assignments={"ps1"}, students={"alice", "bob"})
    submitted = after(DUE, hours=47)
    assert rules.deadline("ps1", "alice") == DUE_UTC + dt.timedelta(hours=48)
    assert not lateness(rules.deadline("ps1", "alice"), submitted).late
    assert lateness(rules.deadline("ps1", "bob"), submitted).days == 2
    # An assignment without c.Course.due takes nbgrader's duedate (naive UTC) if any.
    assert rules.deadline("ps2", "bob") is None
    assert rules.deadline("ps2", "bob", dt.datetime(2027, 2, 1, 12)) == dt.datetime(
        2027, 2, 1, 12, tzinfo=UTC)


def test_the_lms_verdict_overrides_the_times():
    # Canvas knows its own overrides: not flagged late is on time, whatever the times say.
    assert not lateness(DUE, after(DUE, days=3), lms_late=False).late
    # Flagged late although the recorded time is not past our deadline: late by a part-day.
    flagged = lateness(DUE, after(DUE, hours=-5), lms_late=True)
    assert flagged.late and flagged.days == 1
    assert lateness(None, after(DUE, days=1), lms_late=True).text() == (
        "no due date (the LMS marked it late)")
    assert lateness(DUE, after(DUE, days=1, hours=2, minutes=3)).text() == (
        "late: 2 day(s) (1 d 2 h 3 min)")


class OneMarkPerHour(BasePlugin):
    """nbgrader's documented example plugin: 1 mark per hour late, rounded."""

    def late_submission_penalty(self, student_id, score, total_seconds_late):
        return round(total_seconds_late / 3600, 0)


def test_nbgrader_plugin_semantics_per_notebook_clipped_to_its_score():
    late = lateness(DUE, after(DUE, hours=2, minutes=24))  # 2.4 h: 2 marks
    scores = {"first": 3.0, "second": 0.5}
    c = Config()
    c.AssignLatePenalties.plugin_class = OneMarkPerHour
    rules = LateRules(policy="nbgrader", nbgrader_config=c)
    # 2 off the first notebook, 0.5 off the second (clipped to its score): 2.5 of 3.5.
    assert late_penalty(rules, late, 3.5, 10.0, scores, "alice") == pytest.approx(2.5)
    # nbgrader's own LateSubmissionPlugin: "none" gives no penalty, "zero" the whole score.
    c = Config()
    c.LateSubmissionPlugin.penalty_method = "zero"
    zero = LateRules(policy="nbgrader", nbgrader_config=c)
    assert late_penalty(zero, late, 3.5, 10.0, scores, "alice") == pytest.approx(3.5)
    assert late_penalty(LateRules(policy="nbgrader", nbgrader_config=Config()), late, 3.5,
                        10.0, scores, "alice") == 0.0
    # On time: nbgrader does not call the plugin at all.
    assert late_penalty(zero, lateness(DUE, DUE_UTC), 3.5, 10.0, scores, "alice") == 0.0


@pytest.mark.parametrize("settings, says", [
    ({"due": {"ps1": "2027-01-15 23:59"}}, "c.Course.due['ps1']: '2027-01-15 23:59' has no "
                                           "time zone"),
    ({"due": {"ps9": "2027-01-15T23:59Z"}}, "c.Course.due: unknown assignment 'ps9' (known: "
                                            "ps1)"),
    ({"due": "2027-01-15T23:59Z"}, "c.Course.due: expected a dict"),
    ({"late_policy": "harsh"}, "c.Course.late_policy: expected one of none, percent_per_day, "
                               "zero_after_cutoff, nbgrader, got 'harsh'"),
    ({"extensions": {"mallory": {"ps1": "48h"}}}, "c.Course.extensions['mallory']: unknown "
                                                  "student 'mallory'"),
    ({"extensions": {"alice": {"ps1": "two days"}}}, "c.Course.extensions['alice']['ps1']: "
                                                     "expected a duration"),
    ({"late_percent_per_day": 150}, "c.Course.late_percent_per_day: expected a number from 0 "
                                    "to 100, got 150"),
    ({"lms_time_zone": "Nowhere/Land"}, "c.Course.lms_time_zone: expected an IANA zone"),
])
def test_bad_settings_name_what_was_expected_and_what_came(settings, says):
    with pytest.raises(CourseError) as caught:
        rules_from_config(config(**settings), assignments={"ps1"}, students={"alice"})
    assert says in str(caught.value)


def test_an_nbgrader_plugin_that_cannot_be_imported_is_refused_at_once():
    c = config(late_policy="nbgrader")
    c.AssignLatePenalties.plugin_class = "no_such_module.Penalty"
    with pytest.raises(CourseError, match="cannot import 'no_such_module.Penalty'"):
        rules_from_config(c)
