"""Reading students' notebooks strictly, and rebuilding the notebook that is executed.

The executed notebook is the release's structure: its markdown and locked cells, the
source's test cells (with the hidden tests), and from the student only the contents of the
solution cells (matched by grade_id, first occurrence, same cell type) plus the student's own
unmarked cells, kept after the marked cell they followed. Editing, deleting, duplicating or
re-ordering test cells or their metadata therefore changes nothing.
"""

from __future__ import annotations

import copy
import json

import nbformat

from .course import NotebookStructure, grade_id_of, is_solution, is_test, nb_meta

#: Largest notebook accepted from a student.
MAX_NOTEBOOK_BYTES = 8 * 1024**2


class BadNotebook(ValueError):
    """A student's file that cannot be read as an nbformat 4 notebook."""


def read_student_notebook(data: bytes, max_bytes: int = MAX_NOTEBOOK_BYTES):
    """Parse a student's notebook strictly.

    Parameters
    ----------
    data : bytes
        The file's content.
    max_bytes : int
        Size limit.

    Returns
    -------
    nb : nbformat.NotebookNode

    Raises
    ------
    BadNotebook
        With a reason a student can act on.

    """
    if len(data) > max_bytes:
        raise BadNotebook(f"notebook is {len(data) / 1024**2:.1f} MiB, over the "
                          f"{max_bytes / 1024**2:.0f} MiB limit")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise BadNotebook(f"notebook is not UTF-8 text (byte {exc.start})") from None
    try:
        raw = json.loads(text)
    except (json.JSONDecodeError, RecursionError) as exc:
        raise BadNotebook(f"notebook is not valid JSON ({exc})"[:200]) from None
    if not isinstance(raw, dict) or not isinstance(raw.get("cells"), list):
        version = raw.get("nbformat") if isinstance(raw, dict) else None
        if version is not None and version != 4:
            raise BadNotebook(f"notebook is nbformat {version}; only nbformat 4 is accepted "
                              "(open and save it with a current Jupyter)")
        raise BadNotebook("file is JSON but not a notebook (no list of cells)")
    if raw.get("nbformat") != 4:
        raise BadNotebook(f"notebook is nbformat {raw.get('nbformat')}; only nbformat 4 "
                          "is accepted (open and save it with a current Jupyter)")
    cells = []
    for cell in raw["cells"]:
        if not isinstance(cell, dict) or cell.get("cell_type") not in ("code", "markdown", "raw"):
            continue  # a cell we cannot use is dropped, not the whole notebook
        source = cell.get("source", "")
        if isinstance(source, list):
            if not all(isinstance(s, str) for s in source):
                continue
            source = "".join(source)
        if not isinstance(source, str):
            continue
        metadata = cell.get("metadata") if isinstance(cell.get("metadata"), dict) else {}
        maker = {"code": nbformat.v4.new_code_cell, "markdown": nbformat.v4.new_markdown_cell,
                 "raw": nbformat.v4.new_raw_cell}[cell["cell_type"]]
        new = maker(source)
        new.metadata = nbformat.from_dict(json.loads(json.dumps(metadata)))
        cells.append(new)
    nb = nbformat.v4.new_notebook()
    nb.cells = cells
    return nb


def _normal(text: str) -> str:
    return "\n".join(line.rstrip() for line in text.strip().splitlines())


def _clean(cell, source=None):
    """Return a copy of a release cell with its trusted metadata and no outputs."""
    new = copy.deepcopy(cell)
    if source is not None:
        new.source = source
    if new.cell_type == "code":
        new.outputs = []
        new.execution_count = None
    new.pop("attachments", None)
    return new


def rebuild(structure: NotebookStructure, student_nb):
    """Build the notebook to execute from the trusted structure and a student's notebook.

    Parameters
    ----------
    structure : NotebookStructure
        Release and source of the notebook.
    student_nb : nbformat.NotebookNode or None
        The student's notebook from :func:`read_student_notebook`; None if not submitted
        (the release's blank cells are used).

    Returns
    -------
    nb : nbformat.NotebookNode
        The notebook to execute; cells carry the release's metadata.
    test_cells : dict
        Test grade_id -> index of its cell in ``nb``.
    notes : list of str
        What was noticed (missing answers, ignored cells).

    """
    answers, extras, notes = {}, {}, []
    known = {gid for gid in (grade_id_of(c) for c in structure.release.cells) if gid}
    release_texts = {_normal(c.source) for c in structure.release.cells}
    answer_by_cell_id = {
        c.get("id"): grade_id_of(c)
        for c in structure.release.cells
        if c.get("id") and grade_id_of(c) in structure.solutions
    }
    anchor = None
    if student_nb is not None:
        for cell in student_nb.cells:
            gid = grade_id_of(cell)
            if gid is None and cell.get("id") in answer_by_cell_id:
                # Some editors drop the nbgrader metadata but keep Jupyter's cell id, which
                # still says which answer cell this is.
                gid = answer_by_cell_id[cell["id"]]
            if gid in known:
                anchor = gid
                if gid in structure.solutions and gid not in answers:
                    if cell.cell_type == structure.solutions[gid]:
                        answers[gid] = cell.source
                    else:
                        notes.append(f"answer cell {gid} changed type; the blank was used")
                        answers[gid] = None
                continue
            if not cell.source.strip() or _normal(cell.source) in release_texts:
                continue  # a copy of a cell of the release (its metadata lost): not the student's
            extra = nbformat.v4.new_code_cell(cell.source) if cell.cell_type == "code" else (
                nbformat.v4.new_markdown_cell(cell.source))
            extras.setdefault(anchor, []).append(extra)
    missing = [gid for gid in structure.solutions if answers.get(gid) is None]
    if student_nb is not None and missing and len(missing) == len(structure.solutions):
        notes.append("no answer cell found (were the cells' metadata removed?)")

    cells = list(extras.get(None, []))
    test_cells = {}
    pairs = zip(structure.release.cells, structure.source.cells, strict=True)
    for release_cell, source_cell in pairs:
        gid = grade_id_of(release_cell)
        if gid is not None and is_test(release_cell):
            test_cells[gid] = len(cells)
            cells.append(_clean(release_cell, source=source_cell.source))
        elif gid is not None and is_solution(release_cell) and answers.get(gid) is not None:
            cells.append(_clean(release_cell, source=answers[gid]))
        else:
            cells.append(_clean(release_cell))
        if gid is not None:
            cells.extend(extras.get(gid, []))
    nb = copy.deepcopy(structure.release)
    nb.cells = cells
    return nb, test_cells, notes


def feedback_cell(cell, text: str, release_cell):
    """Return the autograded test cell: the release's text and the trusted feedback only."""
    new = _clean(release_cell)
    new.outputs = [nbformat.v4.new_output("stream", name="stdout", text=text.rstrip() + "\n")]
    new.execution_count = cell.get("execution_count")
    return new


def cell_points(cell) -> float:
    """Return the points of a graded cell (from its trusted metadata)."""
    return float(nb_meta(cell).get("points", 0) or 0)
