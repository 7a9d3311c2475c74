"""The interactive figure's 4.8 MB plotly.js never holds a page back (issue 21, item 8).

In Chromium, from the local server: plotly.js is requested only after the page's load event
and after MathJax has typeset the page's math, by the deferred loader that
``book/_ext/plotly_offline.py`` adds to the one page with a figure, which still renders.
The time budgets (DOMContentLoaded <= 1 s and math typeset <= 3 s on every page) are
measured by ``tests/bench/bench_book_pages.py``, a benchmark, not here.
Build the site first: ``python book/build.py``.
"""

from __future__ import annotations

import re

from test_book_site import SITE, _site_or_fail, _Visit, browser, server  # noqa: F401

PAGE = "book/camera_anatomy.html"
FIGURE = "camera-frustum-3d"

#: Run before the page's own scripts: the time the last typeset formula entered the page.
LAST_MATH = """
window.__lastMath = null;
new MutationObserver(records => {
    for (const record of records) {
        for (const node of record.addedNodes) {
            if (node.nodeName === 'MJX-CONTAINER') { window.__lastMath = performance.now(); }
        }
    }
}).observe(document, {childList: true, subtree: true});
"""


def test_no_page_loads_plotly_in_its_head_or_runs_a_figure_before_it():
    _site_or_fail()
    for path in sorted(SITE.rglob("*.html")):
        html = path.read_text(encoding="utf-8")
        assert "plotly.min.js" not in re.sub(r"data-plotly=\"[^\"]*\"", "", html), path
        assert not re.search(r'<script(?: type="text/javascript")?>[^<]*Plotly\.newPlot',
                             html), path
    tags = re.findall(r"<script[^>]*data-plotly[^>]*>",
                      (SITE / PAGE).read_text(encoding="utf-8"))
    assert len(tags) == 1 and "defer" in tags[0], tags


def test_plotly_comes_after_the_text_and_the_math(browser, server):  # noqa: F811
    visit = _Visit(browser, server)
    try:
        visit.context.add_init_script(LAST_MATH)
        page = visit.open(PAGE)
        page.wait_for_function(
            "id => document.getElementById(id).querySelector('canvas') !== null",
            arg=FIGURE, timeout=60000)
        timing = page.evaluate(
            """() => {
                const nav = performance.getEntriesByType('navigation')[0];
                const lib = performance.getEntriesByType('resource').find(
                    e => e.name.split('?')[0].endsWith('/_static/plotly/plotly.min.js'));
                return {ready: nav.domContentLoadedEventEnd, load: nav.loadEventStart,
                        math: window.__lastMath, library: lib ? lib.startTime : null};
            }""")
        assert timing["library"] is not None, timing
        assert timing["math"] is not None, timing  # the page has formulas
        assert timing["library"] >= timing["load"] >= timing["ready"], timing
        assert timing["library"] >= timing["math"], timing
        assert page.locator(f"#{FIGURE}").is_visible()
        assert not visit.console, f"console errors: {visit.console}"
        assert not visit.failed, f"failed requests: {visit.failed}"
    finally:
        visit.close()
