"""A problem set's notebook opened without its folder stops at once and says why; the zip the
book offers, unpacked, holds everything the notebook needs (issue 21, item 4).

Without ``selfcheck.py`` and ``selfcheck.json`` next to it, the notebook's first code cell (put
there by ``build_source.py``) raises with the reason and the zip to download, and every later
cell raises the same, so neither Run All nor ``nbgrader validate`` passes a notebook whose
self-checks could not run. Needs the release and the built site (``make book``).
"""

from __future__ import annotations

import shutil
import subprocess
import zipfile
from pathlib import Path

import nbformat
import pytest
from exercises_class import _fill, solution_cells

ROOT = Path(__file__).resolve().parents[1]
EXERCISES = ROOT / "exercises"
SITE = ROOT / "_build" / "html"
ASSIGNMENT = "ps1_homogeneous"
REASON = "missing: unzip"


def _solved_release():
    """The released notebook with every answer cell holding the source's solution."""
    release = EXERCISES / "release" / ASSIGNMENT / f"{ASSIGNMENT}.ipynb"
    if not release.is_file():
        pytest.fail(f"{release} is missing: release the sets first with `make release`",
                    pytrace=False)
    source = nbformat.read(EXERCISES / "source" / ASSIGNMENT / f"{ASSIGNMENT}.ipynb", 4)
    return _fill(nbformat.read(release, 4), solution_cells(source))


def _downloaded_zip() -> Path:
    """The zip the chapter's Problem set box links to, as the built site serves it."""
    found = sorted(SITE.glob(f"_downloads/*/{ASSIGNMENT}.zip"))
    if not found:
        pytest.fail(f"no {ASSIGNMENT}.zip under {SITE}/_downloads: build the book first with "
                    "`make book`", pytrace=False)
    return found[0]


def _validate(notebook: Path, env: dict) -> subprocess.CompletedProcess:
    return subprocess.run(["nbgrader", "validate", notebook.name], cwd=notebook.parent,
                          capture_output=True, text=True, env=env, timeout=600)


def test_the_site_offers_the_zip_and_not_the_notebook_alone():
    page = (SITE / "book" / "homogeneous_coordinates.html").read_text(encoding="utf-8")
    box = page[page.index("Problem set: "):][:3000]
    assert f"{ASSIGNMENT}.zip" in box and "does not run without those files" in box
    assert f'{ASSIGNMENT}.ipynb"' not in box  # no link to the notebook alone


def test_a_lone_notebook_stops_in_its_first_code_cell_saying_why(tmp_path):
    from nbclient import NotebookClient
    from nbclient.exceptions import CellExecutionError

    nb = _solved_release()
    client = NotebookClient(nb, timeout=300, kernel_name="python3",
                            resources={"metadata": {"path": str(tmp_path)}})
    with pytest.raises(CellExecutionError) as info:
        client.execute()
    assert f"selfcheck.py, selfcheck.json {REASON} {ASSIGNMENT}.zip" in str(info.value)
    first_code = next(cell for cell in nb.cells if cell.cell_type == "code")
    assert first_code.outputs and first_code.outputs[-1]["ename"] == "FileNotFoundError"
    later = [cell for cell in nb.cells if cell.cell_type == "code"][1]
    assert not later.get("outputs")  # Run All stopped at the first code cell


def test_validate_fails_on_a_lone_notebook_and_passes_in_the_unzipped_folder(tmp_path,
                                                                              tool_env):
    solved = _solved_release()
    alone = tmp_path / "alone" / f"{ASSIGNMENT}.ipynb"
    alone.parent.mkdir()
    nbformat.write(solved, alone)
    result = _validate(alone, dict(tool_env))
    assert "Success!" not in result.stdout, result.stdout
    assert REASON in result.stdout + result.stderr, result.stdout + result.stderr

    with zipfile.ZipFile(_downloaded_zip()) as archive:
        archive.extractall(tmp_path / "unzipped")
    folder = tmp_path / "unzipped" / ASSIGNMENT
    assert {"selfcheck.py", "selfcheck.json", f"{ASSIGNMENT}.ipynb"} <= {
        p.name for p in folder.iterdir()}
    nbformat.write(solved, folder / f"{ASSIGNMENT}.ipynb")  # the student's answers
    result = _validate(folder / f"{ASSIGNMENT}.ipynb", dict(tool_env))
    assert "Success!" in result.stdout, result.stdout + result.stderr
    shutil.rmtree(tmp_path / "unzipped")


def test_nothing_released_holds_a_rubric():
    """A written part's rubric is its mark scheme: the source has it, the release and every
    zip the site offers do not (``make release`` takes it out as ``autograder release`` does)."""
    sources = sorted((EXERCISES / "source").glob("*/*.ipynb"))
    assert any('"rubric"' in p.read_text(encoding="utf-8") for p in sources)
    released = sorted((EXERCISES / "release").glob("*/*.ipynb"))
    assert len(released) == len(sources), "release the sets first with `make release`"
    for path in released:
        assert '"rubric"' not in path.read_text(encoding="utf-8"), path
    zips = sorted(SITE.glob("_downloads/*/*.zip"))
    assert zips, "build the book first with `make book`"
    for path in zips:
        with zipfile.ZipFile(path) as archive:
            for name in archive.namelist():
                assert b'"rubric"' not in archive.read(name), f"{path.name}: {name}"
