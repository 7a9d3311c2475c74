"""A page's text comes first, its math next, the rest after (issue 21, item 8).

What the budget (DOMContentLoaded <= 1 s, math typeset <= 3 s on every page) asks of the
pages, checked in a way the machine's load cannot make flaky:

* in the built HTML, no page's head has a script that holds the parser (a ``<script src>``
  without ``async`` or ``defer``) but :data:`BLOCKING_ALLOWED`; MathJax, the theme's JS and
  Font Awesome's icon kit are *late* scripts (``book/_ext/page_loading.py`` loads them at
  DOMContentLoaded); the search scripts are only on the search page; plotly.js only on the
  page with the interactive figure, through its deferred loader
  (``book/_ext/plotly_offline.py``);
* in Chromium, no script is render-blocking (``renderBlockingStatus``) but the allowed one,
  MathJax is fetched while the page is parsed and typesets the math after DOMContentLoaded
  (``MathJax.startup.promise`` resolves, every formula is typeset), and plotly.js is
  requested after the load event and the math, and the figure still renders.

The times themselves are measured by ``tests/bench/bench_book_pages.py`` (a benchmark, not a
timed test: the project's rule). Build the site first: ``python book/build.py``.
"""

from __future__ import annotations

import re

import pytest
from test_book_site import (  # noqa: F401 - browser and server are fixtures
    FIGURE,
    FIGURE_PAGE,
    SITE,
    _pages,
    _site_or_fail,
    _Visit,
    _wait_for_figure,
    browser,
    server,
)

PAGE = FIGURE_PAGE
#: Pages with math for the browser checks: the biggest (errata), one with \boldsymbol
#: (MathJax fetches an extension then), and the figure's page.
MATH_PAGES = ["book/errata.html", "book/intro.html", PAGE]

#: The one script allowed to hold the parser: 320 bytes, and the inline
#: ``DOCUMENTATION_OPTIONS.pagename = ...`` scripts after it need what it defines.
BLOCKING_ALLOWED = ("_static/documentation_options.js",)
LATE = "text/x-course-late"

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

_SCRIPT = re.compile(r"<script\b([^>]*)>", re.S)


_ATTR = re.compile(r"""([\w:-]+)(?:=(?:"([^"]*)"|'([^']*)'|([^\s"'>]+)))?""")


def _attrs(tag: str) -> dict[str, str]:
    """The attributes of a start tag's inside (the text after ``<script``)."""
    return {m.group(1).lower(): next((g for g in m.groups()[1:] if g is not None), "")
            for m in _ATTR.finditer(tag)}


def _html(rel: str) -> str:
    return (SITE / rel).read_text(encoding="utf-8")


def _head(html: str) -> str:
    return html.split("</head>", 1)[0]


def _scripts(fragment: str) -> list[dict[str, str]]:
    return [_attrs(m.group(1)) for m in _SCRIPT.finditer(fragment)]


def test_attribute_parser():
    tag = '<script defer="defer" src="a.js?v=1" data-late="2"></script>'
    assert _scripts(tag) == [{"defer": "defer", "src": "a.js?v=1", "data-late": "2"}]
    assert _scripts("<script defer src=\"b.js\">") == [{"defer": "", "src": "b.js"}]


@pytest.mark.parametrize("rel", _pages() if (SITE / "index.html").is_file() else ["<missing>"])
def test_no_script_holds_the_parser(rel):
    _site_or_fail()
    html = _html(rel)
    blocking = [s["src"] for s in _scripts(_head(html)) if "src" in s
                and not ({"async", "defer"} & s.keys()) and s.get("type") != "module"]
    assert all(src.split("?")[0].endswith(BLOCKING_ALLOWED) for src in blocking), (
        f"{rel}: scripts that hold the parser: {blocking}")
    for s in _scripts(html):
        src = s.get("src", "")
        if re.search(r"(tex-chtml[\w-]*|fontawesome|bootstrap|pydata-sphinx-theme)\.js", src):
            pytest.fail(f"{rel}: {src} is loaded before DOMContentLoaded, not late")
    late = [s for s in _scripts(html) if s.get("type") == LATE]
    assert all(s.get("data-src") and s.get("data-late") for s in late), late
    if rel != "index.html":  # Jupyter Book's redirect page has no theme
        names = {s["data-src"].split("?")[0].rsplit("/", 1)[-1] for s in late}
        assert {"fontawesome.js", "bootstrap.js", "pydata-sphinx-theme.js"} <= names, names
    if 'class="math' in html:
        assert any(re.search(r"/tex-chtml[\w-]*\.js$", s["data-src"]) for s in late), rel
        assert re.search(r'<link rel="preload" as="script" href="[^"]*tex-chtml[\w-]*\.js"',
                         _head(html)), f"{rel}: MathJax is not preloaded"
    search = {"searchtools.js", "language_data.js", "searchindex.js"}
    present = {s["src"].split("?")[0].rsplit("/", 1)[-1] for s in _scripts(html) if "src" in s}
    if rel == "search.html":
        assert search <= present, present
    else:
        assert not search & present, f"{rel}: search scripts on a page without search"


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


@pytest.mark.parametrize("rel", MATH_PAGES)
def test_text_first_then_math(browser, server, rel):  # noqa: F811
    visit = _Visit(browser, server)
    try:
        visit.context.add_init_script(LAST_MATH)
        page = visit.open(rel)
        page.wait_for_function("() => window.MathJax && MathJax.startup "
                               "&& MathJax.startup.promise", timeout=60000)
        page.evaluate("() => MathJax.startup.promise")
        timing = page.evaluate(
            """() => {
                const nav = performance.getEntriesByType('navigation')[0];
                const res = performance.getEntriesByType('resource');
                const mathjax = res.find(
                    e => /\\/tex-chtml[\\w-]*\\.js$/.test(e.name.split('?')[0]));
                return {ready: nav.domContentLoadedEventEnd, math: window.__lastMath,
                        mathjax: mathjax ? mathjax.startTime : null,
                        blocking: res.filter(e => e.renderBlockingStatus === 'blocking'
                                                  && e.initiatorType === 'script')
                                     .map(e => e.name),
                        formulas: document.querySelectorAll('.math').length,
                        typeset: document.querySelectorAll('mjx-container').length};
            }""")
        assert all(name.split("?")[0].endswith(BLOCKING_ALLOWED)
                   for name in timing["blocking"]), timing["blocking"]
        assert timing["formulas"] > 0 and timing["typeset"] > 0, timing
        assert timing["math"] is not None and timing["math"] >= timing["ready"], timing
        # fetched while the page is parsed (the preload), not only once it is there
        assert timing["mathjax"] is not None and timing["mathjax"] < timing["ready"], timing
        assert page.evaluate("() => document.querySelectorAll("
                             f"'script[type=\"{LATE}\"]').length") == 0
        assert page.evaluate("() => typeof bootstrap === 'object'")
        assert not visit.console, f"console errors: {visit.console}"
        assert not visit.failed, f"failed requests: {visit.failed}"
    finally:
        visit.close()


def test_plotly_comes_after_the_text_and_the_math(browser, server):  # noqa: F811
    visit = _Visit(browser, server)
    try:
        visit.context.add_init_script(LAST_MATH)
        page = visit.open(PAGE)
        _wait_for_figure(page)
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
