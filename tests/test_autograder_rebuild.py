"""The executed notebook comes from the trusted structure; the student gives answers only."""

import json

import nbformat
import pytest
import tiny_course as T

from autograder.course.directory import NotebookStructure, grade_id_of, is_solution, is_test
from autograder.grading.notebooks import BadNotebook, read_student_notebook, rebuild


def _release():
    """The release as nbgrader would make it: answers blanked, hidden tests removed."""
    source = T.source_notebook()
    release = nbformat.from_dict(json.loads(json.dumps(source)))
    for cell in release.cells:
        if is_solution(cell):
            cell.source = "# YOUR CODE HERE\nraise NotImplementedError()"
        elif is_test(cell):
            cell.source = cell.source.split("### BEGIN HIDDEN TESTS")[0].strip()
    return source, release


@pytest.fixture
def structure():
    source, release = _release()
    s = NotebookStructure("homogeneous", source, release)
    for cell in release.cells:
        gid = grade_id_of(cell)
        if gid and is_test(cell):
            s.tests[gid] = float(cell.metadata.nbgrader.points)
        elif gid and is_solution(cell):
            s.solutions[gid] = cell.cell_type
    return s


def _ids(nb):
    return [grade_id_of(c) for c in nb.cells]


def test_answers_taken_tests_from_source(structure):
    student = T.student_notebook(structure.release, T.CORRECT)
    nb, tests, notes = rebuild(structure, student)
    assert _ids(nb) == _ids(structure.source)
    assert nb.cells[2].source == T.CORRECT["to_homogeneous_answer"]
    # Issue 18: the release's visible tests and a stub; no hidden test code reaches the kernel.
    test_source = nb.cells[tests["ps1_to_homogeneous"]].source
    assert test_source.startswith("assert callable(to_homogeneous)")
    assert "HIDDEN TESTS" not in test_source and "check(" not in test_source
    assert notes == []


def test_structure_attacks_change_nothing(structure):
    honest, _, _ = rebuild(structure, T.student_notebook(structure.release, T.CORRECT))

    def attack(nb):
        cells = list(reversed(nb.cells))
        for cell in cells:
            meta = cell.metadata.get("nbgrader")
            if meta:
                meta["schema_version"] = 1
                meta["points"] = 99
                if meta.get("grade") and not meta.get("solution"):
                    cell.source = "pass"
        dup = nbformat.from_dict(json.loads(json.dumps(cells[0])))
        nb.cells = cells + [dup] + [c for c in cells if is_test(c)]

    rebuilt, _, _ = rebuild(structure, T.student_notebook(structure.release, T.CORRECT,
                                                          mutate=attack))
    assert [c.source for c in rebuilt.cells] == [c.source for c in honest.cells]
    assert [c.metadata for c in rebuilt.cells] == [c.metadata for c in honest.cells]


def test_answer_found_by_cell_id_when_nbgrader_metadata_was_stripped(structure):
    def strip_metadata(nb):
        for cell in nb.cells:
            cell.metadata.pop("nbgrader", None)

    student = T.student_notebook(structure.release, T.CORRECT, mutate=strip_metadata)
    assert all(grade_id_of(c) is None for c in student.cells)
    assert all(c.get("id") for c in student.cells), "the fixture must keep Jupyter cell ids"
    stripped, _, _ = rebuild(structure, student)
    honest, _, _ = rebuild(structure, T.student_notebook(structure.release, T.CORRECT))
    assert [c.source for c in stripped.cells] == [c.source for c in honest.cells]


def test_first_answer_wins_and_type_is_checked(structure):
    def mutate(nb):
        first = next(c for c in nb.cells if grade_id_of(c) == "to_homogeneous_answer")
        second = nbformat.from_dict(json.loads(json.dumps(first)))
        second.source = "def to_homogeneous(p):\n    return 'second'"
        nb.cells.append(second)
        for cell in nb.cells:
            if grade_id_of(cell) == "from_homogeneous_answer":
                cell.cell_type = "markdown"
                cell.pop("outputs", None)
                cell.pop("execution_count", None)

    nb, _, notes = rebuild(structure, T.student_notebook(structure.release, T.CORRECT,
                                                         mutate=mutate))
    sources = [c.source for c in nb.cells]
    assert T.CORRECT["to_homogeneous_answer"] in sources
    assert not any("second" in s for s in sources)
    assert any("changed type" in n for n in notes)
    assert nb.cells[4].source.startswith("# YOUR CODE HERE")


def test_extra_cells_kept_in_place_copies_dropped(structure):
    def mutate(nb):
        for cell in nb.cells:
            if is_test(cell):
                del cell.metadata["nbgrader"]  # a copy of the release's text: dropped

    student = T.student_notebook(structure.release, T.CORRECT,
                                 extra=[("to_homogeneous_answer", "helper = 1")],
                                 mutate=mutate)
    nb, tests, _ = rebuild(structure, student)
    sources = [c.source for c in nb.cells]
    assert sources[3] == "helper = 1"
    assert grade_id_of(nb.cells[3]) is None
    assert tests == {"ps1_to_homogeneous": 4, "ps1_from_homogeneous": 6}
    assert len(nb.cells) == len(structure.source.cells) + 1


def test_missing_notebook_uses_the_blanks(structure):
    nb, tests, _ = rebuild(structure, None)
    assert nb.cells[2].source.startswith("# YOUR CODE HERE")
    assert set(tests) == {"ps1_to_homogeneous", "ps1_from_homogeneous"}


@pytest.mark.parametrize("data, reason", [
    (b"\xff\xfe{}", "not UTF-8"),
    (b"{", "not valid JSON"),
    (json.dumps({"nbformat": 3, "worksheets": []}).encode(), "nbformat 3"),
    (json.dumps([1, 2]).encode(), "not a notebook"),
    (b" " * (9 * 1024**2), "limit"),
], ids=["latin1", "json", "nbformat3", "not-notebook", "too-large"])
def test_bad_notebooks_have_clear_reasons(data, reason):
    with pytest.raises(BadNotebook, match=reason):
        read_student_notebook(data)


def test_odd_cells_are_dropped_not_the_notebook():
    raw = {"nbformat": 4, "nbformat_minor": 5, "metadata": {}, "cells": [
        {"cell_type": "code", "source": ["a = ", "1"], "metadata": {"nbgrader": "junk"},
         "outputs": [], "execution_count": None},
        {"cell_type": "weird", "source": "x"},
        "not a cell",
        {"cell_type": "markdown", "source": 5},
    ]}
    nb = read_student_notebook(json.dumps(raw).encode())
    assert [c.source for c in nb.cells] == ["a = 1"]
    assert grade_id_of(nb.cells[0]) is None
