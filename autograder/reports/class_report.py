"""The class report: what to teach again, on one self-contained page that works offline.

Per part: the pass rate (share of full credit) and mean credit over the students whose part is
graded (written parts nobody graded yet are left out, and the page says how many), and the
named mistakes with how many students made each (the checker's ``Score.mistakes``, recorded
per attempt by ``autograder grade``). Per student: the score (late penalty applied), the
lateness and a link to the feedback pages. The histogram (integer student counts) is
embedded in the page as a PNG data URL; the page loads nothing, so it opens from a file,
offline.
"""

from __future__ import annotations

import base64
import html
import io
import os
from collections import Counter
from pathlib import Path

from autograder.course.directory import Course
from autograder.protocol import clean_text
from autograder.reports.export import grade_rows

__all__ = ["class_report"]


def _histogram(scores, max_score, assignment, folder) -> str:
    """Return the histogram as a PNG data URL (y axis: whole numbers of students).

    The same PNG is also written as ``histogram.png`` beside the page, to reuse elsewhere.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    fig, ax = plt.subplots(figsize=(6, 3.5), dpi=100)
    bins = max(1, min(20, int(max_score) or 1))
    ax.hist(scores, bins=bins, range=(0, max_score or 1), color="#3a6ea5", edgecolor="white")
    ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_xlabel(f"score (of {max_score:g})")
    ax.set_ylabel("students")
    ax.set_title(f"{assignment}: {len(scores)} submissions")
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    plt.close(fig)
    (folder / "histogram.png").write_bytes(buffer.getvalue())
    return "data:image/png;base64," + base64.b64encode(buffer.getvalue()).decode("ascii")


def _mistakes(course, assignment) -> dict:
    from nbgrader import api

    from autograder.gradebook.writer import course_id_of, latest_attempts

    with api.Gradebook(course.db_url, course_id=course_id_of(course)) as gb:
        return {student: named for student, (_, named) in
                latest_attempts(gb.db, assignment).items()}


def class_report(course: Course, assignment: str, folder: Path | None = None,
                 final: bool = False) -> Path:
    """Write ``index.html`` of the class report into ``folder``; return its path."""
    rows, parts = grade_rows(course, assignment, final)
    submitted = [r for r in rows if r.get("submitted")]
    folder = Path(folder) if folder else course.root / "reports" / assignment
    folder.mkdir(parents=True, exist_ok=True)
    max_score = float(rows[0]["max_score"]) if rows else 0.0
    scores = [float(r["score"]) for r in submitted]
    mistakes = _mistakes(course, assignment)

    def esc(text):
        # Recorded text is cleaned already; a page never shows a control character anyway.
        return html.escape(clean_text(text))

    lines = []
    for notebook, name, points in parts:
        got = [float(r[name]) for r in submitted if r.get(name) is not None]
        waits = sum(1 for r in submitted if r.get(name) is None)
        full = sum(1 for g in got if points and g >= points - 1e-9)
        rate = f"{full / len(got):.0%}" if got else "-"
        mean = f"{sum(got) / len(got) / points:.0%}" if got and points else "-"
        counts = Counter(m for r in submitted
                         for m in dict.fromkeys(mistakes.get(r["student_id"], {}).get(name, [])))
        named = "<br>".join(
            f"{esc(m)}: {n} of {len(submitted)} ({n / len(submitted):.0%})"
            for m, n in counts.most_common()) or "-"
        note = f" ({waits} not graded yet, left out)" if waits else ""
        lines.append(f"<tr><td>{esc(notebook)}</td><td>{esc(name)}</td><td>{points:g}</td>"
                     f"<td>{rate}{note}</td><td>{mean}</td><td>{named}</td></tr>")
    students = []
    for r in sorted(submitted, key=lambda r: r["student_id"]):
        pages = sorted((course.root / "feedback" / r["student_id"] / assignment).glob("*.html"))
        links = " ".join(
            f'<a href="{esc(Path(os.path.relpath(p, folder)).as_posix())}">{esc(p.stem)}</a>'
            for p in pages) or "no feedback generated yet"
        waits = f" (waiting: {esc(', '.join(r['waiting']))})" if r["waiting"] else ""
        penalty = float(r["late_submission_penalty"] or 0)
        late = esc(r["lateness"]) + (f"; penalty {penalty:g} of raw {float(r['raw_score']):g}"
                                     if penalty else "")
        students.append(f"<tr><td>{esc(r['student_id'])}</td><td>{float(r['score']):g}"
                        f"{waits}</td><td>{late}</td><td>{links}</td></tr>")
    waiting = sum(1 for r in submitted if r["waiting"])
    notice = (f"<p class=\"waiting\">{waiting} submission(s) have written answers not graded "
              "yet: those parts are left out of the pass rates and the scores count only what "
              "is graded (<code>autograder export --final</code> counts them as 0).</p>"
              if waiting else "")
    mean_total = sum(scores) / len(scores) if scores else 0.0
    late_count = sum(1 for r in submitted if r["late"].late)
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{esc(assignment)}: class report</title>
<style>body{{font-family:sans-serif;margin:2em}}table{{border-collapse:collapse}}
td,th{{border:1px solid #ccc;padding:.3em .6em;text-align:left;vertical-align:top}}
.waiting{{color:#8a5a00}}</style></head><body>
<h1>{esc(assignment)}: class report</h1>
<p>{len(submitted)} of {len(rows)} students submitted; mean score {mean_total:.2f} of
{max_score:g} (late penalties applied); <span id="late-count">{late_count} late</span>.</p>
{notice}
<h2>Parts</h2>
<table id="parts"><tr><th>notebook</th><th>part</th><th>points</th>
<th>pass rate (full credit)</th><th>mean credit</th><th>named mistakes (students)</th></tr>
{chr(10).join(lines)}
</table>
<h2>Scores</h2>
<img id="histogram" src="{_histogram(scores, max_score, assignment, folder)}"
 alt="histogram of the scores"> (also as <a href="histogram.png">histogram.png</a>)
<h2>Students</h2>
<table id="students"><tr><th>student</th><th>score</th><th>lateness</th><th>feedback</th></tr>
{chr(10).join(students)}
</table>
</body></html>
"""
    target = folder / "index.html"
    target.write_text(page, encoding="utf-8")
    return target
