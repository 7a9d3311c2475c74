"""``autograder similarity``: pairs of submissions whose code is suspiciously similar.

An aid for the instructor, never a verdict and never a penalty: nothing here touches a grade.
The page lists the most similar pairs with both codes side by side and the shared spans
marked, for a person to read.

What is compared: each student's code from their submitted notebooks, the answer cells only
(the release's solution cells, matched by grade id) and the code cells the student added;
the release's other cells (setup, tests) are not theirs. The fingerprints are copydetect's
(winnowed k-grams of the code after its tokenizer has replaced every name by one letter and
dropped comments and whitespace, so renamed variables and changed comments do not hide a
copy, and reordered lines only split the shared spans). Every fingerprint of the release
notebooks' code (the starter code and stubs every student receives) is boilerplate,
removed before comparing, as copydetect's ``boilerplate_dirs`` does: identical starter code
makes no pair similar.

A pair's similarity is the smaller of the two shares (copydetect's: tokens of one file
found in the other, over its tokens): a short answer wholly contained in a long one scores
the short one's share on one side only, so it ranks below two answers that are each mostly
the other's. copydetect's own HTML report loads Bootstrap from a CDN; this page is ours,
loads nothing and escapes every student byte (Jinja2 autoescaping, after
:func:`autograder.protocol.clean_text`).
"""

from __future__ import annotations

import io
import itertools
from dataclasses import dataclass
from pathlib import Path

import nbformat
import numpy as np

from autograder.course.directory import CourseError, grade_id_of, is_solution, is_test
from autograder.grading.notebooks import BadNotebook, read_student_notebook
from autograder.protocol import clean_text
from autograder.reports.class_report import render

__all__ = ["Pair", "Submission", "release_code", "student_code", "similar_pairs",
           "similarity_report", "NOISE_THRESHOLD"]

#: Characters of filtered code (copydetect's ``noise_t``, its default): a shared run shorter
#: than this is noise (``return np.asarray(`` alone is not a copy).
NOISE_THRESHOLD = 25
#: Put between two cells of a student's code: a character the Python lexer keeps as one
#: token, so that it stays in copydetect's filtered text, where every k-gram across it is
#: dropped. Cells are separate pieces of code: without it, the end of one answer and the
#: start of the next cell's starter code make k-grams the release does not hold, and two
#: students who wrote next to nothing would share them. Taken out of the students' own text
#: first (a private-use character), and not shown.
CELL_BREAK = "\ue000"
#: Most characters of one student's code compared: 20 notebooks' worth of answers; beyond it
#: the code is cut (said on the page), so one huge file cannot make the report slow.
MAX_CODE = 200_000


@dataclass
class Submission:
    """One student's code, as compared and as shown."""

    student: str
    code: str
    problems: list


@dataclass
class Pair:
    """Two students' code and what copydetect found shared.

    ``shares`` are the shares of each one's tokens found in the other; ``spans`` the shared
    character ranges of each one's code, as ``[(start, end), ...]``.
    """

    first: Submission
    second: Submission
    shares: tuple
    tokens: int
    spans: tuple

    @property
    def similarity(self) -> float:
        """The smaller share: how much of each one is the other's."""
        return float(min(self.shares))


def _release_notebooks(course, assignment):
    """Return ``[(name, notebook)]`` of the release, or raise CourseError."""
    course.check_assignment(assignment)
    folder = course.step("release", None, assignment)
    paths = sorted(folder.glob("*.ipynb"))
    if not paths:
        raise CourseError(f"{assignment} has no released notebooks in {folder} "
                          "(run `autograder release` first)")
    return [(p.stem, nbformat.read(p, as_version=4)) for p in paths]


def release_code(course, assignment: str) -> str:
    """Return every code cell of the release notebooks: the code all students start from."""
    return "".join(f"{CELL_BREAK}\n{cell.source}\n"
                   for _, nb in _release_notebooks(course, assignment)
                   for cell in nb.cells if cell.cell_type == "code")


def _own_cells(nb, solution_ids, release_sources):
    """Yield ``(label, source)`` of the cells that are the student's in ``nb``."""
    for number, cell in enumerate(nb.cells, start=1):
        if cell.cell_type != "code" or not cell.source.strip():
            continue
        gid = grade_id_of(cell)
        # A cell with the id of a release cell that is not an answer (setup, a test) is the
        # release's, whatever the student did to it; one that is still the release's text
        # is not theirs either.
        if gid is not None and gid not in solution_ids:
            continue
        if cell.source.strip() in release_sources:
            continue
        yield (clean_text(gid or f"cell {number} (added)", 80),
               clean_text(cell.source).replace(CELL_BREAK, "\ufffd"))


def student_code(course, assignment: str) -> list:
    """Return a :class:`Submission` per student who submitted ``assignment``, by student id.

    A notebook that cannot be read is skipped and said in the submission's ``problems``.
    """
    notebooks = _release_notebooks(course, assignment)
    release_sources = {c.source.strip() for _, nb in notebooks for c in nb.cells
                       if c.cell_type == "code"}
    submitted = course.root / "submitted"
    found = []
    students = sorted(p.name for p in submitted.iterdir() if p.is_dir()) \
        if submitted.is_dir() else []
    for student in students:
        folder = course.step("submitted", student, assignment)
        if not folder.is_dir():
            continue
        parts, problems = [], []
        for name, release in notebooks:
            path = folder / f"{name}.ipynb"
            if not path.is_file():
                problems.append(f"{name}.ipynb not submitted")
                continue
            solution_ids = {grade_id_of(c) for c in release.cells
                            if is_solution(c) and not is_test(c) and c.cell_type == "code"}
            try:
                nb = read_student_notebook(path.read_bytes())
            except (BadNotebook, OSError) as exc:
                problems.append(f"{name}.ipynb not read: {clean_text(exc, 200)}")
                continue
            for label, source in _own_cells(nb, solution_ids, release_sources):
                # The header is a comment: copydetect's filter drops it, the page shows it.
                label = label.replace(CELL_BREAK, "\ufffd")
                parts.append(f"{CELL_BREAK}\n# --- {name}: {label} ---\n{source.rstrip()}\n")
        code = "\n".join(parts)
        if len(code) > MAX_CODE:
            code = code[:MAX_CODE]
            problems.append(f"code cut at {MAX_CODE} characters")
        found.append(Submission(clean_text(student, 80), code, problems))
    return found


def _fingerprint(code: str, boilerplate):
    """Return copydetect's fingerprint of ``code``, without the k-grams across two cells."""
    # copydetect is imported where it is used: it imports matplotlib.pyplot (over a second).
    from copydetect import CodeFingerprint
    from copydetect.utils import get_token_coverage

    # ``fp`` hands copydetect the text (it reads no file); the name only picks the lexer,
    # forced to Python anyway. win_size 1: copydetect's default (guarantee = noise).
    found = CodeFingerprint("answer.py", NOISE_THRESHOLD, 1, boilerplate, filter=True,
                            language="python", fp=io.StringIO(code))
    text, k = found.filtered_code, found.k
    if CELL_BREAK in text:
        kept = {}
        for value, starts in found.hash_idx.items():
            starts = [i for i in starts if CELL_BREAK not in text[i:i + k]]
            if starts:
                kept[value] = starts
        found.hash_idx, found.hashes = kept, set(kept)
        found.token_coverage = get_token_coverage(kept, k, len(text))
    return found


def _boilerplate(code: str):
    if not code.strip():
        return np.array([], dtype=np.int64)
    return np.unique(np.array(sorted(_fingerprint(code, None).hashes), dtype=np.int64))


def _spans(slices) -> list:
    if len(slices) == 0 or len(slices[0]) == 0:
        return []
    return [(int(a), int(b)) for a, b in zip(slices[0], slices[1], strict=True)]


def similar_pairs(submissions, boilerplate: str = "") -> list:
    """Return every pair with shared code, most similar first.

    Parameters
    ----------
    submissions : list of Submission
        From :func:`student_code`.
    boilerplate : str
        Code whose fingerprints are removed first (:func:`release_code`).

    Returns
    -------
    list of Pair
        Sorted by :attr:`Pair.similarity`, then shared tokens, then the students' ids.

    """
    from copydetect import compare_files  # (imports matplotlib.pyplot: see _fingerprint)

    excluded = _boilerplate(boilerplate)
    prints = [(s, _fingerprint(s.code, excluded)) for s in submissions if s.code.strip()]
    pairs = []
    for (a, fa), (b, fb) in itertools.combinations(prints, 2):
        tokens, shares, slices = compare_files(fa, fb)
        if tokens <= 0:
            continue
        pairs.append(Pair(a, b, (float(shares[0]), float(shares[1])), int(tokens),
                          (_spans(slices[0]), _spans(slices[1]))))
    pairs.sort(key=lambda p: (-p.similarity, -p.tokens, p.first.student, p.second.student))
    return pairs


def _segments(code: str, spans) -> list:
    """Split ``code`` into ``[(text, shared)]`` along the shared spans (escaped by Jinja)."""
    return [(text.replace(CELL_BREAK, ""), shared) for text, shared in _split(code, spans)]


def _split(code, spans):
    out, at = [], 0
    for start, end in sorted(spans):
        start, end = max(start, at), min(end, len(code))
        if start >= end:
            continue
        if start > at:
            out.append((code[at:start], False))
        out.append((code[start:end], True))
        at = end
    if at < len(code):
        out.append((code[at:], False))
    return out


def similarity_report(course, assignment: str, top: int = 20, folder: Path | None = None):
    """Write ``similarity.html`` into ``folder``; return ``(path, pairs)``.

    Parameters
    ----------
    course : autograder.course.directory.Course
        The course.
    assignment : str
        The assignment id (released, with submissions collected).
    top : int
        How many pairs the page shows (all pairs are returned).
    folder : Path, optional
        Default ``COURSE/reports/ASSIGNMENT``.

    Raises
    ------
    CourseError
        An unknown or unreleased assignment, or ``top`` below 1.

    """
    if top < 1:
        raise CourseError(f"--top must be at least 1 (got {top})")
    submissions = student_code(course, assignment)
    pairs = similar_pairs(submissions, release_code(course, assignment))
    folder = Path(folder) if folder else course.root / "reports" / assignment
    folder.mkdir(parents=True, exist_ok=True)
    shown = [{"rank": rank, "pair": pair,
              "first": _segments(pair.first.code, pair.spans[0]),
              "second": _segments(pair.second.code, pair.spans[1])}
             for rank, pair in enumerate(pairs[:top], start=1)]
    page = render("similarity.html", assignment=assignment, shown=shown, total=len(pairs),
                  submissions=submissions, noise=NOISE_THRESHOLD,
                  problems=[(s.student, p) for s in submissions for p in s.problems],
                  empty=[s.student for s in submissions if not s.code.strip()])
    target = folder / "similarity.html"
    target.write_text(page, encoding="utf-8")
    return target, pairs
