"""Reading students' notebooks strictly, and rebuilding the notebook that is executed.

The executed notebook is the release's structure: its markdown and locked cells, its test
cells (the visible tests, with a stub where the source's hidden tests were: the kernel never
receives hidden test code), and from the student only the contents of the solution cells
(matched by grade_id, first occurrence, same cell type) plus the student's own unmarked
cells, kept after the marked cell they followed. Editing, deleting, duplicating or re-ordering
test cells or their metadata therefore changes nothing.
"""

from __future__ import annotations

import base64
import copy
import html
import json
import keyword
import re

import nbformat
import nh3

from autograder.course.directory import (
    NotebookStructure,
    grade_id_of,
    is_solution,
    is_test,
    nb_meta,
)
from autograder.protocol import clean_text

# The limits on what a student's notebook may hold, in one place: collect refuses a notebook
# beyond them (with a row saying which limit and what came) and grade refuses it again if it
# reached submitted/ another way, since every cell costs time in each stage (60,000 cells of
# 5 MB took collect 56 s, a grade slot 336 s and feedback 275 s).

#: Largest notebook accepted from a student.
MAX_NOTEBOOK_BYTES = 8 * 1024**2
#: Most cells in a student's notebook. The released notebooks have 34 to 49 cells; a student
#: who adds scratch cells under every question might reach 3-5 times that (about 250). 1,000
#: leaves four times that again, and bounds a notebook's cost to seconds per stage.
MAX_NOTEBOOK_CELLS = 1_000
#: Longest source of one cell, in characters. The longest cell of any release is 2.7 kB; a
#: pasted table or a long derivation stays far below 256 KiB.
MAX_CELL_SOURCE = 256 * 1024
#: Bytes of one cell's outputs (as JSON): the most a student's saved notebook may hold (the
#: rebuild keeps none of them), and the most of a graded cell's outputs that is recorded (the
#: sandbox caps new outputs; this bounds anything that reaches a page whatever it did).
MAX_OUTPUT_BYTES = 2 * 1024**2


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
        With a reason a student can act on: not UTF-8 JSON in nbformat 4, over
        ``max_bytes``, more than :data:`MAX_NOTEBOOK_CELLS` cells, a cell's source longer
        than :data:`MAX_CELL_SOURCE` characters or its outputs over :data:`MAX_OUTPUT_BYTES`.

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
    except (ValueError, RecursionError) as exc:
        # ValueError also covers a number too long to convert (Python's int digit limit).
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
    if len(raw["cells"]) > MAX_NOTEBOOK_CELLS:
        # Counted before any cell is built: the refusal costs no more than the parse.
        raise BadNotebook(f"notebook has {len(raw['cells'])} cells; at most "
                          f"{MAX_NOTEBOOK_CELLS} are accepted (delete scratch cells)")
    cells = []
    for number, cell in enumerate(raw["cells"], start=1):
        if not isinstance(cell, dict) or cell.get("cell_type") not in ("code", "markdown", "raw"):
            continue  # a cell we cannot use is dropped, not the whole notebook
        source = cell.get("source", "")
        if isinstance(source, list):
            if not all(isinstance(s, str) for s in source):
                continue
            source = "".join(source)
        if not isinstance(source, str):
            continue
        if len(source) > MAX_CELL_SOURCE:
            raise BadNotebook(f"cell {number} holds {len(source)} characters of source; at "
                              f"most {MAX_CELL_SOURCE} are accepted in one cell")
        _check_output_size(cell.get("outputs"), number)
        metadata = cell.get("metadata") if isinstance(cell.get("metadata"), dict) else {}
        maker = {"code": nbformat.v4.new_code_cell, "markdown": nbformat.v4.new_markdown_cell,
                 "raw": nbformat.v4.new_raw_cell}[cell["cell_type"]]
        new = maker(source)
        new.metadata = nbformat.from_dict(json.loads(json.dumps(metadata)))
        cells.append(new)
    nb = nbformat.v4.new_notebook()
    nb.cells = cells
    return nb


def _check_output_size(outputs, number: int):
    """Refuse a cell whose saved outputs exceed :data:`MAX_OUTPUT_BYTES` (as JSON)."""
    if not outputs:
        return
    try:
        size = len(json.dumps(outputs))
    except (TypeError, ValueError, RecursionError):
        return  # outputs are never kept: what cannot be measured is dropped with them
    if size > MAX_OUTPUT_BYTES:
        raise BadNotebook(f"cell {number} has {size / 1024**2:.1f} MiB of saved outputs; at "
                          f"most {MAX_OUTPUT_BYTES / 1024**2:.0f} MiB are accepted in one cell "
                          "(clear the outputs, save and submit again)")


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


def _student_text(cell) -> str:
    """Return a student's cell source, safe to record (markdown also made inert)."""
    if cell.cell_type == "markdown":
        return clean_markdown(cell.source)
    return clean_text(cell.source)


def hidden_tests_stub(answer: str | None) -> str:
    """Return the code run in the kernel in place of a test cell's hidden tests.

    The grader scores a part itself, calling its answer on the hidden cases in phase 2, so in
    phase 1 the hidden tests (in this course one ``check(part, answer, points=...)`` call,
    which only records) have nothing left to do but fail when the answer is not defined. The
    stub keeps exactly that: it names the answer (a ``NameError`` if it is missing, the
    semicolon keeps it from being displayed) and carries nothing of the hidden code.

    Examples
    --------
    >>> print(hidden_tests_stub("to_homogeneous"))
    # (hidden tests: run by the grader, outside this kernel)
    to_homogeneous;
    >>> print(hidden_tests_stub(None))
    # (hidden tests: run by the grader, outside this kernel)

    """
    note = "# (hidden tests: run by the grader, outside this kernel)"
    if answer is None or not answer.isidentifier() or keyword.iskeyword(answer):
        return note
    return f"{note}\n{answer};"


def rebuild(structure: NotebookStructure, student_nb, answer_names=None):
    """Build the notebook to execute from the trusted structure and a student's notebook.

    Parameters
    ----------
    structure : NotebookStructure
        Release and source of the notebook.
    student_nb : nbformat.NotebookNode or None
        The student's notebook from :func:`read_student_notebook`; None if not submitted
        (the release's blank cells are used).
    answer_names : dict, optional
        Part id -> the name its answer has in the notebook (the checker's
        ``PartSpec.answer``), named by the stub that replaces the part's hidden tests.

    Notes
    -----
    Nothing of the student's notebook but cell sources is kept: its cell and notebook
    metadata, attachments and outputs are not carried over (the release's are), so they cannot
    be large or active. Sources are cleaned (:func:`autograder.protocol.clean_text`) and
    markdown is made inert (:func:`clean_markdown`).

    A test cell is the release's text, what nbgrader shows the student (the visible tests),
    followed, if the source's cell held more (hidden tests), by :func:`hidden_tests_stub`:
    no hidden test code reaches the kernel, where a hook (``pre_run_cell``, ``In``,
    ``sys.settrace``) of the student's could print it into the feedback.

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
                        answers[gid] = _student_text(cell)
                    else:
                        notes.append(f"answer cell {gid} changed type; the blank was used")
                        answers[gid] = None
                continue
            if not cell.source.strip() or _normal(cell.source) in release_texts:
                continue  # a copy of a cell of the release (its metadata lost): not the student's
            maker = (nbformat.v4.new_code_cell if cell.cell_type == "code"
                     else nbformat.v4.new_markdown_cell)
            extra = maker(_student_text(cell))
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
            visible = release_cell.source
            if _normal(source_cell.source) != _normal(visible):
                stub = hidden_tests_stub((answer_names or {}).get(gid))
                visible = f"{visible.rstrip()}\n{stub}" if visible.strip() else stub
            cells.append(_clean(release_cell, source=visible))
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


# -- making what a student wrote safe to record and to open ------------------------------------

#: Output types a page may show: everything else (scripts, widgets, unknown types) is dropped.
_SAFE_IMAGES = ("image/png", "image/jpeg", "image/gif")
_BASE64 = re.compile(r"^[A-Za-z0-9+/=\s]*$")
_TAG_LIKE = re.compile(r"<[A-Za-z!/?]")
_MD_LINK = re.compile(r"(!?)(\[[^\]\n]*\]\(\s*)(<[^>\n]*>|(?:[^\s()]|\([^\s()]*\))*)")
_MD_REFDEF = re.compile(r"(?m)^( {0,3}\[[^\]\n]+\]:[ \t]*)(<[^>\n]*>|\S+)")
_SCRIPT_SCHEME = re.compile(r"(?i)(java|vb|live)(\s|&#?\w+;?)*script(\s|&#?\w+;?)*:")
# MathJax commands that make links, load extensions or set CSS (an external url()).
_MATHJAX_ACTIVE = re.compile(r"\\(href|url|style|class|cssId|require|unicode)(?![A-Za-z])")


def _plain_target(target: str) -> str:
    target = html.unescape(target.strip().strip("<>"))
    return "".join(c for c in target if c > " ").lower()


def _safe_link(target: str, image: bool) -> bool:
    plain = _plain_target(target)
    if image:
        return plain.startswith(("data:image/png", "data:image/jpeg", "data:image/gif",
                                 "attachment:"))
    if plain.startswith(("http://", "https://", "mailto:", "#")):
        return True
    return ":" not in plain.split("/", 1)[0]  # relative, with no scheme


def _attribute_filter(element, attribute, value):
    if attribute == "src":
        return value if _safe_link(value, image=True) else None
    if attribute == "href":
        return value if _safe_link(value, image=False) else None
    return value


def clean_html(text: str) -> str:
    """Sanitize an HTML fragment: no script, handler, frame, form, style or remote resource.

    Uses nh3 (Ammonia): only its list of harmless tags and attributes survives; ``src`` only
    as an inline ``data:image/...`` (or a notebook ``attachment:``), ``href`` only to http(s),
    mailto, a fragment or a relative path.

    Examples
    --------
    >>> clean_html('<b onclick="x()">hi</b><script>alert(1)</script>')
    '<b>hi</b>'
    >>> clean_html('<img src="http://evil.example/t.png" alt="t">')
    '<img alt="t">'

    """
    return nh3.clean(clean_text(text), url_schemes={"http", "https", "mailto", "data",
                                                    "attachment"},
                     attribute_filter=_attribute_filter, link_rel="noopener noreferrer")


def _neutralize(text: str) -> str:
    text = _SCRIPT_SCHEME.sub("blocked:", text)
    return _MATHJAX_ACTIVE.sub(r"\\mathrm", text)


def clean_markdown(text: str) -> str:
    r"""Make a student's markdown inert but keep it readable.

    Embedded HTML goes through :func:`clean_html` (only when the text has something that
    looks like a tag, so plain markdown and math are left as written); link and image targets
    that are not safe become ``#blocked``; ``javascript:`` and MathJax's active commands
    (``\href``, ``\style``...) are neutralized.

    Examples
    --------
    >>> clean_markdown("$a < b$ and **bold**")
    '$a < b$ and **bold**'
    >>> clean_markdown('x <img src=x onerror=alert(1)> [a](javascript:alert(1))')
    'x <img> [a](#blocked)'
    >>> clean_markdown("![t](https://evil.example/t.png)")
    '![t](#blocked)'

    """
    text = clean_text(text)
    if _TAG_LIKE.search(text):
        text = clean_html(text)
        # Ammonia escapes text; ">" and "&" cannot open a tag, and markdown needs ">" for
        # quotes: undo those two escapes ("<" stays escaped).
        text = text.replace("&gt;", ">").replace("&amp;", "&")

    def link(match):
        image, head, target = match.groups()
        return match.group(0) if _safe_link(target, bool(image)) else f"{image}{head}#blocked"

    def refdef(match):
        head, target = match.groups()
        return match.group(0) if _safe_link(target, image=True) else f"{head}#blocked"

    text = _MD_LINK.sub(link, text)
    text = _MD_REFDEF.sub(refdef, text)
    return _neutralize(text)


def _svg_as_image(svg: str) -> str:
    # An SVG shown through <img> runs no script and loads nothing.
    data = base64.b64encode(clean_text(svg).encode("utf-8")).decode("ascii")
    return f'<img src="data:image/svg+xml;base64,{data}" alt="SVG image">'


def clean_data(data) -> tuple[dict, list]:
    """Return a display output's data with only inert representations, and what was dropped."""
    kept, dropped = {}, []
    if not isinstance(data, dict):
        return {"text/plain": "[output removed: malformed]"}, ["malformed output"]
    for mime, value in data.items():
        if isinstance(value, list) and all(isinstance(v, str) for v in value):
            value = "".join(value)
        if not isinstance(value, str):
            dropped.append(clean_text(mime, 80))
            continue
        if mime == "text/plain":
            kept[mime] = clean_text(value)
        elif mime == "text/html":
            kept[mime] = clean_html(value)
        elif mime == "text/markdown":
            kept[mime] = clean_markdown(value)
        elif mime == "text/latex":
            kept[mime] = _neutralize(clean_text(value))
        elif mime in _SAFE_IMAGES and _BASE64.match(value):
            kept[mime] = value
        elif mime == "image/svg+xml":
            kept.setdefault("text/html", _svg_as_image(value))
        else:
            dropped.append(clean_text(mime, 80))
    if "image/svg+xml" in data and "text/html" in data and isinstance(data["text/html"], str):
        kept["text/html"] = clean_html(data["text/html"])
    if not kept:
        kept["text/plain"] = "[output removed: " + (", ".join(dropped) or "empty") + "]"
    return kept, dropped


def clean_outputs(outputs, limit: int = MAX_OUTPUT_BYTES) -> tuple[list, list]:
    """Return a code cell's outputs made inert and capped, and notes on what was cut.

    Stream and error text is cleaned (:func:`autograder.protocol.clean_text`); display data
    keeps only plain text, sanitized HTML/markdown/LaTeX, base64 PNG/JPEG/GIF and SVG shown as
    an image; output metadata is dropped; outputs beyond ``limit`` bytes are cut with a note.
    """
    kept, notes, used = [], [], 0
    for out in outputs if isinstance(outputs, list) else []:
        if not isinstance(out, dict):
            continue
        kind = out.get("output_type")
        if kind == "stream":
            new = nbformat.v4.new_output(
                "stream", name="stderr" if out.get("name") == "stderr" else "stdout",
                text=clean_text(out.get("text") if isinstance(out.get("text"), str)
                                else "".join(t for t in out.get("text") or []
                                             if isinstance(t, str))))
        elif kind == "error":
            trace = out.get("traceback")
            new = nbformat.v4.new_output(
                "error", ename=clean_text(out.get("ename", ""), 200),
                evalue=clean_text(out.get("evalue", ""), 2000),
                traceback=[clean_text(t) for t in trace if isinstance(t, str)][:200]
                if isinstance(trace, list) else [])
        elif kind in ("display_data", "execute_result"):
            data, dropped = clean_data(out.get("data"))
            if dropped:
                notes.append("removed output types: " + ", ".join(sorted(set(dropped))))
            new = nbformat.v4.new_output(kind, data=data)
            if kind == "execute_result":
                count = out.get("execution_count")
                new.execution_count = count if type(count) is int else None
        else:
            notes.append(f"removed an output of type {clean_text(kind, 40)!r}")
            continue
        size = len(json.dumps(new))
        if used + size > limit:
            kept.append(nbformat.v4.new_output(
                "stream", name="stdout",
                text=f"[output cut: over {limit // 1024} KiB of output in this cell]\n"))
            notes.append(f"output cut at {limit // 1024} KiB in a cell")
            break
        used += size
        kept.append(new)
    return kept, notes


def clean_strings(obj):
    r"""Return a copy of a JSON-like value with every string made safe to record.

    Examples
    --------
    >>> clean_strings({"a\x00": ["x\udc80"]}) == {"a": ["x\ufffd"]}
    True

    """
    if isinstance(obj, str):
        return clean_text(obj)
    if isinstance(obj, dict):
        return type(obj)((clean_text(k), clean_strings(v)) for k, v in obj.items())
    if isinstance(obj, list | tuple):
        return [clean_strings(v) for v in obj]
    return obj
