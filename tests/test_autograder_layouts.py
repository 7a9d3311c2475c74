"""collect reads the downloads instructors get, with a roster, and says what it did with each file.

Sample downloads are built here in each layout (nbgrader's under a wrapping folder, as a zip;
Canvas; Moodle; GitHub Classroom; flat ``<id>.ipynb``), with names holding spaces, accents and a
late marker; bad input (nested zips, a roster with duplicate ids or missing columns, a file
that is not a notebook, two files for one student, an id no roster row matches) is reported
by name, nothing is half imported, and the gradebook is unchanged when collect fails.
"""

import hashlib
import os
import shutil
import sqlite3
import subprocess
import sys
import zipfile
from pathlib import Path

import nbformat
import pytest
import tiny_course as T
from nbgrader import api

from autograder.course.directory import Course, CourseError
from autograder.intake.collect import collect
from autograder.intake.roster import import_roster

PATH = f"{Path(sys.executable).parent}:{os.environ.get('PATH', '')}"
NB = f"{T.NOTEBOOK}.ipynb"
ROSTER = ("ID,First Name,Last Name,Email,Canvas ID,Moodle ID,GitHub\n"
          "jnunez,José,Núñez,jose@uni.example,4711,301,jnunez-gh\n"
          "avdberg,Anne,van den Berg,anne@uni.example,4712,302,annevdb\n"
          "zoe,Zoë,Ölçer,zoe@uni.example,4713,303,zoeo\n")


def cli(course, *args):
    return subprocess.run(
        [sys.executable, "-m", "autograder", "--course", str(course), "--no-progress", *args],
        capture_output=True, text=True, env={**os.environ, "PATH": PATH}, timeout=300)


@pytest.fixture(scope="module")
def released(tmp_path_factory, tiny_released):
    root = tmp_path_factory.mktemp("layouts")
    course = T.released_course(root / "course", tiny_released)
    release_nb = nbformat.read(course / "release" / T.ASSIGNMENT / NB, 4)
    good = nbformat.writes(T.student_notebook(release_nb, T.CORRECT)).encode()
    return root, course, good


@pytest.fixture
def course(released, tmp_path):
    _, source, good = released
    target = tmp_path / "course"
    shutil.copytree(source, target)
    (tmp_path / "roster.csv").write_text(ROSTER, encoding="utf-8")
    assert import_roster(Course(target), tmp_path / "roster.csv") == 3
    return Course(target), good, tmp_path


def _students(course):
    with api.Gradebook(course.db_url, course_id=course.course_id) as gb:
        return {s.id: (s.first_name, s.last_name, s.email, s.lms_user_id)
                for s in gb.students}


def _submitted(course):
    return sorted(p.name for p in (course.root / "submitted").iterdir()
                  if (p / T.ASSIGNMENT / NB).is_file())


def _zip(path, files):
    with zipfile.ZipFile(path, "w") as archive:
        for name, data in files.items():
            archive.writestr(name, data)
    return path


def _tree(root, files):
    for name, data in files.items():
        (root / name).parent.mkdir(parents=True, exist_ok=True)
        (root / name).write_bytes(data)
    return root


def _rows(report):
    return {r["who"]: (r["outcome"], r["reason"]) for r in report.rows}


def test_the_roster_fills_nbgrader_students(course):
    course, _, _ = course
    students = _students(course)
    assert students["jnunez"] == ("José", "Núñez", "jose@uni.example", "4711")
    assert students["avdberg"][1] == "van den Berg"


@pytest.mark.parametrize("roster, problem", [
    ("ID,First Name,Email\nx,X,x@u\n", "no column last name"),
    ("id,first name,last name,email\nbob,B,C,b@u\nbob,D,E,d@u\n", "duplicate id 'bob'"),
    ("id,first name,last name,email,canvas id\na,A,A,a@u,9\nb,B,B,b@u,9\n",
     "duplicate canvas id '9'"),
    ("id,first name,last name,email\nbad id,B,C,b@u\n", "bad id 'bad id'"),
])
def test_a_bad_roster_is_refused_whole(course, roster, problem):
    course, _, tmp = course
    before = _students(course)
    (tmp / "bad.csv").write_text(roster + "newcomer,N,N,n@u\n", encoding="utf-8")
    proc = cli(course.root, "roster", "import", str(tmp / "bad.csv"))
    assert proc.returncode == 2 and problem in proc.stderr, proc.stderr
    assert _students(course) == before  # nothing half imported


def test_nbgrader_layout_under_a_wrapping_folder_as_a_zip(course):
    course, good, tmp = course
    archive = _zip(tmp / "ps1 submissions.zip", {
        f"ps1_submissions/jnunez/{T.ASSIGNMENT}/{NB}": good,
        f"ps1_submissions/zoe/{T.ASSIGNMENT}/{NB}": good,
        f"ps1_submissions/zoe/ps2_other/{NB}": good,
    })
    proc = cli(course.root, "collect", T.ASSIGNMENT, str(archive))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert _submitted(course) == ["jnunez", "zoe"]
    assert f"not for {T.ASSIGNMENT}" in proc.stdout  # ignored, with its reason


def test_canvas_download(course):
    course, good, tmp = course
    archive = _zip(tmp / "submissions.zip", {
        f"nunezjose_4711_90001_{NB}": good,
        # A late one, whose file Canvas renamed on a second upload.
        f"vandenberganne_late_4712_90002_{T.NOTEBOOK}-1.ipynb": good,
        # Not in the roster: rejected by name, never imported under a guessed id.
        f"strangerstella_9999_90003_{NB}": good,
        # Not a notebook.
        "olcerzoe_4713_90004_answers.pdf": b"%PDF-1.4",
    })
    before = _students(course)
    report = collect(course, T.ASSIGNMENT, archive, progress=False)
    rows = _rows(report)
    assert _submitted(course) == ["avdberg", "jnunez"]
    assert "Canvas, marked late" in rows["avdberg"][1]
    stranger = rows[f"strangerstella_9999_90003_{NB}"]
    assert stranger[0] == "rejected" and "'strangerstella' (id 9999)" in stranger[1]
    assert rows["olcerzoe_4713_90004_answers.pdf"][0] == "rejected"
    assert "not a notebook" in rows["olcerzoe_4713_90004_answers.pdf"][1]
    assert not report.ok and set(_students(course)) == set(before)
    proc = cli(course.root, "collect", T.ASSIGNMENT, str(archive))
    assert proc.returncode == 1 and "strangerstella" in proc.stdout


def test_moodle_download(course):
    course, good, tmp = course
    folder = _tree(tmp / "moodle", {
        f"José Núñez_301_assignsubmission_file_/{NB}": good,
        f"Anne van den Berg_302_assignsubmission_file_/{NB}": good,
    })
    proc = cli(course.root, "collect", T.ASSIGNMENT, str(folder))
    assert proc.returncode == 0, proc.stdout
    assert _submitted(course) == ["avdberg", "jnunez"]
    assert "Moodle" in proc.stdout


def test_github_classroom_clones(course):
    course, good, tmp = course
    folder = _tree(tmp / "classroom", {
        f"{T.ASSIGNMENT}-annevdb/{NB}": good,
        f"{T.ASSIGNMENT}-annevdb/README.md": b"# hi",
        f"{T.ASSIGNMENT}-annevdb/.git/config": b"[core]",
        f"{T.ASSIGNMENT}-zoeo/{NB}": good,
        f"{T.ASSIGNMENT}-octocat/{NB}": good,
    })
    report = collect(course, T.ASSIGNMENT, folder, progress=False)
    rows = _rows(report)
    assert _submitted(course) == ["avdberg", "zoe"]
    assert rows[f"{T.ASSIGNMENT}-annevdb/README.md"][0] == "ignored"
    octocat = rows[f"{T.ASSIGNMENT}-octocat/{NB}"]
    assert octocat[0] == "rejected" and "'octocat'" in octocat[1]


def test_flat_folder_of_student_ids(course):
    course, good, tmp = course
    folder = _tree(tmp / "flat", {"jnunez.ipynb": good, "zoe.ipynb": good})
    proc = cli(course.root, "collect", T.ASSIGNMENT, str(folder))
    assert proc.returncode == 0, proc.stdout
    assert _submitted(course) == ["jnunez", "zoe"]


def test_bad_downloads_are_reported_by_name_and_change_nothing(course):
    course, good, tmp = course
    db = course.db_path
    digest = hashlib.sha256(db.read_bytes()).hexdigest()
    inner = _zip(tmp / "inner.zip", {f"jnunez/{T.ASSIGNMENT}/{NB}": good})
    archive = _zip(tmp / "nested.zip", {
        "inner.zip": inner.read_bytes(),
        # Two files for one student's one notebook in no order an LMS recorded: neither is
        # imported (Canvas's -1 copies are ordered: tests/test_autograder_resubmissions.py).
        f"jnunez/{T.ASSIGNMENT}/{NB}": good,
        f"wrap/jnunez/{T.ASSIGNMENT}/{NB}": good,
    })
    proc = cli(course.root, "collect", T.ASSIGNMENT, str(archive))
    assert proc.returncode == 1
    assert "inner.zip" in proc.stdout and "nested archives are not opened" in proc.stdout
    assert f"jnunez/{T.ASSIGNMENT}/{NB}" in proc.stdout
    assert f"wrap/jnunez/{T.ASSIGNMENT}/{NB}" in proc.stdout
    assert "nothing was imported" in proc.stderr
    assert not (course.root / "submitted").exists() or _submitted(course) == []
    # A file that is not a zip fails the command: the gradebook is byte for byte the same.
    (tmp / "notazip.zip").write_bytes(b"not a zip")
    proc = cli(course.root, "collect", T.ASSIGNMENT, str(tmp / "notazip.zip"))
    assert proc.returncode == 2 and "not a" in proc.stderr
    with pytest.raises(CourseError):
        collect(course, T.ASSIGNMENT, tmp / "notazip.zip", progress=False)
    assert hashlib.sha256(db.read_bytes()).hexdigest() == digest
    con = sqlite3.connect(db)
    try:
        assert con.execute("SELECT count(*) FROM submitted_assignment").fetchone()[0] == 0
    finally:
        con.close()
