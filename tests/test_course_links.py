"""Every "Read:" link a self-check or a feedback page can print lands in the built book.

The links start with the book's address (``c.Course.book_url`` in ``exercises/nbgrader_config.py``,
stamped into the release by ``make release``), followed by a page of the built site and a
section's anchor. The test collects them the way a student meets them: the released
``selfcheck.py`` run on every part with every catalogued mistake and with a blank answer, and
the feedback (``scoring.format_feedback``) of every part for every mistake on hidden cases; each
must name an existing page of ``_build/html`` and an ``id`` in it.

Build the site first (``make book``: the release, then ``python book/build.py``).
"""

from __future__ import annotations

import importlib.util
import json
import re
import sys
from pathlib import Path

import pytest
from coursecheck import kernel, public, scoring
from coursecheck.parts import ASSIGNMENTS, PARTS

ROOT = Path(__file__).resolve().parents[1]
SITE = ROOT / "_build" / "html"
RELEASE = ROOT / "exercises" / "release"
LINK = re.compile(r"Read: (\S+)")


def _built_site() -> Path:
    if not (SITE / "index.html").is_file():
        pytest.fail(f"{SITE} is missing: build the book first with `make book` (the release, "
                    "then python book/build.py)", pytrace=False)
    return SITE


def _released(assignment: str) -> Path:
    folder = RELEASE / assignment
    if not (folder / "selfcheck.json").is_file():
        pytest.fail(f"{folder} is missing: release the sets first with `make release`",
                    pytrace=False)
    return folder


def _shipped_module(folder: Path):
    """The release's own selfcheck.py, imported from its folder under a name of its own."""
    spec = importlib.util.spec_from_file_location(f"selfcheck_{folder.name}",
                                                  folder / "selfcheck.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def _not_answered(*args):
    raise NotImplementedError


def dead_link(url: str, base: str) -> str | None:
    """Return why ``url`` does not land in the built site, or None when it does."""
    if not url.startswith(base):
        return f"{url} does not start with the book's address {base}"
    page, _, anchor = url[len(base):].partition("#")
    path = SITE / page
    if not page.endswith(".html") or not path.is_file():
        return f"{url}: no page {page} in {SITE}"
    if not anchor:
        return f"{url}: no section anchor"
    if not re.search(rf'\bid="{re.escape(anchor)}"', path.read_text(encoding="utf-8")):
        return f"{url}: {page} has no element with id {anchor!r}"
    return None


def self_check_links(assignment: str) -> dict[str, set]:
    """Part id -> the links its released self-check prints, for each mistake and a blank."""
    folder = _released(assignment)
    module = _shipped_module(folder)
    data = module.load(folder / "selfcheck.json")
    links: dict[str, set] = {}
    for pid in data["parts"]:
        part = PARTS[pid]
        answers = list(part.mistakes.values())
        if part.kind == "function":
            answers.append(_not_answered)
        for answer in answers:
            try:
                module.self_check(pid, answer, data)
            except module.SelfCheckFailed as failed:
                links.setdefault(pid, set()).update(LINK.findall(str(failed)))
    return links


def feedback_links(pid: str) -> set:
    """The links the feedback of a function part prints for each of its mistakes."""
    cases = scoring.cases_for(pid, 20260101)
    links = set()
    for variant in PARTS[pid].mistakes.values():
        result = scoring.score_cases(pid, cases, kernel.evaluate(variant, cases))
        links.update(LINK.findall(scoring.format_feedback(result, points=1)))
    return links


def test_every_link_of_a_self_check_or_feedback_lands_in_the_built_book():
    _built_site()
    base = public.book_url()
    printed: dict[str, set] = {}
    for assignment in ASSIGNMENTS:
        shipped = json.loads((_released(assignment) / "selfcheck.json").read_text("utf-8"))
        assert shipped["book_base"] == base, assignment  # the release carries the address
        for pid, links in self_check_links(assignment).items():
            printed.setdefault(pid, set()).update(links)
    for pid, part in PARTS.items():
        if part.kind == "function":
            printed.setdefault(pid, set()).update(feedback_links(pid))
        printed.setdefault(pid, set()).add(scoring.book_link(pid))  # what any feedback says
    silent = sorted(pid for pid, links in printed.items() if not links)
    assert not silent, f"parts whose messages print no link: {silent}"
    every = set().union(*printed.values())
    dead = sorted(filter(None, (dead_link(url, base) for url in every)))
    assert not dead, f"{len(dead)} of {len(every)} links are dead:\n" + "\n".join(dead)
    assert len(every) > 20


def test_a_link_to_a_missing_page_or_section_is_dead():
    _built_site()
    base = "http://127.0.0.1:8000/"
    assert dead_link(base + "book/intro.html#no-such-section", base) is not None
    assert dead_link(base + "homogeneous_coordinates.html#sec-2d-points", base) is not None
    assert dead_link("http://elsewhere/book/intro.html", base) is not None
    good = base + public.book_section("ps1_to_homogeneous")
    assert dead_link(good, base) is None


def _config(tmp_path, monkeypatch, text: str) -> None:
    config = tmp_path / "nbgrader_config.py"
    config.write_text("c = get_config()  # noqa: F821\n" + text, encoding="utf-8")
    monkeypatch.setattr(public, "COURSE_CONFIG", config)
    monkeypatch.delenv("COURSE_BOOK_URL", raising=False)


def test_the_book_address_comes_from_the_course_configuration(tmp_path, monkeypatch):
    _config(tmp_path, monkeypatch, 'c.Course.book_url = "https://course.example.org/camera/"\n')
    assert public.book_url() == "https://course.example.org/camera/"
    assert scoring.book_link("ps1_to_homogeneous") == (
        "https://course.example.org/camera/book/homogeneous_coordinates.html#sec-2d-points")
    data = public.selfcheck_data("ps1_homogeneous")
    assert data["book_base"] == "https://course.example.org/camera/"
    monkeypatch.setenv("COURSE_BOOK_URL", "http://127.0.0.1:8001/")  # make site PORT=8001
    assert public.book_url() == "http://127.0.0.1:8001/"


@pytest.mark.parametrize(("setting", "message"), [
    ("", "sets no c.Course.book_url"),
    ('c.Course.book_url = "127.0.0.1:8000/"\n', "must be an http"),
    ('c.Course.book_url = "http://127.0.0.1:8000/book"\n', "ending with '/'"),
])
def test_a_missing_or_malformed_book_address_is_refused(tmp_path, monkeypatch, setting,
                                                        message):
    _config(tmp_path, monkeypatch, setting)
    with pytest.raises(ValueError, match=message):
        public.book_url()


def test_the_release_is_stamped_with_the_address_it_is_served_at(tmp_path, monkeypatch):
    sys.path.insert(0, str(ROOT / "exercises"))
    import build_source

    folder = tmp_path / "release" / "ps1_homogeneous"
    folder.mkdir(parents=True)
    shipped = json.loads((ROOT / "exercises" / "source" / "ps1_homogeneous" /
                          "selfcheck.json").read_text(encoding="utf-8"))
    (folder / "selfcheck.json").write_text(build_source.selfcheck_json(shipped), "utf-8")
    monkeypatch.setenv("COURSE_BOOK_URL", "http://127.0.0.1:8001/")
    assert build_source.stamp_release(tmp_path / "release") == [folder / "selfcheck.json"]
    stamped = json.loads((folder / "selfcheck.json").read_text(encoding="utf-8"))
    assert stamped == {**shipped, "book_base": "http://127.0.0.1:8001/"}
    assert build_source.stamp_release(tmp_path / "release") == []  # already stamped
