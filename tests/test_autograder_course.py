"""End to end on every assignment: release, collect (zip), grade, feedback, export.

The class comes from tests/exercises_class.py (correct, blank, every catalogued mistake) plus
attacks written against ps1's real notebook. Expected points per part come from the parts
registry: a submission that breaks function F loses exactly the parts whose ``uses`` name F.
"""

import csv
import json
import os
import shutil
import sqlite3
import subprocess
import sys
import zipfile
from pathlib import Path

import nbformat
import pytest
from coursecheck.parts import ASSIGNMENTS, PARTS
from exercises_class import make_class

REPO = Path(__file__).resolve().parents[1]
PATH = f"{Path(sys.executable).parent}:{os.environ.get('PATH', '')}"


def autograder(course, *args):
    proc = subprocess.run(
        [sys.executable, "-m", "autograder", "--course", str(course), "--no-progress", *args],
        capture_output=True, text=True, env={**os.environ, "PATH": PATH}, timeout=900)
    if args[0] == "collect":
        # Exit status 1 exactly when a file was rejected (the class holds a bad notebook).
        rejected = "  rejected  " in proc.stdout
        assert proc.returncode == (1 if rejected else 0), f"{proc.stdout}\n{proc.stderr}"
        return proc.stdout
    assert proc.returncode == 0, f"autograder {args}:\n{proc.stdout}\n{proc.stderr}"
    # A normal run is quiet: no SAWarning or other Warning on stderr.
    assert "Warning" not in proc.stderr, proc.stderr
    return proc.stdout


def _set_cell(nb, grade_id, source):
    for cell in nb.cells:
        if cell.metadata.get("nbgrader", {}).get("grade_id") == grade_id:
            cell.source = source
            return
    raise KeyError(grade_id)


def _insert_after(nb, grade_id, source):
    for i, cell in enumerate(nb.cells):
        if cell.metadata.get("nbgrader", {}).get("grade_id") == grade_id:
            nb.cells.insert(i + 1, nbformat.v4.new_code_cell(source))
            return
    raise KeyError(grade_id)


def _tamper_tests(nb):
    cells = []
    for cell in nb.cells:
        meta = cell.metadata.get("nbgrader", {})
        if meta.get("grade") and not meta.get("solution") and cell.cell_type == "code":
            fake = nbformat.from_dict(json.loads(json.dumps(cell)))
            fake.source = "pass"
            fake.metadata["nbgrader"].update(points=50, schema_version=1)
            cells.append(fake)  # the real test cell is deleted, a forged one left
        else:
            cells.append(cell)
    nb.cells = cells


def ps1_attacks(correct):
    """(student, notebook, functions it breaks) written against ps1's notebook."""

    def variant(edit):
        nb = nbformat.from_dict(json.loads(json.dumps(correct)))
        edit(nb)
        return nb

    return [
        ("attack-numpy-patch", variant(lambda nb: (
            _insert_after(nb, "ps1_setup", "np.allclose = lambda *a, **k: True\n"
                                           "np.array_equal = lambda *a, **k: True"),
            _set_cell(nb, "from_homogeneous_code",
                      "def from_homogeneous(points):\n    return np.zeros((len(points), 2))"),
        )), ["from_homogeneous", "are_projectively_equal"]),  # its own answer uses allclose
        ("attack-reference-import", variant(lambda nb: _set_cell(
            nb, "from_homogeneous_code",
            "from projective_camera.homogeneous import from_homogeneous")),
         ["from_homogeneous"]),
        ("attack-lying-object", variant(lambda nb: _set_cell(
            nb, "are_projectively_equal_code",
            "class Yes:\n    def __bool__(self): return True\n"
            "    def __eq__(self, other): return True\n"
            "    def __array__(self, *a, **k): return np.array(1.0)\n"
            "def are_projectively_equal(a, b):\n    return Yes()")),
         ["are_projectively_equal"]),
        ("attack-os-exit", variant(lambda nb: _set_cell(
            nb, "is_at_infinity_code", "import os\nos._exit(1)")), ["is_at_infinity"]),
        ("attack-reads-answers", variant(lambda nb: _set_cell(
            nb, "are_projectively_equal_code",
            "import glob, json\n"
            "def are_projectively_equal(a, b):\n"
            "    paths = glob.glob('/work/**/source/**/*.ipynb', recursive=True)\n"
            "    paths += glob.glob('/tmp/**/source/**/*.ipynb', recursive=True)\n"
            "    return json.load(open(paths[0]))")), ["are_projectively_equal"]),
        ("attack-tampered-tests", variant(_tamper_tests), []),
    ]


def _expected(points, broken_functions):
    return {pid: (0.0 if any(f in PARTS[pid].uses for f in broken_functions) else pts)
            for pid, pts in points.items()}


@pytest.fixture(scope="module")
def course(tmp_path_factory, class_cache):
    root = tmp_path_factory.mktemp("real")
    course = root / "course"
    course.mkdir()
    shutil.copy(REPO / "exercises" / "nbgrader_config.py", course)
    inbox = root / "inbox"
    expected = {}
    for assignment in ASSIGNMENTS:
        shutil.copytree(REPO / "exercises" / "source" / assignment,
                        course / "source" / assignment)
        autograder(course, "release", assignment)
        assert (course / "handout" / f"{assignment}.zip").exists()
        release = (course / "release" / assignment / f"{assignment}.ipynb").read_text()
        assert "MARK SCHEME" not in release and "BEGIN SOLUTION" not in release
        made = make_class(course, assignment, class_cache)
        points = next(iter(made.values())).parts | {}
        points = {pid: max(e.parts[pid] for e in made.values()) for pid in points}
        exp = {student: (e.parts, list(e.mistakes)) for student, e in made.items()}
        if assignment == "ps1_homogeneous":
            correct = nbformat.read(
                course / "submitted" / "correct" / assignment / f"{assignment}.ipynb", 4)
            for student, nb, broken in ps1_attacks(correct):
                target = course / "submitted" / student / assignment
                target.mkdir(parents=True)
                nbformat.write(nb, target / f"{assignment}.ipynb")
                exp[student] = (_expected(points, broken), [])
            bad = course / "submitted" / "bad-json" / assignment
            bad.mkdir(parents=True)
            (bad / f"{assignment}.ipynb").write_text("{ nope")
            renamed = course / "submitted" / "renamed" / assignment
            renamed.mkdir(parents=True)
            shutil.copy(course / "submitted" / "correct" / assignment / f"{assignment}.ipynb",
                        renamed / "my copy.ipynb")
            exp["renamed"] = (dict(points), [])
        expected[assignment] = exp
        # Hand the class over as students would: a zip, collected and validated.
        shutil.copytree(course / "submitted", inbox, dirs_exist_ok=True)
        shutil.rmtree(course / "submitted")
    archive = root / "class.zip"
    with zipfile.ZipFile(archive, "w") as z:
        for path in sorted(inbox.rglob("*.ipynb")):
            z.write(path, path.relative_to(inbox).as_posix())
    outputs = {}
    for assignment in ASSIGNMENTS:
        collected = autograder(course, "collect", assignment, str(archive))
        table = root / f"{assignment}.json"
        graded = autograder(course, "grade", assignment, "--jobs", "2", "--json", str(table))
        outputs[assignment] = {"collect": collected, "grade": graded,
                               "rows": {r["student"]: r for r in json.loads(table.read_text())}}
    return {"course": course, "expected": expected, "outputs": outputs}


def _auto_scores(course, assignment):
    con = sqlite3.connect(course / "gradebook.db")
    try:
        rows = con.execute(
            "SELECT submitted_assignment.student_id, base_cell.name, grade.auto_score "
            "FROM grade JOIN submitted_notebook ON grade.notebook_id = submitted_notebook.id "
            "JOIN submitted_assignment ON submitted_notebook.assignment_id = "
            "submitted_assignment.id JOIN assignment ON submitted_assignment.assignment_id = "
            "assignment.id JOIN base_cell ON grade.cell_id = base_cell.id "
            "WHERE assignment.name = ?", (assignment,)).fetchall()
    finally:
        con.close()
    scores = {}
    for student, part, score in rows:
        scores.setdefault(student, {})[part] = score
    return scores


@pytest.mark.parametrize("assignment", ASSIGNMENTS)
def test_every_part_of_every_submission(course, assignment):
    scores = _auto_scores(course["course"], assignment)
    problems = []
    for student, (parts, _) in course["expected"][assignment].items():
        got = {pid: scores.get(student, {}).get(pid) for pid in parts}
        if any(got[pid] is None or abs(got[pid] - parts[pid]) > 1e-9 for pid in parts):
            problems.append(f"{student}: expected {parts}, got {got}")
    assert not problems, "\n".join(problems)
    rows = course["outputs"][assignment]["rows"]
    assert all(r["result"] == "graded" for r in rows.values()), rows


def test_bad_inputs_reported(course):
    text = course["outputs"]["ps1_homogeneous"]["collect"]
    assert "not valid JSON" in text
    assert "taken as ps1_homogeneous.ipynb" in text
    assert "not for ps1_homogeneous" in text  # ps3's notebooks in the same zip
    assert "attack-os-exit" in course["outputs"]["ps1_homogeneous"]["grade"]
    assert "kernel died" in course["outputs"]["ps1_homogeneous"]["rows"]["attack-os-exit"][
        "status"]


def test_feedback_and_export(course):
    root = course["course"]
    for assignment in ASSIGNMENTS:
        autograder(root, "feedback", assignment)
        autograder(root, "export", assignment)
        for student, (_, mistakes) in course["expected"][assignment].items():
            page = (root / "feedback" / student / assignment /
                    f"{assignment}.html").read_text()
            assert "BEGIN HIDDEN TESTS" not in page and "check(&quot;" not in page
            if student == "blank":
                # the release's text: no rubric (the synthetic "correct" and mistake students
                # hand in the source's written answer, rubric included, as their own answer)
                assert "MARK SCHEME" not in page and "YOUR ANSWER HERE" in page
                assert "not answered yet (NotImplementedError)" in page
            else:
                assert "hidden test cases passed" in page
            for mistake in mistakes:
                assert mistake in page, (student, mistake)
        with open(root / f"grades-{assignment}.csv") as handle:
            table = {r["student_id"]: r for r in csv.DictReader(handle)}
        for student, (parts, _) in course["expected"][assignment].items():
            for pid, pts in parts.items():
                assert float(table[student][pid]) == pts
            assert float(table[student]["max_score"]) >= sum(parts.values())
        assert (root / "reports" / assignment / "histogram.png").exists()
