"""One Run All shows every part: the self-check cells print their verdicts and go on, the summary
cell at the end fails when a part fails; ``python selfcheck.py`` (the course's validate, shipped
with the release) says the same from a terminal, with its exit status.

The notebooks are what a student has: the source with its hidden tests cleared by nbgrader's own
preprocessor (and, for the blank one, its solutions too), in a folder holding only the shipped
``selfcheck.py`` and ``selfcheck.json``.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import nbformat
import numpy as np
import pytest
from coursecheck import selfcheck
from coursecheck.mistakes import MISTAKES
from coursecheck.parts import parts_of
from exercises_class import MISTAKE_VARIANTS, solution_cells
from nbclient import NotebookClient
from nbclient.exceptions import CellExecutionError

ROOT = Path(__file__).resolve().parents[1]
SOURCE = ROOT / "exercises" / "source"
ASSIGNMENT = "ps1_homogeneous"
#: Three catalogued mistakes in three different functions, each let through by the visible
#: tests (a visible test that fails stops Run All, as in any notebook) and caught by a
#: self-check.
THREE = ("divide_by_last", "signed_w_test", "signed_direction")


def student_folder(tmp_path: Path, kind: str, mistakes: tuple = ()) -> Path:
    """A released folder (the notebook, ``selfcheck.py``, ``selfcheck.json``) whose notebook is
    ``correct`` (the solutions, with ``mistakes``' variants in place of theirs) or ``blank``."""
    from nbgrader.preprocessors import ClearHiddenTests, ClearSolutions

    folder = tmp_path / ASSIGNMENT
    folder.mkdir()
    for name in ("selfcheck.py", "selfcheck.json"):
        shutil.copy(SOURCE / ASSIGNMENT / name, folder / name)
    nb = nbformat.read(SOURCE / ASSIGNMENT / f"{ASSIGNMENT}.ipynb", as_version=4)
    nb, _ = ClearHiddenTests().preprocess(nb, {})
    solutions = solution_cells(nb)
    if kind == "blank":
        nb, _ = ClearSolutions().preprocess(nb, {})
    for cell in nb.cells:
        gid = cell.metadata.get("nbgrader", {}).get("grade_id", "")
        if kind == "correct" and gid in solutions:
            cell.source = solutions[gid]
        for mistake in mistakes:
            variants = MISTAKE_VARIANTS[ASSIGNMENT][mistake]
            if gid.removesuffix("_code") in variants:
                cell.source = variants[gid.removesuffix("_code")]
    nbformat.write(nb, folder / f"{ASSIGNMENT}.ipynb")
    return folder


def broken_parts(mistake: str) -> set:
    """The parts whose self-check the mistake fails (its functions' parts)."""
    functions = set(MISTAKE_VARIANTS[ASSIGNMENT][mistake])
    return {pid for pid, part in parts_of(ASSIGNMENT).items() if part.call in functions}


def run_all(folder: Path):
    """Run All as JupyterLab does: top to bottom, stopping at the first cell that raises."""
    nb = nbformat.read(folder / f"{ASSIGNMENT}.ipynb", as_version=4)
    client = NotebookClient(nb, timeout=300, allow_errors=False, kernel_name="python3",
                            resources={"metadata": {"path": str(folder)}})
    try:
        client.execute()
        error = None
    except CellExecutionError as exc:
        error = exc
    return nb, error


def text_of(cell) -> str:
    return "".join(o.get("text", "") for o in cell.outputs if o.output_type == "stream")


def grade_id(cell) -> str:
    return cell.metadata.get("nbgrader", {}).get("grade_id", "")


def test_the_three_mistakes_are_in_different_functions_and_caught():
    functions = [set(MISTAKE_VARIANTS[ASSIGNMENT][m]) for m in THREE]
    assert not functions[0] & functions[1] and not functions[1] & functions[2] \
        and not functions[0] & functions[2]
    assert all(broken_parts(m) for m in THREE)


def test_run_all_with_three_mistakes_shows_every_failure_and_the_summary_raises(tmp_path):
    nb, error = run_all(student_folder(tmp_path, "correct", THREE))
    summary = nb.cells[-1]
    assert grade_id(summary) == selfcheck.SUMMARY_ID
    assert error is not None, "the summary must fail"
    # the one cell that raised is the summary: every cell before it ran without an error
    raised = [grade_id(c) for c in nb.cells if c.cell_type == "code"
              and any(o.output_type == "error" for o in c.outputs)]
    assert raised == [selfcheck.SUMMARY_ID]
    (err,) = [o for o in summary.outputs if o.output_type == "error"]
    assert err.ename == "SelfCheckFailed"
    summary_text = " ".join("\n".join(err.traceback).split())  # wrapped for nbgrader validate
    for mistake in THREE:
        for pid in broken_parts(mistake):
            cell = next(c for c in nb.cells if grade_id(c) == f"{pid}_selfcheck")
            shown = " ".join(text_of(cell).split())
            assert shown.startswith(f"Self-check failed: {pid}"), shown
            assert f"({mistake})" in shown
            assert MISTAKES[mistake].description.rstrip(".") in shown
            assert f"{pid}: fail: " in summary_text and f"({mistake})" in summary_text
    passing = set(parts_of(ASSIGNMENT)) - set().union(*map(broken_parts, THREE))
    assert passing
    for pid in passing:
        assert f"{pid}: pass" in summary_text


def test_run_all_of_a_correct_notebook_runs_clean(tmp_path):
    nb, error = run_all(student_folder(tmp_path, "correct"))
    assert error is None, error
    text = " ".join(text_of(nb.cells[-1]).split())
    for pid in parts_of(ASSIGNMENT):
        assert f"{pid}: pass" in text
    assert f"All {len(parts_of(ASSIGNMENT))} parts pass" in text


def validate(folder: Path, *args: str) -> subprocess.CompletedProcess:
    """``python selfcheck.py`` run as a student runs it: in the folder, with nothing of the
    course importable (only what is shipped, numpy, sympy and Jupyter)."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    return subprocess.run([sys.executable, "selfcheck.py", *args], cwd=folder, env=env,
                          capture_output=True, text=True, timeout=600)


def test_validate_a_correct_notebook_exits_0(tmp_path):
    out = validate(student_folder(tmp_path, "correct"))
    assert out.returncode == 0, out.stdout + out.stderr
    lines = out.stdout.splitlines()
    assert sorted(lines[:-1]) == sorted(f"{pid}: pass" for pid in parts_of(ASSIGNMENT))
    assert lines[-1].startswith(f"All {len(parts_of(ASSIGNMENT))} parts pass")


def test_validate_a_blank_notebook_says_not_answered_and_exits_0(tmp_path):
    """Nothing answered fails nothing: every part is listed as not answered yet."""
    out = validate(student_folder(tmp_path, "blank"), f"{ASSIGNMENT}.ipynb")
    assert out.returncode == 0, out.stdout + out.stderr
    lines = out.stdout.splitlines()
    assert {line.split(": ")[0] for line in lines[:-1]} == set(parts_of(ASSIGNMENT))
    assert all(": not answered yet" in line for line in lines[:-1]), lines
    assert f"{len(parts_of(ASSIGNMENT))} of {len(parts_of(ASSIGNMENT))} not answered" in lines[-1]


def test_validate_three_mistakes_exits_1_with_one_whole_line_per_failing_part(tmp_path):
    out = validate(student_folder(tmp_path, "correct", THREE), f"{ASSIGNMENT}.ipynb")
    assert out.returncode == 1, out.stdout + out.stderr
    lines = out.stdout.splitlines()
    failing = [line for line in lines if ": fail: " in line]
    expected = {pid: m for m in THREE for pid in broken_parts(m)}
    assert sorted(line.split(": ")[0] for line in failing) == sorted(expected)
    for line in failing:
        pid = line.split(": ")[0]
        description = MISTAKES[expected[pid]].description.rstrip(".")
        assert f"({expected[pid]}) {description}" in line.replace(":", "") \
            or f"({expected[pid]}): {description}" in line  # the whole sentence, uncut
        assert "read http" in line and max(len(line) for line in failing) > 88
    assert lines[-1].startswith(f"{len(expected)} of {len(parts_of(ASSIGNMENT))} parts fail")


def test_validate_reports_a_cell_that_raises_and_a_missing_helper(tmp_path):
    folder = student_folder(tmp_path, "correct")
    path = folder / f"{ASSIGNMENT}.ipynb"
    nb = nbformat.read(path, as_version=4)
    cell = next(c for c in nb.cells if grade_id(c) == "to_homogeneous_code")
    cell.source = "def to_homogeneous(points):\n    return points +\n"  # a syntax error
    nbformat.write(nb, path)
    out = validate(folder)
    assert out.returncode == 1
    assert "ps1_to_homogeneous: fail: its self-check cell raised NameError" in out.stdout
    assert "to_homogeneous_code: fail: the cell raised SyntaxError" in out.stdout
    (folder / "selfcheck.json").unlink()
    out = validate(folder)
    assert out.returncode == 2 and "selfcheck.json" in out.stdout


def test_a_ps7_failure_is_readable():
    """The calibration parts take 30 correspondences: the message names the arguments'
    shapes (and a first row), never lists them whole, and no line passes 100 characters."""
    data = json.loads((SOURCE / "ps7_calibration" / "selfcheck.json").read_text("utf-8"))

    def calibrated_C(X, pixels):  # noqa: N802 - the notebook's name
        return np.array([1.0, 2.0, 3.0])

    found = selfcheck.verdict("ps7_calibrate_C", calibrated_C, data)
    assert found.status == selfcheck.FAIL
    lines = found.message.splitlines()
    assert max(map(len, lines)) <= selfcheck.WIDTH, found.message
    flat = " ".join(found.message.split())
    assert "X=<array (30, 3), first row [" in flat and "pixels=<array (30, 2), first row [" in flat
    assert len(found.message) < 1000
    from coursecheck import kernel, scoring

    cases = scoring.cases_for("ps7_calibrate_C", 7)
    text = scoring.format_feedback(scoring.score_cases(
        "ps7_calibrate_C", cases, kernel.evaluate(calibrated_C, cases)))
    call = next(line for line in text.splitlines() if "first failing hidden case" in line)
    assert "X=<array (30, 3), first row [" in call and len(call) < 400


@pytest.mark.parametrize("width", [30, 200])
def test_a_long_row_is_split_into_groups_of_columns_nothing_cut(width):
    expected = np.arange(float(width))
    got = expected.copy()
    got[-1] = -1.0
    lines = selfcheck.aligned(got, expected, {"type": "allclose", "rtol": 1e-9, "atol": 0})
    assert max(map(len, lines)) <= selfcheck.WIDTH
    shown = " ".join(line for line in lines if "returned [" in line)
    assert f"{width - 2:g}" in shown and "-1]" in shown  # every entry is there
    assert lines[-1].strip() == "^"  # only the last entry is marked
