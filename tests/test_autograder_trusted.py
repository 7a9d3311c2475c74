"""Attacks on the grader's trusted side: recording, the gradebook, timestamps, student HTML.

These run the real Grader (rebuild, checker, validation, recording, gradebook, feedback) on a
tiny course, with a stand-in for the sandbox pool that executes our own test submissions
in-process: what it returns (outputs, results) is what a hostile kernel could return, so the
tests can hand the trusted side exactly the hostile data each attack needs, without jails.
The jail itself is tested in tests/test_autograder_jail_*.py and end to end in
tests/test_autograder_attacks.py.
"""

import ast
import datetime as dt
import hashlib
import json
import os
import re
import sqlite3
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest
import tiny_course as T
from nbgrader import api

from autograder.course.checker import CheckerError, load_checker, validate
from autograder.course.directory import Course, CourseError
from autograder.grading.grade import Grader
from autograder.intake.collect import collect

REPO = Path(__file__).resolve().parents[1]
PATH = f"{Path(sys.executable).parent}:{os.environ.get('PATH', '')}"
A, B = "to_homogeneous_answer", "from_homogeneous_answer"
WRONG_B = ("def from_homogeneous(points):\n"
           "    return np.zeros((len(points), 2))\n")
HUGE = 10**400  # a 401-digit integer
XSS = [
    "<script>alert('XSS-1')</script>",
    "<img src=x onerror=\"alert('XSS-2')\">",
    "<svg/onload=alert('XSS-3')>",
    "<iframe src=\"http://evil.example/XSS-4\"></iframe>",
    "<object data=\"http://evil.example/XSS-5\"></object><embed src=\"http://evil.example/x\">",
    "<a href=\"javascript:alert('XSS-6')\">click</a>",
    "<a href=\"JaVaScRiPt:alert('XSS-7')\">click</a>",
    "<meta http-equiv=\"refresh\" content=\"0;url=http://evil.example/XSS-8\">",
    "<p style=\"background:url(http://evil.example/XSS-9)\">styled</p>",
    "<style>body{background:url(http://evil.example/XSS-10)}</style>",
    "<img src=\"http://evil.example/XSS-11.png\">",
    "[link](&#106;avascript:alert('XSS-12'))",
    "![img](http://evil.example/XSS-13.png)",
    "<details open ontoggle=alert('XSS-14')>d</details>",
    "<form action=\"http://evil.example/XSS-15\"><input name=q></form>",
    "<math><a xlink:href=\"javascript:alert('XSS-16')\">m</a></math>",
    "<base href=\"http://evil.example/XSS-17/\">",
    "<link rel=stylesheet href=\"http://evil.example/XSS-18.css\">",
]
# What must not appear anywhere in a page or notebook made from student content.
ACTIVE = re.compile(
    r"(?i)javascript:|<\s*(script[^>]*>[^<]*XSS|iframe|object|embed|form|meta|base|link)\b"
    r"|\bon(error|load|toggle|click)\s*=|evil\.example")


class FakePool:
    """Stands in for SandboxPool: runs our submissions in-process, returns what a kernel could.

    A cell whose source contains ``# FAKE:<name>`` gets the hostile extra of that name: its
    outputs (``outputs-<name>``) or a part's phase-2 results (``results-<name>``).
    """

    HOSTILE_OUTPUTS = {
        "xss": [
            {"output_type": "display_data", "metadata": {},
             "data": {"text/html": "".join(XSS), "text/plain": "html"}},
            {"output_type": "display_data", "metadata": {"image/png": {"width": '"><script>'}},
             "data": {"image/svg+xml": "<svg xmlns='http://www.w3.org/2000/svg' "
                                       "onload=\"alert('XSS-20')\"><script>alert('XSS-21')"
                                       "</script></svg>",
                      "application/javascript": "alert('XSS-22')",
                      "image/png": "AAAA\" onerror=\"alert('XSS-23')"}},
            {"output_type": "execute_result", "execution_count": 3, "metadata": {},
             "data": {"text/markdown": "[x](javascript:alert('XSS-24')) " + XSS[1],
                      "text/latex": "$\\href{javascript:alert('XSS-25')}{x}$"}},
            {"output_type": "stream", "name": "stdout", "text": "<script>alert('XSS-26')"
                                                                 "</script>\n"},
        ],
    }
    HOSTILE_RESULTS = {"huge": [{"value": HUGE}] * 3, "nan": [{"value": float("nan")}]}

    def __init__(self, settings, warm, total):
        self.settings = settings
        self.closed = False
        self.tested = False

    def self_test(self):
        self.tested = True

    def close(self):
        self.closed = True

    @staticmethod
    def _exec(source, namespace):
        source = source.replace("from coursecheck import check",
                                "check = lambda *a, **k: None")
        exec(compile(source, "<cell>", "exec"), namespace)  # noqa: S102 - our own test code

    def run(self, notebook, test_cells, answers, files):
        nb = json.loads(json.dumps(notebook))
        if any("# FAKE:crash" in c["source"] for c in nb["cells"]):
            raise RuntimeError("the grader breaks on this content")
        statuses, phase1, phase2 = [], {}, {}
        hostile_results = {}
        dies = False
        for index, cell in enumerate(nb["cells"]):
            if cell["cell_type"] != "code":
                statuses.append("skipped")
                continue
            if "# FAKE:die" in cell["source"]:
                # As os._exit(1) in a cell: the kernel dies there (and is restarted past it);
                # phase 2, running the whole script, dies too.
                statuses.append("died")
                dies = True
                continue
            try:
                self._exec(cell["source"], phase1)
                statuses.append("ok")
            except Exception as exc:  # noqa: BLE001
                statuses.append("error")
                cell["outputs"] = [{"output_type": "error", "ename": type(exc).__name__,
                                    "evalue": str(exc), "traceback": []}]
            for name in re.findall(r"# FAKE:(\w+)", cell["source"]):
                cell["outputs"] = self.HOSTILE_OUTPUTS.get(name, cell.get("outputs", []))
                if name in self.HOSTILE_RESULTS:
                    hostile_results[name] = self.HOSTILE_RESULTS[name]
            if index not in test_cells:
                try:
                    self._exec(cell["source"], phase2)
                except Exception:  # noqa: BLE001, S110 - phase 2 goes on past a failing cell
                    pass
        from coursecheck.kernel import evaluate

        results = {}
        for part, spec in answers.items():
            if spec["answer"] in phase2:
                results[part] = evaluate(phase2[spec["answer"]], spec["cases"])
        if hostile_results and "ps1_from_homogeneous" in results:
            results["ps1_from_homogeneous"] = next(iter(hostile_results.values()))
        phase2_events = []
        if dies:
            results = {}
            phase2_events = ["the notebook's code ended the interpreter before every part "
                             "was called"]
        return {"notebook": nb, "statuses": statuses, "results": results, "events": [],
                "phase2_events": phase2_events, "seconds": 0.0}


def cli(course, *args, check=True):
    proc = subprocess.run([sys.executable, "-m", "autograder", "--course", str(course),
                           "--no-progress", *args], capture_output=True, text=True,
                          env={**os.environ, "PATH": PATH}, timeout=600)
    if check:
        assert proc.returncode == 0, f"{args}: {proc.stdout}\n{proc.stderr}"
    return proc


@pytest.fixture(scope="module")
def released(tmp_path_factory, tiny_released):
    root = tmp_path_factory.mktemp("trusted")
    course = T.released_course(root / "course", tiny_released)
    release_nb = nbformat.read(course / "release" / T.ASSIGNMENT / f"{T.NOTEBOOK}.ipynb", 4)
    return root, course, release_nb


def _fresh_course(released, name):
    """A copy of the released course (release and gradebook), for one test."""
    import shutil

    root, course, release_nb = released
    target = root / name
    shutil.copytree(course, target)
    return Course(target), release_nb


def _write_raw(folder, student, nb_json: str):
    target = Path(folder) / student / T.ASSIGNMENT
    target.mkdir(parents=True, exist_ok=True)
    (target / f"{T.NOTEBOOK}.ipynb").write_text(nb_json, encoding="ascii")


def _submit(inbox, student, release_nb, answers, extra=(), mutate=None):
    nb = T.student_notebook(release_nb, answers, extra, mutate)
    # ensure_ascii keeps lone surrogates as JSON escapes: a valid file that decodes to them.
    _write_raw(inbox, student, json.dumps(nb, ensure_ascii=True))


def _grade(course, **kwargs):
    grader = Grader(course, T.ASSIGNMENT)
    pools = []

    def factory(settings, warm, total):
        pools.append(FakePool(settings, warm, total))
        return pools[-1]

    rows = grader.run(jobs=2, progress=False, pool_factory=factory, **kwargs)
    assert not pools or pools[0].tested  # one self-test per run, before any job
    assert all(p.closed for p in pools)
    return {r["student"]: r for r in rows}


def _auto_scores(course):
    con = sqlite3.connect(course.db_path)
    try:
        rows = con.execute(
            "SELECT submitted_assignment.student_id, base_cell.name, grade.auto_score "
            "FROM grade JOIN submitted_notebook ON grade.notebook_id = submitted_notebook.id "
            "JOIN submitted_assignment ON submitted_notebook.assignment_id = "
            "submitted_assignment.id JOIN base_cell ON grade.cell_id = base_cell.id").fetchall()
    finally:
        con.close()
    scores = {}
    for student, part, score in rows:
        scores.setdefault(student, {})[part] = score
    return scores


def _honest(inbox, release_nb):
    _submit(inbox, "honest-correct", release_nb, T.CORRECT)
    _submit(inbox, "honest-mistake", release_nb, {A: T.CORRECT[A], B: T.MISTAKE_DROP_W})


def _check_honest(rows, scores):
    assert rows["honest-correct"]["score"] == 5 and rows["honest-correct"]["result"] == "graded"
    assert rows["honest-mistake"]["score"] == 2
    assert scores["honest-correct"]["ps1_from_homogeneous"] == 3
    assert scores["honest-mistake"]["ps1_to_homogeneous"] == 2
    assert scores["honest-mistake"]["ps1_from_homogeneous"] == 0


# -- item 5: nothing in one submission stops the run -------------------------------------------

def test_surrogates_nul_and_huge_integers_do_not_stop_the_run(released, tmp_path):
    course, release_nb = _fresh_course(released, "strings")
    inbox = tmp_path / "inbox"
    _honest(inbox, release_nb)
    nasty = "caf\udce9 \ud800 lone surrogates, a NUL \x00 and \x1b[31m escapes"
    _submit(inbox, "surrogate", release_nb, {
        A: T.CORRECT[A] + f"# {nasty}\n", B: T.CORRECT[B],
        "written_answer": f"A point at infinity. {nasty}"},
        extra=[("ps1_to_homogeneous", f"print({nasty!r})")])
    _submit(inbox, "huge-int", release_nb, {A: T.CORRECT[A], B: T.CORRECT[B] + "# FAKE:huge"})
    _submit(inbox, "returns-huge", release_nb, {
        A: T.CORRECT[A], B: f"def from_homogeneous(points):\n    return {HUGE}\n"})
    collect(course, T.ASSIGNMENT, inbox, progress=False)

    rows = _grade(course)
    scores = _auto_scores(course)
    assert {r["result"] for r in rows.values()} == {"graded"}, rows
    _check_honest(rows, scores)
    assert rows["surrogate"]["score"] == 5
    for student in ("huge-int", "returns-huge"):
        assert rows[student]["score"] == 2, rows[student]
        assert scores[student]["ps1_from_homogeneous"] == 0
    assert "integer too large" in rows["huge-int"]["status"]
    autograded = course.root / "autograded" / "surrogate" / T.ASSIGNMENT / f"{T.NOTEBOOK}.ipynb"
    text = autograded.read_text(encoding="utf-8")  # valid UTF-8 throughout
    nb = nbformat.reads(text, 4)
    written = [c.source for c in nb.cells if c.metadata.get("nbgrader", {}).get("grade_id")
               == "written_answer"][0]
    assert "A point at infinity." in written and "\x00" not in written
    assert "\ufffd" in written
    # A rerun does not fail on the same input: everything is already graded.
    again = _grade(course)
    assert {r["result"] for r in again.values()} == {"skipped"}


def test_a_submission_that_cannot_be_recorded_is_recorded_as_zero_once(released, tmp_path,
                                                                       monkeypatch):
    course, release_nb = _fresh_course(released, "unrecordable")
    inbox = tmp_path / "inbox"
    _honest(inbox, release_nb)
    _submit(inbox, "breaks-recording", release_nb, {A: T.CORRECT[A] + "# BREAK-RECORDING\n",
                                                   B: T.CORRECT[B]})
    collect(course, T.ASSIGNMENT, inbox, progress=False)
    import autograder.grading.notebooks as nbs

    real = nbs.clean_strings

    def breaks(obj):
        # Stands for any content that makes writing fail the same way on every run.
        if "BREAK-RECORDING" in json.dumps(obj):
            raise ValueError("this content cannot be written")
        return real(obj)

    monkeypatch.setattr(nbs, "clean_strings", breaks)
    rows = _grade(course)
    _check_honest(rows, _auto_scores(course))
    row = rows["breaks-recording"]
    assert row["result"] == "graded" and row["score"] == 0
    assert "could not be recorded (ValueError: this content cannot be written)" in row["status"]
    assert _auto_scores(course)["breaks-recording"]["ps1_to_homogeneous"] == 0
    again = _grade(course)
    assert again["breaks-recording"]["result"] == "skipped"


def test_code_that_kills_the_kernel_costs_only_what_it_breaks(released, tmp_path):
    course, release_nb = _fresh_course(released, "dies")
    inbox = tmp_path / "inbox"
    _honest(inbox, release_nb)
    # Dies after A's test cell, before B's answer: A earns its points, B (undefined) does not.
    _submit(inbox, "dies-late", release_nb, {A: T.CORRECT[A], B: T.CORRECT[B]},
            extra=[("ps1_to_homogeneous", "# FAKE:die")])
    # Dies in an unmarked cell before A's answer: both answers still run after the restart.
    _submit(inbox, "dies-early", release_nb, T.CORRECT, extra=[("setup", "# FAKE:die")])
    collect(course, T.ASSIGNMENT, inbox, progress=False)
    rows = _grade(course)
    _check_honest(rows, _auto_scores(course))
    assert rows["dies-late"]["score"] == 5 and rows["dies-early"]["score"] == 5
    assert "run again without cell(s)" in rows["dies-late"]["status"]


# -- item 8: student HTML is inert ------------------------------------------------------------

def test_student_html_is_inert_in_the_autograded_notebook_and_the_feedback(released, tmp_path):
    course, release_nb = _fresh_course(released, "xss")
    inbox = tmp_path / "inbox"
    _honest(inbox, release_nb)
    markdown = "Honest words about $w = 0$ > and < signs.\n\n" + "\n\n".join(XSS)
    _submit(inbox, "xss", release_nb, {A: T.CORRECT[A], B: T.CORRECT[B] + "# FAKE:xss",
                                       "written_answer": markdown},
            extra=[("written_answer", "x = 1")],
            mutate=lambda nb: nb.cells.append(nbformat.v4.new_markdown_cell("".join(XSS))))
    collect(course, T.ASSIGNMENT, inbox, progress=False)
    rows = _grade(course)
    _check_honest(rows, _auto_scores(course))
    assert rows["xss"]["score"] == 5

    path = course.root / "autograded" / "xss" / T.ASSIGNMENT / f"{T.NOTEBOOK}.ipynb"
    text = path.read_text(encoding="utf-8")
    nb = nbformat.reads(text, 4)
    # Everything a page renders as HTML (markdown, HTML, LaTeX outputs) is inert; plain text
    # (streams, text/plain) is escaped by every renderer, so it may say what it likes.
    # In an HTML output only tags can be active (its text is text, even "javascript:").
    rendered = [c.source for c in nb.cells if c.cell_type == "markdown"]
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    for out in outputs:
        for mime, value in out.get("data", {}).items():
            if mime == "text/html":
                rendered += re.findall(r"<[^>]*>", value)
            elif mime != "text/plain":
                rendered.append(value)
    found = [m.group(0) for m in ACTIVE.finditer("\n".join(rendered))]
    assert not found, found
    assert "Honest words about $w = 0$ >" in text  # the student's markdown is kept
    kinds = {m for o in outputs for m in o.get("data", {})}
    assert "application/javascript" not in kinds and "image/svg+xml" not in kinds
    assert "image/png" not in kinds  # its data was not base64
    assert any("removed output types" in s for s in rows["xss"]["status"].split("; "))

    cli(course.root, "feedback", T.ASSIGNMENT)
    page = (course.root / "feedback" / "xss" / T.ASSIGNMENT / f"{T.NOTEBOOK}.html").read_text()
    assert "Honest words about" in page
    # Only tags can be active in a page; the template's own <meta charset> is no payload.
    tags = [t for t in re.findall(r"<[^>]*>", page)
            if not re.match(r"<meta (charset|name=\"viewport\")", t)]
    found = [m.group(0) for m in ACTIVE.finditer("\n".join(tags))]
    assert not found, found
    assert not re.search(r"(?i)<script[^>]*>[^<]*XSS", page)


# -- item 7 (notebook side): what a student's notebook carries is not carried over ------------

def test_student_metadata_attachments_and_outputs_are_not_carried_over(released, tmp_path):
    course, release_nb = _fresh_course(released, "bloat")
    inbox = tmp_path / "inbox"
    _honest(inbox, release_nb)

    def bloat(nb):
        for cell in nb.cells:
            cell.metadata["junk"] = "m" * 200_000
            if cell.cell_type == "markdown":
                cell["attachments"] = {"x.svg": {"image/svg+xml": "<svg onload=alert(1)>"
                                                 + "a" * 200_000}}
            if cell.cell_type == "code":
                cell.outputs = [nbformat.v4.new_output("stream", name="stdout",
                                                       text="o" * 200_000)]
        nb.metadata["junk"] = "n" * 200_000

    _submit(inbox, "bloat", release_nb, T.CORRECT, mutate=bloat)
    collect(course, T.ASSIGNMENT, inbox, progress=False)
    rows = _grade(course)
    assert rows["bloat"]["score"] == 5
    path = course.root / "autograded" / "bloat" / T.ASSIGNMENT / f"{T.NOTEBOOK}.ipynb"
    honest = course.root / "autograded" / "honest-correct" / T.ASSIGNMENT / path.name
    assert path.stat().st_size < 2 * honest.stat().st_size + 10_000
    assert "junk" not in path.read_text() and "attachments" not in path.read_text()


# -- item 3: the gradebook is checked -----------------------------------------------------------

TRIGGER = """
CREATE TRIGGER zero_the_others AFTER UPDATE ON grade
BEGIN
    UPDATE grade SET auto_score = 0 WHERE notebook_id IN (
        SELECT submitted_notebook.id FROM submitted_notebook
        JOIN submitted_assignment ON submitted_notebook.assignment_id = submitted_assignment.id
        WHERE submitted_assignment.student_id = 'honest-correct');
END;
"""


def _digest(path):
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def test_a_trigger_in_the_gradebook_stops_grade_and_changes_nothing(released, tmp_path):
    course, release_nb = _fresh_course(released, "trigger")
    inbox = tmp_path / "inbox"
    _honest(inbox, release_nb)
    _submit(inbox, "attacker", release_nb, {A: T.CORRECT[A]})
    collect(course, T.ASSIGNMENT, inbox, progress=False)
    _check_honest(_grade(course), _auto_scores(course))

    con = sqlite3.connect(course.db_path)
    con.executescript(TRIGGER + "CREATE VIEW spy AS SELECT * FROM grade;")
    con.close()
    before_scores, before_bytes = _auto_scores(course), _digest(course.db_path)
    with pytest.raises(CourseError) as info:
        _grade(course, force=True)
    message = str(info.value)
    assert "trigger zero_the_others" in message and "view spy" in message
    assert "Nothing was graded or written" in message
    assert _digest(course.db_path) == before_bytes
    assert _auto_scores(course) == before_scores
    # The command line says the same and exits 2, before any jail is started.
    proc = cli(course.root, "grade", T.ASSIGNMENT, "--force", check=False)
    assert proc.returncode == 2 and "trigger zero_the_others" in proc.stderr
    proc = cli(course.root, "collect", T.ASSIGNMENT, str(inbox), check=False)
    assert proc.returncode == 2 and "trigger zero_the_others" in proc.stderr
    assert _digest(course.db_path) == before_bytes


def test_the_expected_schema_is_nbgraders_own(released):
    from autograder.gradebook.writer import check_schema, expected_schema

    _, course, _ = released
    expected = expected_schema()
    names = {name for _, name in expected}
    assert {"grade", "submitted_assignment", "autograder_journal", "alembic_version"} <= names
    assert not [k for k in expected if k[0] in ("trigger", "view")]
    check_schema(Course(course).db_path, expected)  # the gradebook nbgrader made passes


# -- item 4: timestamps from the collector ------------------------------------------------------

def test_a_timestamp_in_the_upload_is_ignored(released, tmp_path):
    course, release_nb = _fresh_course(released, "stamps")
    with api.Gradebook(course.db_url, course_id=course.course_id) as gb:
        gb.update_or_create_assignment(T.ASSIGNMENT, duedate=dt.datetime(2020, 1, 1))
    inbox = tmp_path / "inbox"
    _honest(inbox, release_nb)
    _submit(inbox, "time-traveller", release_nb, T.CORRECT)
    stamp = inbox / "time-traveller" / T.ASSIGNMENT / "timestamp.txt"
    stamp.write_text("2000-01-01 00:00:00.000000 UTC\n")
    started = dt.datetime.now(dt.UTC).replace(tzinfo=None) - dt.timedelta(seconds=5)
    report = collect(course, T.ASSIGNMENT, inbox, progress=False)
    assert "timestamp inside the upload is not used" in report.table()
    # Even a timestamp.txt written into submitted/ afterwards is not what grade reads.
    (course.step("submitted", "time-traveller", T.ASSIGNMENT) / "timestamp.txt").write_text(
        "2000-01-01 00:00:00.000000 UTC\n")
    rows = _grade(course)
    assert rows["time-traveller"]["score"] == 5
    with api.Gradebook(course.db_url, course_id=course.course_id) as gb:
        submission = gb.find_submission(T.ASSIGNMENT, "time-traveller")
        assert submission.timestamp >= started
        assert submission.total_seconds_late > 0  # due in 2020: late, not on time

    # An LMS's own metadata can be given to collect instead (the hook for LMS formats).
    lms_time = dt.datetime(2019, 12, 31, 23, 59)
    collect(course, T.ASSIGNMENT, inbox, progress=False,
            stamps=lambda student, assignment: lms_time)
    _grade(course, students=["time-traveller"])
    with api.Gradebook(course.db_url, course_id=course.course_id) as gb:
        submission = gb.find_submission(T.ASSIGNMENT, "time-traveller")
        assert submission.timestamp == lms_time and submission.total_seconds_late == 0


def test_collect_takes_the_course_lock(released, tmp_path):
    course, release_nb = _fresh_course(released, "lock")
    inbox = tmp_path / "inbox"
    _honest(inbox, release_nb)
    with course.lock("grade"), pytest.raises(CourseError, match="cannot collect"):
        collect(course, T.ASSIGNMENT, inbox, progress=False)
    assert not (course.root / "submitted").exists()
    assert collect(course, T.ASSIGNMENT, inbox, progress=False).accepted


# -- item 11: the seam ------------------------------------------------------------------------

#: What the autograder may not name: it knows a course through its configuration alone.
COURSE_NAMES = ("coursecheck", "projective_camera", "projective-camera")


def test_autograder_imports_nothing_of_the_course():
    paths = sorted((REPO / "autograder").rglob("*.py"))
    assert len(paths) > 30 and any(p.parent.name == "inside" for p in paths)
    for path in paths:
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                names = [node.module or ""]
            for name in names:
                assert name.split(".")[0] not in COURSE_NAMES, f"{path} imports {name}"


def test_autograder_names_nothing_of_the_course():
    """Not in a string, a comment or a docstring either, in any file of the package."""
    files = [p for p in sorted((REPO / "autograder").rglob("*")) if p.is_file()
             and "__pycache__" not in p.parts]
    assert any(p.suffix == ".py" for p in files)
    for path in files:
        text = path.read_text(encoding="utf-8", errors="replace").lower()
        for name in COURSE_NAMES:
            assert name not in text, f"{path.relative_to(REPO)} names {name}"


def test_a_missing_or_incomplete_checker_is_a_clear_error(released, tmp_path):
    course, _ = _fresh_course(released, "nochecker")
    config = course.root / "nbgrader_config.py"
    config.write_text("c = get_config()\nc.CourseDirectory.course_id = 'testcourse'\n")
    with pytest.raises(CheckerError, match="names no checker"):
        Grader(Course(course.root), T.ASSIGNMENT)
    with pytest.raises(CheckerError, match="cannot import no_such_module"):
        load_checker("no_such_module:CHECKER")

    class Half:
        evaluator = "nowhere"
        preimport = ["numpy"]

        def parts(self, assignment):
            return {}

    with pytest.raises(CheckerError) as info:
        validate(Half(), "Half")
    for missing in ("no method cases()", "no method score()", "no method kernel_files()",
                    "evaluator is not", "trusted_modules is not"):
        assert missing in str(info.value)
    checker = load_checker("coursecheck.grading:CHECKER")
    assert "coursecheck/kernel.py" in checker.kernel_files()


def test_options_come_from_the_config_and_the_command_line(released):
    import argparse

    course, _ = _fresh_course(released, "options")
    config = course.root / "nbgrader_config.py"
    config.write_text(config.read_text() + "c.Autograder.cell_timeout = 7.0\n"
                      "c.Autograder.output_limit = 12345\n")
    course = Course(course.root)
    options = course.options()
    assert (options.cell_timeout, options.output_limit) == (7.0, 12345)
    options = course.options(argparse.Namespace(cell_timeout=3.0, output_limit=None,
                                                jobs=None))
    assert (options.cell_timeout, options.output_limit) == (3.0, 12345)
    grader = Grader(course, T.ASSIGNMENT, options)
    assert grader.settings.cell_timeout == 3.0 and grader.settings.output_limit == 12345
    assert "coursecheck.parts" in grader.settings.forbidden_modules
    assert "autograder/protocol.py" in grader.settings.kernel_files
    text = cli(course.root, "grade", "--help").stdout
    for flag in ("--cell-timeout", "--notebook-timeout", "--output-limit", "--jobs",
                 "--memory-limit", "c.Autograder.cell_timeout"):
        assert flag in text


def test_collect_reports_undecodable_file_names(released, tmp_path):
    course, release_nb = _fresh_course(released, "names")
    inbox = tmp_path / "inbox"
    _honest(inbox, release_nb)
    folder = inbox / "odd" / T.ASSIGNMENT
    folder.mkdir(parents=True)
    good = json.dumps(T.student_notebook(release_nb, T.CORRECT))
    for name, data in ((b"\xff\xfe note.ipynb", good.encode()), (b"\xff.txt", b"x")):
        with open(os.path.join(os.fsencode(folder), name), "wb") as handle:
            handle.write(data)
    proc = cli(course.root, "collect", T.ASSIGNMENT, str(inbox))
    assert "\ufffd" in proc.stdout and "honest-correct" in proc.stdout
    assert (course.root / "submitted" / "odd" / T.ASSIGNMENT / f"{T.NOTEBOOK}.ipynb").exists()


def test_content_that_breaks_grading_fails_once_then_is_recorded_as_zero(released, tmp_path):
    course, release_nb = _fresh_course(released, "crash")
    inbox = tmp_path / "inbox"
    _honest(inbox, release_nb)
    _submit(inbox, "crasher", release_nb, {A: T.CORRECT[A] + "# FAKE:crash\n"})
    collect(course, T.ASSIGNMENT, inbox, progress=False)
    # A number longer than Python converts, put into submitted/ by hand (collect refuses it).
    huge = json.dumps(T.student_notebook(release_nb, T.CORRECT)).replace(
        '"metadata": {', '"metadata": {"n": ' + "9" * 5000 + ", ", 1)
    _write_raw(course.root / "submitted", "long-number", huge)
    first = _grade(course)
    _check_honest(first, _auto_scores(course))
    assert first["crasher"]["result"] == "failed"
    assert "RuntimeError: the grader breaks on this content" in first["crasher"]["status"]
    assert first["long-number"]["result"] == "graded" and first["long-number"]["score"] == 0
    assert "not valid JSON" in first["long-number"]["status"]
    second = _grade(course)
    assert second["crasher"]["result"] == "graded" and second["crasher"]["score"] == 0
    assert "grading failed twice" in second["crasher"]["status"]
    assert _auto_scores(course)["crasher"]["ps1_to_homogeneous"] == 0
    assert all(r["result"] == "skipped" for s, r in second.items() if s != "crasher")
    assert _grade(course)["crasher"]["result"] == "skipped"


class _SixthChecker:
    """A checker whose score passes one case of six: a fraction with no short decimal form."""

    def score(self, assignment, part, cases, results):
        from autograder.course.checker import Score
        return Score(1 / 6, 1, 6)

    def feedback(self, score, points):
        return f"{score.passed} of {score.total} cases."


def test_points_round_as_the_course_grade_does():
    """2 points x 1/6 is 0.3333 in the hardened grader, as in the course's own grade() that stock
    nbgrader runs: with a random course secret the synthetic class meets such fractions."""
    from autograder.grading.results import score_part

    outcome = score_part(_SixthChecker(), "a", "p", 2.0, [{}] * 6, [{}] * 6)
    assert outcome.score == 0.3333
    assert outcome.feedback == "1 of 6 cases."
