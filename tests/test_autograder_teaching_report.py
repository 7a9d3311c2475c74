"""The class report that helps teach (issue 23 item 8): per part difficulty, discrimination,
named mistakes, why parts got 0, attempts, lateness; a page per student; plots offline.

The gradebook is written through the autograder's own writer (``GradebookWriter.record``, as
``autograder grade`` does) with scores drawn at random, so every statistic is checked against
an independent computation (numpy, scipy.stats.pointbiserialr) of the same scores, and every
cause against the reasons the grader's own functions word.
"""

from __future__ import annotations

import html
import os
import re
import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
import tiny_course as T
from scipy import stats

from autograder.course.directory import Course
from autograder.gradebook.writer import GradebookWriter
from autograder.grading.results import CellFailure, why_not_ok
from autograder.reports.class_report import CAUSES, class_report, discrimination, zero_cause

PATH = f"{Path(sys.executable).parent}:{os.environ.get('PATH', '')}"
A = T.ASSIGNMENT
TO, FROM, WRITTEN = "ps1_to_homogeneous", "ps1_from_homogeneous", "written_answer"
POINTS = {TO: 2.0, FROM: 3.0, WRITTEN: 1.0}
TO_CELL = "cell 3 of 8 (to_homogeneous_answer)"
HOSTILE = '<script>alert("x")</script>&amp;'

# The grader's own wording of each cause (autograder.grading.results).
REASONS = {
    "time limit": "the cell that defines to_homogeneous failed: "
                  + CellFailure(2, TO_CELL, "time limit of 3 s reached").text(),
    "memory limit or kernel died": why_not_ok("died"),
    "syntax error": (f"function to_homogeneous is not defined because its cell, {TO_CELL}, "
                     "failed: syntax error at line 4: invalid syntax"),
    "exception raised": "the cell that defines to_homogeneous failed: "
                        + CellFailure(2, TO_CELL, "ValueError raised", "not done").text(),
}


def cli(course, *args):
    return subprocess.run(
        [sys.executable, "-m", "autograder", "--course", str(course), "--no-progress", *args],
        capture_output=True, text=True, env={**os.environ, "PATH": PATH}, timeout=900)


def _class(rng):
    """student -> (scores per part, ps1_to_homogeneous's cause or None, attempt, mistakes)."""
    plan = {}
    causes = [None] * 6 + list(REASONS) + ["not attempted", "not attempted",
                                           "grading failed"]
    for number, cause in enumerate(causes):
        to = 0.0 if cause else float(rng.choice([0.5, 1.0, 1.5, 2.0]))
        # from_homogeneous is right or wrong (point-biserial), likelier right for the strong.
        frm = 3.0 if rng.random() < 0.25 + 0.3 * to else 0.0
        written = float(rng.choice([0.0, 1.0]))
        if cause == "grading failed":  # the whole submission recorded as 0
            frm = written = 0.0
        mistakes = {FROM: ["drop_w_without_dividing"]} if frm == 0 and number % 2 else {}
        plan[f"s{number:02d}"] = ({TO: to, FROM: frm, WRITTEN: written}, cause,
                                  number % 3, mistakes)
    return plan


@pytest.fixture(scope="module")
def report(tmp_path_factory, tiny_released):
    root = tmp_path_factory.mktemp("teaching")
    course_dir = T.released_course(root / "course", tiny_released)
    course = Course(course_dir)
    plan = _class(np.random.default_rng(23))
    writer = GradebookWriter(course)
    try:
        for student, (scores, cause, attempt, mistakes) in plan.items():
            writer.gb.update_or_create_student(student, first_name=HOSTILE,
                                               last_name="O'Neil")
            status = "ok"
            comments = {}
            if cause == "not attempted":
                comments["to_homogeneous_answer"] = "No response."
                status = (f"{TO}: 0 (the cell that defines to_homogeneous failed: "
                          f"NotImplementedError raised in {TO_CELL})")
            elif cause == "grading failed":
                # As Grader._zero words it.
                status = ("grading failed twice (notebook is not valid JSON); recorded as 0 "
                          "(`grade --force --student ID` retries)")
            elif cause:
                status = f"{T.NOTEBOOK}: note; {TO}: 0 ({REASONS[cause]})"
            writer.record(A, student, None, {T.NOTEBOOK: dict(scores)}, {T.NOTEBOOK: comments},
                          {"digest": f"d-{student}", "run_id": "r", "score": sum(scores.values()),
                           "max_score": 6.0, "status": status, "seeds": {},
                           "attempt": attempt, "mistakes": mistakes})
    finally:
        writer.close()
    index = class_report(course, A)
    return {"course": course, "plan": plan, "index": index, "folder": index.parent,
            "page": index.read_text(encoding="utf-8")}


class _Links(HTMLParser):
    def __init__(self):
        super().__init__()
        self.urls, self.rows = [], []

    def handle_starttag(self, tag, attrs):
        self.urls.extend(v for k, v in attrs if k in ("src", "href") and v is not None)


def _cells(page, table_id):
    """Rows of the table with ``id=table_id`` as lists of cell texts."""
    body = page.split(f'id="{table_id}"', 1)[1].split("</table>", 1)[0]
    rows = []
    for row in re.findall(r"<tr>(.*?)</tr>", body, flags=re.S)[1:]:
        cells = re.findall(r"<td>(.*?)</td>", row, flags=re.S)
        rows.append([html.unescape(re.sub(r"<[^>]+>", " ", c)).split() for c in cells])
    return rows


def test_difficulty_and_discrimination_match_independent_computations(report):
    plan = report["plan"]
    table = {" ".join(row[2]): row for row in _cells(report["page"], "parts")}
    assert set(table) == set(POINTS)
    for part, points in POINTS.items():
        scores = np.array([plan[s][0][part] for s in sorted(plan)])
        rest = np.array([sum(v for k, v in plan[s][0].items() if k != part)
                         for s in sorted(plan)])
        difficulty = scores.mean() / points
        assert table[part][5] == [f"{difficulty:.0%}"], part
        full = np.mean(scores == points)
        assert table[part][4][0] == f"{full:.0%}"
        r = np.corrcoef(scores, rest)[0, 1]
        assert table[part][6] == [f"{r:.2f}"], part
    # The dichotomous part: the point-biserial r, by scipy.
    scores = np.array([plan[s][0][FROM] for s in sorted(plan)])
    rest = np.array([plan[s][0][TO] + plan[s][0][WRITTEN] for s in sorted(plan)])
    expected = stats.pointbiserialr(scores == 3.0, rest).statistic
    assert discrimination(scores, rest) == pytest.approx(expected)
    assert table[FROM][6] == [f"{expected:.2f}"]


def test_discrimination_is_undefined_without_spread_and_refuses_mismatched_input():
    assert discrimination([1, 1, 1], [0, 1, 2]) is None
    assert discrimination([0, 1], [0, 1]) is None
    with pytest.raises(ValueError, match="3 part scores but 2"):
        discrimination([0, 1, 1], [1, 2])


def test_named_mistakes_and_each_cause_are_counted(report):
    plan = report["plan"]
    table = {" ".join(row[2]): " ".join(w for w in sum(row[7:9], [])) for row in
             _cells(report["page"], "parts")}
    made = sum(1 for s in plan.values() if s[3])
    assert f"drop_w_without_dividing: {made} of {len(plan)}" in table[FROM]
    counts = {c: sum(1 for s in plan.values() if s[1] == c) for c in CAUSES}
    for cause, count in counts.items():
        if count:
            assert f"{cause}: {count}" in table[TO], (cause, table[TO])
    # The not-attempted students' status says NotImplementedError raised: it is counted
    # once, as not attempted.
    assert "exception raised: 1" in table[TO]
    # The submission graded as 0 whole: every part, and nothing else in the other parts.
    assert table[FROM].endswith(" grading failed: 1")
    assert table[WRITTEN].endswith("- grading failed: 1")


def test_zero_cause_reads_the_graders_wording():
    for cause, reason in REASONS.items():
        assert zero_cause(reason) == cause
    assert zero_cause(why_not_ok("timeout")) == "time limit"
    assert zero_cause(why_not_ok("skipped")) == "test cell failed"
    assert zero_cause("no answer was recorded") == "other"


def test_every_student_has_a_page_linked_from_the_class_page(report):
    folder, plan = report["folder"], report["plan"]
    parser = _Links()
    parser.feed(report["page"])
    pages = {u for u in parser.urls if u.startswith("students/")}
    assert pages == {f"students/{s}.html" for s in plan}
    for student, (scores, cause, attempt, mistakes) in plan.items():
        page = (folder / "students" / f"{student}.html").read_text(encoding="utf-8")
        rows = {" ".join(r[1]): r for r in _cells(page, "parts")}
        for part, score in scores.items():
            assert rows[part][2][:3] == [f"{score:g}", "of", f"{POINTS[part]:g}"]
        if cause:
            assert " ".join(rows[TO][3]).startswith(cause + ":")
        if cause == "grading failed":
            assert " ".join(rows[FROM][3]).startswith("grading failed: grading failed twice")
        if mistakes:
            assert rows[FROM][4] == ["drop_w_without_dividing"]
        assert 'id="lateness">no due date<' in page
        assert f"attempt graded:\n{attempt + 1}" in page or f"attempt graded: {attempt + 1}" \
            in " ".join(page.split())
        assert '<a href="../index.html">' in page
    attempts = [row[3] for row in _cells(report["page"], "students")]
    assert attempts == [[str(plan[s][2] + 1)] for s in sorted(plan)]
    resubmitted = sum(1 for s in plan.values() if s[2] > 0)
    assert f'<span id="resubmitted">{resubmitted} resubmitted</span>' in report["page"]


def test_plots_are_svg_and_no_page_loads_anything_from_the_network(report):
    folder = report["folder"]
    for name in ("histogram.svg", "parts.svg"):
        svg = (folder / name).read_text(encoding="utf-8")
        assert "<svg" in svg and "</svg>" in svg
        assert not re.search(r"""(?:src|href)\s*=\s*["']\s*(?:https?:)?//""", svg)
        assert name in report["page"]
    assert (folder / "histogram.png").read_bytes().startswith(b"\x89PNG")
    pages = [report["index"], *sorted((folder / "students").glob("*.html"))]
    assert len(pages) == 1 + len(report["plan"])
    for path in pages:
        parser = _Links()
        parser.feed(path.read_text(encoding="utf-8"))
        for url in parser.urls:
            assert not re.match(r"\s*(?:[a-z]+:|//)", url, flags=re.I), (path, url)
            assert (path.parent / url).is_file(), (path, url)


def test_hostile_names_are_escaped(report):
    page = (report["folder"] / "students" / "s00.html").read_text(encoding="utf-8")
    assert "<script" not in page and HOSTILE not in page
    # What a browser shows is the name as typed, ampersands and all.
    heading = page.split("<h1>", 1)[1].split("</h1>", 1)[0]
    assert html.unescape(heading) == f"{A}: s00 ({HOSTILE} O'Neil)"


# A class graded for real, in jails (the submissions of test_autograder_causes): each cause
# as the grader records it, counted by the report. What each student did is known, so the
# expected cause is written down per student here, not derived by the report's own rules.
REAL_CAUSES = {"syntax-error": "syntax error", "timeout": "time limit",
               "infinite-loop": "time limit", "ignores-interrupt": "time limit",
               "memory": "memory limit or kernel died", "raises-first": "exception raised"}


@pytest.fixture(scope="module")
def real(tmp_path_factory, tiny_released):
    import nbformat
    from test_autograder_causes import CELL_TIMEOUT, CLASS, MEMORY_MIB

    root = tmp_path_factory.mktemp("teaching-real")
    course = T.released_course(root / "course", tiny_released)
    release_nb = nbformat.read(course / "release" / A / f"{T.NOTEBOOK}.ipynb", 4)
    for student, (a_cell, _, _) in CLASS.items():
        nb = T.student_notebook(release_nb, {"to_homogeneous_answer": a_cell,
                                             "from_homogeneous_answer": T.CORRECT[
                                                 "from_homogeneous_answer"]})
        T.write_submission(root / "inbox", student, nb)
    assert cli(course, "collect", A, str(root / "inbox")).returncode == 0
    graded = cli(course, "grade", A, "--jobs", "2", "--cell-timeout", str(CELL_TIMEOUT),
                 "--max-restarts", "0", "--memory-limit", str(MEMORY_MIB * 2**20),
                 "--output-limit", "200000")
    assert graded.returncode == 0, graded.stdout + graded.stderr
    made = cli(course, "report", A)
    assert made.returncode == 0, made.stderr
    return course, list(CLASS)


def test_a_really_graded_class_has_each_cause_counted(real):
    course, students = real
    page = (course / "reports" / A / "index.html").read_text(encoding="utf-8")
    table = {" ".join(row[2]): " ".join(sum(row[8:9], [])) for row in _cells(page, "parts")}
    expected = {}
    for cause in REAL_CAUSES.values():
        expected[cause] = expected.get(cause, 0) + 1
    said = dict(re.findall(r"([a-z ]+): (\d+)", table[TO].replace("<br>", " ")))
    assert {k.strip(): int(v) for k, v in said.items()} == expected, table[TO]
    assert table[FROM] == "-"  # B is judged on its own: every student's B scored
    # Nobody touched the written answer: nbgrader's "No response." on every one.
    assert table[WRITTEN] == f"not attempted: {len(students)}"
    assert "1 with output cut at the output limit" in " ".join(page.split())
    for student in students:
        own = (course / "reports" / A / "students" / f"{student}.html").read_text()
        rows = {" ".join(r[1]): " ".join(r[3]) for r in _cells(own, "parts")}
        cause = REAL_CAUSES.get(student)
        assert rows[TO].startswith(f"{cause}:") if cause else rows[TO] == "-", (student,
                                                                                 rows[TO])
