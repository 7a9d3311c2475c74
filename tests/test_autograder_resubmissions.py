"""Resubmissions, lateness and re-collects on LMS-style downloads made here (issue 23, items 1-3).

Canvas downloads with ``late_`` flags and ``-1`` copies, Moodle downloads merged from two
weeks, GitHub Classroom clones: the latest submission is taken (by the time the LMS recorded
in its zip, else Canvas's numbering) and graded, the earlier ones are kept and listed by
``status``, and the collect summary names the file taken; where nothing the LMS recorded
orders two files, none is imported. Lateness and the late policy's penalty appear in the grade
table, ``status``, the CSV, the Canvas and Moodle exports (penalised grade, raw score kept)
and the class report. Collecting the same download again keeps nothing in ``replaced/``.
"""

import csv
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import nbformat
import pytest
import tiny_course as T
from nbgrader import api

from autograder.course.directory import Course
from autograder.intake.collect import collect, superseded
from autograder.intake.roster import import_roster
from autograder.reports.export import CANVAS_COLUMNS, MOODLE_COLUMNS, lms_late_columns

PATH = f"{Path(sys.executable).parent}:{os.environ.get('PATH', '')}"
NB = f"{T.NOTEBOOK}.ipynb"
A = T.ASSIGNMENT
ROSTER = ("id,first name,last name,email,canvas id,moodle id,github\n"
          "alice,Alice,Arc,alice@uni.example,501,601,alice-gh\n"
          "bob,Bob,Bay,bob@uni.example,502,602,bob-gh\n"
          "carol,Carol,Cole,carol@uni.example,503,603,carol-gh\n"
          "dave,Dave,Dune,dave@uni.example,504,604,dave-gh\n")
#: Due 2027-01-15 23:59 at UTC+1, that is 22:59 UTC; the zips' times are UTC (the default
#: c.Course.lms_time_zone).
DEADLINES = f"""
c.Course.due = {{"{A}": "2027-01-15T23:59:00+01:00"}}
c.Course.extensions = {{"carol": {{"{A}": "48h"}}}}
c.Course.late_policy = "percent_per_day"
c.Course.late_percent_per_day = 10
c.Course.late_cap_percent = 30
c.Course.late_cutoff = "7d"
"""


def cli(course, *args):
    return subprocess.run(
        [sys.executable, "-m", "autograder", "--course", str(course), "--no-progress", *args],
        capture_output=True, text=True, env={**os.environ, "PATH": PATH}, timeout=900)


@pytest.fixture(scope="module")
def released(tmp_path_factory, tiny_released):
    root = tmp_path_factory.mktemp("resubmissions")
    course = T.released_course(root / "course", tiny_released)
    release_nb = nbformat.read(course / "release" / A / NB, 4)
    good = nbformat.writes(T.student_notebook(release_nb, T.CORRECT)).encode()
    blank = nbformat.writes(T.student_notebook(release_nb)).encode()
    return course, good, blank


@pytest.fixture
def course(released, tmp_path):
    source, good, blank = released
    target = tmp_path / "course"
    shutil.copytree(source, target)
    (tmp_path / "roster.csv").write_text(ROSTER, encoding="utf-8")
    import_roster(Course(target), tmp_path / "roster.csv")
    return Course(target), good, blank, tmp_path


def with_deadlines(course, text=DEADLINES):
    with open(course.root / "nbgrader_config.py", "a", encoding="utf-8") as handle:
        handle.write(text)
    return Course(course.root)  # a fresh object: the config is read once per Course


def lms_zip(path, files):
    """Write a zip as an LMS does: ``{name: (bytes, (Y, M, D, h, m, s))}``, times its record."""
    with zipfile.ZipFile(path, "w") as archive:
        for name, (data, when) in files.items():
            archive.writestr(zipfile.ZipInfo(name, date_time=when), data)
    return path


def canvas_download(tmp, good, blank):
    return lms_zip(tmp / "canvas.zip", {
        # Alice's first upload (blank), then her late resubmission (right), which Canvas
        # renamed with -1: late by 1 d 11 h 1 min, 2 part-days.
        f"arcalice_501_9001_{NB}": (blank, (2027, 1, 15, 20, 0, 0)),
        f"arcalice_late_501_9002_{T.NOTEBOOK}-1.ipynb": (good, (2027, 1, 17, 10, 0, 0)),
        # After our deadline, but Canvas did not flag it late (its own override): on time.
        f"baybob_502_9003_{NB}": (good, (2027, 1, 16, 0, 30, 0)),
    })


def rows_of(report):
    return {r["who"]: (r["outcome"], r["reason"]) for r in report.rows}


def submitted_bytes(course, student):
    return (course.step("submitted", student, A) / NB).read_bytes()


def test_canvas_resubmission_latest_taken_earlier_kept_and_the_latest_graded(course):
    course, good, blank, tmp = course
    course = with_deadlines(course)
    report = collect(course, A, canvas_download(tmp, good, blank), progress=False)
    rows = rows_of(report)
    assert report.ok, report.table()
    assert rows["alice"][0] == "accepted"
    assert (f"latest of 2 files for {T.NOTEBOOK}.ipynb taken, by the LMS's time: "
            f"arcalice_late_501_9002_{T.NOTEBOOK}-1.ipynb") in rows["alice"][1]
    assert rows[f"arcalice_501_9001_{NB}"][0] == "superseded"
    assert submitted_bytes(course, "alice") == good
    (kept,) = superseded(course, A)["alice"]
    assert kept["from"] == f"arcalice_501_9001_{NB}"
    assert Path(kept["kept"]).read_bytes() == blank

    status = cli(course.root, "status", A)
    assert status.returncode == 0, status.stdout + status.stderr
    assert f"alice: arcalice_501_9001_{NB}, LMS time 2027-01-15T20:00:00+00:00" in status.stdout
    lines = status.stdout.splitlines()
    assert "alice: late: 2 day(s) (1 d 11 h 1 min) (deadline 2027-01-15T23:59:00+01:00)" in lines
    assert "bob: on time" in lines
    # The status table's own line for a student is still the only one starting with the id.
    assert len([line for line in lines if line.split()[:1] == ["alice"]]) == 1

    # Graded for real: the right resubmission earns both autograded parts (2 + 3 points); the
    # blank first upload would earn none.
    graded = cli(course.root, "grade", A, "--jobs", "1", "--student", "alice")
    assert graded.returncode == 0, graded.stdout + graded.stderr
    assert "late: 2 day(s) (1 d 11 h 1 min)" in graded.stdout  # in the grade table
    with api.Gradebook(course.db_url, course_id=course.course_id) as gb:
        assert gb.find_submission(A, "alice").score == 5.0


def test_canvas_numbering_orders_copies_when_no_time_is_recorded(course):
    course, good, blank, tmp = course
    folder = tmp / "canvas-folder"  # unzipped: the files' times are not the LMS's record
    folder.mkdir()
    (folder / f"arcalice_501_9001_{NB}").write_bytes(good)
    (folder / f"arcalice_501_9002_{T.NOTEBOOK}-1.ipynb").write_bytes(blank)
    os.utime(folder / f"arcalice_501_9001_{NB}", (2_000_000_000, 2_000_000_000))
    report = collect(course, A, folder, progress=False)
    assert report.ok, report.table()
    assert "by Canvas's numbering" in rows_of(report)["alice"][1]
    assert submitted_bytes(course, "alice") == blank  # the -1 copy, whatever the mtimes say


def test_moodle_resubmission_in_merged_downloads_is_ordered_by_moodles_times(course):
    course, good, blank, tmp = course
    archive = lms_zip(tmp / "moodle.zip", {
        # Listed first, but recorded later: this one is the resubmission.
        f"week2/Alice Arc_601_assignsubmission_file_/{NB}": (good, (2027, 1, 16, 9, 0, 0)),
        f"week1/Alice Arc_601_assignsubmission_file_/{NB}": (blank, (2027, 1, 14, 9, 0, 0)),
    })
    report = collect(course, A, archive, progress=False)
    rows = rows_of(report)
    assert report.ok and "by the LMS's time" in rows["alice"][1], report.table()
    assert rows[f"week1/Alice Arc_601_assignsubmission_file_/{NB}"][0] == "superseded"
    assert submitted_bytes(course, "alice") == good


def test_two_classroom_clones_of_one_user_are_not_guessed(course):
    course, good, blank, tmp = course
    folder = tmp / "classroom"
    for wrap, data in (("monday", blank), ("friday", good)):
        (folder / wrap / f"{A}-alice-gh").mkdir(parents=True)
        (folder / wrap / f"{A}-alice-gh" / NB).write_bytes(data)
    (folder / "friday" / f"{A}-bob-gh").mkdir()
    (folder / "friday" / f"{A}-bob-gh" / NB).write_bytes(good)
    report = collect(course, A, folder, progress=False)
    rows = rows_of(report)
    assert report.accepted == ["bob"]
    assert rows["alice"][0] == "rejected"
    assert "collect them one at a time" in rows[f"monday/{A}-alice-gh/{NB}"][1]
    assert not course.step("submitted", "alice", A).exists()


def test_an_unchanged_recollect_keeps_nothing_in_replaced(course):
    course, good, blank, tmp = course
    replaced = course.state / "replaced"
    archive = canvas_download(tmp, good, blank)
    collect(course, A, archive, progress=False)
    again = collect(course, A, archive, progress=False)
    assert "the same notebooks as collected before (attempt 0 kept)" in rows_of(again)["alice"][1]
    assert not replaced.exists() or not any(replaced.iterdir())
    assert len(superseded(course, A)["alice"]) == 1  # her first upload is kept once
    # A changed notebook is a resubmission: the previous one is kept.
    lms_zip(tmp / "changed.zip", {f"baybob_502_9010_{NB}": (blank, (2027, 1, 18, 0, 0, 0))})
    collect(course, A, tmp / "changed.zip", progress=False)
    (kept,) = list(replaced.iterdir())
    assert (kept / "bob" / NB).read_bytes() == good


def _give_full_marks(course, students):
    """Record 6 of 6 points for each student, as a grade run and a person in formgrader would."""
    with api.Gradebook(course.db_url, course_id=course.course_id) as gb:
        for student in students:
            submission = gb.add_submission(A, student)
            for notebook in submission.notebooks:
                for grade in notebook.grades:
                    grade.auto_score = grade.max_score
                    grade.needs_manual_grade = False
        gb.db.commit()


def _csv(path):
    with open(path, newline="", encoding="utf-8") as handle:
        return list(csv.reader(handle))


def test_lateness_and_penalties_in_the_csv_the_lms_exports_and_the_report(course):
    course, good, blank, tmp = course
    course = with_deadlines(course)
    assert collect(course, A, canvas_download(tmp, good, blank), progress=False).ok
    moodle = lms_zip(tmp / "moodle.zip", {
        # Carol's extension: her deadline is 2027-01-17 22:59 UTC, so 12:00 is on time.
        f"Carol Cole_603_assignsubmission_file_/{NB}": (good, (2027, 1, 17, 12, 0, 0)),
        # 7 d 1 h 1 min late: past the 7 d cutoff, the score is 0.
        f"Dave Dune_604_assignsubmission_file_/{NB}": (good, (2027, 1, 23, 0, 0, 0)),
    })
    assert collect(course, A, moodle, progress=False).ok
    _give_full_marks(course, ["alice", "bob", "carol", "dave"])

    # Alice: 2 part-days at 10% of 6 points = 1.2 off; Bob and Carol on time; Dave zero.
    expected = {"alice": (6.0, 1.2, 4.8), "bob": (6.0, 0.0, 6.0), "carol": (6.0, 0.0, 6.0),
                "dave": (6.0, 6.0, 0.0)}
    assert cli(course.root, "export", A).returncode == 0
    with open(course.root / f"grades-{A}.csv", newline="", encoding="utf-8") as handle:
        table = {r["student_id"]: r for r in csv.DictReader(handle)}
    for student, (raw, penalty, score) in expected.items():
        row = table[student]
        assert float(row["raw_score"]) == pytest.approx(raw)
        assert float(row["late_submission_penalty"]) == pytest.approx(penalty)
        assert float(row["score"]) == pytest.approx(score)
    assert table["alice"]["lateness"] == "late: 2 day(s) (1 d 11 h 1 min)"
    assert table["alice"]["days_late"] == "2"
    assert table["bob"]["lateness"] == "on time"
    assert table["carol"]["duedate"] == "2027-01-17T23:59:00+01:00"
    assert table["dave"]["days_late"] == "8"

    for fmt, columns, key in (("canvas", CANVAS_COLUMNS, 2), ("moodle", MOODLE_COLUMNS, 1)):
        assert cli(course.root, "export", A, "--format", fmt).returncode == 0
        lms = _csv(course.root / f"grades-{A}-{fmt}.csv")
        assert lms[0] == columns + [A] + lms_late_columns(A)
        by_student = {row[key]: row for row in lms[1:]}
        for student, (raw, penalty, score) in expected.items():
            assert [float(x) for x in by_student[student][-3:]] == pytest.approx(
                [score, raw, penalty])

    page = (course.root / "reports" / A / "index.html").read_text(encoding="utf-8")
    assert "late: 2 day(s) (1 d 11 h 1 min); penalty 1.2 of raw 6" in page
    assert '<span id="late-count">2 late</span>' in page


@pytest.mark.parametrize("setting, says", [
    (f'c.Course.due = {{"{A}": "2027-01-15 23:59"}}\n', "has no time zone"),
    ('c.Course.late_policy = "harsh"\n', "expected one of none, percent_per_day"),
    (f'c.Course.extensions = {{"mallory": {{"{A}": "48h"}}}}\n', "unknown student 'mallory'"),
])
def test_bad_deadline_settings_stop_export_with_a_clear_error(course, setting, says):
    course, good, blank, tmp = course
    assert collect(course, A, canvas_download(tmp, good, blank), progress=False).ok
    _give_full_marks(course, ["alice"])
    course = with_deadlines(course, setting)
    exported = cli(course.root, "export", A)
    assert exported.returncode == 2 and says in exported.stderr, exported.stderr
    assert not (course.root / f"grades-{A}.csv").exists()  # nothing half written


def test_a_bad_deadline_setting_warns_in_a_grade_run_and_costs_no_grade(course):
    course, good, blank, tmp = course
    assert collect(course, A, canvas_download(tmp, good, blank), progress=False).ok
    course = with_deadlines(course, 'c.Course.late_policy = "harsh"\n')
    graded = cli(course.root, "grade", A, "--jobs", "1", "--student", "bob")
    assert graded.returncode == 0, graded.stdout + graded.stderr
    assert "WARNING: lateness not shown in the table" in graded.stderr
    assert "got 'harsh'" in graded.stderr
    with api.Gradebook(course.db_url, course_id=course.course_id) as gb:
        assert gb.find_submission(A, "bob").score == 5.0
