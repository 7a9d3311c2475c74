"""One answer that is slow to score costs its own part only: issue 18, item 3.

Scoring runs in a worker process per part (``autograder.checker.BudgetedChecker``) with one
time and memory budget for all of the part's verdicts, under no lock: over the budget the
worker (and what it started) is killed and the part scores 0 with the reason. The attack: a
class where three students answer the symbolic part with ``ref + exp(exp(exp(exp(exp(exp(x))))))``
(40 s to score with the 20 s per verdict of old, one verdict after another under the grader's
lock), next to honest students.
"""

import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from autograder import testing as T
from autograder.checker import (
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


def test_the_course_scores_alike_in_its_worker_and_the_tower_costs_one_budget():
    from coursecheck.kernel import evaluate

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
    tower = evaluate(_e_of_scaled(_tower()), cases)
    started = time.monotonic()
    with pytest.raises(ScoringOverrun, match="took more than 3 s: too complex to decide"):
        scorer.score(T.ASSIGNMENT, SYMBOLIC_PART, cases, tower)
    # one budget for the verdict and the mistakes' (20 s each of old), plus the worker's start
    assert time.monotonic() - started < 3.0 + 10
