"""The assignments as authored: notebooks up to date, metadata consistent with the registry."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import nbformat
import pytest
from coursecheck.parts import ASSIGNMENTS, PARTS, parts_of

ROOT = Path(__file__).resolve().parents[1]
EXERCISES = ROOT / "exercises"


def _build_source():
    spec = importlib.util.spec_from_file_location("build_source", EXERCISES / "build_source.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _source(assignment):
    return nbformat.read(EXERCISES / "source" / assignment / f"{assignment}.ipynb", as_version=4)


def _graded(nb):
    for cell in nb.cells:
        meta = cell.metadata.get("nbgrader", {})
        if meta.get("grade"):
            yield cell, meta


def test_every_assignment_has_authoring_text_and_source():
    for assignment in ASSIGNMENTS:
        assert (EXERCISES / "authoring" / f"{assignment}.md").exists()
        assert (EXERCISES / "source" / assignment / f"{assignment}.ipynb").exists()


def test_source_notebooks_are_up_to_date_with_the_markdown():
    build = _build_source()
    for assignment in ASSIGNMENTS:
        text = build.build(assignment)
        path = EXERCISES / "source" / assignment / f"{assignment}.ipynb"
        assert path.read_text(encoding="utf-8") == text, (
            f"{path} is stale: run python exercises/build_source.py")


def test_at_least_7_assignments_and_45_autograded_parts_and_points_add_up():
    total_parts = 0
    for assignment in ASSIGNMENTS:
        nb = _source(assignment)
        auto = {m["grade_id"]: float(m["points"]) for c, m in _graded(nb)
                if c.cell_type == "code" and not m["solution"]}
        manual = {m["grade_id"]: float(m["points"]) for c, m in _graded(nb)
                  if c.cell_type == "markdown" and m["solution"]}
        assert len(auto) >= 5, assignment
        assert manual, f"{assignment} has no written answer"
        assert set(auto) == set(parts_of(assignment)), assignment
        # the points of the assignment are exactly its cells' points
        all_points = sum(float(m["points"]) for _, m in _graded(nb))
        assert all_points == pytest.approx(sum(auto.values()) + sum(manual.values()))
        assert all(p > 0 for p in auto.values())
        total_parts += len(auto)
    assert len(ASSIGNMENTS) >= 7
    assert total_parts >= 45
    assert total_parts == len(PARTS)


def test_check_calls_match_grade_id_and_points():
    build = _build_source()
    for assignment in ASSIGNMENTS:
        for cell, meta in _graded(_source(assignment)):
            if cell.cell_type != "code":
                continue
            calls = build.check_calls(cell.source)
            assert calls == [(meta["grade_id"], pytest.approx(float(meta["points"])))], (
                assignment, meta["grade_id"], calls)
            # the check call is the cell's last expression
            assert cell.source.rstrip().endswith("### END HIDDEN TESTS")
            last = cell.source.split("### BEGIN HIDDEN TESTS")[1].strip().splitlines()[-2]
            assert last.startswith("check(")


def test_an_answer_not_passed_by_its_name_is_refused():
    """check(part, lambda ...) passes stock nbgrader but the hardened grader calls by name."""
    build = _build_source()
    assignment = "ps5_camera"
    nb = nbformat.read(EXERCISES / "source" / assignment / f"{assignment}.ipynb", 4)
    cell = next(c for c, m in _graded(nb) if m["grade_id"] == "ps5_decompose_K")
    name = PARTS["ps5_decompose_K"].call
    assert f'check("ps5_decompose_K", {name}, ' in cell.source
    build.validate(nb, assignment)  # as authored: accepted
    cell.source = cell.source.replace(f'check("ps5_decompose_K", {name}, ',
                                      'check("ps5_decompose_K", lambda P: decompose(P)[0], ')
    with pytest.raises(build.AuthoringError, match=f"by its name, '{name}'"):
        build.validate(nb, assignment)


def test_schema_v3_and_unique_grade_ids():
    for assignment in ASSIGNMENTS:
        ids = []
        for cell in _source(assignment).cells:
            meta = cell.metadata.get("nbgrader")
            if meta is None:
                continue
            assert meta["schema_version"] == 3
            assert {"grade", "grade_id", "locked", "solution"} <= set(meta)
            ids.append(meta["grade_id"])
        assert len(ids) == len(set(ids)), assignment


def test_no_expected_answers_or_reference_library_in_student_parts():
    for assignment in ASSIGNMENTS:
        for cell in _source(assignment).cells:
            meta = cell.metadata.get("nbgrader", {})
            text = cell.source
            visible = text.split("### BEGIN HIDDEN TESTS")[0]
            # neither the solutions nor the visible tests may lean on the reference library
            assert "projective_camera" not in visible or cell.cell_type == "markdown", (
                assignment, meta.get("grade_id"))
            assert "coursecheck" not in visible, (assignment, meta.get("grade_id"))
            if "### BEGIN HIDDEN TESTS" in text:
                hidden = text.split("### BEGIN HIDDEN TESTS")[1]
                body = [ln.strip() for ln in hidden.splitlines()
                        if ln.strip() and not ln.strip().startswith("#")]
                assert body[0] == "from coursecheck import check"
                assert len(body) == 2 and re.match(r"check\(\"[A-Za-z0-9_]+\", ", body[1])


def test_intro_says_solutions_must_be_own():
    for assignment in ASSIGNMENTS:
        intro = _source(assignment).cells[0].source
        assert "must be your own" in intro and "projective_camera" in intro


def test_parts_are_named_after_their_assignment():
    for pid, part in PARTS.items():
        assert part.assignment in ASSIGNMENTS
        assert pid.split("_")[0] == part.assignment.split("_")[0]
        assert part.kind in ("function", "sympy")
