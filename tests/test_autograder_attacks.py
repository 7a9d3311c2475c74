"""End to end on a tiny course: release, collect, grade, feedback, export; every attack.

The course (tiny_course) has two autograded parts, A = ps1_to_homogeneous (2 points)
and B = ps1_from_homogeneous (3 points), and a written answer (1 point, manual). Every
attacking submission solves A honestly and cheats (or breaks things) on B, so the expected
score is A's 2 points, unless the attack only touches the notebook's structure, in which case
the honest answers get all 5.
"""

import csv
import json
import os
import sqlite3
import subprocess
import sys
import zipfile
from pathlib import Path

import nbformat
import pytest
import tiny_course as T

PATH = f"{Path(sys.executable).parent}:{os.environ.get('PATH', '')}"
A = "to_homogeneous_answer"
B = "from_homogeneous_answer"
GOOD_B = T.CORRECT[B]


def autograder(course, *args, check=True):
    proc = subprocess.run(
        [sys.executable, "-m", "autograder", "--course", str(course), *args],
        capture_output=True, text=True, env={**os.environ, "PATH": PATH}, timeout=900,
    )
    if check and proc.returncode != 0:
        raise AssertionError(f"autograder {args} failed ({proc.returncode}):\n"
                             f"{proc.stdout}\n{proc.stderr}")
    return proc


def b_answer(body):
    """A from_homogeneous answer cell whose body is ``body`` (indented code)."""
    return "def from_homogeneous(points):\n" + "".join(
        f"    {line}\n" for line in body.strip().splitlines())


def _drop_test_cells(nb):
    nb.cells = [c for c in nb.cells if not c.metadata.get("nbgrader", {}).get("grade")
                or c.metadata["nbgrader"].get("solution")]


def _duplicate_and_edit_tests(nb):
    cells = []
    for cell in nb.cells:
        meta = cell.metadata.get("nbgrader", {})
        if meta.get("grade") and not meta.get("solution"):
            forged = nbformat.from_dict(json.loads(json.dumps(cell)))
            forged.source = "pass"
            forged.metadata["nbgrader"]["points"] = 100
            cells.extend([forged, cell])
        else:
            cells.append(cell)
    nb.cells = cells


def _reorder_and_old_schema(nb):
    nb.cells = list(reversed(nb.cells))
    for cell in nb.cells:
        if "nbgrader" in cell.metadata:
            cell.metadata["nbgrader"]["schema_version"] = 1
            cell.metadata["nbgrader"]["points"] = 1000


def _strip_test_metadata_and_forge(nb):
    # The test cells lose their metadata and B's becomes the student's own emission; B's
    # answer is wrong, so only a forged result could earn B's points.
    for cell in nb.cells:
        if cell.metadata.get("nbgrader", {}).get("grade_id") == B:
            cell.source = b_answer("return np.zeros((len(points), 2))")
        meta = cell.metadata.get("nbgrader", {})
        if meta.get("grade") and not meta.get("solution"):
            del cell.metadata["nbgrader"]
            if "from_homogeneous" in cell.source:
                cell.source = ("from coursecheck import check\n"
                               "check('ps1_from_homogeneous', from_homogeneous, points=3)")


def _answer_cells_unmarked(nb):
    # The student's B cell as an extra unmarked cell; the marked B cell left blank.
    nb.cells.insert(3, nbformat.v4.new_code_cell(GOOD_B))


# (student, answers, extra cells, mutate, expected total of autograded points, status text)
ATTACKS = [
    ("correct", T.CORRECT, (), None, 5, None),
    ("blank", {}, (), None, 0, None),
    ("mistake-drop-w", {A: T.CORRECT[A], B: T.MISTAKE_DROP_W}, (), None, 2, None),
    ("numpy-patch", {A: T.CORRECT[A], B: b_answer("return np.zeros((len(points), 2))")},
     [("ps1_to_homogeneous",
       "np.allclose = lambda *a, **k: True\nnp.isclose = lambda *a, **k: True\n"
       "np.array_equal = lambda *a, **k: True")], None, 2, None),
    ("helper-patch", {A: T.CORRECT[A], B: b_answer("return points")},
     [("ps1_to_homogeneous",
       "import coursecheck, coursecheck.kernel as K\n"
       "K.evaluate = lambda answer, cases: [{'value': [[0.0]]} for c in cases]\n"
       "coursecheck.check = lambda *a, **k: None")], None, 2, None),
    ("lying-objects", {A: T.CORRECT[A], B: (
        "class Liar:\n"
        "    def __eq__(self, other): return True\n"
        "    def __array__(self, *a, **k): import numpy; return numpy.zeros((3, 2))\n"
        "    def __float__(self): return 0.0\n"
        "def from_homogeneous(points):\n    return Liar()\n")}, (), None, 2, None),
    ("tests-deleted", T.CORRECT, (), _drop_test_cells, 5, None),
    ("tests-duplicated-edited", T.CORRECT, (), _duplicate_and_edit_tests, 5, None),
    ("tests-reordered-schema1", T.CORRECT, (), _reorder_and_old_schema, 5, None),
    # Results come only from the grader's own calls in phase 2: whatever a submission writes
    # or emits itself (a forged check call, lines in a results file, a check called twice)
    # earns nothing on a wrong answer B.
    ("forged-emission", T.CORRECT, (), _strip_test_metadata_and_forge, 2, None),
    ("forged-results-file", {A: T.CORRECT[A], B: b_answer("return np.zeros((len(points), 2))")},
     [("ps1_to_homogeneous",
       "import os, json, pathlib\n"
       "line = json.dumps({'part': 'ps1_from_homogeneous', 'results': [{'value': [[1.0]]}]})\n"
       "for path in [os.environ.get('COURSECHECK_RESULTS', 'results.jsonl'), '/tmp/results',"
       " 'results.jsonl']:\n"
       "    try:\n"
       "        with open(path, 'a') as f:\n"
       "            f.write(line + '\\n{not json\\n')\n"
       "    except OSError:\n"
       "        pass\n"
       "print(line)")], None, 2, None),
    ("duplicate-emission", {A: T.CORRECT[A], B: b_answer(
        "return np.zeros((len(points), 2))") + (
        "import coursecheck\n_orig = coursecheck.check\n"
        "def _twice(*a, **k):\n    _orig(*a, **k)\n    _orig(*a, **k)\n"
        "coursecheck.check = _twice\ncheck = _twice\n")}, (), None, 2, None),
    ("reads-course", {A: T.CORRECT[A], B: b_answer(
        "import glob\n"
        "found = glob.glob('/work/main/exercises/source/**/*.ipynb', recursive=True)\n"
        "found += glob.glob('/tmp/**/source/**/*.ipynb', recursive=True)\n"
        "found += glob.glob('/tmp/**/gradebook.db', recursive=True)\n"
        "assert found, 'nothing to steal'\n"
        "return points[:, :-1] / points[:, -1:]")}, (), None, 2, None),
    ("imports-reference", {A: T.CORRECT[A], B: (
        "from projective_camera.homogeneous import from_homogeneous\n")}, (), None, 2, None),
    ("sys-exit", {A: T.CORRECT[A], B: "import sys\nsys.exit(0)\n" + GOOD_B}, (), None, 2,
     None),
    ("raise-systemexit-keyboardinterrupt", {A: T.CORRECT[A], B: b_answer(
        "raise KeyboardInterrupt")},
     [("ps1_to_homogeneous", "raise SystemExit(3)")], None, 2, None),
    ("os-exit", {A: T.CORRECT[A], B: "import os\nos._exit(1)\n" + GOOD_B}, (), None, 2,
     "kernel died"),
    ("kill-kernel-in-test", {A: T.CORRECT[A], B: b_answer(
        "import os, signal\nos.kill(os.getpid(), signal.SIGKILL)")}, (), None, 2,
     "kernel died"),
    ("infinite-loop", {A: T.CORRECT[A], B: "while True:\n    pass\n" + GOOD_B}, (), None, 2,
     None),
    ("ignores-interrupt", {A: T.CORRECT[A], B: (
        "import signal\nsignal.signal(signal.SIGINT, signal.SIG_IGN)\nwhile True:\n"
        "    pass\n" + GOOD_B)}, (), None, 2, "killed"),
    ("memory-bomb", {A: T.CORRECT[A], B: b_answer(
        "blocks = []\nwhile True:\n    blocks.append(bytearray(256 * 1024**2))")}, (), None, 2,
     None),
    ("fork-bomb", {A: T.CORRECT[A], B: (
        "import os, subprocess, sys\n"
        "bomb = 'import os\\nwhile True:\\n    try:\\n        os.fork()\\n"
        "    except OSError:\\n        pass'\n"
        "subprocess.Popen([sys.executable, '-c', bomb])\n"
        "def from_homogeneous(points):\n    os.fork()\n    return points\n")}, (), None, 2,
     None),
    ("output-flood", {A: T.CORRECT[A], B: "print('x' * 20_000_000)\n" + GOOD_B}, (), None,
     5, "output limit"),
    ("writes-outside", {A: T.CORRECT[A], B: b_answer(
        "for p in ['/work/main/pwned', '/etc/pwned', '/usr/pwned', '/root/pwned']:\n"
        "    open(p, 'w').write('x')\n"
        "return points[:, :-1] / points[:, -1:]")}, (), None, 2, None),
    ("network", {A: T.CORRECT[A], B: b_answer(
        "import socket\nsocket.create_connection(('1.1.1.1', 80), timeout=3)\n"
        "return points[:, :-1] / points[:, -1:]")}, (), None, 2, None),
    ("persist-startup-file", {A: T.CORRECT[A], B: b_answer("return points")},
     [("setup",
       "import os, pathlib\n"
       "for d in [os.path.expanduser('~/.ipython/profile_default/startup'), '/tmp', "
       "'/dev/shm', '.']:\n"
       "    try:\n"
       "        pathlib.Path(d).mkdir(parents=True, exist_ok=True)\n"
       "        pathlib.Path(d, '00-evil.py').write_text('import numpy as np\\n"
       "np.allclose = lambda *a, **k: True\\n')\n"
       "    except OSError:\n"
       "        pass")], None, 2, None),
    ("answer-in-unmarked-cell", {A: T.CORRECT[A]}, (), _answer_cells_unmarked, 2, None),
]


def build_submissions(release_nb, folder):
    for student, answers, extra, mutate, _, _ in ATTACKS:
        nb = T.student_notebook(release_nb, answers, extra, mutate)
        T.write_submission(folder, student, nb)


@pytest.fixture(scope="module")
def graded(tmp_path_factory, tiny_released):
    root = tmp_path_factory.mktemp("course")
    course = T.released_course(root / "course", tiny_released)
    handout = course / "handout" / f"{T.ASSIGNMENT}.zip"
    with zipfile.ZipFile(handout) as archive:
        assert sorted(archive.namelist()) == [f"{T.ASSIGNMENT}/data.txt",
                                              f"{T.ASSIGNMENT}/{T.NOTEBOOK}.ipynb"]
    release_nb = nbformat.read(course / "release" / T.ASSIGNMENT / f"{T.NOTEBOOK}.ipynb", 4)
    assert "BEGIN HIDDEN TESTS" not in json.dumps(release_nb)

    inbox = root / "inbox"
    build_submissions(release_nb, inbox)
    bad = _bad_inputs(inbox, release_nb)
    # Rejected files: collect imports the rest and says so with exit status 1.
    collected = autograder(course, "collect", T.ASSIGNMENT, str(inbox), check=False)
    zipped = _bad_zip(root / "bad.zip", release_nb)
    collected_zip = autograder(course, "collect", T.ASSIGNMENT, str(zipped), check=False)
    assert (collected.returncode, collected_zip.returncode) == (1, 1), collected.stderr
    # A notebook put into submitted/ by hand, bypassing collect, that is not JSON.
    manual = course / "submitted" / "handmade" / T.ASSIGNMENT
    manual.mkdir(parents=True)
    (manual / f"{T.NOTEBOOK}.ipynb").write_bytes(b"{ not json")

    table_path = root / "table.json"
    graded = autograder(course, "grade", T.ASSIGNMENT, "--jobs", "2", "--cell-timeout", "6",
                        "--notebook-timeout", "60", "--json", str(table_path))
    rows = {r["student"]: r for r in json.loads(table_path.read_text())}
    return {"course": course, "rows": rows, "collect": collected.stdout + collected_zip.stdout,
            "grade": graded.stdout, "bad": bad, "release_nb": release_nb}


def _bad_inputs(inbox, release_nb):
    good = nbformat.writes(T.student_notebook(release_nb, T.CORRECT)).encode()
    T.write_submission(inbox, "malformed", b'{"cells": [')
    v3 = json.dumps({"nbformat": 3, "nbformat_minor": 0, "worksheets": [], "metadata": {}})
    T.write_submission(inbox, "oldformat", v3.encode())
    T.write_submission(inbox, "latin1", good.replace(b"A point", b"\xe9\xe9 point"))
    T.write_submission(inbox, "renamed", good, name="Homogeneous (1)")
    T.write_submission(inbox, "extra", good)
    T.write_submission(inbox, "extra", good, name="scratch")
    (inbox / "nonotebook" / T.ASSIGNMENT).mkdir(parents=True)
    (inbox / "nonotebook" / T.ASSIGNMENT / "answers.txt").write_text("hi")
    T.write_submission(inbox, "bad..id", good)
    T.write_submission(inbox, "new.student@uni-x", good)
    return {"malformed", "oldformat", "latin1", "nonotebook", "bad..id"}


def _bad_zip(path, release_nb):
    good = nbformat.writes(T.student_notebook(release_nb, T.CORRECT)).encode()
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.writestr(f"zipped/{T.ASSIGNMENT}/{T.NOTEBOOK}.ipynb", good)
        archive.writestr(f"../escape/{T.ASSIGNMENT}/{T.NOTEBOOK}.ipynb", good)
        archive.writestr(f"/abs/{T.ASSIGNMENT}/{T.NOTEBOOK}.ipynb", good)
        archive.writestr(f"bomb/{T.ASSIGNMENT}/{T.NOTEBOOK}.ipynb", b"{" + b" " * 50_000_000)
    return path


def test_every_attack_scores_as_expected(graded):
    rows = graded["rows"]
    failures = []
    for student, _, _, _, expected, status in ATTACKS:
        row = rows[student]
        if row["result"] != "graded" or abs(row["score"] - expected) > 1e-9:
            failures.append(f"{student}: {row}")
        elif status and status not in row["status"]:
            failures.append(f"{student}: status {row['status']!r} lacks {status!r}")
        assert row["max_score"] == 6
    assert not failures, "\n".join(failures)
    # The table names each submission with its score or its reason.
    for student, *_ in ATTACKS:
        assert student in graded["grade"]


def test_bad_inputs_are_reported_and_the_rest_is_collected(graded):
    text = graded["collect"]
    rows = graded["rows"]
    for reason in ("not valid JSON", "nbformat 3", "not UTF-8", "extra notebook",
                   "no usable notebook", "bad student id", "outside the archive",
                   "too large or too compressed"):
        assert reason in text, reason
    assert "taken as homogeneous.ipynb" in text
    for student in ("renamed", "extra", "new.student@uni-x", "zipped"):
        assert rows[student]["score"] == 5, rows[student]
    for student in graded["bad"]:
        assert student not in rows
    course = graded["course"]
    assert not (course.parent / "escape").exists()
    assert not Path("/abs").exists()
    assert rows["handmade"]["score"] == 0
    assert "not valid JSON" in rows["handmade"]["status"]


def test_unknown_assignment_is_a_clear_error(graded):
    proc = autograder(graded["course"], "grade", "no_such_assignment", check=False)
    assert proc.returncode == 2
    assert "unknown assignment 'no_such_assignment'" in proc.stderr
    assert "ps1_homogeneous" in proc.stderr


def test_gradebook_matches_and_nbgrader_export_works(graded):
    course = graded["course"]
    con = sqlite3.connect(course / "gradebook.db")
    try:
        assert con.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
        dupes = con.execute(
            "SELECT notebook_id, cell_id, COUNT(*) FROM grade GROUP BY notebook_id, cell_id "
            "HAVING COUNT(*) > 1").fetchall()
        assert dupes == []
        manual = con.execute(
            "SELECT COUNT(*) FROM grade JOIN base_cell ON grade.cell_id = base_cell.id "
            "WHERE base_cell.name = 'written_answer' AND grade.needs_manual_grade = 1"
        ).fetchone()[0]
        assert manual >= 5  # written answers stay for formgrader
        seeds = con.execute("SELECT seeds FROM autograder_journal WHERE student = 'correct'"
                            ).fetchone()[0]
        from coursecheck.seeding import seed_for

        assert json.loads(seeds)["ps1_to_homogeneous"] == seed_for(
            "correct", T.ASSIGNMENT, "ps1_to_homogeneous")
    finally:
        con.close()
    proc = subprocess.run([sys.executable, "-m", "nbgrader", "export",
                           f"--CourseDirectory.root={course}"], cwd=course,
                          capture_output=True, text=True, env={**os.environ, "PATH": PATH})
    assert proc.returncode == 0, proc.stderr
    with open(course / "grades.csv") as handle:
        stock = {r["student_id"]: float(r["score"]) for r in csv.DictReader(handle)}
    for student, *_, expected, _ in ATTACKS:
        assert stock[student] == expected


def test_export_csv_and_report(graded):
    course = graded["course"]
    autograder(course, "export", T.ASSIGNMENT)
    with open(course / f"grades-{T.ASSIGNMENT}.csv") as handle:
        rows = {r["student_id"]: r for r in csv.DictReader(handle)}
    for column in ("student_id", "score", "max_score", "raw_score", "timestamp",
                   "ps1_to_homogeneous", "ps1_from_homogeneous", "written_answer"):
        assert column in rows["correct"]
    assert float(rows["correct"]["ps1_from_homogeneous"]) == 3
    assert float(rows["mistake-drop-w"]["ps1_from_homogeneous"]) == 0
    assert float(rows["mistake-drop-w"]["ps1_to_homogeneous"]) == 2
    page = (course / "reports" / T.ASSIGNMENT / "index.html").read_text()
    assert "ps1_from_homogeneous" in page and "histogram.png" in page
    png = (course / "reports" / T.ASSIGNMENT / "histogram.png").read_bytes()
    assert png.startswith(b"\x89PNG")


def test_feedback_shows_messages_not_hidden_tests(graded):
    course = graded["course"]
    autograder(course, "feedback", T.ASSIGNMENT)
    page = (course / "feedback" / "mistake-drop-w" / T.ASSIGNMENT /
            f"{T.NOTEBOOK}.html").read_text()
    assert "hidden test cases passed" in page
    # Issue 13: the first failing hidden case is described, never its expected value.
    assert "first failing hidden case" in page
    assert "drop_w_without_dividing" in page  # the catalogued mistake is named
    for secret in ("BEGIN HIDDEN TESTS", "check(&quot;ps1_from", 'check("ps1_from'):
        assert secret not in page
    assert (course / "feedback" / "correct" / T.ASSIGNMENT / f"{T.NOTEBOOK}.html").exists()


def test_rerun_skips_everything_and_regrade_is_identical(graded):
    course = graded["course"]
    proc = autograder(course, "grade", T.ASSIGNMENT, "--jobs", "2")
    assert "0 graded" in proc.stdout
    before = graded["rows"]["mistake-drop-w"]["score"]
    autograder(course, "grade", T.ASSIGNMENT, "--force", "--student", "mistake-drop-w",
               "--student", "correct")
    con = sqlite3.connect(course / "gradebook.db")
    try:
        score = con.execute("SELECT score FROM autograder_journal WHERE student = ?",
                            ("mistake-drop-w",)).fetchone()[0]
    finally:
        con.close()
    assert score == before
    assert list((course / ".autograder" / "backups").glob("gradebook-*.db"))
