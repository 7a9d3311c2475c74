"""Manual grading with a rubric: the rubric in the source, the marking page, the feedback.

One tiny course is released and graded once for the module (two students: one honest answer,
one hostile); the tests then mark its written answers through the command line and through
the HTTP page, make the feedback, and regrade.
"""

import http.client
import json
import os
import re
import sqlite3
import subprocess
import sys
import threading
import urllib.parse
import zipfile
from pathlib import Path

import nbformat
import pytest
import tiny_course as T
from nbgrader import api

from autograder.course.directory import Course
from autograder.course.release import strip_private_metadata
from autograder.gradebook.rubric import (
    RubricError,
    compose_comment,
    parse_rubric,
    read_comment,
    written_parts,
)
from autograder.reports.marking import MarkingServer

PATH = f"{Path(sys.executable).parent}:{os.environ.get('PATH', '')}"

RUBRIC = {"items": [{"id": "w-zero", "points": 0.5, "text": "Says that $w = 0$."},
                    {"id": "direction", "points": 0.5, "text": "Says it is a direction."}],
          "comments": ["Say why $w = 0$ means a direction.", "Well argued."]}
HONEST = "A point at infinity has $w = 0$: it is the direction $(x, y, 0)$."
HOSTILE = ("<script>alert('pwned')</script> <img src=x onerror=alert(1)> "
           "[click](javascript:alert(1)) $\\href{javascript:alert(2)}{x}$ \"><b>bold</b>")


def cli(course, *args, ok=True):
    proc = subprocess.run(
        [sys.executable, "-m", "autograder", "--course", str(course), "--no-progress", *args],
        capture_output=True, text=True, env={**os.environ, "PATH": PATH}, timeout=900)
    if ok:
        assert proc.returncode == 0, f"{args}:\n{proc.stdout}\n{proc.stderr}"
    return proc


def _with_rubric(root):
    """The tiny course, its written cell with RUBRIC and a second written cell without one."""
    path = root / "source" / T.ASSIGNMENT / f"{T.NOTEBOOK}.ipynb"
    nb = nbformat.read(path, 4)
    nb.cells[-1].metadata["rubric"] = RUBRIC
    free = nbformat.v4.new_markdown_cell("YOUR ANSWER HERE")
    free.metadata["nbgrader"] = {"grade": True, "solution": True, "locked": False,
                                 "schema_version": 3, "grade_id": "free_answer", "points": 2}
    nb.cells += [nbformat.v4.new_markdown_cell("Anything else?"), free]
    nbformat.write(nb, path)


def submit(course, inbox, student, written):
    release_nb = nbformat.read(course / "release" / T.ASSIGNMENT / f"{T.NOTEBOOK}.ipynb", 4)
    T.write_submission(inbox, student, T.student_notebook(
        release_nb, dict(T.CORRECT, written_answer=written, free_answer="Nothing.")))
    cli(course, "collect", T.ASSIGNMENT, str(inbox))


@pytest.fixture(scope="module")
def graded(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("rubric")
    course = T.make_course(tmp / "course")
    _with_rubric(course)
    cli(course, "release", T.ASSIGNMENT)
    submit(course, tmp / "in1", "alice", HONEST)
    submit(course, tmp / "in2", "mallory", HOSTILE)
    cli(course, "grade", T.ASSIGNMENT, "--jobs", "2")
    return course


def gradebook_state(course, student, cell="written_answer"):
    with api.Gradebook(f"sqlite:///{course / 'gradebook.db'}", course_id="testcourse") as gb:
        grade = gb.find_grade(cell, T.NOTEBOOK, T.ASSIGNMENT, student)
        comment = gb.find_comment(cell, T.NOTEBOOK, T.ASSIGNMENT, student)
        return grade.manual_score, grade.needs_manual_grade, comment.manual_comment


# -- the rubric in the source --------------------------------------------------------------

def _meta(**changes):
    meta = json.loads(json.dumps(RUBRIC))
    meta.update(changes)
    return meta


@pytest.mark.parametrize(("meta", "message"), [
    ([1, 2], r"must be a mapping with 'items'.*got list"),
    (_meta(scores=[1]), r"unknown key\(s\) \['scores'\]: expected only 'items' and "
                        r"'comments'"),
    (_meta(items=[]), r"needs 'items', a non-empty list"),
    (_meta(items=[{"id": "a", "points": 1}]),
     r"item 1 must have exactly the keys \['id', 'points', 'text'\], got \['id', 'points'\]"),
    (_meta(items=[{"id": "a", "points": 0.5, "text": "x"},
                  {"id": "a", "points": 0.5, "text": "y"}]), r"id 'a' is used twice"),
    (_meta(items=[{"id": "Bad Id", "points": 1, "text": "x"}]), r"id must be 1-40 lowercase"),
    (_meta(items=[{"id": "a", "points": -1, "text": "x"}]), r"positive number, got -1"),
    (_meta(items=[{"id": "a", "points": True, "text": "x"}]), r"positive number, got True"),
    (_meta(items=[{"id": "a", "points": 0.5, "text": "x"}]),
     r"items add up to 0.5 points, but the cell is worth 1"),
    (_meta(comments=["ok", ""]), r"'comments' must be a list of non-empty strings"),
    (_meta(comments="Good."), r"'comments' must be a list"),
])
def test_a_malformed_rubric_is_refused_saying_what_was_expected(meta, message):
    with pytest.raises(RubricError, match=message):
        parse_rubric(meta, 1, "ps/nb.ipynb, cell w")


def test_a_good_rubric_parses_and_its_block_reads_back():
    rubric = parse_rubric(RUBRIC, 1, "w")
    assert [i.id for i in rubric.items] == ["w-zero", "direction"]
    text = compose_comment(rubric, ["direction"], "Say more.\n\nSecond line.", 0.75, 1)
    assert "- \u2717 [w-zero] 0 / 0.5: Says that $w = 0$." in text
    assert "- \u2713 [direction] 0.5 / 0.5: Says it is a direction." in text
    assert "Score given by the grader: 0.75 of 1 points." in text
    assert read_comment(text) == (["direction"], "Say more.\n\nSecond line.")
    assert read_comment("a formgrader comment") == (None, "a formgrader comment")
    assert read_comment(None) == (None, "")


def test_written_parts_come_from_source_and_a_bad_rubric_names_its_cell(tmp_path):
    course = T.make_course(tmp_path / "c")
    _with_rubric(course)
    parts = written_parts(Course(course), T.ASSIGNMENT)
    assert [(p.cell, p.points, p.rubric is None) for p in parts] == [
        ("written_answer", 1.0, False), ("free_answer", 2.0, True)]
    path = course / "source" / T.ASSIGNMENT / f"{T.NOTEBOOK}.ipynb"
    nb = nbformat.read(path, 4)
    nb.cells[-1].metadata["rubric"] = RUBRIC  # 1 point of items on a 2-point cell
    nbformat.write(nb, path)
    with pytest.raises(RubricError, match=r"homogeneous.ipynb, cell free_answer: rubric items "
                                          r"add up to 1 points, but the cell is worth 2"):
        written_parts(Course(course), T.ASSIGNMENT)
    nb.cells[-1].metadata.pop("rubric")
    nb.cells[3].metadata["rubric"] = RUBRIC  # a test cell
    nbformat.write(nb, path)
    with pytest.raises(RubricError, match=r"cell ps1_to_homogeneous: a rubric belongs to a "
                                          r"manually graded cell"):
        written_parts(Course(course), T.ASSIGNMENT)


def test_every_written_part_of_the_course_has_a_rubric_that_adds_up():
    """The course's own sets: each written part's rubric parses and sums to its points."""
    course = Course(Path(__file__).resolve().parents[1] / "exercises")
    found = {a: written_parts(course, a) for a in course.assignments()}
    assert len(found) >= 8
    for assignment, parts in found.items():
        assert parts, f"{assignment} has no written part"
        for part in parts:
            assert part.rubric is not None, f"{assignment}: {part.cell} has no rubric"
            assert len(part.rubric.items) >= 3 and part.rubric.comments, part.cell


def test_a_release_holds_no_rubric(graded, tmp_path):
    """The rubric is the mark scheme: in source/, never in what students get."""
    source = graded / "source" / T.ASSIGNMENT / f"{T.NOTEBOOK}.ipynb"
    assert '"rubric"' in source.read_text(encoding="utf-8")
    released = graded / "release" / T.ASSIGNMENT / f"{T.NOTEBOOK}.ipynb"
    assert '"rubric"' not in released.read_text(encoding="utf-8")
    with zipfile.ZipFile(graded / "handout" / f"{T.ASSIGNMENT}.zip") as handout:
        assert not any(b'"rubric"' in handout.read(n) for n in handout.namelist())
    copy = tmp_path / "release"
    copy.mkdir()
    (copy / f"{T.NOTEBOOK}.ipynb").write_bytes(source.read_bytes())
    assert strip_private_metadata(copy) == 1
    assert '"rubric"' not in (copy / f"{T.NOTEBOOK}.ipynb").read_text(encoding="utf-8")
    assert strip_private_metadata(copy) == 0


# -- marking from the command line --------------------------------------------------------

def test_mark_from_the_command_line(graded):
    out = cli(graded, "mark", T.ASSIGNMENT, "--student", "alice", "--part", "written_answer",
              "--apply", "w-zero,direction", "--comment", "Well argued.").stdout
    assert "alice written_answer: 1 / 1 (items w-zero, direction)" in out
    score, needs, comment = gradebook_state(graded, "alice")
    assert (score, needs) == (1.0, False)
    assert read_comment(comment) == (["w-zero", "direction"], "Well argued.")

    bad = cli(graded, "mark", T.ASSIGNMENT, "--student", "alice", "--part", "written_answer",
              "--apply", "w-zero,bogus", ok=False)
    assert bad.returncode == 2
    assert "unknown rubric item(s) ['bogus']; the items are ['w-zero', 'direction']" in (
        bad.stderr)
    far = cli(graded, "mark", T.ASSIGNMENT, "--student", "alice", "--part", "written_answer",
              "--score", "3", ok=False)
    assert far.returncode == 2 and "a number from 0 to 1, got 3.0" in far.stderr
    assert gradebook_state(graded, "alice")[0] == 1.0  # refused marks changed nothing


def test_a_part_without_rubric_is_marked_with_a_score(graded):
    need = cli(graded, "mark", T.ASSIGNMENT, "--student", "alice", "--part", "free_answer",
               ok=False)
    assert need.returncode == 2 and "free_answer has no rubric: give the score" in need.stderr
    cli(graded, "mark", T.ASSIGNMENT, "--student", "alice", "--part", "free_answer",
        "--score", "1.5", "--comment", "Fine.")
    assert gradebook_state(graded, "alice", "free_answer") == (1.5, False, "Fine.")


# -- the marking page ---------------------------------------------------------------------

@pytest.fixture
def page(graded):
    server = MarkingServer(Course(graded), T.ASSIGNMENT, part="written_answer")
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield server
    server.shutdown()
    thread.join(5)


def request(server, method, path, body=None, headers=None):
    con = http.client.HTTPConnection("127.0.0.1", server.port, timeout=30)
    try:
        con.request(method, path, body=body, headers=headers or {})
        response = con.getresponse()
        return response.status, dict(response.getheaders()), response.read().decode()
    finally:
        con.close()


def login(server):
    status, headers, _ = request(server, "GET", f"/?token={server.token}")
    assert status == 303 and headers["Location"] == "/"
    cookie = headers["Set-Cookie"]
    assert "HttpOnly" in cookie and "SameSite=Strict" in cookie
    return cookie.split(";")[0]


def test_the_page_needs_its_token_and_its_own_host(page):
    assert page.url.startswith("http://127.0.0.1:") and page.httpd.server_address[0] == (
        "127.0.0.1")
    assert request(page, "GET", "/")[0] == 403
    assert request(page, "GET", "/?token=wrong")[0] == 403
    assert request(page, "GET", "/static/mark.js")[0] == 403
    cookie = login(page)
    assert request(page, "GET", "/", headers={"Cookie": cookie})[0] == 200
    # DNS rebinding: the right cookie through another name is refused
    assert request(page, "GET", "/", headers={"Cookie": cookie, "Host": "evil.example"})[0] \
        == 403
    status, headers, _ = request(page, "GET", "/static/mathjax/tex-chtml.js",
                                 headers={"Cookie": cookie})
    assert status == 200 and headers["Content-Type"].startswith("text/javascript")
    assert request(page, "GET", "/static/mathjax/../../../../etc/passwd",
                   headers={"Cookie": cookie})[0] == 404


def test_the_page_shows_a_hostile_answer_inert(page):
    cookie = login(page)
    status, headers, body = request(page, "GET", "/answer?student=mallory&part=written_answer",
                                    headers={"Cookie": cookie})
    assert status == 200
    assert "script-src 'self'" in headers["Content-Security-Policy"]
    assert "'unsafe-inline'" not in headers["Content-Security-Policy"].split("script-src")[1
                                                                               ].split(";")[0]
    answer = re.search(r'<div class="answer" id="answer">(.*?)</div>', body, re.S).group(1)
    assert "<" not in answer and "&lt;" in answer  # every tag the student wrote is text
    assert "javascript:" not in body
    assert "\\href" not in answer
    # every script the page loads is this server's own file, none inline
    assert re.findall(r"<script([^>]*)>", body) == [
        ' src="/static/mathjax-config.js"',
        ' src="/static/mathjax/tex-chtml.js" id="MathJax-script" defer',
        ' src="/static/mark.js"']
    # the rubric: labelled checkboxes with their points, the bank as buttons
    assert re.search(r'<input type="checkbox" name="item" id="item-0" value="w-zero" '
                     r'data-points="0.5"> <label for="item-0">', body)
    assert 'data-comment="Say why $w = 0$ means a direction."' in body
    assert '<label for="comment">' in body and '<label for="score">' in body


def _form(server, cookie, fields, extra=None):
    return request(server, "POST", "/save", urllib.parse.urlencode(fields, doseq=True),
                   {"Cookie": cookie, "Content-Type": "application/x-www-form-urlencoded",
                    **(extra or {})})


def test_saving_needs_the_csrf_token_and_writes_the_gradebook(page, graded):
    cookie = login(page)
    body = request(page, "GET", "/answer?student=mallory&part=written_answer",
                   headers={"Cookie": cookie})[2]
    shown = re.search(r'name="answer" value="([0-9a-f]{64})"', body).group(1)
    fields = {"student": "mallory", "part": "written_answer", "item": ["direction"],
              "comment": "Say why $w = 0$ means a direction.", "score": "", "answer": shown}
    before = gradebook_state(graded, "mallory")
    assert _form(page, cookie, fields)[0] == 403  # no CSRF token
    assert _form(page, cookie, {**fields, "csrf": "guess"})[0] == 403
    assert _form(page, "x=y", {**fields, "csrf": page.csrf})[0] == 403  # no session
    assert _form(page, cookie, {**fields, "csrf": page.csrf},
                 {"Origin": "http://evil.example"})[0] == 403
    assert _form(page, cookie, {**fields, "csrf": page.csrf}, {"Origin": "null"})[0] == 403
    assert request(page, "POST", "/save", json.dumps(fields),
                   {"Cookie": cookie, "Content-Type": "application/json"})[0] == 400
    assert gradebook_state(graded, "mallory") == before  # nothing refused was written

    status, headers, _ = _form(page, cookie, {**fields, "csrf": page.csrf},
                               {"Origin": f"http://127.0.0.1:{page.port}"})
    assert status == 303 and "saved=mallory" in headers["Location"]
    score, needs, comment = gradebook_state(graded, "mallory")
    assert (score, needs) == (0.5, False)
    assert read_comment(comment) == (["direction"], "Say why $w = 0$ means a direction.")
    # the page shows the saved state again: the item checked, the comment in its box
    body = request(page, "GET", "/answer?student=mallory&part=written_answer",
                   headers={"Cookie": cookie})[2]
    assert 'value="direction" data-points="0.5" checked>' in body
    assert 'value="w-zero" data-points="0.5">' in body
    # marks for a text the grader did not see (a regrade since the page was loaded)
    status, _, text = _form(page, cookie, {**fields, "csrf": page.csrf, "answer": "0" * 64})
    assert status == 400 and "changed since the page was loaded" in text
    assert gradebook_state(graded, "mallory")[0] == 0.5
    # an unknown item is refused with the reason
    status, _, text = _form(page, cookie, {**fields, "csrf": page.csrf, "item": ["nope"]})
    assert status == 400 and "unknown rubric item(s) ['nope']" in text


# -- feedback and regrades ----------------------------------------------------------------

def test_the_applied_items_are_in_the_feedback_and_the_hostile_answer_is_not_live(graded):
    cli(graded, "mark", T.ASSIGNMENT, "--student", "alice", "--part", "written_answer",
        "--apply", "w-zero", "--comment", "Say why $w = 0$ means a direction.")
    cli(graded, "mark", T.ASSIGNMENT, "--student", "mallory", "--part", "free_answer",
        "--score", "0")
    cli(graded, "mark", T.ASSIGNMENT, "--student", "mallory", "--part", "written_answer",
        "--apply", "", "--comment", "No answer to the question.")
    cli(graded, "feedback", T.ASSIGNMENT)
    page = (graded / "feedback" / "alice" / T.ASSIGNMENT / f"{T.NOTEBOOK}.html").read_text(
        encoding="utf-8")
    assert "\u2713 [w-zero] 0.5 / 0.5: Says that $w = 0$." in page
    assert "\u2717 [direction] 0 / 0.5: Says it is a direction." in page
    assert "Say why $w = 0$ means a direction." in page
    assert "<strong>Rubric</strong>: 0.5 of 1 points" in page
    hostile = (graded / "feedback" / "mallory" / T.ASSIGNMENT /
               f"{T.NOTEBOOK}.html").read_text(encoding="utf-8")
    assert "\u2717 [w-zero] 0 / 0.5" in hostile and "No answer to the question." in hostile
    assert "alert('pwned')" not in hostile and "onerror" not in hostile
    assert "javascript:alert" not in hostile  # (nbgrader's own CSS names the scheme)
    assert not re.search(r"<script(?![^>]*\bsrc=)[^>]*>[^<]*alert", hostile)


def test_a_regrade_keeps_the_items_until_the_text_changes(graded, tmp_path):
    cli(graded, "mark", T.ASSIGNMENT, "--student", "alice", "--part", "written_answer",
        "--apply", "direction", "--comment", "Half.")
    cli(graded, "grade", T.ASSIGNMENT, "--force", "--student", "alice")
    score, needs, comment = gradebook_state(graded, "alice")
    assert (score, needs) == (0.5, False)
    assert read_comment(comment) == (["direction"], "Half.")

    submit(graded, tmp_path / "again", "alice", "Points at infinity are directions.")
    cli(graded, "grade", T.ASSIGNMENT, "--student", "alice")
    assert gradebook_state(graded, "alice") == (None, True, None)
    con = sqlite3.connect(graded / "gradebook.db")
    try:
        (superseded,) = con.execute(
            "SELECT superseded FROM autograder_answers WHERE student = 'alice' AND "
            "cell = 'written_answer'").fetchone()
    finally:
        con.close()
    earlier = json.loads(superseded)[-1]
    assert earlier["manual_score"] == 0.5
    assert read_comment(earlier["manual_comment"]) == (["direction"], "Half.")


# -- in a browser -------------------------------------------------------------------------

CHROMIUM = "/usr/bin/chromium"
LAUNCH_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking",
               "--disable-component-update"]


def test_a_grader_marks_an_answer_in_chromium_with_the_keyboard_and_clicks(page, graded):
    """Two items (one by keyboard), a bank comment and a free comment, then Save."""
    assert Path(CHROMIUM).exists(), f"{CHROMIUM} is missing: apt-get install -y chromium"
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=LAUNCH_ARGS, headless=True)
        try:
            tab = browser.new_page()
            requested, errors = [], []
            tab.on("request", lambda r: requested.append(r.url))
            tab.on("pageerror", lambda exc: errors.append(str(exc)))
            tab.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
            tab.goto(page.url)
            assert "token=" not in tab.url  # traded for the cookie
            tab.get_by_role("link", name="mallory").click()
            # (a locator's wait, not wait_for_function: polling a predicate needs eval, which
            # the page's CSP rightly forbids)
            tab.locator("#answer mjx-container").first.wait_for(timeout=30_000)
            tab.evaluate("MathJax.startup.promise")
            # the hostile answer's math is typeset, its markup is text, nothing ran
            assert tab.locator("#answer mjx-container").count() >= 1
            # (grading already dropped the script element; the rest of the markup shows)
            assert "<img>" in tab.inner_text("#answer") and "<b>bold</b>" in tab.inner_text(
                "#answer")
            assert tab.locator("#answer script, #answer img, #answer a").count() == 0
            for box in tab.get_by_role("checkbox").all():
                if box.is_checked():
                    box.uncheck()
            tab.get_by_label("Says that").check()  # a click on the label
            tab.get_by_label("Says it is a direction.").focus()
            tab.keyboard.press("Space")  # and one by the keyboard
            assert tab.inner_text("#items-total") == "1"
            tab.get_by_role("button", name="Well argued.").click()
            tab.get_by_label("Comment to the student").press("Control+End")
            tab.keyboard.type(" And $x$ too.")
            with tab.expect_navigation():
                tab.get_by_role("button", name="Save", exact=True).click()
            assert tab.locator("p.saved").inner_text().startswith("Saved: mallory")
            assert not errors, errors
            assert all(u.startswith(f"http://127.0.0.1:{page.port}/") for u in requested), [
                u for u in requested if not u.startswith(f"http://127.0.0.1:{page.port}/")]
        finally:
            browser.close()
    score, needs, comment = gradebook_state(graded, "mallory")
    assert (score, needs) == (1.0, False)
    applied, text = read_comment(comment)
    assert applied == ["w-zero", "direction"]
    assert text.endswith("Well argued. And $x$ too.")
