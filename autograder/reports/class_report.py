"""The class report: what to teach again, on self-contained pages that work offline.

The page ``index.html`` shows, per part, over the students whose part is graded (written
parts nobody graded yet are left out, and the page says how many):

* the pass rate (share of full credit) and the difficulty (mean credit, as a share of the
  part's points: 1 is easy);
* the discrimination: the corrected item-total correlation, Pearson's r of the part's
  score against the rest of the student's raw total (every other graded part), which for a
  part scored 0 or full is the point-biserial correlation. Near 0 or below, the part does
  not separate the students who did well overall from the others;
* the named mistakes with how many students made each (the checker's ``Score.mistakes``,
  recorded per attempt by ``autograder grade``);
* why parts got 0 (:data:`CAUSES`): not attempted (every answer cell of the part left as
  released, nbgrader's "No response."), or the cause the grader recorded in the journal's
  status (time limit, memory limit or a dead kernel, syntax error, another exception).

Per student: the score (late penalty applied), the lateness, the attempt graded (how many
times the submission was collected), a link to the feedback pages and to a page of their own
(``students/STUDENT.html``: each part's score, its cause and named mistakes). The plots (the
score histogram; each part's difficulty against its discrimination) are drawn by
matplotlib (Agg) into SVG files beside the page (the histogram also as ``histogram.png``).
Every page is rendered from a Jinja2 template (``templates/``) with autoescaping, after
:func:`autograder.protocol.clean_text` of every value; the pages load nothing from the
network, so they open from a file, offline.
"""

from __future__ import annotations

import io
import os
from collections import Counter
from functools import lru_cache
from pathlib import Path

import jinja2
import nbformat
import numpy as np
from markupsafe import Markup
from nbgrader import api
from sqlalchemy import text

from autograder.course.directory import Course, grade_id_of, is_solution, is_test, nb_meta
from autograder.gradebook.writer import course_id_of, latest_attempts
from autograder.protocol import clean_text
from autograder.reports.export import grade_rows

__all__ = ["CAUSES", "class_report", "discrimination", "part_statistics", "render",
           "zero_cause"]

#: Why a part got 0, as the report counts it, in the order the page lists them.
CAUSES = ("not attempted", "time limit", "memory limit or kernel died", "syntax error",
          "exception raised", "test cell failed", "grading failed", "other")

# The grader's reasons (autograder.grading.results), most specific first: the root cause
# of "function F is not defined because its cell ... failed: syntax error" is the syntax
# error, so the limits and syntax errors are looked for before the generic words.
_CAUSE_WORDS = (
    ("time limit", ("time limit", "ran out of time")),
    ("memory limit or kernel died", ("memory limit", "kernel died")),
    ("syntax error", ("syntax error",)),
    ("exception raised", (" raised",)),
    ("test cell failed", ("test cell",)),
)
#: The note the grader records on a submission whose output it cut (the part still counts).
_OUTPUT_CUT = "output limit reached"
#: The end of the status of a submission the grader could not grade and recorded as 0
#: whole (``Grader._zero``: "grading failed twice (...); recorded as 0", "could not be
#: recorded (...); recorded as 0").
_RECORDED_AS_ZERO = "recorded as 0"
#: nbgrader's auto comment on an answer cell left exactly as released.
_NO_RESPONSE = "No response."


@lru_cache(maxsize=1)
def _environment():
    def finalize(value):
        # Every value printed goes through clean_text (no control character reaches a page);
        # autoescaping then escapes it. Markup is ours (none holds student text).
        if isinstance(value, Markup) or not isinstance(value, str):
            return value
        return clean_text(value)

    return jinja2.Environment(
        loader=jinja2.FileSystemLoader(Path(__file__).parent / "templates"),
        autoescape=True, finalize=finalize, undefined=jinja2.StrictUndefined,
        trim_blocks=True, lstrip_blocks=True)


def render(template: str, **context) -> str:
    """Render ``templates/<template>`` with autoescaping; return the page."""
    return _environment().get_template(template).render(**context)


def zero_cause(reason: str) -> str:
    """Return the :data:`CAUSES` entry of a reason the grader gave for a part's 0.

    Examples
    --------
    >>> zero_cause("function f is not defined because its cell, cell 3 of 8 (f_code), "
    ...            "failed: syntax error at line 4")
    'syntax error'
    >>> zero_cause("its test cell ran out of time")
    'time limit'

    """
    text = reason.lower()
    for cause, words in _CAUSE_WORDS:
        if any(word in text for word in words):
            return cause
    return "other"


def _zero_reasons(status: str, parts) -> dict:
    """Part -> the reason of its 0 in a journal status (``"PART: 0 (REASON)"`` lines)."""
    found = {}
    for part in parts:
        marker = f"{part}: 0 ("
        at = status.find(marker)
        if at < 0:
            continue
        # The reason runs to its closing parenthesis (reasons nest "(cell_id)").
        depth, start = 1, at + len(marker)
        end = start
        while end < len(status) and depth:
            depth += {"(": 1, ")": -1}.get(status[end], 0)
            end += 1
        found[part] = status[start:end - 1] if depth == 0 else status[start:]
    return found


def _answer_cells(course, assignment) -> dict:
    """Part -> the answer cells (grade ids) it judges, from the release notebooks.

    A test cell judges the answer cells since the previous test cell (the notebooks put each
    part's answer before its test); a written answer (graded and a solution) is its own.
    """
    cells = {}
    for path in sorted(course.step("release", None, assignment).glob("*.ipynb")):
        pending = []
        for cell in nbformat.read(path, as_version=4).cells:
            gid, meta = grade_id_of(cell), nb_meta(cell)
            if gid is None:
                continue
            if is_test(cell):
                cells[gid], pending = pending, []
            elif is_solution(cell) and meta.get("grade"):
                cells[gid] = [gid]
            elif is_solution(cell) and not meta.get("task"):
                # A task is a part of its own, graded by a person; nbgrader says nothing
                # of its text.
                pending.append(gid)
    return cells


def _gradebook_facts(course, assignment) -> dict:
    """Student -> ``mistakes``, ``attempt``, ``status`` and ``unanswered`` (answer cells)."""
    facts = {}
    with api.Gradebook(course.db_url, course_id=course_id_of(course)) as gb:
        for student, (attempt, named) in latest_attempts(gb.db, assignment).items():
            facts.setdefault(student, {})["mistakes"] = named
            facts[student]["attempt"] = attempt
        try:
            rows = gb.db.execute(text("SELECT student, status FROM autograder_journal "
                                      "WHERE assignment = :a"), {"a": assignment}).fetchall()
        except Exception:  # noqa: BLE001 - a gradebook nobody graded with the autograder
            gb.db.rollback()
            rows = []
        for student, status in rows:
            facts.setdefault(student, {})["status"] = status or ""
        try:
            assignment_row = gb.find_assignment(assignment)
        except api.MissingEntry:
            return facts
        for submission in assignment_row.submissions:
            unanswered = {comment.name for notebook in submission.notebooks
                          for comment in notebook.comments
                          if (comment.auto_comment or "").strip() == _NO_RESPONSE}
            facts.setdefault(submission.student_id, {})["unanswered"] = unanswered
        gb.db.commit()
    return facts


def _student_causes(fact, parts, answer_cells) -> dict:
    """Part -> (cause, reason) of each part that got 0 for a stated reason."""
    unanswered = fact.get("unanswered", set())
    status = fact.get("status", "")
    reasons = _zero_reasons(status, parts)
    failed = status if _RECORDED_AS_ZERO in status else None
    causes = {}
    for part in parts:
        own = answer_cells.get(part, [])
        if own and all(cell in unanswered for cell in own):
            causes[part] = ("not attempted", "every answer cell of the part is as released")
        elif part in reasons:
            causes[part] = (zero_cause(reasons[part]), reasons[part])
        elif failed:
            causes[part] = ("grading failed", clean_text(failed, 300))
    return causes


def discrimination(part_scores, rest_scores) -> float | None:
    """Return Pearson's r of a part's scores against the rest of the totals.

    With the part left out of the total (the corrected item-total correlation), a part does
    not correlate with itself; for scores of 0 or full credit this is the point-biserial r.

    Returns
    -------
    float or None
        None with fewer than three students or when either side does not vary (r is
        undefined).

    """
    x = np.asarray(part_scores, dtype=float)
    y = np.asarray(rest_scores, dtype=float)
    if x.shape != y.shape:
        raise ValueError(f"{x.size} part scores but {y.size} rest scores")
    if x.size < 3 or np.ptp(x) == 0 or np.ptp(y) == 0:
        return None
    return float(np.corrcoef(x, y)[0, 1])


def part_statistics(rows, parts, facts, answer_cells=None) -> list:
    """Return ``(table, causes)``: per part its statistics, per student each part's 0 cause.

    Parameters
    ----------
    rows, parts
        :func:`autograder.reports.export.grade_rows`.
    facts : dict
        Student -> ``mistakes`` ({part: [names]}), ``status``, ``unanswered``.
    answer_cells : dict, optional
        Part -> its answer cells (for "not attempted").

    Returns
    -------
    table : list of dict
        Per part: ``notebook``, ``name``, ``points``, ``graded`` and ``waiting`` (students),
        ``pass_rate`` (share of full credit), ``difficulty`` (mean credit over points),
        ``discrimination`` (:func:`discrimination` against the rest of the raw total),
        ``mistakes`` and ``causes`` (``[(name, students)]``, most frequent first / in
        :data:`CAUSES` order).
    causes : dict
        Student -> {part: (cause, reason)}.

    """
    submitted = [r for r in rows if r.get("submitted")]
    names = [name for _, name, _ in parts]
    causes = {r["student_id"]: _student_causes(facts.get(r["student_id"], {}), names,
                                               answer_cells or {}) for r in submitted}
    table = []
    for notebook, name, points in parts:
        graded = [r for r in submitted if r.get(name) is not None]
        got = [float(r[name]) for r in graded]
        rest = [sum(float(r[n]) for n in names if n != name and r.get(n) is not None)
                for r in graded]
        full = sum(1 for g in got if points and g >= points - 1e-9)
        mistakes = Counter(m for r in submitted for m in dict.fromkeys(
            facts.get(r["student_id"], {}).get("mistakes", {}).get(name, [])))
        counted = Counter(causes[r["student_id"]][name][0] for r in graded
                          if name in causes[r["student_id"]])
        table.append({
            "notebook": notebook, "name": name, "points": points, "graded": len(got),
            "waiting": len(submitted) - len(graded),
            "pass_rate": full / len(got) if got else None,
            "difficulty": float(np.mean(got)) / points if got and points else None,
            "discrimination": discrimination(got, rest),
            "mistakes": mistakes.most_common(),
            "causes": [(c, counted[c]) for c in CAUSES if counted[c]],
        })
    return table, causes


def _figure():
    # matplotlib is imported here, and only for the figures: its backend is chosen first.
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    # Text as paths: the SVG holds no font name and needs none installed where it opens.
    plt.rcParams["svg.fonttype"] = "path"
    return plt


def _save_svg(fig, path: Path):
    buffer = io.StringIO()
    # No metadata: the default names the SVG's RDF type by a URL, the page needs nothing.
    fig.savefig(buffer, format="svg", metadata={"Date": None, "Creator": None,
                                                 "Format": None, "Type": None})
    path.write_text(buffer.getvalue(), encoding="utf-8")


def _histogram(scores, max_score, assignment, folder):
    """Draw the histogram as ``histogram.svg`` and ``histogram.png`` in ``folder``."""
    plt = _figure()
    from matplotlib.ticker import MaxNLocator  # after the backend's choice (_figure)

    fig, ax = plt.subplots(figsize=(6, 3.5), dpi=100)
    bins = max(1, min(20, int(max_score) or 1))
    ax.hist(scores, bins=bins, range=(0, max_score or 1), color="#3a6ea5", edgecolor="white")
    ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_xlabel(f"score (of {max_score:g})")
    ax.set_ylabel("students")
    ax.set_title(f"{assignment}: {len(scores)} submissions")
    fig.tight_layout()
    _save_svg(fig, folder / "histogram.svg")
    fig.savefig(folder / "histogram.png", format="png")
    plt.close(fig)


def _item_plot(table, folder):
    """Draw each part's difficulty against its discrimination as ``parts.svg``."""
    plt = _figure()
    fig, ax = plt.subplots(figsize=(6, 4), dpi=100)
    shown = [p for p in table if p["difficulty"] is not None
             and p["discrimination"] is not None]
    ax.axhline(0.2, color="#bbbbbb", linestyle="--", linewidth=1)
    ax.scatter([p["difficulty"] for p in shown], [p["discrimination"] for p in shown],
               color="#3a6ea5")
    for number, part in enumerate(table, start=1):
        if part in shown:
            ax.annotate(str(number), (part["difficulty"], part["discrimination"]),
                        textcoords="offset points", xytext=(4, 4))
    ax.set_xlim(-0.05, 1.05)
    ax.set_ylim(-1.05, 1.05)
    ax.set_xlabel("difficulty (mean credit: 1 = everyone full marks)")
    ax.set_ylabel("discrimination (r with the rest)")
    ax.set_title("parts (numbered as in the table)")
    fig.tight_layout()
    _save_svg(fig, folder / "parts.svg")
    plt.close(fig)


def _feedback_links(course, assignment, student, folder):
    pages = sorted((course.root / "feedback" / student / assignment).glob("*.html"))
    return [(Path(os.path.relpath(p, folder)).as_posix(), p.stem) for p in pages]


def _student_entry(course, assignment, row, parts, facts, causes, folder):
    """Return the facts of one student, for the class table and their own page."""
    student = row["student_id"]
    fact = facts.get(student, {})
    named = fact.get("mistakes", {})
    penalty = float(row["late_submission_penalty"] or 0)
    late = row["lateness"] + (f"; penalty {penalty:g} of raw {float(row['raw_score']):g}"
                              if penalty else "")
    own = causes.get(student, {})
    return {
        "id": student, "page": f"students/{student}.html",
        "name": " ".join(x for x in (row["first_name"], row["last_name"]) if x),
        "score": float(row["score"]), "raw": float(row["raw_score"]),
        "max_score": float(row["max_score"]), "waiting": list(row["waiting"]),
        "late": late, "attempt": fact.get("attempt"),
        "output_cut": _OUTPUT_CUT in fact.get("status", ""),
        "feedback": _feedback_links(course, assignment, student, folder),
        "student_feedback": _feedback_links(course, assignment, student, folder / "students"),
        "parts": [{"notebook": nb, "name": name, "points": points, "score": row.get(name),
                   "cause": own.get(name), "mistakes": list(dict.fromkeys(named.get(name, [])))}
                  for nb, name, points in parts],
    }


def _summary(rows, submitted, students):
    scores = [float(r["score"]) for r in submitted]
    attempts = [s["attempt"] + 1 for s in students if s["attempt"] is not None]
    return {
        "total": len(rows), "submitted": len(submitted),
        "max_score": float(rows[0]["max_score"]) if rows else 0.0,
        "mean": float(np.mean(scores)) if scores else 0.0,
        "median": float(np.median(scores)) if scores else 0.0,
        "late": sum(1 for r in submitted if r["late"].late),
        "waiting": sum(1 for r in submitted if r["waiting"]),
        "resubmitted": sum(1 for a in attempts if a > 1),
        "most_attempts": max(attempts, default=0),
        "output_cut": sum(1 for s in students if s["output_cut"]),
    }


def class_report(course: Course, assignment: str, folder: Path | None = None,
                 final: bool = False) -> Path:
    """Write the class report into ``folder``; return the path of its ``index.html``.

    Parameters
    ----------
    course : Course
        The course.
    assignment : str
        The assignment id (in the gradebook).
    folder : Path, optional
        Default ``COURSE/reports/ASSIGNMENT``; the student pages go to ``students/``.
    final : bool
        Count written answers nobody graded yet as 0 (as ``export --final``).

    """
    rows, parts = grade_rows(course, assignment, final)
    submitted = [r for r in rows if r.get("submitted")]
    folder = Path(folder) if folder else course.root / "reports" / assignment
    (folder / "students").mkdir(parents=True, exist_ok=True)
    facts = _gradebook_facts(course, assignment)
    table, causes = part_statistics(rows, parts, facts, _answer_cells(course, assignment))
    students = [_student_entry(course, assignment, r, parts, facts, causes, folder)
                for r in sorted(submitted, key=lambda r: r["student_id"])]
    summary = _summary(rows, submitted, students)
    _histogram([float(r["score"]) for r in submitted], summary["max_score"], assignment,
               folder)
    _item_plot(table, folder)
    for entry in students:
        page = render("class_student.html", assignment=assignment, student=entry)
        (folder / entry["page"]).write_text(page, encoding="utf-8")
    target = folder / "index.html"
    target.write_text(render("class_report.html", assignment=assignment, summary=summary,
                             parts=table, students=students, causes=CAUSES),
                      encoding="utf-8")
    return target
