"""The gradebook on a real PostgreSQL server, made by ``initdb`` here and removed after.

Courses put ``c.CourseDirectory.db_url`` in their nbgrader_config.py, as an instructor would,
so nbgrader's own commands (generate_assignment, export, generate_feedback) use the server
too. Covered: a full grading run with export, status and feedback; two grading runs on
different assignments at once while a person writes manual grades; a run SIGKILLed and
rerun (the class collected with ``autograder collect``); ``autograder db copy`` checked row
for row; and bad input (a wrong URL, a server that
does not answer, a schema of another nbgrader), each refused before anything is written.
"""

from __future__ import annotations

import csv
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import nbformat
import pytest
import tiny_course as T
from exercises_class import make_class
from servers import Postgres, free_port
from sqlalchemy import create_engine, text

from autograder.course.directory import Course
from autograder.gradebook import database

REPO = Path(__file__).resolve().parents[1]
PATH = f"{Path(sys.executable).parent}:{os.environ.get('PATH', '')}"
PS1, PS3 = "ps1_homogeneous", "ps3_rotations_extrinsics"


def cli(course, *args, check=True, timeout=600, db=None):
    extra = ["--db", db] if db else []
    proc = subprocess.run(
        [sys.executable, "-m", "autograder", "--course", str(course), "--no-progress", *extra,
         *args], capture_output=True, text=True, env={**os.environ, "PATH": PATH},
        timeout=timeout)
    if check:
        assert proc.returncode == 0, f"autograder {args}:\n{proc.stdout}\n{proc.stderr}"
    return proc


def popen(course, *args):
    return subprocess.Popen(
        [sys.executable, "-m", "autograder", "--course", str(course), "--no-progress", *args],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env={**os.environ, "PATH": PATH})


def rows(url, sql, **params):
    engine = create_engine(url)
    try:
        with engine.connect() as con:
            return con.execute(text(sql), params).fetchall()
    finally:
        engine.dispose()


def scores(url, assignment) -> dict:
    """(student, part) -> auto score; refuses a part recorded twice."""
    found = {}
    for student, part, score in rows(
            url, "SELECT sa.student_id, bc.name, g.auto_score FROM grade g JOIN "
            "submitted_notebook sn ON g.notebook_id = sn.id JOIN submitted_assignment sa ON "
            "sn.assignment_id = sa.id JOIN assignment a ON sa.assignment_id = a.id JOIN "
            "base_cell bc ON g.cell_id = bc.id WHERE a.name = :a", a=assignment):
        assert (student, part) not in found, f"{student} {part} recorded twice"
        found[(student, part)] = score
    return found


def journal(url, assignment) -> dict:
    try:
        return dict(rows(url, "SELECT student, run_id FROM autograder_journal WHERE "
                              "assignment = :a", a=assignment))
    except Exception:  # noqa: BLE001 - not created yet
        return {}


def snapshot(url) -> dict:
    """Table -> (rows, content digest) of every gradebook table."""
    engine = database.engine_for(url)
    try:
        with engine.connect() as con:
            return {t.name: database.table_digest(con, t) for t in database._tables(engine)}
    finally:
        engine.dispose()


@pytest.fixture(scope="module")
def server():
    pg = Postgres()
    try:
        yield pg
    finally:
        pg.close()


def make_course(root: Path, url: str, assignments, keep) -> dict:
    """A real course on ``url`` with a few synthetic students per assignment."""
    root.mkdir(parents=True)
    config = (REPO / "exercises" / "nbgrader_config.py").read_text(encoding="utf-8")
    (root / "nbgrader_config.py").write_text(
        config + f"\nc.CourseDirectory.db_url = {url!r}\n", encoding="utf-8")
    expected = {}
    for assignment in assignments:
        shutil.copytree(REPO / "exercises" / "source" / assignment,
                        root / "source" / assignment)
        cli(root, "release", assignment)
        made = make_class(root, assignment)
        chosen = sorted(made)[:keep]
        for student in set(made) - set(chosen):
            shutil.rmtree(root / "submitted" / student / assignment)
        expected[assignment] = {s: made[s] for s in chosen}
    return expected


def assert_scores(url, assignment, expected):
    got = scores(url, assignment)
    for student, exp in expected.items():
        for part, points in exp.parts.items():
            assert got[(student, part)] == pytest.approx(points), (student, part)


def test_full_run_export_status_feedback_and_copy(server, tmp_path):
    url = server.create_database("full")
    course = tmp_path / "course"
    expected = make_course(course, url, [PS1], keep=5)[PS1]
    out = cli(course, "grade", PS1)
    assert f"{len(expected)} graded, 0 already graded, 0 failed" in out.stdout
    assert_scores(url, PS1, expected)
    assert sorted(journal(url, PS1)) == sorted(expected)
    assert not (course / "gradebook.db").exists()  # nothing went to SQLite

    cli(course, "export", PS1)
    with open(course / f"grades-{PS1}.csv") as handle:
        table = {r["student_id"]: r for r in csv.DictReader(handle)}
    for student, exp in expected.items():
        for part, points in exp.parts.items():
            assert float(table[student][part]) == pytest.approx(points)
    nbgrader = subprocess.run([sys.executable, "-m", "nbgrader", "export"], cwd=course,
                              capture_output=True, text=True, env={**os.environ, "PATH": PATH})
    assert nbgrader.returncode == 0, nbgrader.stdout + nbgrader.stderr
    with open(course / "grades.csv") as handle:
        theirs = {r["student_id"]: float(r["raw_score"]) for r in csv.DictReader(handle)
                  if r["assignment"] == PS1}
    assert theirs == {s: pytest.approx(e.total) for s, e in expected.items()}
    status = cli(course, "status", PS1).stdout
    assert all(student in status for student in expected)
    cli(course, "feedback", PS1)
    for student in expected:
        assert (course / "feedback" / student / PS1 / f"{PS1}.html").exists()

    # The run's backup is a SQLite copy of the server gradebook; `db copy` moves it to a
    # fresh database, checked row for row, and refuses to overwrite unless told.
    backup = sorted((course / ".autograder" / "backups").glob("gradebook-*.db"))[-1]
    target = server.create_database("copied")
    before_run = snapshot(f"sqlite:///{backup}")
    copied = cli(course, "db", "copy", str(backup), target).stdout
    assert "same count and content" in copied
    assert snapshot(target) == before_run
    again = cli(course, "db", "copy", str(backup), target, check=False)
    assert again.returncode == 2 and "already holds a gradebook" in again.stderr
    assert len(again.stderr.strip().splitlines()) == 1
    # The graded gradebook (as SQLite) copied over that non-empty one with --replace: the
    # same rows, and it exports as the original.
    sqlite_copy = tmp_path / "graded.db"
    database.copy_gradebook(url, f"sqlite:///{sqlite_copy}")
    cli(course, "db", "copy", str(sqlite_copy), target, "--replace")
    assert snapshot(target) == snapshot(url)
    cli(course, "export", PS1, "--output", str(tmp_path / "copy.csv"), db=target)
    with open(tmp_path / "copy.csv") as handle:
        assert {r["student_id"]: r for r in csv.DictReader(handle)} == table


def test_two_runs_at_once_and_manual_grades(server, tmp_path):
    """Grading ps1 and ps3 at the same time while a person grades in formgrader."""
    from nbgrader import api

    url = server.create_database("concurrent")
    course = tmp_path / "course"
    expected = make_course(course, url, [PS1, PS3], keep=4)
    runs = [popen(course, "grade", PS1, "--jobs", "1"),
            popen(course, "grade", PS3, "--jobs", "1")]
    manual = {}
    deadline = time.monotonic() + 300
    # As formgrader does (nbgrader's Gradebook, one commit per grade), on ps1 submissions
    # the ps1 run has recorded, while both runs go on writing.
    with api.Gradebook(url, course_id="projective-camera") as gb:
        while any(r.poll() is None for r in runs) and time.monotonic() < deadline:
            for student in set(journal(url, PS1)) - set(manual):
                grade = gb.find_grade("ps1_to_homogeneous", PS1, PS1, student)
                grade.manual_score = 0.5
                gb.db.commit()
                manual[student] = 0.5
            time.sleep(0.1)
    for run in runs:
        out, err = run.communicate(timeout=300)
        assert run.returncode == 0, out + err
    assert manual, "no manual grade was written while the runs were going"
    for assignment in (PS1, PS3):
        assert_scores(url, assignment, expected[assignment])
        assert sorted(journal(url, assignment)) == sorted(expected[assignment])
    with api.Gradebook(url, course_id="projective-camera") as gb:
        for student, score in manual.items():
            grade = gb.find_grade("ps1_to_homogeneous", PS1, PS1, student)
            assert grade.manual_score == score and grade.auto_score is not None


def test_sigkill_then_rerun(server, tmp_path):
    url = server.create_database("killed")
    course = T.make_course(tmp_path / "course")
    with open(course / "nbgrader_config.py", "a") as handle:
        handle.write(f"c.CourseDirectory.db_url = {url!r}\n")
    cli(course, "release", T.ASSIGNMENT)
    release_nb = nbformat.read(course / "release" / T.ASSIGNMENT / f"{T.NOTEBOOK}.ipynb", 4)
    kinds = {"correct": (T.CORRECT, 5.0), "blank": ({}, 0.0),
             "mistake": (dict(T.CORRECT, from_homogeneous_answer=T.MISTAKE_DROP_W), 2.0)}
    students = {f"s{i:02d}": kind for i, kind in enumerate(
        ["correct", "blank", "mistake", "correct", "mistake", "correct", "blank", "correct"])}
    for student, kind in students.items():
        T.write_submission(tmp_path / "inbox", student,
                           T.student_notebook(release_nb, kinds[kind][0]))
    collected = cli(course, "collect", T.ASSIGNMENT, str(tmp_path / "inbox")).stdout
    assert f"{len(students)} submission(s) imported" in collected
    run = popen(course, "grade", T.ASSIGNMENT, "--jobs", "2")
    deadline = time.monotonic() + 300
    while len(journal(url, T.ASSIGNMENT)) < 3 and time.monotonic() < deadline \
            and run.poll() is None:
        time.sleep(0.05)
    os.kill(run.pid, signal.SIGKILL)
    run.wait()
    first = journal(url, T.ASSIGNMENT)
    assert 3 <= len(first) < len(students), "the kill should land part-way"
    rerun = cli(course, "grade", T.ASSIGNMENT, "--jobs", "2").stdout
    assert f"{len(students) - len(first)} graded, {len(first)} already graded" in rerun
    final = journal(url, T.ASSIGNMENT)
    assert sorted(final) == sorted(students)
    assert all(final[s] == run_id for s, run_id in first.items()), "graded twice"
    totals = {}
    for (student, _), score in scores(url, T.ASSIGNMENT).items():
        totals[student] = totals.get(student, 0.0) + (score or 0.0)
    assert totals == {s: kinds[k][1] for s, k in students.items()}


# -- bad input: one line, nothing graded, the gradebook unchanged ---------------------------

@pytest.fixture(scope="module")
def graded_tiny(server, tmp_path_factory):
    """A tiny course released on its own database (nothing graded yet)."""
    url = server.create_database("tiny")
    course = T.make_course(tmp_path_factory.mktemp("tiny") / "course")
    with open(course / "nbgrader_config.py", "a") as handle:
        handle.write(f"c.CourseDirectory.db_url = {url!r}\n")
    cli(course, "release", T.ASSIGNMENT)
    release_nb = nbformat.read(course / "release" / T.ASSIGNMENT / f"{T.NOTEBOOK}.ipynb", 4)
    T.write_submission(course / "submitted", "s1", T.student_notebook(release_nb, T.CORRECT))
    cli(course, "status", T.ASSIGNMENT)  # the gradebook exists, and is nbgrader's
    return course, url


def refused(capsys, course, url, db=None) -> str:
    """Run ``autograder grade`` (in this process: the command line's own main) and expect
    it to stop with one line, the gradebook and the course unchanged."""
    from autograder.cli import main

    before = snapshot(url)
    capsys.readouterr()
    status = main(["--course", str(course), "--no-progress", *(["--db", db] if db else []),
                   "grade", T.ASSIGNMENT])
    out, err = capsys.readouterr()
    assert status == 2, out + err
    lines = err.strip().splitlines()
    assert len(lines) == 1, lines
    assert snapshot(url) == before
    assert not (course / "autograded").exists()
    return lines[0]


@pytest.mark.parametrize("bad, said", [
    ("mysql://grader@localhost/course", "must be sqlite:///FILE or postgresql"),
    ("postgres://grader@localhost/course", "must be sqlite:///FILE or postgresql"),
    ("postgresql+psycopg2://postgres@127.0.0.1:{closed}/course", "Connection refused"),
    ("postgresql+psycopg2://postgres@127.0.0.1:{port}/no_such_db",
     'database "no_such_db" does not exist'),
])
def test_bad_database_url(server, graded_tiny, capsys, bad, said):
    course, url = graded_tiny
    bad = bad.format(closed=free_port(), port=server.port)
    line = refused(capsys, course, url, db=bad)
    assert said in line, line


@pytest.mark.parametrize("change, undo, said", [
    ("CREATE TABLE grade_audit (id TEXT)", "DROP TABLE grade_audit",
     "table grade_audit"),
    ("CREATE FUNCTION zero() RETURNS trigger AS $$ BEGIN NEW.auto_score := 0; RETURN NEW; "
     "END $$ LANGUAGE plpgsql; CREATE TRIGGER zero_grades BEFORE UPDATE ON grade FOR EACH ROW "
     "EXECUTE FUNCTION zero()", "DROP TRIGGER zero_grades ON grade; DROP FUNCTION zero()",
     "trigger grade.zero_grades"),
    ("CREATE RULE no_scores AS ON UPDATE TO grade DO INSTEAD NOTHING",
     "DROP RULE no_scores ON grade", "rule grade.no_scores"),
    ("ALTER TABLE grade ADD COLUMN bonus FLOAT", "ALTER TABLE grade DROP COLUMN bonus",
     "column grade.bonus"),
    ("UPDATE alembic_version SET version_num = 'b6d005d67074'",
     f"UPDATE alembic_version SET version_num = '{database.alembic_head()}'",
     "alembic revision b6d005d67074"),
])
def test_schema_of_another_nbgrader(server, graded_tiny, capsys, change, undo, said):
    course, url = graded_tiny
    server.sql(change, "tiny")
    try:
        line = refused(capsys, course, url)
        assert said in line and "Nothing was graded or written" in line, line
    finally:
        server.sql(undo, "tiny")


def test_same_assignment_twice_at_once(graded_tiny, capsys):
    """Runs on different assignments share the course; one assignment is one run's."""
    import fcntl

    course, url = graded_tiny
    lock = course / ".autograder" / "locks" / f"grade-{T.ASSIGNMENT}.lock"
    lock.parent.mkdir(parents=True, exist_ok=True)
    with open(lock, "a+") as handle:  # as a run of this assignment holds it
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        line = refused(capsys, course, url)
    assert f"another `autograder grade {T.ASSIGNMENT}` is running" in line
    with open(course / ".autograder" / "grade.lock", "a+") as handle:  # as collect holds it
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        line = refused(capsys, course, url)
    assert "`autograder collect` is running" in line


def test_a_password_in_the_db_url_stays_off_nbgrader_command_lines(server, tmp_path):
    """``--db`` naming a role that must give its password: release, grade and feedback work,
    nbgrader's own subprocesses get the password as PGPASSWORD, and their command line (which
    any local user can read in /proc) has none."""
    url = server.create_password_database("secret_course", "grader_pw", "s3cret-Word")
    course = T.make_course(tmp_path / "course")
    cli(course, "release", T.ASSIGNMENT, db=url)
    release_nb = nbformat.read(course / "release" / T.ASSIGNMENT / f"{T.NOTEBOOK}.ipynb", 4)
    target = course / "submitted" / "alice" / T.ASSIGNMENT
    target.mkdir(parents=True)
    nbformat.write(T.student_notebook(release_nb, T.CORRECT), target / f"{T.NOTEBOOK}.ipynb")
    assert "1 graded, 0 already graded, 0 failed" in cli(course, "grade", T.ASSIGNMENT,
                                                          db=url).stdout
    cli(course, "feedback", T.ASSIGNMENT, db=url)
    assert (course / "feedback" / "alice" / T.ASSIGNMENT / f"{T.NOTEBOOK}.html").exists()
    assert not (course / "gradebook.db").exists()
    flags = Course(course, db_url=url).nbgrader_flags()
    assert flags and not any("s3cret" in flag for flag in flags)
    # The role really is password-checked: the same flags without PGPASSWORD are refused.
    denied = subprocess.run(
        [sys.executable, "-m", "nbgrader", "db", "student", "list", *flags], cwd=course,
        capture_output=True, text=True, env={**os.environ, "PATH": PATH}, timeout=120)
    assert denied.returncode != 0 and "password" in (denied.stdout + denied.stderr).lower()


def test_runs_that_start_at_once_create_the_autograder_tables_once(server, tmp_path):
    """Eight gradebook writers opened at the same instant on a database where only nbgrader's
    tables exist (as after ``release``): each creates the journal and attempts tables if they
    are missing, and none fails (PostgreSQL's CREATE TABLE IF NOT EXISTS alone races)."""
    import threading

    from nbgrader import api

    from autograder.gradebook.writer import GradebookWriter

    url = server.create_database("race")
    api.Gradebook(url, course_id="testcourse").close()
    course = Course(T.make_course(tmp_path / "course"), db_url=url)
    assert course.db_url == url
    start, errors = threading.Barrier(8), []

    def open_writer():
        start.wait()
        try:
            GradebookWriter(course).close()
        except Exception as exc:  # noqa: BLE001 - collected, and the test says which
            errors.append(repr(exc)[:300])

    threads = [threading.Thread(target=open_writer) for _ in range(8)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(timeout=120)
    assert not errors, errors
    tables = {row[0] for row in server.sql("SELECT tablename FROM pg_tables WHERE "
                                           "schemaname = 'public'", database="race")}
    assert {"autograder_journal", "autograder_attempts"} <= tables
