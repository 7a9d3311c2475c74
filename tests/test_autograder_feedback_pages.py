"""`autograder feedback` says so when nbgrader writes fewer pages than there are notebooks."""

import os
import sys
import time

import pytest

from autograder.course.directory import Course, CourseError
from autograder.reports import feedback as fb


def _course(tmp_path, students):
    (tmp_path / "source" / "ps").mkdir(parents=True)
    for student in students:
        folder = tmp_path / "autograded" / student / "ps"
        folder.mkdir(parents=True)
        (folder / "ps.ipynb").write_text("{}", encoding="utf-8")
    return Course(tmp_path)


def _fake_nbgrader(write_for):
    """A stand-in for `nbgrader generate_feedback` that writes pages for some students only."""
    script = (
        "import pathlib\n"
        f"for s in {write_for!r}:\n"
        "    p = pathlib.Path('feedback') / s / 'ps' / 'ps.html'\n"
        "    p.parent.mkdir(parents=True, exist_ok=True)\n"
        "    p.write_text('<html><head></head><body>$x$</body></html>')\n"
    )
    return lambda *args: [sys.executable, "-c", script]


def test_every_page_written_returns_them_all(tmp_path, monkeypatch):
    course = _course(tmp_path, ["alice", "bob"])
    monkeypatch.setattr(fb, "nbgrader_command", _fake_nbgrader(["alice", "bob"]))
    pages = fb.feedback(course, "ps", progress=False, final=True)
    assert sorted(p.parent.parent.name for p in pages) == ["alice", "bob"]
    text = pages[0].read_text(encoding="utf-8")
    assert "_static/mathjax/tex-chtml.js" in text and "cdn" not in text.lower()


def test_a_missing_page_is_an_error_naming_the_student(tmp_path, monkeypatch):
    course = _course(tmp_path, ["alice", "bob"])
    # an old page of bob's from an earlier run must not count as written now
    old = tmp_path / "feedback" / "bob" / "ps" / "ps.html"
    old.parent.mkdir(parents=True)
    old.write_text("<html></html>", encoding="utf-8")
    past = time.time() - 3600
    os.utime(old, (past, past))
    monkeypatch.setattr(fb, "nbgrader_command", _fake_nbgrader(["alice"]))
    with pytest.raises(CourseError, match=r"wrote 1 of 2 feedback pages; none for bob/ps.html"):
        fb.feedback(course, "ps", progress=False, final=True)
    # alice's page was still written and fixed
    page = tmp_path / "feedback" / "alice" / "ps" / "ps.html"
    assert "_static/mathjax/tex-chtml.js" in page.read_text(encoding="utf-8")
