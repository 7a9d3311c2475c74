"""Accessibility of the built book (issue 21, item 11), in headless Chromium.

axe-core (the npm package pinned in ``tests/browser/package.json``, installed by
``make browser-deps``, a prerequisite of ``make pytest``) is injected into every page of the
site, with its experimental rules on (``label-content-name-mismatch`` is one), once the page
has loaded, MathJax has typeset it and, on camera_anatomy, the interactive figure is drawn
(``test_book_site.page_report``: the visit test_book_site.py's page test reads too): no
violation of impact moderate, serious or critical may remain. A keyboard-only walk through a
chapter then reaches, by Tab alone, the main content's first link, the search field and the
interactive figure.
Build the site first: ``python book/build.py``.
"""

from __future__ import annotations

import pytest
from test_book_site import (  # noqa: F401 - browser and server are fixtures
    FIGURE_PAGE,
    SITE,
    _pages,
    _Visit,
    _wait_for_figure,
    browser,
    page_report,
    server,
)

#: the impacts that fail the test (axe's scale: minor < moderate < serious < critical)
FAILING_IMPACTS = ("moderate", "serious", "critical")
#: Tab presses allowed to reach everything on the walk (the sidebar lists every chapter)
MAX_TABS = 600

# test_book_site.py's visit of each page runs axe too: this file's tests go to its worker.
pytestmark = pytest.mark.xdist_group("test_book_site")


@pytest.mark.parametrize("rel", _pages() if (SITE / "index.html").is_file() else ["<missing>"])
def test_page_has_no_moderate_or_worse_axe_violation(browser, server, rel):  # noqa: F811
    violations = page_report(browser, server, rel)["violations"]
    failing = [v for v in violations if v["impact"] in FAILING_IMPACTS]
    report = [
        f"{v['impact']} {v['id']}: {v['help']} at "
        + "; ".join(" ".join(node["target"]) for node in v["nodes"])
        for v in failing
    ]
    assert not failing, f"{rel}: {len(failing)} axe violations:\n" + "\n".join(report)


def _focused(page) -> dict:
    return page.evaluate(
        """() => { const e = document.activeElement;
            return {tag: e.tagName, id: e.id, href: e.getAttribute('href'),
                    cls: e.className && e.className.baseVal === undefined ? e.className : '',
                    label: e.getAttribute('aria-label'),
                    inMain: e.closest('main') !== null}; }"""
    )


def test_keyboard_walk_reaches_content_search_and_figure(browser, server):  # noqa: F811
    visit = _Visit(browser, server)
    try:
        page = visit.open(FIGURE_PAGE)
        _wait_for_figure(page)
        # the first link a reader can reach (the headings' permalinks show only on hover)
        first_link = page.evaluate(
            "() => document.querySelector('main article a[href]:not(.headerlink)')"
            ".getAttribute('href')")
        reached = {"first link": None, "search": None, "figure": None}
        walk = []
        for presses in range(1, MAX_TABS + 1):
            page.keyboard.press("Tab")
            focus = _focused(page)
            walk.append(focus)
            if reached["first link"] is None and focus["inMain"] and focus["tag"] == "A":
                reached["first link"] = focus
            if reached["search"] is None and "search-button" in focus["cls"]:
                reached["search"] = focus
                presses_to_search = presses
            if "frustum-interactive" in focus["cls"]:
                reached["figure"] = focus
                break
        missing = [name for name, focus in reached.items() if focus is None]
        assert not missing, f"Tab never reached {missing}; the walk: {walk}"
        assert reached["first link"]["href"] == first_link, reached["first link"]
        assert "camera" in (reached["figure"]["label"] or ""), reached["figure"]

        # Enter on the search button reached by Tab opens the search field, focused
        page.reload(wait_until="load")
        for _ in range(presses_to_search):
            page.keyboard.press("Tab")
        page.keyboard.press("Enter")
        field = page.locator("#pst-search-dialog input[name=q]")
        field.wait_for(state="visible", timeout=10000)
        assert page.evaluate(
            "() => document.activeElement.matches('#pst-search-dialog input[name=q]')")
        assert not visit.console, f"console errors: {visit.console}"
    finally:
        visit.close()
