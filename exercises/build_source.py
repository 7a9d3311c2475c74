"""Build nbgrader's source notebooks from the reviewable MyST text in ``authoring/``.

``authoring/<assignment>.md`` (jupytext MyST, nbgrader cell metadata in the cell metadata)
becomes ``source/<assignment>/<assignment>.ipynb``, with a locked, ungraded self-check cell
inserted before every autograded test cell and a locked cell before the first code cell that
stops the notebook, saying why, when it was opened without the files next to it, and next to it
``selfcheck.py`` (a copy of ``coursecheck/selfcheck.py``) and ``selfcheck.json`` (the public cases
with their expected and mistake outputs, from ``coursecheck.public``; book links start with the
course's ``c.Course.book_url``), which nbgrader copies into the release. The output is
deterministic (cell ids are derived from the position and grade id), so ``--check`` can tell
whether the committed notebooks are up to date::

    python exercises/build_source.py            # write every source notebook
    python exercises/build_source.py --check    # exit 1 if a notebook is stale or invalid
    python exercises/build_source.py ps3_rotations_extrinsics   # just one assignment
    python exercises/build_source.py --stamp-release   # release/*/selfcheck.json: book_url
    python exercises/build_source.py --generated   # only the copies below, where missing

``selfcheck.py`` and ``nbgrader_config.py`` are the same in every set: one source each
(``coursecheck/selfcheck.py``, :data:`STUDENT_CONFIG`), copied into each source folder when
it is built or released (``make release`` runs ``--generated`` first) and never committed
(``.gitignore``); ``--check`` leaves them out.

``--stamp-release`` (run by ``make release`` after ``nbgrader generate_assignment``) writes the
book's address as configured now (``$COURSE_BOOK_URL`` or ``c.Course.book_url``) into the
released ``selfcheck.json`` files, so that a release for another address needs no new source.

Besides converting, it checks what a hidden test cell must satisfy: it contains exactly one
``check("<part id>", <answer>, points=<points>)`` call, the part id equals the cell's
``grade_id``, is registered in ``coursecheck.parts.PARTS`` for this assignment, and ``points``
equals the cell's nbgrader points; every registered part of the assignment has its cell. The
assignments are the authoring files themselves (``coursecheck.parts.ASSIGNMENTS`` lists them).
"""

from __future__ import annotations

import argparse
import ast
import json
import os
import re
import sys
from pathlib import Path

import jupytext
import nbformat

HERE = Path(__file__).resolve().parent
AUTHORING = HERE / "authoring"
SOURCE = HERE / "source"

HIDDEN = "### BEGIN HIDDEN TESTS"
REQUIRED_KEYS = {"grade", "grade_id", "locked", "schema_version", "solution"}


class AuthoringError(ValueError):
    """An authoring file that would give a broken or inconsistent assignment."""


def _cell_id(index: int, cell) -> str:
    grade_id = cell.metadata.get("nbgrader", {}).get("grade_id", "")
    base = re.sub(r"[^A-Za-z0-9_-]", "-", grade_id)[:50]
    return f"c{index:02d}-{base}" if base else f"c{index:02d}"


SELFCHECK_NOTE = ("# Self-check (not graded): your answer on the public cases, the chapter's edge "
                  "cases\n# included. The hidden tests in the next cell run whatever it says.")


def check_answer(source: str) -> tuple[str, str] | None:
    """Return ``(part_id, answer source)`` of a test cell's ``check`` call, or None."""
    if HIDDEN not in source:
        return None
    hidden = source.split(HIDDEN, 1)[1].split("### END HIDDEN TESTS", 1)[0]
    for node in ast.walk(ast.parse(hidden)):
        if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "check":
            return node.args[0].value, ast.get_source_segment(hidden, node.args[1])
    return None


#: The files the notebook's self-checks need next to it (the release's zip holds them).
HELPERS = ("selfcheck.py", "selfcheck.json")

#: The first code cell: a notebook opened without its folder stops here with the reason, and
#: every later cell stops with it too (an input transformer replaces their code), so that
#: neither Run All nor ``nbgrader validate`` can pass a notebook whose self-checks never ran.
FILES_CELL = """# Locked: checks that the problem set's files are next to this notebook.
import pathlib as _pathlib

_missing = [name for name in {helpers!r}
            if not _pathlib.Path(name).is_file()]
if _missing:
    from IPython import get_ipython as _get_ipython

    _message = (f"{{', '.join(_missing)}} missing: unzip "
                "{assignment}.zip "
                "(the download in the book's chapter) and open the notebook in the folder it "
                "makes; the self-checks need the files next to the notebook.")
    if _get_ipython() is not None:  # every later cell stops with the same message
        _get_ipython().input_transformers_cleanup.append(
            lambda lines: [f"raise FileNotFoundError({{_message!r}})\\n"])
    raise FileNotFoundError(_message)"""


def files_cell(assignment: str):
    """The locked cell, before the first code cell, that stops a notebook without its files."""
    cell = nbformat.v4.new_code_cell(FILES_CELL.format(helpers=HELPERS, assignment=assignment))
    cell.metadata["nbgrader"] = {"grade": False, "grade_id": "selfcheck_files", "locked": True,
                                 "schema_version": 3, "solution": False, "task": False}
    return cell


def with_files_check(nb, assignment: str):
    """Insert :func:`files_cell` before the notebook's first code cell."""
    first = next((i for i, cell in enumerate(nb.cells) if cell.cell_type == "code"),
                 len(nb.cells))
    nb.cells.insert(first, files_cell(assignment))
    return nb


def selfcheck_cell(part_id: str, answer: str):
    """The locked, ungraded self-check cell that goes before a part's test cell (a sympy
    answer is passed by name, so that a blank, never assigned, says so)."""
    sys.path.insert(0, str(HERE))
    from coursecheck.parts import PARTS

    if PARTS[part_id].kind == "sympy" and answer.isidentifier():
        answer = f'"{answer}"'
    cell = nbformat.v4.new_code_cell(
        f"{SELFCHECK_NOTE}\nfrom selfcheck import report\n\n"
        f'report("{part_id}", {answer})')
    cell.metadata["nbgrader"] = {"grade": False, "grade_id": f"{part_id}_selfcheck",
                                 "locked": True, "schema_version": 3, "solution": False,
                                 "task": False}
    return cell


SUMMARY_NOTE = ("# Summary of the self-checks (not graded): every part's verdict; it fails if "
                "a part fails.\n# `python selfcheck.py` in a terminal says the same.")


def summary_cell():
    """The locked, ungraded last cell: every part's self-check verdict, raising if one failed
    (the self-check cells print and go on, so that one Run All shows every part)."""
    cell = nbformat.v4.new_code_cell(f"{SUMMARY_NOTE}\nfrom selfcheck import summary\n\nsummary()")
    cell.metadata["nbgrader"] = {"grade": False, "grade_id": "selfcheck_summary", "locked": True,
                                 "schema_version": 3, "solution": False, "task": False}
    return cell


def with_selfchecks(nb):
    """Insert a self-check cell before every autograded test cell, and the summary at the end."""
    cells = []
    for cell in nb.cells:
        meta = cell.metadata.get("nbgrader", {})
        found = check_answer(cell.source) if cell.cell_type == "code" else None
        if found and meta.get("grade") and not meta.get("solution"):
            cells.append(selfcheck_cell(*found))
        cells.append(cell)
    if len(cells) > len(nb.cells):  # the summary of the self-checks just inserted
        cells.append(summary_cell())
    nb.cells = cells
    return nb


def check_calls(source: str) -> list[tuple[str, float]]:
    """Return ``(part_id, points)`` of every ``check(...)`` call in a cell's hidden tests.

    Parameters
    ----------
    source : str
        The cell source.

    Returns
    -------
    calls : list of tuple
        One entry per call, in order.
    """
    if HIDDEN not in source:
        return []
    hidden = source.split(HIDDEN, 1)[1].split("### END HIDDEN TESTS", 1)[0]
    calls = []
    for node in ast.walk(ast.parse(hidden)):
        if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "check":
            part_id = node.args[0].value if node.args else None
            points = next((k.value.value for k in node.keywords if k.arg == "points"), None)
            calls.append((part_id, points))
    return calls


def _check_cell_metadata(meta: dict, assignment: str, seen: set) -> None:
    """Raise :class:`AuthoringError` if one cell's nbgrader metadata is malformed.

    Parameters
    ----------
    meta : dict
        The cell's ``nbgrader`` metadata.
    assignment : str
        Its assignment id, for the message.
    seen : set
        The grade ids of the cells before it; this cell's is added.
    """
    missing = REQUIRED_KEYS - set(meta)
    if missing:
        raise AuthoringError(f"{assignment}: cell {meta} lacks {sorted(missing)}")
    if meta["schema_version"] != 3:
        raise AuthoringError(f"{assignment}: {meta['grade_id']} is not schema_version 3")
    if meta["grade_id"] in seen:
        raise AuthoringError(f"{assignment}: duplicate grade_id {meta['grade_id']}")
    seen.add(meta["grade_id"])
    if meta["grade"] and "points" not in meta:
        raise AuthoringError(f"{assignment}: {meta['grade_id']} has no points")


def _check_test_cell(cell, meta: dict, calls: list, registered: dict, assignment: str) -> str:
    """Raise :class:`AuthoringError` unless a test cell makes the one right ``check()`` call.

    Parameters
    ----------
    cell : nbformat.NotebookNode
        A graded code cell that is not a solution.
    meta : dict
        Its ``nbgrader`` metadata.
    calls : list of (str, object)
        Its ``check()`` calls, as :func:`check_calls` finds them.
    registered : dict
        The assignment's parts, by id.
    assignment : str
        Its assignment id, for the message.

    Returns
    -------
    part_id : str
        The part the cell tests.
    """
    if len(calls) != 1:
        raise AuthoringError(f"{assignment}: test cell {meta['grade_id']} must make "
                             f"exactly one check() call, found {len(calls)}")
    part_id, points = calls[0]
    if part_id != meta["grade_id"]:
        raise AuthoringError(f"{assignment}: check({part_id!r}) in the cell whose "
                             f"grade_id is {meta['grade_id']!r}")
    if part_id not in registered:
        raise AuthoringError(f"{assignment}: part {part_id} is not in PARTS")
    # The hardened grader calls the answer by its name in a fresh interpreter, so a
    # lambda or an expression here would pass stock nbgrader and score 0 there.
    answer = check_answer(cell.source)[1]
    if answer != registered[part_id].call:
        raise AuthoringError(f"{assignment}: check({part_id!r}, {answer}) must pass "
                             f"the answer by its name, {registered[part_id].call!r}")
    if points is None or float(points) != float(meta["points"]):
        raise AuthoringError(f"{assignment}: {part_id} says points={points} but the "
                             f"cell has {meta['points']}")
    if not cell.source.rstrip().endswith("### END HIDDEN TESTS"):
        raise AuthoringError(f"{assignment}: {part_id}: the hidden tests must end the "
                             "cell, so that check() is the cell's last expression")
    return part_id


def validate(nb, assignment: str) -> None:
    """Raise :class:`AuthoringError` if the notebook's nbgrader metadata is inconsistent.

    Parameters
    ----------
    nb : nbformat.NotebookNode
        The converted notebook.
    assignment : str
        Its assignment id.
    """
    sys.path.insert(0, str(HERE))
    from coursecheck.parts import parts_of

    registered = parts_of(assignment)
    seen, tested = set(), set()
    for cell in nb.cells:
        meta = cell.metadata.get("nbgrader")
        if meta is None:
            continue
        _check_cell_metadata(meta, assignment, seen)
        calls = check_calls(cell.source) if cell.cell_type == "code" else []
        if meta["grade"] and not meta["solution"] and cell.cell_type == "code":
            tested.add(_check_test_cell(cell, meta, calls, registered, assignment))
        elif calls:
            raise AuthoringError(f"{assignment}: check() outside a test cell: {calls}")
    if set(registered) - tested:
        raise AuthoringError(f"{assignment}: parts without a test cell: "
                             f"{sorted(set(registered) - tested)}")


def build(assignment: str) -> str:
    """Convert one authoring file and return the notebook's JSON text.

    Parameters
    ----------
    assignment : str
        The assignment id (``authoring/<assignment>.md`` must exist).

    Returns
    -------
    text : str
        The ``.ipynb`` content, as ``nbformat.writes`` formats it.
    """
    nb = jupytext.read(AUTHORING / f"{assignment}.md")
    nb.metadata.pop("jupytext", None)
    nb.metadata["kernelspec"] = {"display_name": "Python 3", "language": "python",
                                 "name": "python3"}
    nb.metadata["language_info"] = {"name": "python"}
    nb.nbformat, nb.nbformat_minor = 4, 5
    nb = with_files_check(with_selfchecks(nb), assignment)
    for i, cell in enumerate(nb.cells):
        cell["id"] = _cell_id(i, cell)
        if cell.cell_type == "code":
            cell.outputs, cell.execution_count = [], None
    validate(nb, assignment)
    nbformat.validate(nb)
    return nbformat.writes(nb) + "\n"


#: The ``nbgrader_config.py`` that ships next to the notebook: ``nbgrader validate``, run in
#: the notebook's folder, then lists a failing self-check cell (locked, not graded) too.
STUDENT_CONFIG = '''"""nbgrader settings: `nbgrader validate` here lists failing self-checks."""

c = get_config()  # noqa: F821 - nbgrader provides get_config
c.Validator.validate_all = True
'''


#: The files that are the same in every set: generated into each source folder, not committed.
GENERATED = ("selfcheck.py", "nbgrader_config.py")


def write_generated(names=None) -> list[Path]:
    """Write :data:`GENERATED` into each source folder where missing or different.

    Each file is written whole under a temporary name and renamed, so that concurrent callers
    (the test workers at start-up, ``make release``) never see half a file.

    Parameters
    ----------
    names : iterable of str, optional
        The assignments (default: all of them).

    Returns
    -------
    written : list of Path
        The files written.
    """
    module = (HERE / "coursecheck" / "selfcheck.py").read_text(encoding="utf-8")
    texts = {"selfcheck.py": module, "nbgrader_config.py": STUDENT_CONFIG}
    written = []
    for assignment in names or assignments():
        folder = SOURCE / assignment
        if not folder.is_dir():
            continue  # not built yet: build() writes the folder and these with it
        for name, text in texts.items():
            target = folder / name
            if target.exists() and target.read_text(encoding="utf-8") == text:
                continue
            partial = target.with_name(f".{name}.{os.getpid()}.tmp")
            partial.write_text(text, encoding="utf-8")
            os.replace(partial, target)
            written.append(target)
    return written


def release_files(assignment: str) -> dict[str, str]:
    """The files that go next to the notebook (and into the release): the self-check module
    and its public data, computed here in the trusted process."""
    sys.path.insert(0, str(HERE))
    from coursecheck.public import selfcheck_data

    module = (HERE / "coursecheck" / "selfcheck.py").read_text(encoding="utf-8")
    return {"selfcheck.py": module, "selfcheck.json": selfcheck_json(selfcheck_data(assignment)),
            "nbgrader_config.py": STUDENT_CONFIG}


def selfcheck_json(data: dict) -> str:
    """The text of a ``selfcheck.json`` (one format for the source and the stamped release)."""
    return json.dumps(data, indent=1, sort_keys=True, allow_nan=False) + "\n"


def stamp_release(release: Path = HERE / "release") -> list[Path]:
    """Write the book's address into every released ``selfcheck.json`` under ``release``.

    Also takes the instructor's cell metadata (the rubrics) out of the released notebooks.

    Parameters
    ----------
    release : Path, optional
        nbgrader's release folder (default ``exercises/release``).

    Returns
    -------
    changed : list of Path
        The files whose address changed.
    """
    sys.path.insert(0, str(HERE))
    from coursecheck.public import book_url

    # make release runs nbgrader itself: the rubrics (the mark scheme) leave here as they
    # leave `autograder release`.
    sys.path.insert(0, str(HERE.parent))
    from autograder.course.release import strip_private_metadata

    for folder in sorted(p for p in release.iterdir() if p.is_dir()) if release.is_dir() else []:
        strip_private_metadata(folder)
    url, changed = book_url(), []
    for path in sorted(release.glob("*/selfcheck.json")):
        data = json.loads(path.read_text(encoding="utf-8"))
        if data.get("book_base") != url:
            path.write_text(selfcheck_json({**data, "book_base": url}), encoding="utf-8")
            changed.append(path)
    return changed


def assignments() -> list[str]:
    """Return the assignment ids: coursecheck's list, read from the authoring files."""
    sys.path.insert(0, str(HERE))
    from coursecheck.parts import ASSIGNMENTS

    return list(ASSIGNMENTS)


def main(argv: list[str] | None = None) -> int:
    """Build (or with ``--check`` verify) the source notebooks; return the exit status."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("assignments", nargs="*", help="default: every authoring/*.md")
    parser.add_argument("--check", action="store_true",
                        help="do not write; fail if a notebook is missing or out of date")
    parser.add_argument("--stamp-release", action="store_true",
                        help="only write the book's address into release/*/selfcheck.json")
    parser.add_argument("--generated", action="store_true",
                        help="only write the copies every set shares (selfcheck.py, "
                             "nbgrader_config.py) where missing or stale")
    args = parser.parse_args(argv)
    if args.generated:
        for path in write_generated(args.assignments):
            print(f"wrote {path.relative_to(HERE)}")
        return 0
    if args.stamp_release:
        for path in stamp_release():
            print(f"stamped {path.relative_to(HERE)} with the book's address")
        return 0
    stale = []
    for assignment in args.assignments or assignments():
        files = {f"{assignment}.ipynb": build(assignment), **release_files(assignment)}
        for name, text in files.items():
            target = SOURCE / assignment / name
            if args.check:
                if name in GENERATED:
                    continue  # not committed: written at build and release
                if not target.exists() or target.read_text(encoding="utf-8") != text:
                    stale.append(str(target.relative_to(HERE)))
                continue
            target.parent.mkdir(parents=True, exist_ok=True)
            if not target.exists() or target.read_text(encoding="utf-8") != text:
                target.write_text(text, encoding="utf-8")
                print(f"wrote {target.relative_to(HERE)}")
    if stale:
        print("out of date (run python exercises/build_source.py):", *stale, sep="\n  ")
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
