"""The instructor's week end to end with the hardened grader: roster, collect, a quiet grade run,
manual grading as a step (status, gating, a grade entered through nbgrader's Gradebook API as
formgrader does, ``--final``), Canvas and Moodle exports checked against their documented
headers with a round trip of the values, and the feedback pages and the class report opened
offline in Chromium (math typeset from the local MathJax, no request leaves the files).
"""

import contextlib
import csv
import json
import os
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import nbformat
import pytest
import tiny_course as T
from nbgrader import api

from autograder.course.directory import Course
from autograder.reports.export import CANVAS_COLUMNS, MOODLE_COLUMNS
from autograder.reports.formgrader import command

PATH = f"{Path(sys.executable).parent}:{os.environ.get('PATH', '')}"
CHROMIUM = "/usr/bin/chromium"
LAUNCH_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking",
               "--disable-component-update"]
ROSTER = ("id,first name,last name,email,canvas id,moodle id\n"
          "writer,Élodie,Dupont,elodie@uni.example,5001,801\n"
          "mistaken,Ana María,López,ana@uni.example,5002,802\n"
          "blank,Bo,Ek,bo@uni.example,5003,803\n"
          "absent,Al,Sent,al@uni.example,5004,804\n")
WRITTEN = "A point at infinity has $w = 0$: it is the direction $(x, y, 0)$."


def cli(course, *args, status=0):
    proc = subprocess.run(
        [sys.executable, "-m", "autograder", "--course", str(course), "--no-progress", *args],
        capture_output=True, text=True, env={**os.environ, "PATH": PATH}, timeout=600)
    assert proc.returncode == status, f"{args}:\n{proc.stdout}\n{proc.stderr}"
    return proc


@pytest.fixture(scope="module")
def week(tmp_path_factory, tiny_released):
    root = tmp_path_factory.mktemp("week")
    course = T.released_course(root / "course", tiny_released)
    (root / "roster.csv").write_text(ROSTER, encoding="utf-8")
    cli(course, "roster", "import", str(root / "roster.csv"))
    release_nb = nbformat.read(course / "release" / T.ASSIGNMENT / f"{T.NOTEBOOK}.ipynb", 4)
    answers = {"writer": dict(T.CORRECT, written_answer=WRITTEN),
               # Its written answer left as released: an automatic 0, nothing waits.
               "mistaken": {"to_homogeneous_answer": T.CORRECT[
                   "to_homogeneous_answer"], "from_homogeneous_answer": T.MISTAKE_DROP_W},
               "blank": {}}
    # A Canvas download: the roster maps Canvas user ids to student ids.
    inbox = root / "canvas"
    inbox.mkdir()
    for uid, (student, given) in zip((5001, 5002, 5003), answers.items(), strict=True):
        nb = T.student_notebook(release_nb, given)
        nbformat.write(nb, inbox / f"{student}name_{uid}_{uid + 100}_{T.NOTEBOOK}.ipynb")
    cli(course, "collect", T.ASSIGNMENT, str(inbox))
    graded = cli(course, "grade", T.ASSIGNMENT, "--jobs", "2")
    return {"course": course, "root": root, "grade": graded}


def _csv(path):
    with open(path, newline="", encoding="utf-8") as handle:
        return list(csv.reader(handle))


def test_a_grade_run_is_quiet_and_ends_with_the_formgrader_step(week):
    graded = week["grade"]
    assert "Warning" not in graded.stderr, graded.stderr
    assert "1 submission(s) have written answers waiting" in graded.stdout
    assert (f"`autograder --course {week['course']} formgrader`, menu Nbgrader > Formgrader"
            in graded.stdout)


def test_manual_grading_is_a_step(week):
    course, root = week["course"], week["root"]
    status = cli(course, "status", T.ASSIGNMENT).stdout
    lines = {line.split()[0]: line for line in status.splitlines()[2:] if line.strip()}
    assert "written_answer" in lines["writer"] and "attempt 0" in lines["writer"]
    assert lines["blank"].rstrip().endswith("-")  # an unanswered written cell does not wait
    assert lines["absent"].split()[1] == "no"

    # Before a person grades it: not shown as 0 anywhere.
    out = cli(course, "export", T.ASSIGNMENT).stdout
    assert "1 submission(s) have written answers not graded yet" in out
    rows = {r["student_id"]: r for r in csv.DictReader(open(course / f"grades-{T.ASSIGNMENT}.csv"))}
    assert rows["writer"]["written_answer"] == "" and rows["blank"]["written_answer"] == "0.0"
    cli(course, "export", T.ASSIGNMENT, "--format", "canvas")
    canvas = {r[1]: r for r in _csv(course / f"grades-{T.ASSIGNMENT}-canvas.csv")[1:]}
    assert canvas["5001"][-1] == ""  # no partial total pushed to the LMS
    assert float(canvas["5002"][-1]) == 2.0
    cli(course, "feedback", T.ASSIGNMENT)
    page = (course / "feedback" / "writer" / T.ASSIGNMENT / f"{T.NOTEBOOK}.html").read_text()
    assert "not graded yet" in page.lower() and "Score: 0.0 / 1.0" not in page
    report = (course / "reports" / T.ASSIGNMENT / "index.html").read_text()
    assert "not graded yet" in report

    # --final counts it as 0 on purpose.
    cli(course, "export", T.ASSIGNMENT, "--final", "--output", str(root / "final.csv"))
    final = {r["student_id"]: r for r in csv.DictReader(open(root / "final.csv"))}
    assert float(final["writer"]["written_answer"]) == 0.0

    # A person grades it, through nbgrader's Gradebook API as formgrader does.
    with api.Gradebook(f"sqlite:///{course / 'gradebook.db'}", course_id="testcourse") as gb:
        grade = gb.find_grade("written_answer", T.NOTEBOOK, T.ASSIGNMENT, "writer")
        grade.manual_score = 1.0
        grade.needs_manual_grade = False
        gb.db.commit()
    status = cli(course, "status", T.ASSIGNMENT).stdout
    assert "0 with written answers waiting" in status
    out = cli(course, "export", T.ASSIGNMENT).stdout
    assert "not graded yet" not in out
    rows = {r["student_id"]: r for r in csv.DictReader(open(course / f"grades-{T.ASSIGNMENT}.csv"))}
    assert float(rows["writer"]["written_answer"]) == 1.0
    assert float(rows["writer"]["score"]) == 6.0


def test_lms_exports_have_the_documented_headers_and_round_trip(week):
    course = week["course"]
    with api.Gradebook(f"sqlite:///{course / 'gradebook.db'}", course_id="testcourse") as gb:
        truth = {}
        for student in gb.students:
            try:
                score = gb.find_submission(T.ASSIGNMENT, student.id).score
            except api.MissingEntry:
                score = None
            truth[student.id] = (student.lms_user_id, student.email, score)
    cli(course, "export", T.ASSIGNMENT, "--format", "canvas", "--final")
    table = _csv(course / f"grades-{T.ASSIGNMENT}-canvas.csv")
    assert table[0] == CANVAS_COLUMNS + [T.ASSIGNMENT]
    assert CANVAS_COLUMNS == ["Student", "ID", "SIS User ID", "SIS Login ID", "Section"]
    by_id = {row[2]: row for row in table[1:]}
    assert set(by_id) == set(truth)
    for student, (lms_id, email, score) in truth.items():
        row = by_id[student]
        assert (row[1], row[3]) == (lms_id, email)
        assert float(row[-1]) == pytest.approx(score or 0.0)
    assert by_id["writer"][0] == "Dupont, Élodie"

    cli(course, "export", T.ASSIGNMENT, "--format", "moodle", "--final")
    table = _csv(course / f"grades-{T.ASSIGNMENT}-moodle.csv")
    assert table[0] == MOODLE_COLUMNS + [T.ASSIGNMENT]
    by_email = {row[0]: row for row in table[1:]}
    for student, (_, email, score) in truth.items():
        assert by_email[email][1] == student
        assert float(by_email[email][2]) == pytest.approx(score or 0.0)


def _chromium():
    assert Path(CHROMIUM).exists(), f"{CHROMIUM} is missing: apt-get install -y chromium"
    from playwright.sync_api import sync_playwright

    return sync_playwright()


def _open_offline(browser, path):
    """Open a file:// page; return (page, every URL requested, errors)."""
    context = browser.new_context(offline=True)
    page = context.new_page()
    requested, errors = [], []
    page.on("request", lambda r: requested.append(r.url))
    page.on("pageerror", lambda exc: errors.append(str(exc)))
    page.on("requestfailed", lambda r: errors.append(f"failed {r.url}"))
    page.goto(path.as_uri())
    return page, requested, errors


def test_feedback_and_report_work_offline_in_chromium(week):
    course = week["course"]
    cli(course, "feedback", T.ASSIGNMENT)
    cli(course, "export", T.ASSIGNMENT)
    feedback = course / "feedback" / "writer" / T.ASSIGNMENT / f"{T.NOTEBOOK}.html"
    report = course / "reports" / T.ASSIGNMENT / "index.html"
    assert "cdnjs" not in feedback.read_text() and "mathjax" in feedback.read_text().lower()
    with _chromium() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=LAUNCH_ARGS, headless=True)
        try:
            page, requested, errors = _open_offline(browser, feedback)
            page.wait_for_function("window.MathJax && MathJax.startup && MathJax.startup.promise"
                                   " && document.querySelectorAll('mjx-container').length > 0",
                                   timeout=30_000)
            page.evaluate("MathJax.startup.promise")
            assert page.locator("mjx-container").count() >= 2  # $w = 0$ and $(x, y, 0)$
            assert "$w = 0$" not in page.inner_text("body")
            assert all(u.startswith(("file://", "data:")) for u in requested), requested
            assert not errors, errors

            page, requested, errors = _open_offline(browser, report)
            page.wait_for_load_state("load")
            assert all(u.startswith(("file://", "data:")) for u in requested), requested
            assert not errors, errors
            assert page.evaluate("document.getElementById('histogram').naturalWidth") > 0
            text = page.inner_text("#parts")
            assert "drop_w_without_dividing" in text and "1 of 3" in text
            links = page.eval_on_selector_all("#students a", "els => els.map(e => e.href)")
            # Per student: their own page in the report, and their feedback page.
            assert len(links) == 6
            assert sum("/students/" in link for link in links) == 3
            for link in links:
                assert Path(link[len("file://"):]).is_file(), link
        finally:
            browser.close()


@contextlib.contextmanager
def _formgrader(course, *options):
    """Run ``autograder [options] formgrader`` (a Jupyter server on 127.0.0.1) until the block
    ends; yield ``(base URL, token)``. The whole process group is stopped: the server is a
    child of the autograder process."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    token = "formgrader-test"
    server = subprocess.Popen(
        [sys.executable, "-m", "autograder", "--course", str(course), *options, "formgrader",
         "--", "server", "--no-browser", f"--port={port}", "--ServerApp.ip=127.0.0.1",
         f"--IdentityProvider.token={token}", "--ServerApp.allow_root=True"],
        env={**os.environ, "PATH": PATH}, stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL, start_new_session=True)
    base = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 90
        while True:
            try:
                urllib.request.urlopen(f"{base}/api/status?token={token}", timeout=2)
                break
            except OSError:
                assert time.monotonic() < deadline and server.poll() is None, "no server"
                time.sleep(0.5)
        yield base, token
    finally:
        os.killpg(server.pid, signal.SIGTERM)
        server.wait(timeout=30)


def test_formgrader_typesets_math_offline(week):
    """Formgrader started the way the README says renders a submission with local MathJax."""
    course = week["course"]
    with _formgrader(course) as (base, token):
        with api.Gradebook(f"sqlite:///{course / 'gradebook.db'}",
                           course_id="testcourse") as gb:
            notebook_id = gb.find_submission_notebook(T.NOTEBOOK, T.ASSIGNMENT, "writer").id
        with _chromium() as pw:
            browser = pw.chromium.launch(executable_path=CHROMIUM, args=LAUNCH_ARGS,
                                         headless=True)
            try:
                context = browser.new_context()
                outside = []
                context.route("**/*", lambda route: route.continue_()
                              if route.request.url.startswith((base, "data:"))
                              else (outside.append(route.request.url), route.abort()))
                page = context.new_page()
                errors = []  # formgrade.js's MathJax 2 calls ('Startup') must find MathJax
                page.on("pageerror", lambda error: errors.append(str(error)))
                page.goto(f"{base}/formgrader/submissions/{notebook_id}/?token={token}")
                page.wait_for_function("document.querySelectorAll('mjx-container').length >= 2",
                                       timeout=60_000)
                assert not outside, outside
                page.wait_for_function("MathJax.loaded === true", timeout=60_000)
                assert not errors, errors
            finally:
                browser.close()


def test_formgrader_grades_in_the_gradebook_that_db_names(tmp_path):
    """``autograder --db URL formgrader`` serves that gradebook (formgrader is nbgrader's and
    reads c.CourseDirectory.db_url); one that nbgrader_config.py contradicts is refused."""
    course = T.make_course(tmp_path / "course")
    other = tmp_path / "elsewhere.db"
    for path, student in ((course / "gradebook.db", "in_the_default"), (other, "in_elsewhere")):
        with api.Gradebook(f"sqlite:///{path}", course_id="testcourse") as gb:
            gb.update_or_create_student(student)
    for options, expected in (((), "in_the_default"),
                              (("--db", f"sqlite:///{other}"), "in_elsewhere")):
        with _formgrader(course, *options) as (base, token):
            with urllib.request.urlopen(f"{base}/formgrader/api/students?token={token}",
                                        timeout=30) as reply:
                assert [s["id"] for s in json.load(reply)] == [expected], options
    # The URL (a password, on PostgreSQL) is not on the server's command line, where ps shows it.
    argv, env = command(Course(course, db_url=f"sqlite:///{other}"))
    assert not any(str(other) in arg for arg in argv)
    settings = Path(env["JUPYTER_CONFIG_PATH"].split(os.pathsep)[0]) / "jupyter_server_config.py"
    assert settings.stat().st_mode & 0o777 == 0o600 and str(other) in settings.read_text()
    config = course / "nbgrader_config.py"
    config.write_text(config.read_text() + f"c.CourseDirectory.db_url = "
                      f"'sqlite:///{course / 'gradebook.db'}'\n", encoding="utf-8")
    refused = cli(course, "--db", f"sqlite:///{other}", "formgrader", status=2)
    assert "c.CourseDirectory.db_url" in refused.stderr and str(other) in refused.stderr
