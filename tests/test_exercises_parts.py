"""The parts registry as a whole: every assignment's parts and their notebook, credit that
cannot be guessed, and a model that matches the notebooks' solutions."""

from __future__ import annotations

import ast

import numpy as np
import pytest
import sympy as sp
from coursecheck import kernel, scoring, seeding
from coursecheck.parts import ASSIGNMENTS, PARTS, notebook_of
from exercises_class import solution_cells

STUDENTS = ("alice", "bob", "instructor", "mistake-plus_RC")


def _first_argument(*args, **kwargs):
    return args[0]


#: Answers that know nothing: each must earn 0 on every part.
TRIVIAL = {
    "constant True": lambda *a, **k: True,
    "constant False": lambda *a, **k: False,
    "zeros like the first argument": lambda *a, **k: np.zeros_like(a[0]),
    "zero": lambda *a, **k: 0.0,
    "the first argument": _first_argument,
}
TRIVIAL_SYMPY = {"zero": sp.Integer(0), "one": sp.Integer(1)}


@pytest.mark.parametrize("pid", sorted(PARTS))
def test_trivial_answers_earn_nothing(pid):
    part = PARTS[pid]
    answers = TRIVIAL_SYMPY if part.kind == "sympy" else TRIVIAL
    for student in STUDENTS:
        seed = seeding.seed_for(student, part.assignment, pid)
        cases = scoring.cases_for(pid, seed)
        for what, answer in answers.items():
            result = scoring.score_cases(pid, cases, kernel.evaluate(answer, cases))
            assert result.fraction == 0.0, (pid, student, what, result.passed, result.total)


@pytest.mark.parametrize("pid", sorted(p for p in PARTS if PARTS[p].credit == "balanced"))
def test_yes_no_parts_are_balanced_and_cannot_be_guessed(pid):
    part = PARTS[pid]
    for student in STUDENTS:
        seed = seeding.seed_for(student, part.assignment, pid)
        cases = scoring.cases_for(pid, seed)
        truth = [e["value"] for e in scoring.expected_for(pid, cases)]
        assert sorted(set(truth)) == [0.0, 1.0] and truth.count(1.0) == truth.count(0.0)
        # an answer right on all the true cases and half the false ones: half the credit
        half, seen = [], 0
        for value in truth:
            seen += value == 0.0
            half.append({"value": 1.0 if value == 1.0 or seen % 2 else 0.0})
        result = scoring.score_cases(pid, cases, half)
        assert result.fraction == pytest.approx(0.5), (pid, student)
        assert "yes/no part" in scoring.format_feedback(result)


def test_every_part_that_answers_yes_or_no_has_balanced_credit():
    for pid, part in PARTS.items():
        seed = seeding.seed_for("alice", part.assignment, pid)
        values = [e.get("value") for e in scoring.expected_for(pid, scoring.cases_for(pid, seed))]
        boolean = all(isinstance(v, float) and v in (0.0, 1.0) for v in values)
        assert boolean == (part.credit == "balanced"), pid


def test_allclose_with_the_identity_earns_nothing_on_is_rotation():
    def guess(R):  # passes the notebook's visible tests
        return bool(np.allclose(R, np.eye(3)))

    for student in STUDENTS:
        seed = seeding.seed_for(student, "ps3_rotations_extrinsics", "ps3_is_rotation")
        results = kernel.evaluate(guess, scoring.cases_for("ps3_is_rotation", seed))
        assert scoring.score("ps3_is_rotation", seed, results).fraction == 0.0


def test_one_parts_module_per_authoring_file():
    import pkgutil

    from coursecheck import parts
    from coursecheck.parts import AUTHORING

    modules = {m.name for m in pkgutil.iter_modules(parts.__path__) if m.name[0] != "_"}
    assert modules == set(ASSIGNMENTS) == {p.stem for p in AUTHORING.glob("*.md")}
    assert list(ASSIGNMENTS) == sorted(ASSIGNMENTS)


def test_other_attempts_draw_other_cases():
    for pid, part in PARTS.items():
        first = seeding.seed_for("alice", part.assignment, pid)
        assert seeding.seed_for("alice", part.assignment, pid, attempt=0) == first
        again = seeding.seed_for("alice", part.assignment, pid, attempt=1)
        assert again != first
        assert scoring.cases_for(pid, again) != scoring.cases_for(pid, first), pid
    with pytest.raises(ValueError, match="attempt"):
        seeding.seed_for("alice", "ps1_homogeneous", "ps1_to_homogeneous", attempt=-1)


def test_score_cases_scores_the_cases_that_were_sent():
    pid = "ps4_point_depth"
    cases = scoring.cases_for(pid, 3)[:2]
    expected = scoring.expected_for(pid, cases)
    result = scoring.score_cases(pid, cases, expected)
    assert (result.fraction, result.passed, result.total) == (1.0, 2, 2)
    assert scoring.score(pid, 3, expected).passed == 2  # the seed's cases: the rest missing
    with pytest.raises(TypeError, match="cases must be a list"):
        scoring.score_cases(pid, "junk", [])


def _calls(source: str, functions) -> dict:
    """Notebook function -> the notebook functions its solution calls."""
    out = {}
    try:
        tree = ast.parse(source)
    except SyntaxError:  # a written (markdown) answer
        return out
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef) and node.name in functions:
            out[node.name] = {n.func.id for n in ast.walk(node) if isinstance(n, ast.Call)
                              and isinstance(n.func, ast.Name) and n.func.id in functions}
    return out


@pytest.mark.parametrize("assignment", ASSIGNMENTS)
def test_the_model_calls_what_the_solutions_call(assignment):
    """``Part.uses`` is read from the model; the model must call what the notebook's solution
    cells call, or a mistake would be expected to break the wrong parts."""
    import nbformat
    from coursecheck.parts import AUTHORING

    source = AUTHORING.parent / "source" / assignment / f"{assignment}.ipynb"
    nb = nbformat.read(source, as_version=4)
    # the solution cells, and the locked cells that define notebook functions for the students
    texts = list(solution_cells(nb).values()) + [
        c.source for c in nb.cells if c.cell_type == "code"
        and c.metadata.get("nbgrader", {}).get("locked")
        and not c.metadata.get("nbgrader", {}).get("grade")]
    notebook = notebook_of(assignment)
    functions = set(notebook.functions)
    solved = {}
    for text in texts:
        solved.update(_calls(text, functions))
    assert set(solved) == functions, assignment
    for name in functions:
        modelled = set(notebook.uses(name)) - {name}
        assert modelled == solved[name], (assignment, name, modelled, solved[name])
