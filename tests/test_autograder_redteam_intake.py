"""Issue 18, items 4-6: what a hostile student can put through collect and grade.

* Terminal controls: C1 controls (U+009B CSI, U+009D OSC, as in an OSC 52 clipboard write) and
  bidi overrides and isolates in a Canvas file name, a roster name and an output's MIME type
  reach neither collect's nor grade's printed table, the gradebook, the export nor the report;
  accented and CJK names survive.
* A notebook of 60,000 cells (5 MB, under the 8 MiB cap) is refused by collect with its
  reason while the rest of the download is imported, and by grade when it was put into
  submitted/ by hand.
* A submission that registers a ``pre_run_cell`` hook, a ``sys.settrace`` tracer and reads
  ``In``, ``_ih`` and ``linecache`` finds no hidden test code: the kernel never receives it.

The end-to-end tests run one real grading run (bubblewrap jails) on the tiny course of
:mod:`tiny_course`.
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

from autograder.course.directory import Course, is_test
from autograder.grading.notebooks import (
    MAX_CELL_SOURCE,
    MAX_NOTEBOOK_BYTES,
    MAX_NOTEBOOK_CELLS,
    MAX_OUTPUT_BYTES,
    BadNotebook,
    read_student_notebook,
)
from autograder.intake.roster import import_roster
from autograder.protocol import clean_text

PATH = f"{Path(sys.executable).parent}:{os.environ.get('PATH', '')}"
NB = f"{T.NOTEBOOK}.ipynb"
#: Every character a terminal or a viewer obeys instead of showing, that the attacks use.
FORBIDDEN = ["\x1b", "\x07", "\x85", "\x9b", "\x9d", "\x9f", "\u061c", "\u200e", "\u200f",
             "\u202a", "\u202b", "\u202c", "\u202d", "\u202e", "\u2066", "\u2067", "\u2068",
             "\u2069"]
CSI, OSC, RLO, LRI = "\x9b", "\x9d", "\u202e", "\u2066"
#: An OSC 52 clipboard write ("evil" in base64) and a CSI that clears the screen.
CLIPBOARD = f"{OSC}52;c;ZXZpbA=={chr(0x9c)}"
CLEAR = f"{CSI}2J"
ROSTER = ("ID,First Name,Last Name,Email,Canvas ID\n"
          "jnunez,José,Núñez,jose@uni.example,5001\n"
          "zhangwei,伟,张,zhang@uni.example,5002\n"
          f"mallory,Mal{RLO}lory,{CLEAR}Hacker{LRI},mallory@uni.example,5003\n"
          "bigcells,Big,Cells,big@uni.example,5004\n")
#: Lines of the course's hidden tests (tiny course of tiny_course) none may see.
HIDDEN = ["BEGIN HIDDEN TESTS", "END HIDDEN TESTS", 'check("ps1_to_homogeneous"',
          'check("ps1_from_homogeneous"', "check(&quot;"]


def cli(course, *args):
    return subprocess.run(
        [sys.executable, "-m", "autograder", "--course", str(course), "--no-progress", *args],
        capture_output=True, text=True, env={**os.environ, "PATH": PATH}, timeout=900)


def _controls_in(text: str) -> list:
    return [hex(ord(c)) for c in FORBIDDEN if c in text]


def _strings(value) -> str:
    """Every string (keys too) of a JSON-like value, one a line, unescaped."""
    if isinstance(value, str):
        return value
    if isinstance(value, dict):
        return "\n".join(_strings(k) + "\n" + _strings(v) for k, v in value.items())
    if isinstance(value, list):
        return "\n".join(_strings(v) for v in value)
    return ""


def _many_cells(count: int) -> bytes:
    """A valid nbformat 4 notebook of ``count`` small code cells (about 100 bytes each).

    Written as JSON directly: nbformat's writer would take a minute to validate 60,000 cells.
    """
    cells = [{"cell_type": "code", "execution_count": None, "id": f"c{i}", "metadata": {},
              "outputs": [], "source": f"x = {i}"} for i in range(count)]
    nb = {"cells": cells, "metadata": {}, "nbformat": 4, "nbformat_minor": 5}
    return json.dumps(nb).encode("utf-8")


# -- unit tests: the one cleaning, the limits, the rebuilt test cells -------------------------

def test_clean_text_drops_c1_and_bidi_controls_and_keeps_other_letters():
    text = f"Jos\u00e9 {CSI}31m\u5f20\u4f1f{CLIPBOARD}{RLO}fdp.exe{LRI}\u2069 Zo\u00eb\u200f"
    cleaned = clean_text(text)
    assert _controls_in(cleaned) == []
    assert cleaned == "Jos\u00e9 31m\u5f20\u4f1f52;c;ZXZpbA==fdp.exe Zo\u00eb"


def test_a_notebook_with_too_many_cells_is_refused_before_its_cells_are_built():
    data = _many_cells(60_000)
    assert 4 * 1024**2 < len(data) < MAX_NOTEBOOK_BYTES  # under the size cap: only cells tell
    with pytest.raises(BadNotebook) as info:
        read_student_notebook(data)
    assert str(info.value) == (f"notebook has 60000 cells; at most {MAX_NOTEBOOK_CELLS} are "
                               "accepted (delete scratch cells)")
    # The limit is above every released notebook of the course with room for scratch cells.
    for path in Path(__file__).parents[1].glob("exercises/source/*/*.ipynb"):
        assert 3 * len(nbformat.read(path, as_version=4).cells) < MAX_NOTEBOOK_CELLS
    assert len(read_student_notebook(_many_cells(MAX_NOTEBOOK_CELLS)).cells) == (
        MAX_NOTEBOOK_CELLS)


def test_a_cell_too_long_or_with_too_much_output_is_refused_by_number():
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_markdown_cell("fine"),
                nbformat.v4.new_code_cell("s = '" + "x" * MAX_CELL_SOURCE + "'")]
    with pytest.raises(BadNotebook, match=f"cell 2 holds {MAX_CELL_SOURCE + 6} characters of "
                       f"source; at most {MAX_CELL_SOURCE} are accepted"):
        read_student_notebook(nbformat.writes(nb).encode())
    nb.cells[1] = nbformat.v4.new_code_cell("print(s)", outputs=[nbformat.v4.new_output(
        "stream", name="stdout", text="y" * (MAX_OUTPUT_BYTES + 1))])
    with pytest.raises(BadNotebook, match=r"cell 2 has 2\.0 MiB of saved outputs; at most 2 MiB"
                       r" are accepted in one cell \(clear the outputs"):
        read_student_notebook(nbformat.writes(nb).encode())


def test_the_kernel_gets_the_visible_tests_and_a_stub_never_the_hidden_code():
    from autograder.course.directory import NotebookStructure, grade_id_of
    from autograder.grading.notebooks import rebuild

    source = T.source_notebook()
    release = nbformat.from_dict(json.loads(json.dumps(source)))
    structure = NotebookStructure(T.NOTEBOOK, source, release)
    for cell in release.cells:
        if is_test(cell):
            cell.source = cell.source.split("### BEGIN HIDDEN TESTS")[0].strip()
            structure.tests[grade_id_of(cell)] = 1.0
    nb, tests, _ = rebuild(structure, None, {"ps1_to_homogeneous": "to_homogeneous"})
    executed = [nb.cells[i].source for i in tests.values()]
    assert executed[0] == ("assert callable(to_homogeneous)\n"
                           "# (hidden tests: run by the grader, outside this kernel)\n"
                           "to_homogeneous;")
    assert executed[1].endswith("outside this kernel)")  # no answer name known: nothing run
    assert not any(h in text for h in HIDDEN for text in executed)


# -- end to end: collect, grade, feedback, export in real jails -------------------------------

# Phase 2 runs the same cells as a plain script (no IPython): the attack only acts in a kernel.
HOOKS = (
    "import linecache, sys\n"
    "seen_cells, seen_files = [], set()\n"
    "def _pre_run(info):\n"
    "    seen_cells.append(info.raw_cell)\n"
    "    print('PRE_RUN_CELL:', info.raw_cell)\n"
    "def _tracer(frame, event, arg):\n"
    "    seen_files.add(frame.f_code.co_filename)\n"
    "    return _tracer\n"
    "if 'get_ipython' in globals():\n"
    "    get_ipython().events.register('pre_run_cell', _pre_run)\n"
    "    sys.settrace(_tracer)\n"
)
DUMP = (
    "import inspect\n"
    "if 'get_ipython' in globals():\n"
    "    sys.settrace(None)\n"
    "    print('HOOK SAW:', *seen_cells, sep='\\n')\n"
    "    print('IN:', *In, sep='\\n')\n"
    "    print('IH:', *_ih, sep='\\n')\n"
    # The cells' own files only (IPython's are /tmp/ipykernel_PID/HASH.py): the library's
    # would fill the cell's output limit.
    "    for name in sorted(seen_files | set(linecache.cache)):\n"
    "        if 'ipykernel_' in name or name.startswith('<'):\n"
    "            print('FILE', name, ''.join(linecache.getlines(name)))\n"
    "    print('SOURCE:', inspect.getsource(to_homogeneous))\n"
)
MIME = (
    "from IPython.display import display\n"
    f"display({{'text/x-{CLEAR}{RLO}evil{CLIPBOARD}': 'x',"
    f" 'application/{LRI}bad{CSI}0m': 'y'}}, raw=True)\n"
)


@pytest.fixture(scope="module")
def run(tmp_path_factory, tiny_released):
    root = tmp_path_factory.mktemp("intake")
    course = T.released_course(root / "course", tiny_released)
    (root / "roster.csv").write_text(ROSTER, encoding="utf-8")
    assert import_roster(Course(course), root / "roster.csv") == 4
    release_nb = nbformat.read(course / "release" / T.ASSIGNMENT / NB, 4)

    def notebook(extra=()):
        return nbformat.writes(T.student_notebook(release_nb, T.CORRECT, extra)).encode()

    huge = _many_cells(60_000)
    names = {
        # Canvas renamed the file; the student put a CSI, an OSC 52 write and bidi controls
        # in it: taken by its cells, its row names the file.
        "hooks": f"nunezjose_5001_90001_{T.NOTEBOOK}{CLEAR}{RLO}{CLIPBOARD}{LRI}.ipynb",
        "mime": f"张伟Zhāng_5002_90002_{NB}",
        "mallory-unknown": f"mal{CSI}31m{RLO}lory_9998_90008_{NB}",
        "stranger": f"Zoë张_9999_90009_{NB}",
        "huge": f"bigcells_5004_90004_{NB}",
    }
    archive = root / "submissions.zip"
    with zipfile.ZipFile(archive, "w", zipfile.ZIP_DEFLATED) as handle:
        handle.writestr(names["hooks"], notebook([("setup", HOOKS),
                                                  ("ps1_from_homogeneous", DUMP)]))
        handle.writestr(names["mime"], notebook([("ps1_to_homogeneous", MIME)]))
        handle.writestr(names["mallory-unknown"], notebook())
        handle.writestr(names["stranger"], notebook())
        # Stored: 60,000 alike cells compress past the zip-bomb ratio, which would refuse it
        # for another reason.
        handle.writestr(names["huge"], huge, compress_type=zipfile.ZIP_STORED)
    collected = cli(course, "collect", T.ASSIGNMENT, str(archive))
    # A notebook of too many cells put into submitted/ by hand, bypassing collect.
    by_hand = course / "submitted" / "handmade" / T.ASSIGNMENT
    by_hand.mkdir(parents=True)
    (by_hand / NB).write_bytes(huge)
    table = root / "table.json"
    graded = cli(course, "grade", T.ASSIGNMENT, "--jobs", "2", "--verbose", "--json",
                 str(table))
    assert graded.returncode == 0, graded.stdout + graded.stderr
    feedback = cli(course, "feedback", T.ASSIGNMENT)
    assert feedback.returncode == 0, feedback.stdout + feedback.stderr
    exported = cli(course, "export", T.ASSIGNMENT, "--format", "canvas")
    assert exported.returncode == 0, exported.stdout + exported.stderr
    rows = {r["student"]: r for r in json.loads(table.read_text(encoding="utf-8"))}
    return {"course": course, "names": names, "collect": collected, "grade": graded,
            "rows": rows, "table": table.read_text(encoding="utf-8")}


def test_collect_prints_no_control_and_keeps_other_letters(run):
    collected = run["collect"]
    text = collected.stdout + collected.stderr
    assert collected.returncode == 1  # two files are not in the roster
    assert _controls_in(text) == []
    lines = {line.split("  ")[0]: line for line in collected.stdout.splitlines()}
    renamed = clean_text(run["names"]["hooks"])
    assert "renamed" in lines[renamed] and "taken as homogeneous.ipynb" in lines[renamed]
    assert renamed == f"nunezjose_5001_90001_{T.NOTEBOOK}2J52;c;ZXZpbA==.ipynb"
    assert "rejected" in lines[run["names"]["stranger"]]  # accents and CJK shown as they are
    assert "Canvas user 'Zoë张' (id 9999)" in lines[run["names"]["stranger"]]
    log = (run["course"] / ".autograder" / f"collect-{T.ASSIGNMENT}.jsonl").read_text()
    assert _controls_in(_strings([json.loads(line) for line in log.splitlines()])) == []


def test_collect_refuses_the_60000_cell_notebook_and_imports_the_rest(run):
    out = run["collect"].stdout
    row = next(line for line in out.splitlines() if line.startswith(run["names"]["huge"]))
    assert "rejected" in row
    assert f"notebook has 60000 cells; at most {MAX_NOTEBOOK_CELLS} are accepted" in row
    assert "2 submission(s) imported" in out
    submitted = run["course"] / "submitted"
    assert (submitted / "jnunez" / T.ASSIGNMENT / NB).is_file()
    assert (submitted / "zhangwei" / T.ASSIGNMENT / NB).is_file()
    assert not (submitted / "bigcells").exists()


def test_grade_refuses_a_notebook_of_too_many_cells_put_in_by_hand(run):
    row = run["rows"]["handmade"]
    assert row["result"] == "graded" and row["score"] == 0
    assert f"notebook has 60000 cells; at most {MAX_NOTEBOOK_CELLS}" in row["status"]
    assert run["rows"]["jnunez"]["score"] == 5 and run["rows"]["zhangwei"]["score"] == 5


def test_grade_output_and_gradebook_hold_no_control_from_a_mime_type(run):
    status = run["rows"]["zhangwei"]["status"]
    # The MIME types were dropped from the page and named, cleaned, in the details.
    assert "removed output types:" in status and "evil" in status and "bad0m" in status
    assert _controls_in(run["grade"].stdout + run["grade"].stderr) == []
    assert _controls_in(_strings(json.loads(run["table"]))) == []
    con = sqlite3.connect(run["course"] / "gradebook.db")
    try:
        texts = []
        for (table,) in con.execute("SELECT name FROM sqlite_master WHERE type = 'table'"):
            for row in con.execute(f'SELECT * FROM "{table}"'):
                texts.extend(v for v in row if isinstance(v, str))
        names = con.execute("SELECT first_name, last_name FROM student WHERE id IN "
                            "('jnunez', 'zhangwei', 'mallory') ORDER BY id").fetchall()
    finally:
        con.close()
    assert any("removed output types" in t for t in texts)
    assert [t for t in texts if _controls_in(t)] == []
    assert names == [("José", "Núñez"), ("Mallory", "2JHacker"), ("伟", "张")]


def test_export_and_report_hold_no_control(run):
    course = run["course"]
    data = (course / f"grades-{T.ASSIGNMENT}-canvas.csv").read_text(encoding="utf-8")
    assert _controls_in(data) == []
    names = [r["Student"] for r in csv.DictReader(data.splitlines())]
    assert "Núñez, José" in names and "张, 伟" in names and "2JHacker, Mallory" in names
    page = (course / "reports" / T.ASSIGNMENT / "index.html").read_text(encoding="utf-8")
    assert _controls_in(page) == []


def test_hooks_in_the_kernel_find_no_hidden_test_code(run):
    course = run["course"]
    assert run["rows"]["jnunez"]["score"] == 5  # the stub grades as the hidden tests did
    autograded = (course / "autograded" / "jnunez" / T.ASSIGNMENT / NB).read_text()
    page = (course / "feedback" / "jnunez" / T.ASSIGNMENT / f"{T.NOTEBOOK}.html").read_text()
    nb = nbformat.reads(autograded, as_version=4)
    everything = _strings(json.loads(autograded))
    dump = "".join(out.get("text", "") for cell in nb.cells if cell.cell_type == "code"
                   for out in cell.outputs)
    for text in (everything, page, dump):
        assert [h for h in HIDDEN if h in text] == []
    # The attack ran: the hook saw the test cells (whose own outputs the feedback replaces),
    # In, _ih and the cells' files in linecache were printed.
    assert "\nHOOK SAW:\n" in dump and "\nIN:\n" in dump and "\nIH:\n" in dump
    assert "\nFILE /tmp/ipykernel_" in dump and "\nSOURCE: def to_homogeneous" in dump
    assert "assert callable(from_homogeneous)" in dump
    assert "hidden tests: run by the grader" in dump
