"""``autograder export`` and ``autograder feedback``: grades CSV, class report, feedback."""

from __future__ import annotations

import csv
import html
import io
import subprocess
import time
from pathlib import Path

from nbgrader import api

from .course import Course, CourseError, nbgrader_command, nbgrader_env
from .gradebook import course_id_of

#: nbgrader's own CSV columns (nbgrader.plugins.export.CsvExportPlugin), in its order.
NBGRADER_COLUMNS = ["assignment", "duedate", "timestamp", "student_id", "last_name",
                    "first_name", "email", "raw_score", "late_submission_penalty", "score",
                    "max_score"]


def _parts(course, assignment_row):
    """(notebook, grade cell or task name, points) of an assignment, in notebook order."""
    import nbformat

    from .course import grade_id_of

    names = []
    for notebook in sorted(assignment_row.notebooks, key=lambda n: n.name):
        path = course.step("release", None, assignment_row.name) / f"{notebook.name}.ipynb"
        order = {}
        if path.exists():
            for cell in nbformat.read(path, as_version=4).cells:
                if grade_id_of(cell):
                    order.setdefault(grade_id_of(cell), len(order))
        cells = list(notebook.grade_cells) + list(notebook.task_cells)
        cells.sort(key=lambda c: (order.get(c.name, 10**6), c.name))
        names.extend((notebook.name, c.name, float(c.max_score)) for c in cells)
    return names


def grade_rows(course: Course, assignment: str):
    """One dict per student: nbgrader's columns plus one column per graded part."""
    with api.Gradebook(course.db_url, course_id=course_id_of(course)) as gb:
        try:
            assignment_row = gb.find_assignment(assignment)
        except api.MissingEntry:
            raise CourseError(f"{assignment} is not in the gradebook") from None
        parts = _parts(course, assignment_row)
        rows = []
        for student in gb.students:
            row = dict.fromkeys(NBGRADER_COLUMNS, "")
            row.update(assignment=assignment, duedate=assignment_row.duedate or "",
                       student_id=student.id, last_name=student.last_name or "",
                       first_name=student.first_name or "", email=student.email or "",
                       max_score=assignment_row.max_score)
            try:
                submission = gb.find_submission(assignment, student.id)
            except api.MissingEntry:
                row.update(raw_score=0.0, late_submission_penalty=0.0, score=0.0,
                           submitted=False)
                row.update({name: 0.0 for _, name, _ in parts})
                rows.append(row)
                continue
            penalty = submission.late_submission_penalty or 0.0
            row.update(timestamp=submission.timestamp or "", raw_score=submission.score,
                       late_submission_penalty=penalty, score=submission.score - penalty,
                       submitted=True)
            for notebook in submission.notebooks:
                for grade in notebook.grades:
                    row[grade.name] = grade.score
            rows.append(row)
        return rows, parts


def export_csv(course: Course, assignment: str, output: Path | None = None) -> Path:
    """Write the grades CSV; default ``<course>/grades-<assignment>.csv``."""
    rows, parts = grade_rows(course, assignment)
    target = Path(output) if output else course.root / f"grades-{assignment}.csv"
    columns = NBGRADER_COLUMNS + [name for _, name, _ in parts]
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=columns, extrasaction="ignore")
    writer.writeheader()
    for row in rows:
        writer.writerow(row)
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text(buffer.getvalue(), encoding="utf-8")
    return target


def class_report(course: Course, assignment: str, folder: Path | None = None) -> Path:
    """Write the class report (HTML page and a score histogram PNG); return the page."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows, parts = grade_rows(course, assignment)
    submitted = [r for r in rows if r.get("submitted")]
    folder = Path(folder) if folder else course.root / "reports" / assignment
    folder.mkdir(parents=True, exist_ok=True)
    max_score = float(rows[0]["max_score"]) if rows else 0.0
    scores = [float(r["score"]) for r in submitted]

    fig, ax = plt.subplots(figsize=(6, 3.5), dpi=100)
    bins = max(1, min(20, int(max_score) or 1))
    ax.hist(scores, bins=bins, range=(0, max_score or 1), color="#3a6ea5", edgecolor="white")
    ax.set_xlabel(f"score (of {max_score:g})")
    ax.set_ylabel("students")
    ax.set_title(f"{assignment}: {len(scores)} submissions")
    fig.tight_layout()
    fig.savefig(folder / "histogram.png")
    plt.close(fig)

    lines = []
    for notebook, name, points in parts:
        got = [float(r.get(name) or 0.0) for r in submitted]
        full = sum(1 for g in got if points and g >= points - 1e-9)
        rate = full / len(got) if got else 0.0
        mean = (sum(got) / len(got) / points) if got and points else 0.0
        lines.append(f"<tr><td>{html.escape(notebook)}</td><td>{html.escape(name)}</td>"
                     f"<td>{points:g}</td><td>{rate:.0%}</td><td>{mean:.0%}</td></tr>")
    mean_total = sum(scores) / len(scores) if scores else 0.0
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{html.escape(assignment)}: class report</title>
<style>body{{font-family:sans-serif;margin:2em}}table{{border-collapse:collapse}}
td,th{{border:1px solid #ccc;padding:.3em .6em;text-align:left}}</style></head><body>
<h1>{html.escape(assignment)}: class report</h1>
<p>{len(submitted)} of {len(rows)} students submitted; mean score {mean_total:.2f} of
{max_score:g}.</p>
<h2>Parts</h2>
<table><tr><th>notebook</th><th>part</th><th>points</th><th>pass rate (full credit)</th>
<th>mean credit</th></tr>
{chr(10).join(lines)}
</table>
<h2>Scores</h2>
<img src="histogram.png" alt="histogram of the scores">
</body></html>
"""
    target = folder / "index.html"
    target.write_text(page, encoding="utf-8")
    return target


def feedback(course: Course, assignment: str, progress: bool = True) -> list:
    """Generate per-student HTML feedback with nbgrader's generate_feedback.

    The autograded notebooks' test cells hold the release's text (no hidden tests) and the
    trusted feedback messages, so that is what students see.

    Returns
    -------
    files : list of Path
        The feedback pages written.

    """
    course.check_assignment(assignment)
    autograded = sorted(course.root.glob(f"autograded/*/{assignment}/*.ipynb"))
    if not autograded:
        raise CourseError(f"nothing autograded for {assignment}: run `autograder grade` first")
    expected = [course.root / "feedback" / p.parent.parent.name / assignment /
                (p.stem + ".html") for p in autograded]
    started = time.time()
    proc = subprocess.Popen(
        nbgrader_command("generate_feedback", assignment, "--force",
                         f"--CourseDirectory.root={course.root}"),
        cwd=course.root, env=nbgrader_env(), stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT, text=True,
    )
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(expected), unit="page", desc="feedback")
    output = []
    import threading

    reader = threading.Thread(target=lambda: output.extend(proc.stdout), daemon=True)
    reader.start()
    done = 0
    while proc.poll() is None:
        time.sleep(0.5)
        now = sum(1 for p in expected if p.exists() and p.stat().st_mtime >= started - 1)
        if bar is not None and now > done:
            bar.update(now - done)
            done = now
    reader.join(5)
    if bar is not None:
        bar.close()
    if proc.returncode != 0:
        tail = "".join(output[-15:])
        raise CourseError(f"nbgrader generate_feedback failed:\n{tail}")
    return [p for p in expected if p.exists()]
