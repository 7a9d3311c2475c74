"""``autograder handback``: feedback goes back to students, per student and as the LMS's upload.

A class collected from a Canvas download (students whose roster names are hostile: path
separators, ``..``, underscores) is graded and given feedback; then the Canvas and Moodle
bundles must re-import, with the project's own layout reader, into the same students with
their own pages; a dry run writes nothing; no name in a bundle leaves the folder it is
unzipped into.
"""

import csv
import hashlib
import os
import subprocess
import sys
import zipfile
from pathlib import Path, PurePosixPath

import nbformat
import pytest
import tiny_course as T

from autograder.course.directory import Course
from autograder.intake.layouts import place
from autograder.intake.roster import load_roster
from autograder.reports.export import grade_rows
from autograder.reports.handback import lateness_of

PATH = f"{Path(sys.executable).parent}:{os.environ.get('PATH', '')}"
STUDENTS = {  # id: (first name, last name, Canvas user id, Moodle participant id)
    "alice": ("Élodie", "Dupont", "5001", "801"),
    "mallory": ("../../../tmp/escape", "x/..\\_evil_", "5002", "802"),
    "dots": ("..", ".", "5003", "803"),
}


def cli(course, *args, status=0):
    proc = subprocess.run(
        [sys.executable, "-m", "autograder", "--course", str(course), "--no-progress", *args],
        capture_output=True, text=True, env={**os.environ, "PATH": PATH}, timeout=900)
    assert proc.returncode == status, f"{args}:\n{proc.stdout}\n{proc.stderr}"
    return proc


@pytest.fixture(scope="module")
def graded(tmp_path_factory, tiny_released):
    root = tmp_path_factory.mktemp("handback")
    course = T.released_course(root / "course", tiny_released)
    with open(root / "roster.csv", "w", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle)
        writer.writerow(["id", "first name", "last name", "email", "canvas id", "moodle id"])
        for student, (first, last, canvas, moodle) in STUDENTS.items():
            writer.writerow([student, first, last, f"{student}@uni.example", canvas, moodle])
    cli(course, "roster", "import", str(root / "roster.csv"))
    release_nb = nbformat.read(course / "release" / T.ASSIGNMENT / f"{T.NOTEBOOK}.ipynb", 4)
    download = root / "canvas"
    download.mkdir()
    answers = {"alice": T.CORRECT, "mallory": dict(T.CORRECT, from_homogeneous_answer=T
                                                   .MISTAKE_DROP_W), "dots": {}}
    for student, (_, _, uid, _) in STUDENTS.items():
        nb = T.student_notebook(release_nb, answers[student])
        nbformat.write(nb, download / f"{student}name_{uid}_{int(uid) + 700}_{T.NOTEBOOK}.ipynb")
    cli(course, "collect", T.ASSIGNMENT, str(download))
    cli(course, "grade", T.ASSIGNMENT, "--jobs", "2")
    cli(course, "feedback", T.ASSIGNMENT)
    return {"course": course, "download": download, "root": root}


def _tree(folder):
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def _safe_names(archive):
    for name in archive.namelist():
        path = PurePosixPath(name)
        assert not path.is_absolute() and ".." not in path.parts and "\\" not in name, name
        assert not any(p.startswith(".") for p in path.parts), name


def _reimported(bundle, course):
    """Student -> {file name the layout reader gives: bytes}, by autograder.intake.layouts.place."""
    roster = load_roster(Course(course))
    found = {}
    with zipfile.ZipFile(bundle) as archive:
        _safe_names(archive)
        for name in archive.namelist():
            placed = place(name.split("/"), T.ASSIGNMENT, {T.NOTEBOOK}, roster)
            assert placed.student is not None, (name, placed.reason)
            found.setdefault(placed.student, {})[placed.rest[-1]] = archive.read(name)
    return found


def _expected_grades(course):
    rows, _ = grade_rows(Course(course), T.ASSIGNMENT)
    return {row["student_id"]: row for row in rows}


def test_a_dry_run_says_what_goes_to_whom_and_writes_nothing(graded):
    course = graded["course"]
    before = _tree(course)
    for lms in ("canvas", "moodle", "zip"):
        out = cli(course, "handback", T.ASSIGNMENT, "--lms", lms, "--from",
                  str(graded["download"]), "--dry-run").stdout
        assert "dry run: nothing written" in out
        for student, (_, _, uid, participant) in STUDENTS.items():
            line = next(x for x in out.splitlines() if x.startswith(f"{student}"))
            assert f"{T.NOTEBOOK}.html" in line
            assert {"canvas": f"Canvas user {uid}", "moodle": f"Moodle participant "
                    f"{participant}", "zip": ""}[lms] in line
    assert _tree(course) == before
    assert not (course / "handback").exists()


@pytest.mark.parametrize("lms", ["canvas", "moodle"])
def test_the_lms_bundle_reimports_into_the_same_students(graded, lms):
    course = graded["course"]
    out = cli(course, "handback", T.ASSIGNMENT, "--lms", lms, "--from",
              str(graded["download"])).stdout
    bundle = course / "handback" / T.ASSIGNMENT / f"{T.ASSIGNMENT}-{lms}.zip"
    assert f"written: {bundle}" in out
    found = _reimported(bundle, course)
    assert set(found) == set(STUDENTS)
    grades = _expected_grades(course)
    for student, files in found.items():
        page = (course / "feedback" / student / T.ASSIGNMENT / f"{T.NOTEBOOK}.html").read_bytes()
        assert files[f"{T.ASSIGNMENT}-{T.NOTEBOOK}-feedback.html"] == page
        grade = files[f"{T.ASSIGNMENT}-grade.txt"].decode()
        row = grades[student]
        assert grade.startswith(f"{T.ASSIGNMENT}: {float(row['score']):g} / "
                                f"{float(row['max_score']):g}\n"), grade
        # As autograder.intake.lateness states it (through export.grade_rows), or "not known".
        assert f"lateness: {lateness_of(row)}\n" in grade


def test_each_student_gets_a_zip_that_works_offline(graded, tmp_path):
    course = graded["course"]
    cli(course, "handback", T.ASSIGNMENT)
    grades = _expected_grades(course)
    for student in STUDENTS:
        with zipfile.ZipFile(course / "handback" / T.ASSIGNMENT / "students"
                             / f"{student}.zip") as archive:
            _safe_names(archive)
            names = set(archive.namelist())
            folder = f"{student}/{T.ASSIGNMENT}"
            assert {f"{folder}/grade.txt", f"{folder}/{T.NOTEBOOK}.html",
                    "_static/mathjax/tex-chtml.js"} <= names
            assert archive.read(f"{folder}/grade.txt").decode().startswith(
                f"{T.ASSIGNMENT}: {float(grades[student]['score']):g} / ")
            archive.extractall(tmp_path / student)
        # The page's own MathJax reference resolves inside the unzipped folder.
        page = tmp_path / student / folder / f"{T.NOTEBOOK}.html"
        assert (page.parent / "../../_static/mathjax/tex-chtml.js").resolve().is_file()
        assert 'src="../../_static/mathjax/tex-chtml.js"' in page.read_text(encoding="utf-8")


def test_hostile_names_stay_inside_the_bundle(graded, tmp_path):
    course = graded["course"]
    cli(course, "handback", T.ASSIGNMENT, "--lms", "moodle")
    bundle = course / "handback" / T.ASSIGNMENT / f"{T.ASSIGNMENT}-moodle.zip"
    target = tmp_path / "unzipped"
    with zipfile.ZipFile(bundle) as archive:
        _safe_names(archive)
        folders = {name.split("/")[0] for name in archive.namelist()}
        archive.extractall(target)
    # One participant folder each, named as Moodle names them; nothing anywhere else.
    assert len(folders) == len(STUDENTS) and all(
        f.endswith("_assignsubmission_file_") for f in folders), folders
    assert {p.parent for p in target.rglob("*") if p.is_file()} == {
        target / f for f in folders}
    assert not (tmp_path / "tmp").exists() and not Path("/tmp/escape").exists()
    mallory = next(f for f in folders if f.endswith("_802_assignsubmission_file_"))
    assert "/" not in mallory and ".." not in mallory and mallory.count("_") == 4


def test_canvas_without_its_download_is_refused_with_the_reason(graded):
    refused = cli(graded["course"], "handback", T.ASSIGNMENT, "--lms", "canvas", status=2)
    assert "--from" in refused.stderr and "download" in refused.stderr
