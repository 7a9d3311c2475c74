"""A failing cell costs its own part, and every report names the real cause (issues 19.6, 21.5).

One bad cell must not cost the whole set: the cell that loops, raises, hits a limit or kills
the kernel costs the parts whose answers it defines, the other parts earn what their answers
are worth. And the grade table, ``--verbose`` and the feedback page say what happened in the
student's terms ("syntax error at line 4 of cell 3 of 8 (to_homogeneous_answer)", "time limit
of 3 s reached in ..."), as clean text: no terminal escape codes, no bare KeyboardInterrupt.

The slow test grades one class on the small course of :mod:`tiny_course` (part A,
``to_homogeneous``, 2 points, in cell 3 of 8; part B, ``from_homogeneous``, 3 points): every
student breaks A's answer cell in another way and answers B correctly.
"""

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest
import tiny_course as T

from autograder.grading.grade import format_table
from autograder.grading.results import cell_failures, defining_cells, zero_reasons
from autograder.protocol import clean_text

PATH = f"{Path(sys.executable).parent}:{os.environ.get('PATH', '')}"
A, B = "to_homogeneous_answer", "from_homogeneous_answer"
CELL_TIMEOUT = 3
MEMORY_MIB = 1024
# Part A's answer cell as the student counts it: every cell from the top, from 1.
A_CELL = "cell 3 of 8 (to_homogeneous_answer)"
LOOP = "while True:\n    pass\n"
# An escape sequence or what is left of one once the ESC is dropped ("[0;31m").
ESCAPES = re.compile(r"\x1b|\[[0-9;]+m")
UNDEFINED = (f"function to_homogeneous is not defined because its cell, {A_CELL}, failed: "
             "ValueError raised: not done yet")

# student -> (A's answer cell, A's expected points, what the reports must say: the cause, or
# (the table's line, which is cut at 300 characters, and the whole reason in --verbose and the
# feedback))
CLASS = {
    "correct": (T.CORRECT[A], 2, None),
    "syntax-error": (T.CORRECT[A] + "def broken(:\n    pass\n", 0,
                     f"syntax error at line 4 of {A_CELL}"),
    "timeout": (T.CORRECT[A] + "import time\ntime.sleep(600)\n", 0,
                f"time limit of {CELL_TIMEOUT} s reached in {A_CELL}"),
    "infinite-loop": (T.CORRECT[A] + LOOP, 0,
                      f"time limit of {CELL_TIMEOUT} s reached in {A_CELL}"),
    "memory": (T.CORRECT[A] + "blocks = []\nwhile True:\n"
               "    blocks.append(bytearray(64 * 1024**2))\n", 0,
               f"memory limit ({MEMORY_MIB} MiB) reached in {A_CELL}"),
    # Output beyond the limit is cut and said; it costs nothing.
    "output-flood": (T.CORRECT[A] + "for _ in range(300):\n    print('x' * 10_000)\n", 2,
                     f"output limit reached in {A_CELL}"),
    "raises-first": ("raise ValueError('not done yet')\n" + T.CORRECT[A], 0,
                     (f"ValueError raised in {A_CELL}: not done yet", UNDEFINED)),
    # The kernel is killed and, with no restart allowed, phase 1 stops there: B's test cell
    # did not run through no fault of B's.
    "ignores-interrupt": (T.CORRECT[A] + "import signal\n"
                          "signal.signal(signal.SIGINT, signal.SIG_IGN)\n" + LOOP, 0,
                          f"time limit of {CELL_TIMEOUT} s reached in {A_CELL}"),
}


def autograder(course, *args):
    proc = subprocess.run(
        [sys.executable, "-m", "autograder", "--course", str(course), "--no-progress", *args],
        capture_output=True, text=True, env={**os.environ, "PATH": PATH}, timeout=1200)
    assert proc.returncode == 0, f"autograder {args}:\n{proc.stdout}\n{proc.stderr}"
    return proc.stdout


@pytest.fixture(scope="module")
def graded(tmp_path_factory, tiny_released):
    root = tmp_path_factory.mktemp("causes")
    course = T.released_course(root / "course", tiny_released)
    release_nb = nbformat.read(course / "release" / T.ASSIGNMENT / f"{T.NOTEBOOK}.ipynb", 4)
    for student, (a_cell, _, _) in CLASS.items():
        nb = T.student_notebook(release_nb, {A: a_cell, B: T.CORRECT[B]})
        T.write_submission(root / "inbox", student, nb)
    autograder(course, "collect", T.ASSIGNMENT, str(root / "inbox"))
    table = root / "rows.json"
    verbose = autograder(course, "grade", T.ASSIGNMENT, "--jobs", "2", "--verbose",
                         "--cell-timeout", str(CELL_TIMEOUT), "--max-restarts", "0",
                         "--memory-limit", str(MEMORY_MIB * 2**20),
                         "--output-limit", "200000", "--json", str(table))
    autograder(course, "feedback", T.ASSIGNMENT)
    rows = {r["student"]: r for r in json.loads(table.read_text())}
    pages = {s: (course / "feedback" / s / T.ASSIGNMENT / f"{T.NOTEBOOK}.html").read_text()
             for s in CLASS}
    nbs = {s: nbformat.read(course / "autograded" / s / T.ASSIGNMENT / f"{T.NOTEBOOK}.ipynb",
                            4) for s in CLASS}
    return {"rows": rows, "verbose": verbose, "pages": pages, "notebooks": nbs}


def _part_points(nb):
    points = {}
    for cell in nb.cells:
        gid = cell.metadata.get("nbgrader", {}).get("grade_id")
        if gid in ("ps1_to_homogeneous", "ps1_from_homogeneous"):
            text = "".join(o.get("text", "") for o in cell.outputs)
            points[gid] = text
    return points


def test_each_part_is_judged_on_its_own(graded):
    problems = []
    for student, (_, a_points, _) in CLASS.items():
        row = graded["rows"][student]
        if row["result"] != "graded" or row["score"] != a_points + 3:
            problems.append(f"{student}: expected {a_points} + 3, got {row}")
    assert not problems, "\n".join(problems)
    # B earns its points with the reason for A's 0 shown; A's feedback says what failed.
    feedback = _part_points(graded["notebooks"]["infinite-loop"])
    assert "Points: 3 of 3" in feedback["ps1_from_homogeneous"], feedback
    assert (f"the cell that defines to_homogeneous failed: time limit of {CELL_TIMEOUT} s "
            f"reached in {A_CELL}") in feedback["ps1_to_homogeneous"]


def test_the_table_verbose_and_feedback_name_the_cause(graded):
    table = format_table(list(graded["rows"].values()))
    lines = {line.split()[0]: line for line in table.splitlines()[2:]}
    verbose = {line.split()[0]: line for line in graded["verbose"].splitlines()
               if line.split() and line.split()[0] in CLASS}
    problems = []
    for student, (_, _, cause) in CLASS.items():
        page = graded["pages"][student]
        short, whole = cause if isinstance(cause, tuple) else (cause, cause)
        for where, text, said in (("table", lines[student], short),
                                  ("--verbose", verbose[student], whole),
                                  ("feedback", page, whole)):
            if said and said not in text:
                problems.append(f"{student}: {where} lacks {said!r}: {text[:600]}")
            if ESCAPES.search(text):
                problems.append(f"{student}: {where} holds an escape code: "
                                f"{ESCAPES.search(text).group()!r}")
    assert not problems, "\n".join(problems)
    # An infinite loop is our time limit, not the student's KeyboardInterrupt; a function
    # left undefined by a failed cell is not just "not defined".
    assert "KeyboardInterrupt" not in graded["verbose"]
    assert "is not defined after running the notebook" not in graded["verbose"]


# -- the pieces, without a jail -----------------------------------------------------------------

def _cells(*outputs):
    cells = [{"cell_type": "markdown", "metadata": {}, "source": "# Title"}]
    for number, output in enumerate(outputs):
        cells.append({"cell_type": "code", "source": f"def f{number}(x):\n    return x",
                      "metadata": {"nbgrader": {"grade_id": f"f{number}_code"}},
                      "outputs": [output] if output else []})
    return cells


def test_ipython_colours_are_dropped_whole():
    traceback = "\x1b[0;31mValueError\x1b[0m: \x1b[38;5;28;01mboom\x1b[39;00m\x1b]0;title\x07"
    assert clean_text(traceback) == "ValueError: boom"


def test_each_cell_failure_is_said_in_the_students_terms():
    syntax = {"output_type": "error", "ename": "SyntaxError",
              "evalue": "invalid syntax (2063199585.py, line 5)"}
    memory = {"output_type": "error", "ename": "MemoryError", "evalue": ""}
    raised = {"output_type": "error", "ename": "KeyError", "evalue": "'x'"}
    cells = _cells(syntax, memory, raised, None, None)
    statuses = ["skipped", "error", "error", "error", "timeout", "died"]
    said = {i: f.text() for i, f in cell_failures(cells, statuses, 2.5, 512 * 2**20).items()}
    assert said == {
        1: "syntax error at line 5 of cell 2 of 6 (f0_code): invalid syntax",
        2: "memory limit (512 MiB) reached in cell 3 of 6 (f1_code)",
        3: "KeyError raised in cell 4 of 6 (f2_code): 'x'",
        4: "time limit of 2.5 s reached in cell 5 of 6 (f3_code)",
        5: "the kernel died in cell 6 of 6 (f4_code): os._exit, a fatal signal or the memory "
           "limit (512 MiB)",
    }


def test_a_part_is_charged_only_for_the_cell_defining_its_answer():
    cells = _cells(None, None) + [
        {"cell_type": "code", "source": "check()", "outputs": [],
         "metadata": {"nbgrader": {"grade_id": "p1", "grade": True}}}]
    failures = cell_failures(cells, ["skipped", "timeout", "ok", "ok"], 3, 2**30)
    tests = {"p0": 3, "p1": 3}
    # Phase 2 found f0 undefined: the cell that should have defined it is named.
    assert zero_reasons("p0", "f0", "ok", failures, cells, tests, missing={"p0"}) == (
        ("function f0 is not defined because its cell, cell 2 of 4 (f0_code), failed: time "
         "limit of 3 s reached",) * 2 + (True,))
    # A text that merely reads like phase 2's is not phase 2 saying so.
    forged = ["phase 2: p0: f0 is not defined after running the notebook"]
    assert zero_reasons("p0", "f0", "ok", failures, cells, tests, forged)[1:] == (
        "the cell that defines f0 failed: time limit of 3 s reached in cell 2 of 4 (f0_code)",
        False)
    assert zero_reasons("p1", "f1", "ok", failures, cells, tests) == (None, None, False)
    assert defining_cells(cells, "f1") == [2]
