"""One answer that is slow to score costs its own part only: issue 18, item 3.

Scoring runs in a worker process per part (``autograder.course.checker.BudgetedChecker``) with one
time and memory budget for all of the part's verdicts, under no lock: over the budget the
worker (and what it started) is killed and the part scores 0 with the reason. The attack: a
class where three students answer the symbolic part with ``ref + exp(exp(exp(exp(exp(exp(x))))))``
(40 s to score with the 20 s per verdict of old, one verdict after another under the grader's
lock), next to honest students.
"""

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import nbformat
import pytest
import tiny_course as T

from autograder.course.checker import (
    BudgetedChecker,
    CheckerError,
    Score,
    ScoringBudget,
    ScoringOverrun,
    load_checker,
)

PATH = f"{Path(sys.executable).parent}:{os.environ.get('PATH', '')}"


class ProbeChecker:
    """A checker whose ``score`` does what the part id says, and notes its worker's pid."""

    evaluator = "probe:evaluate"
    preimport = []
    trusted_modules = []

    def __init__(self, folder):
        self.folder = str(folder)

    def score(self, assignment, part, cases, results):
        Path(self.folder, f"{part}.pid").write_text(str(os.getpid()))
        if part == "sleeps":
            # and starts a process of its own, which must not outlive the worker either
            child = subprocess.Popen(["sleep", "600"])
            Path(self.folder, f"{part}.child").write_text(str(child.pid))
            time.sleep(600)
        if part == "allocates":
            chunks = []
            while True:
                chunks.append(bytearray(64 * 1024**2))
        if part == "raises":
            raise ValueError("a bug in the course")
        return Score(1.0, 1, 1, [f"{part} scored in {os.getpid()}"], [])


def _running(pid: int) -> bool:
    """Whether ``pid`` is a live process (a zombie is not: it runs nothing)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def _gone(pid: int) -> bool:
    """Whether ``pid`` is neither running nor a zombie: it ended and was reaped."""
    return not Path(f"/proc/{pid}").exists()


@pytest.fixture
def probe(tmp_path):
    return BudgetedChecker(ProbeChecker(tmp_path), ScoringBudget(2.0, 256 * 1024**2))


def test_a_part_that_sleeps_is_killed_at_its_budget_with_what_it_started(probe, tmp_path):
    with pytest.raises(ScoringOverrun, match="scoring this answer took more than 2 s: too "
                                              "complex to decide"):
        probe.score("a", "sleeps", [], [])
    # killed at its budget, not waited for (600 s); the worker's start is not counted
    assert time.time() - (tmp_path / "sleeps.pid").stat().st_mtime < 2.0 + 10
    worker = int((tmp_path / "sleeps.pid").read_text())
    child = int((tmp_path / "sleeps.child").read_text())
    assert worker != os.getpid()
    assert _gone(worker), "the killed worker is left as a process or a zombie"
    deadline = time.monotonic() + 5
    while _running(child) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not _running(child), "the worker's own child outlived it"


def test_a_part_that_allocates_beyond_its_budget_is_stopped_with_the_reason(probe, tmp_path):
    with pytest.raises(ScoringOverrun, match="scoring this answer needed more than 256 MiB: "
                                              "too complex to decide"):
        probe.score("a", "allocates", [], [])
    assert _gone(int((tmp_path / "allocates.pid").read_text()))


def test_a_score_comes_back_from_its_own_worker_and_a_checker_bug_is_an_error(probe, tmp_path):
    score = probe.score("a", "fine", [], [])
    worker = int((tmp_path / "fine.pid").read_text())
    assert (score.fraction, score.messages) == (1.0, [f"fine scored in {worker}"])
    assert worker != os.getpid() and _gone(worker)
    with pytest.raises(CheckerError, match="score for raises raised ValueError: a bug in the "
                                           "course"):
        probe.score("a", "raises", [], [])


def test_stop_ends_a_waiting_score_at_once(probe, tmp_path):
    """Ctrl-C of a run: the thread waiting on a verdict must not wait for the budget."""
    slow = BudgetedChecker(probe.checker, ScoringBudget(60.0, 256 * 1024**2))
    raised = []

    def score():
        try:
            slow.score("a", "sleeps", [], [])
        except CheckerError as exc:
            raised.append(str(exc))

    thread = threading.Thread(target=score)
    thread.start()
    deadline = time.monotonic() + 30
    while not (tmp_path / "sleeps.child").exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    slow.stop()
    thread.join(10)
    assert not thread.is_alive() and raised == ["scoring stopped: the run is ending"]
    assert _gone(int((tmp_path / "sleeps.pid").read_text()))
    with pytest.raises(CheckerError, match="scoring stopped"):
        slow.score("a", "fine", [], [])


def test_bad_budgets_are_refused_with_what_was_expected():
    with pytest.raises(CheckerError, match="positive number of seconds, got 0"):
        ScoringBudget(0, 1024)
    with pytest.raises(CheckerError, match="positive number of bytes, got 1.5"):
        ScoringBudget(1.0, 1.5)


# -- the course's own checker ------------------------------------------------------------------

SYMBOLIC_PART = "ps1_scaled_transform"


def _e_of_scaled(extra=0):
    """The part's answer as a student computes it (plus ``extra`` in its first entry)."""
    import sympy as sp

    M = sp.Matrix(3, 3, sp.symbols("m1:4(1:4)"))
    x, y, w = sp.symbols("x y w")
    v = M * sp.Matrix([w * x, w * y, w])
    return sp.Matrix([v[0] / v[2] + extra, v[1] / v[2]])


def _tower():
    import sympy as sp

    x = sp.Symbol("x")
    return sp.exp(sp.exp(sp.exp(sp.exp(sp.exp(sp.exp(x))))))


#: A fixed course secret for the test below: its hidden cases decide whether the tower is slow.
#: On some samples sympy rejects the tower at once (about one clone's random secret in six did,
#: a correct 0 within the budget), so a clean clone's own secret made the test fail at random.
TOWER_SECRET = "00" * 32


def test_the_course_scores_alike_in_its_worker_and_the_tower_costs_one_budget(tmp_path,
                                                                              monkeypatch):
    from coursecheck.kernel import evaluate

    secret = tmp_path / "course_secret"
    secret.write_text(TOWER_SECRET + "\n", encoding="ascii")
    monkeypatch.setenv("COURSECHECK_SECRET_FILE", str(secret))

    checker = load_checker("coursecheck.grading:CHECKER")
    scorer = BudgetedChecker(checker, ScoringBudget(3.0, 2 * 1024**3))
    _, cases = checker.cases("someone", T.ASSIGNMENT, SYMBOLIC_PART)
    right = evaluate(_e_of_scaled(), cases)
    wrong = evaluate(_e_of_scaled(1), cases)
    for results in (right, wrong):
        here = checker.score(T.ASSIGNMENT, SYMBOLIC_PART, cases, results)
        there = [scorer.score(T.ASSIGNMENT, SYMBOLIC_PART, cases, results) for _ in range(2)]
        assert there[0] == there[1] == here  # the same answer and seed: the same score
    assert here.fraction == 0.0 and there[0].fraction == 0.0
    # one budget for the verdict and the mistakes' (of old 20 s each, one after the other)
    tower = evaluate(_e_of_scaled(_tower()), cases)
    with pytest.raises(ScoringOverrun, match="took more than 3 s: too complex to decide"):
        scorer.score(T.ASSIGNMENT, SYMBOLIC_PART, cases, tower)


# -- the attack: a class with three exp-tower answers ------------------------------------------

#: The test's scoring budget (the course's default is 20 s): small, so that the test is short.
BUDGET = 6.0
#: What the three towers may add to the run on top of one budget: the run grades two
#: submissions at once on two cores, so three towers hold a slot for 1.5 budgets of the run at
#: least; the rest is the noise of a shared machine. Under the old lock they added 3 x 40 s.
MARGIN = BUDGET + 10.0
SOLUTION = ("v = M * sp.Matrix([w * x, w * y, w])\n"
            "e_of_scaled = sp.Matrix([v[0] / v[2], v[1] / v[2]])\n")
TOWER = SOLUTION + ("e_of_scaled = e_of_scaled + sp.Matrix([sp.exp(sp.exp(sp.exp(sp.exp("
                    "sp.exp(sp.exp(x)))))), 0])\n")
HONEST = {"a-correct": dict(T.CORRECT, e_of_scaled_code=SOLUTION),
          "b-mistake": dict(T.CORRECT, from_homogeneous_answer=T.MISTAKE_DROP_W,
                            e_of_scaled_code=SOLUTION)}
OFFENDERS = ("c-tower", "d-tower", "e-tower")


def _graded_cell(source, **nbgrader):
    cell = nbformat.v4.new_code_cell(source)
    cell.metadata["nbgrader"] = {"grade": False, "locked": False, "solution": False,
                                 "schema_version": 3, **nbgrader}
    return cell


def _symbolic_course(root: Path) -> Path:
    """The tiny course (tiny_course) with ps1's symbolic part added, and BUDGET."""
    course = T.make_course(root)
    nb = T.source_notebook()
    nb.cells[-2:-2] = [
        _graded_cell("import sympy as sp\nM = sp.Matrix(3, 3, sp.symbols('m1:4(1:4)'))\n"
                     "x, y, w = sp.symbols('x y w')", grade_id="ps1_symbols", locked=True),
        _graded_cell(f"### BEGIN SOLUTION\n{SOLUTION}### END SOLUTION\n",
                     grade_id="e_of_scaled_code", solution=True),
        _graded_cell("assert isinstance(e_of_scaled, sp.MatrixBase)\n"
                     "### BEGIN HIDDEN TESTS\n"
                     "check(\"ps1_scaled_transform\", e_of_scaled, points=2)\n"
                     "### END HIDDEN TESTS", grade_id=SYMBOLIC_PART, grade=True, locked=True,
                     points=2)]
    nbformat.write(nb, course / "source" / T.ASSIGNMENT / f"{T.NOTEBOOK}.ipynb")
    config = course / "nbgrader_config.py"
    config.write_text(config.read_text() + f"c.Autograder.score_timeout = {BUDGET}\n")
    return course


def _autograder(course, *args):
    proc = subprocess.run([sys.executable, "-m", "autograder", "--course", str(course),
                           "--no-progress", *args], capture_output=True, text=True,
                          env={**os.environ, "PATH": PATH}, timeout=900)
    assert proc.returncode == 0, f"autograder {args}: {proc.stdout}\n{proc.stderr}"
    return proc


def _submit_and_grade(course, inbox, answers: dict, table: Path) -> tuple:
    """Collect ``answers`` (student -> answer cells), grade everyone: (rows, seconds)."""
    release_nb = nbformat.read(course / "release" / T.ASSIGNMENT / f"{T.NOTEBOOK}.ipynb", 4)
    for student, cells in answers.items():
        T.write_submission(inbox, student, T.student_notebook(release_nb, cells))
    _autograder(course, "collect", T.ASSIGNMENT, str(inbox))
    started = time.monotonic()
    _autograder(course, "grade", T.ASSIGNMENT, "--force", "--jobs", "2", "--json", str(table))
    took = time.monotonic() - started
    return {r["student"]: r for r in json.loads(table.read_text())}, took


@pytest.fixture(scope="module")
def towers(tmp_path_factory):
    """The class graded honest (after a warm-up run), then with three towers: timings, rows."""
    root = tmp_path_factory.mktemp("towers")
    course = _symbolic_course(root / "course")
    _autograder(course, "release", T.ASSIGNMENT)
    honest_class = {**HONEST, **{s: HONEST["a-correct"] for s in OFFENDERS}}
    _submit_and_grade(course, root / "inbox", honest_class, root / "warm.json")
    honest_rows, honest = _submit_and_grade(course, root / "inbox", honest_class,
                                            root / "honest.json")
    attack = {**HONEST, **{s: dict(HONEST["a-correct"], e_of_scaled_code=TOWER)
                           for s in OFFENDERS}}
    rows, attacked = _submit_and_grade(course, root / "inbox2", attack, root / "attack.json")
    return {"course": course, "honest_rows": honest_rows, "honest": honest, "rows": rows,
            "attacked": attacked}


def test_three_exp_towers_cost_one_budget_each_not_everyones_scoring(towers):
    assert {s: r["score"] for s, r in towers["honest_rows"].items()} == {
        "a-correct": 7, "b-mistake": 4, **{s: 7 for s in OFFENDERS}}
    rows, course = towers["rows"], towers["course"]
    assert rows["a-correct"]["score"] == 7 and rows["a-correct"]["status"] == "ok"
    assert rows["b-mistake"]["score"] == 4
    reason = f"scoring this answer took more than {BUDGET:g} s: too complex to decide"
    overran = 0
    for student in OFFENDERS:
        # the tower is wrong: its part earns nothing, the student's other parts everything
        assert rows[student]["result"] == "graded" and rows[student]["score"] == 5
        feedback = nbformat.read(course / "autograded" / student / T.ASSIGNMENT
                                 / f"{T.NOTEBOOK}.ipynb", 4)
        if reason in rows[student]["status"]:  # over the budget: the table and feedback say so
            assert f"{SYMBOLIC_PART}: 0 ({reason})" in rows[student]["status"]
            assert reason in json.dumps(feedback)
            overran += 1
        else:  # decided within the budget (seen once on a clean clone, both cores busy)
            assert rows[student]["status"] == "ok", rows[student]["status"]
    print(f"{overran} of {len(OFFENDERS)} towers ran over the {BUDGET:g} s budget")
    honest, attacked = towers["honest"], towers["attacked"]
    print(f"honest run {honest:.1f} s, with three towers {attacked:.1f} s, budget {BUDGET:g} s")
    assert attacked <= honest + BUDGET + MARGIN, (honest, attacked)


def test_sigterm_while_a_tower_is_scored_ends_the_run_and_its_workers(towers):
    """A long budget, so that the signal lands while a worker scores a tower."""
    from test_autograder_stop import STOP_BOUND, _alive, _descendants

    course = towers["course"]
    run = subprocess.Popen(
        [sys.executable, "-m", "autograder", "--course", str(course), "--no-progress",
         "grade", T.ASSIGNMENT, "--force", "--jobs", "2", "--score-timeout", "600"],
        env={**os.environ, "PATH": PATH}, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        text=True)
    seen, scoring = {}, None
    deadline = time.monotonic() + 600
    while scoring is None and run.poll() is None and time.monotonic() < deadline:
        for pid, start in _descendants(run.pid):
            try:
                parent = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[1]
                server = Path(f"/proc/{parent}/cmdline").read_bytes()
            except OSError:
                continue
            if b"multiprocessing.forkserver" in server:  # a scoring worker
                first = seen.setdefault((pid, start), time.monotonic())
                if time.monotonic() - first > 8:  # an honest part takes well under a second
                    scoring = (pid, start)
        time.sleep(0.2)
    assert scoring is not None, "no worker scored a tower"
    everything = _descendants(run.pid)
    sent = time.monotonic()
    run.send_signal(signal.SIGTERM)
    out, err = run.communicate(timeout=60)
    took = time.monotonic() - sent
    assert took <= STOP_BOUND, f"stopping took {took:.1f} s"
    assert run.returncode == 130 and "stopped by SIGTERM" in err, (out, err)
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline and any(_alive(*p) for p in everything):
        time.sleep(0.1)
    assert not [p for p in everything if _alive(*p)], "processes outlived the run"
