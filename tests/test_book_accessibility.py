"""Accessibility of the built book (issue 21, item 11), in headless Chromium.

axe-core (the npm package pinned in ``tests/browser/package.json``, installed by
``make browser-deps``, a prerequisite of ``make pytest``) is injected into every page of the
site, with its experimental rules on (``label-content-name-mismatch`` is one), once the page
has loaded (and, on camera_anatomy, once the interactive figure is drawn): no violation of
impact moderate, serious or critical may remain. A keyboard-only walk through a chapter then
reaches, by Tab alone, the main content's first link, the search field and the interactive
figure.
Build the site first: ``python book/build.py``.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from test_book_site import SITE, _pages, _Visit, browser, server  # noqa: F401

AXE = Path(__file__).resolve().parent / "browser" / "node_modules" / "axe-core" / "axe.min.js"
#: the impacts that fail the test (axe's scale: minor < moderate < serious < critical)
FAILING_IMPACTS = ("moderate", "serious", "critical")
FIGURE_PAGE = "book/camera_anatomy.html"
FIGURE = "camera-frustum-3d"
#: Tab presses allowed to reach everything on the walk (the sidebar lists every chapter)
MAX_TABS = 600

#: axe's default rules (WCAG 2.x A and AA, best practices) and its experimental ones
RUN_AXE = """
() => axe.run(document, {
    resultTypes: ['violations'],
    rules: Object.fromEntries(
        axe.getRules(['experimental']).map(rule => [rule.ruleId, {enabled: true}])),
})
"""


def _axe_source() -> str:
    if not AXE.is_file():
        pytest.fail(f"{AXE} is missing: install the browser tests' npm packages with "
                    "`make browser-deps` (npm ci --prefix tests/browser)", pytrace=False)
    return AXE.read_text(encoding="utf-8")


def _wait_for_figure(page):
    page.wait_for_function(
        "id => { const gd = document.getElementById(id);"
        " return gd !== null && gd.querySelector('canvas') !== null; }",
        arg=FIGURE, timeout=60000)


@pytest.mark.parametrize("rel", _pages() if (SITE / "index.html").is_file() else ["<missing>"])
def test_page_has_no_moderate_or_worse_axe_violation(browser, server, rel):  # noqa: F811
    source = _axe_source()
    visit = _Visit(browser, server)
    try:
        page = visit.open(rel)
        if rel == "index.html":  # Jupyter Book's redirect to the root page
            page.wait_for_url("**/book/intro.html", timeout=15000)
            page.wait_for_load_state("load")
        if rel == FIGURE_PAGE:  # plotly adds its controls when it draws
            _wait_for_figure(page)
        page.add_script_tag(content=source)
        violations = page.evaluate(RUN_AXE)["violations"]
        failing = [v for v in violations if v["impact"] in FAILING_IMPACTS]
        report = [
            f"{v['impact']} {v['id']}: {v['help']} at "
            + "; ".join(" ".join(node["target"]) for node in v["nodes"])
            for v in failing
        ]
        assert not failing, f"{rel}: {len(failing)} axe violations:\n" + "\n".join(report)
    finally:
        visit.close()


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
