"""The course under stock nbgrader: generate, validate, autograde a synthetic class, export.

One session-scoped run (shared by pytest-xdist workers through a lock file) copies the course into
a temporary directory and runs there:

* ``nbgrader generate_assignment`` for every assignment;
* ``nbgrader validate`` on the source versions (everything passes) and ``validate --invert`` on
  the release versions (nothing passes);
* ``nbgrader autograde`` of a synthetic class per assignment (``tests/exercises_class.py``):
  the correct solution, the blank release, every catalogued mistake (a few per submission,
  touching no common part);
* the autograde of one mistaken submission again (determinism), ``nbgrader export`` and
  ``nbgrader generate_feedback`` for one assignment.
"""

from __future__ import annotations

import csv
import fcntl
import json
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import nbformat
import pytest
from coursecheck.mistakes import MISTAKES
from coursecheck.parts import ASSIGNMENTS, PARTS
from exercises_class import holder, make_class, part_points

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
REGRADE = ("ps3_rotations_extrinsics", "plus_RC")  # (assignment, mistake)
FEEDBACK_ASSIGNMENT, FEEDBACK_MISTAKE = "ps5_camera", "centre_W_over_2"


def _nbgrader(course: Path, *args: str, log: list, env: dict) -> str:
    start = time.monotonic()
    proc = subprocess.run([str(BIN / "nbgrader"), *args], cwd=course, env=dict(env),
                          capture_output=True, text=True, timeout=1800)
    out = proc.stdout + proc.stderr
    log.append(f"$ nbgrader {' '.join(args)}  # {time.monotonic() - start:.1f} s\n{out}")
    if proc.returncode != 0:
        raise RuntimeError(f"nbgrader {' '.join(args)} failed ({proc.returncode}):\n{out[-4000:]}")
    return out


def _scores(course: Path) -> dict:
    from nbgrader.api import Gradebook

    out = {}
    with Gradebook(f"sqlite:///{course / 'gradebook.db'}") as gb:
        for assignment in ASSIGNMENTS:
            for sub in gb.assignment_submissions(assignment):
                for nb in sub.notebooks:
                    for grade in nb.grades:
                        if grade.cell_type == "code":
                            key = f"{assignment}/{sub.student.id}/{grade.name}"
                            out[key] = grade.score
    return out


def _test_outputs(course: Path, assignment: str, student: str) -> dict:
    path = course / "autograded" / student / assignment / f"{assignment}.ipynb"
    nb = nbformat.read(path, as_version=4)
    out = {}
    for cell in nb.cells:
        meta = cell.metadata.get("nbgrader", {})
        if cell.cell_type == "code" and meta.get("grade") and not meta.get("solution"):
            texts = []
            for o in cell.outputs:
                if o.output_type == "stream":
                    texts.append(f"[{o.name}] {o.text}")
                elif o.output_type == "error":
                    texts.append("[error] " + o.ename + ": " + o.evalue)
                elif o.output_type == "execute_result":
                    texts.append("[result] " + o.data.get("text/plain", ""))
            out[meta["grade_id"]] = "\n".join(texts)
    return out


def _run(course: Path, env: dict, cache: Path) -> dict:
    log: list = []
    course.mkdir(parents=True)
    shutil.copy(ROOT / "exercises" / "nbgrader_config.py", course)
    shutil.copytree(ROOT / "exercises" / "source", course / "source")
    # One nbgrader process per step ("*" globs the assignments): nbgrader's start-up is slow.
    _nbgrader(course, "generate_assignment", "*", "--force", log=log, env=env)
    validate_source = _nbgrader(course, "validate",
                                *[f"source/{a}/{a}.ipynb" for a in ASSIGNMENTS], log=log, env=env)
    validate_release = _nbgrader(course, "validate", "--invert",
                                 *[f"release/{a}/{a}.ipynb" for a in ASSIGNMENTS], log=log, env=env)
    expected = {a: {s: e.__dict__ for s, e in make_class(course, a, cache).items()}
                for a in ASSIGNMENTS}
    _nbgrader(course, "autograde", "*", "--create", "--force", log=log, env=env)
    first = _scores(course)
    assignment, mistake = REGRADE
    student = holder(expected[assignment], mistake)
    outputs_before = _test_outputs(course, assignment, student)
    _nbgrader(course, "autograde", assignment, "--student", student, "--force", log=log, env=env)
    outputs_after = _test_outputs(course, assignment, student)
    _nbgrader(course, "export", "--to", str(course / "grades.csv"), log=log, env=env)
    _nbgrader(course, "generate_feedback", FEEDBACK_ASSIGNMENT, "--student",
              holder(expected[FEEDBACK_ASSIGNMENT], FEEDBACK_MISTAKE), "--force", log=log,
              env=env)
    state = {
        "expected": expected,
        "scores": first,
        "regraded": _scores(course),
        "outputs_before": outputs_before,
        "outputs_after": outputs_after,
        "validate_source": validate_source,
        "validate_release": validate_release,
    }
    (course / "state.json").write_text(json.dumps(state), encoding="utf-8")
    (course / "nbgrader.log").write_text("\n".join(log), encoding="utf-8")
    return state


@pytest.fixture(scope="session")
def graded_course(tmp_path_factory, tool_env, class_cache):
    """Run the whole nbgrader pipeline once per session; return (course dir, state)."""
    shared = tmp_path_factory.getbasetemp().parent
    if os.environ.get("PYTEST_XDIST_WORKER") is None:
        shared = tmp_path_factory.getbasetemp()
    course = shared / "exercises_course"
    with open(shared / "exercises_course.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            if (course / "state.json").exists():
                state = json.loads((course / "state.json").read_text(encoding="utf-8"))
            else:
                if course.exists():
                    shutil.rmtree(course)
                state = _run(course, tool_env, class_cache)
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)
    return course, state


def test_source_versions_pass_validate(graded_course):
    _, state = graded_course
    out = state["validate_source"]
    assert out.count("Success! Your notebook passes all the tests.") == len(ASSIGNMENTS), out
    # (a kernel may log a ZMQ shutdown race to nbgrader's stderr: that is no test failure)
    assert "VALIDATION FAILED" not in out and "NOTEBOOK HAS CHANGED" not in out.upper()


def test_release_versions_pass_nothing(graded_course):
    _, state = graded_course
    out = state["validate_release"]
    assert out.count("Success! The notebook does not pass any tests.") == len(ASSIGNMENTS), out


def test_release_hides_solutions_and_hidden_tests(graded_course):
    course, _ = graded_course
    for assignment in ASSIGNMENTS:
        text = (course / "release" / assignment / f"{assignment}.ipynb").read_text()
        for secret in ("BEGIN SOLUTION", "HIDDEN TESTS", "coursecheck", "MARK SCHEME"):
            assert secret not in text, (assignment, secret)
        assert not re.search(r"(?<![\w.])check\(", text), assignment  # self_check( is public
        nb = nbformat.reads(text, as_version=4)
        assert set(part_points(nb)) == {p for p in PARTS if PARTS[p].assignment == assignment}


@pytest.mark.parametrize("assignment", ASSIGNMENTS)
def test_class_scores_are_as_expected(graded_course, assignment):
    _, state = graded_course
    scores = state["scores"]
    for student, exp in state["expected"][assignment].items():
        for part, points in exp["parts"].items():
            got = scores[f"{assignment}/{student}/{part}"]
            assert got == pytest.approx(points), (assignment, student, part, got, points)


@pytest.mark.parametrize("assignment", ASSIGNMENTS)
def test_mistakes_break_only_their_parts_and_are_named(graded_course, assignment):
    course, state = graded_course
    students = {s: e for s, e in state["expected"][assignment].items() if e["mistakes"]}
    full = state["expected"][assignment]["correct"]["parts"]
    for student, exp in students.items():
        assert all(exp["parts"][p] < full[p] for p in exp["broken"])
        assert all(exp["parts"][p] == full[p] for p in full if p not in exp["broken"])
        outputs = _test_outputs(course, assignment, student)
        for mistake, broken in exp["mistakes"].items():
            assert broken, (student, mistake, "the mistake breaks nothing")
            named = [p for p in broken
                     if MISTAKES[mistake].description.rstrip(".") in outputs[p]
                     and mistake in outputs[p]]
            assert named, (student, mistake, {p: outputs[p][-600:] for p in broken})
            # feedback says what was called and what came back, never the expected values
            text = outputs[named[0]]
            assert "The first failing hidden case:" in text
            assert "returned" in text or "your expression" in text  # symbolic: no values
            assert "expected [" not in text, text
            assert "[stderr]" not in text, text
    assert students


def test_partial_credit_through_nbgrader(graded_course):
    course, state = graded_course
    partial = {(a, s): e for a in ASSIGNMENTS for s, e in state["expected"][a].items()
               if s.startswith("partial-")}
    assert partial
    for (assignment, student), exp in partial.items():
        full = state["expected"][assignment]["correct"]["parts"]
        outputs = _test_outputs(course, assignment, student)
        for part in exp["broken"]:
            got = state["scores"][f"{assignment}/{student}/{part}"]
            assert 0 < got < full[part], (student, part, got)
            assert got == pytest.approx(exp["parts"][part])
            assert f"[result] {got:g}" in outputs[part]


def test_catalogued_mistakes_in_the_class():
    from exercises_class import MISTAKE_VARIANTS

    used = {m for variants in MISTAKE_VARIANTS.values() for m in variants}
    assert {"no_perspective_divide", "plus_RC", "R_instead_of_R_transpose", "row_vs_column",
            "swapped_principal_point", "skew_wrong_entry"} <= used
    assert used <= set(MISTAKES)


def test_no_stderr_in_any_test_cell(graded_course):
    course, state = graded_course
    for assignment in ASSIGNMENTS:
        for student in state["expected"][assignment]:
            for part, text in _test_outputs(course, assignment, student).items():
                assert "[stderr]" not in text, (assignment, student, part, text)


def test_export_totals(graded_course):
    course, state = graded_course
    with open(course / "grades.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    totals = {(r["assignment"], r["student_id"]): float(r["score"]) for r in rows}
    for assignment in ASSIGNMENTS:
        for student, exp in state["expected"][assignment].items():
            assert totals[(assignment, student)] == pytest.approx(sum(exp["parts"].values())), (
                assignment, student)


def test_grading_twice_gives_the_same(graded_course):
    _, state = graded_course
    assert state["regraded"] == state["scores"]
    assert state["outputs_before"] == state["outputs_after"]


def test_different_students_see_different_hidden_inputs(graded_course):
    course, state = graded_course
    expected = state["expected"]["ps5_camera"]
    a = _test_outputs(course, "ps5_camera", holder(expected, "swapped_principal_point"))
    b = _test_outputs(course, "ps5_camera", holder(expected, "centre_W_over_2"))
    call_a = a["ps5_sensor_calibration"].split(" returned ")[0]
    call_b = b["ps5_sensor_calibration"].split(" returned ")[0]
    assert "calibration_from_sensor(f_mm=" in call_a and call_a != call_b


def test_feedback_html_names_the_mistake(graded_course):
    course, state = graded_course
    student = holder(state["expected"][FEEDBACK_ASSIGNMENT], FEEDBACK_MISTAKE)
    html = (course / "feedback" / student / FEEDBACK_ASSIGNMENT
            / f"{FEEDBACK_ASSIGNMENT}.html").read_text(encoding="utf-8")
    assert "centre_W_over_2" in html and "(W - 1) / 2" in html


def test_release_ships_the_self_check_and_no_reference(graded_course):
    course, _ = graded_course
    for assignment in ASSIGNMENTS:
        folder = course / "release" / assignment
        assert sorted(p.name for p in folder.iterdir()) == sorted(
            [f"{assignment}.ipynb", "nbgrader_config.py", "selfcheck.json", "selfcheck.py"])
        for name in ("selfcheck.py", "selfcheck.json"):
            text = (folder / name).read_text(encoding="utf-8")
            assert "projective_camera" not in text and "import coursecheck" not in text


def test_self_check_fails_before_hand_in_and_names_the_mistake(graded_course):
    """In a graded mistake notebook, the self-check cell before a broken part printed its
    failure with the mistake's name without raising, and the hidden test cell after it ran."""
    course, state = graded_course
    assignment = "ps1_homogeneous"
    student = holder(state["expected"][assignment], "divide_by_last")
    path = course / "autograded" / student / assignment / f"{assignment}.ipynb"
    nb = nbformat.read(path, as_version=4)
    ids = [c.metadata.get("nbgrader", {}).get("grade_id") for c in nb.cells]
    cell = nb.cells[ids.index("ps1_projectively_equal_selfcheck")]
    assert not [o for o in cell.outputs if o.output_type == "error"]  # Run All goes on
    text = "".join(o.get("text", "") for o in cell.outputs if o.output_type == "stream")
    assert text.startswith("Self-check failed: ps1_projectively_equal")
    assert "(divide_by_last)" in text and "#sec-projective-equality" in text
    assert "Traceback" not in text
    got = state["scores"][f"{assignment}/{student}/ps1_projectively_equal"]
    assert got == pytest.approx(state["expected"][assignment][student]["parts"][
        "ps1_projectively_equal"]) and got > 0


def test_validate_shows_the_self_check_message(tmp_path, tool_env):
    """``nbgrader validate`` on a notebook with a wrong answer lists the failing summary cell
    with the failing part: the named mistake and the book link, no traceback."""
    folder = tmp_path / "ps1_homogeneous"
    shutil.copytree(ROOT / "exercises" / "source" / "ps1_homogeneous", folder)
    path = folder / "ps1_homogeneous.ipynb"
    nb = nbformat.read(path, as_version=4)
    for cell in nb.cells:
        if cell.metadata.get("nbgrader", {}).get("grade_id") == "are_projectively_equal_code":
            cell.source = ("def are_projectively_equal(a, b):\n"
                           "    return bool(np.allclose(a / a[-1], b / b[-1]))")
    nbformat.write(nb, path)
    out = subprocess.run(["nbgrader", "validate", str(path)], capture_output=True, text=True,
                         cwd=folder, env=dict(tool_env), timeout=600)
    text = out.stdout + out.stderr
    assert "Self-check failed: summary" in text and "ps1_projectively_equal: fail" in text, text
    assert "(divide_by_last)" in text and "#sec-projective-equality" in text
