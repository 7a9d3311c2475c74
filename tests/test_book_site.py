"""Browser test of the built book (_build/html) in real headless Chromium.

Serves the site from 127.0.0.1 on a random port, loads every page, and checks that
MathJax typeset every formula, every image loaded and has alt text, no request left
the machine, the console stayed clean, every internal link resolves, and the
search page finds the chapter on points at infinity.

Build the site first: ``python book/build.py``.
"""

from __future__ import annotations

import functools
import http.server
import re
import threading
import urllib.error
import urllib.parse
import urllib.request
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SITE = ROOT / "_build" / "html"
CHROMIUM = "/usr/bin/chromium"
LAUNCH_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
]
RAW_TEX = re.compile(r"\$\$|\\[A-Za-z]+|\\[\[\(]")


def _site_or_fail() -> Path:
    if not (SITE / "index.html").is_file():
        pytest.fail(
            f"{SITE} is missing: build the book first with `python book/build.py` "
            "(from the repository root)",
            pytrace=False,
        )
    return SITE


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format, *args):  # noqa: A002
        pass


@pytest.fixture(scope="module")
def server():
    site = _site_or_fail()
    handler = functools.partial(_QuietHandler, directory=str(site))
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{httpd.server_address[1]}"
    finally:
        httpd.shutdown()
        httpd.server_close()


@pytest.fixture(scope="module")
def browser():
    _site_or_fail()
    if not Path(CHROMIUM).exists():
        pytest.fail(f"{CHROMIUM} is missing: apt-get install -y chromium", pytrace=False)
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=LAUNCH_ARGS, headless=True)
        try:
            yield browser
        finally:
            browser.close()


def _pages() -> list[str]:
    site = _site_or_fail()
    pages = []
    for path in sorted(site.rglob("*.html")):
        rel = path.relative_to(site).as_posix()
        if rel.startswith(("_static/", "_sources/", "reports/")):
            continue
        pages.append(rel)
    return pages


class _Visit:
    """Open a page in a fresh context that records every request and console message."""

    def __init__(self, browser, server):
        self.server = server
        self.outside: list[str] = []
        self.failed: list[str] = []
        self.console: list[str] = []
        self.context = browser.new_context()
        self.context.route("**/*", self._route)
        self.page = self.context.new_page()
        self.page.on("console", self._on_console)
        self.page.on("pageerror", lambda exc: self.console.append(f"pageerror: {exc}"))
        self.page.on(
            "response",
            lambda r: self.failed.append(f"{r.status} {r.url}") if r.status >= 400 else None,
        )
        self.page.on("requestfailed", lambda r: self.failed.append(f"failed {r.url}"))

    def _route(self, route):
        url = route.request.url
        parsed = urllib.parse.urlparse(url)
        if parsed.scheme in ("data", "blob", "about") or (
            parsed.hostname == "127.0.0.1" and url.startswith(self.server)
        ):
            route.continue_()
        else:
            self.outside.append(url)
            route.abort()

    def _on_console(self, msg):
        if msg.type in ("error", "assert"):
            self.console.append(f"{msg.type}: {msg.text}")

    def open(self, rel: str):
        self.page.goto(f"{self.server}/{rel}", wait_until="load")
        return self.page

    def close(self):
        self.context.close()


def _wait_for_mathjax(page):
    has_math = page.evaluate("() => document.querySelectorAll('.math, span.math, div.math').length")
    if not has_math:
        return 0
    page.wait_for_function(
        "() => window.MathJax && MathJax.startup && MathJax.startup.promise", timeout=30000
    )
    page.evaluate("() => MathJax.startup.promise")
    return has_math


#: axe-core's browser build (the npm package pinned in ``tests/browser/package.json``, installed
#: by ``make browser-deps``), run on every page by :func:`page_report` for
#: ``test_book_accessibility.py``.
AXE = Path(__file__).resolve().parent / "browser" / "node_modules" / "axe-core" / "axe.min.js"
#: axe's default rules (WCAG 2.x A and AA, best practices) and its experimental ones
RUN_AXE = """
() => axe.run(document, {
    resultTypes: ['violations'],
    rules: Object.fromEntries(
        axe.getRules(['experimental']).map(rule => [rule.ruleId, {enabled: true}])),
})
"""
FIGURE_PAGE = "book/camera_anatomy.html"
FIGURE = "camera-frustum-3d"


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


_REPORTS: dict[str, dict] = {}


def page_report(browser, server, rel: str) -> dict:
    """What the page tests check of the page ``rel``, from one visit.

    The visit waits for the redirect (``index.html``), MathJax's typesetting and, on
    :data:`FIGURE_PAGE`, the interactive figure, then records what :func:`test_page` asserts
    (formulas typeset, raw TeX left, images, internal links, requests and console) and, last,
    axe-core's violations for ``test_book_accessibility.py``. Cached per process: both files'
    tests of a page read one visit (they share an xdist group), where two visits cost a
    page load and a typesetting each.

    Returns
    -------
    report : dict
        ``math``, ``typeset``, ``merror``, ``leftover`` (the visible text without code or
        formulas), ``images``, ``links`` (internal URL -> HTTP status), ``outside``,
        ``failed``, ``console`` (before axe ran), ``violations`` (axe's).
    """
    if rel in _REPORTS:
        return _REPORTS[rel]
    visit = _Visit(browser, server)
    try:
        page = visit.open(rel)
        if rel == "index.html":  # Jupyter Book's redirect to the root page
            page.wait_for_url("**/book/intro.html", timeout=15000)
            page.wait_for_load_state("load")
        report = {"math": _wait_for_mathjax(page)}
        report["typeset"] = page.evaluate(
            "() => document.querySelectorAll('mjx-container').length")
        report["merror"] = page.evaluate(
            "() => document.querySelectorAll('mjx-merror').length")
        report["leftover"] = page.evaluate(
            """() => {
                const root = document.querySelector('main') || document.body;
                const clone = root.cloneNode(true);
                clone.querySelectorAll('pre, code, script, style, mjx-container, .cell_input, '
                    + '.highlight, mjx-assistive-mml').forEach(n => n.remove());
                return clone.textContent;
            }"""
        )
        report["images"] = page.evaluate(
            """() => Array.from(document.images).map(img => ({
                src: img.currentSrc || img.src, ok: img.complete && img.naturalWidth > 0,
                alt: (img.getAttribute('alt') || '').trim()}))"""
        )
        hrefs = page.evaluate(
            "() => Array.from(document.querySelectorAll('a[href]')).map(a => a.href)"
        )
        report["links"] = {}
        for href in sorted(set(hrefs)):
            target = href.split("#", 1)[0]
            if not target.startswith(server):
                continue  # external links are allowed as links; requests are checked below
            try:
                with urllib.request.urlopen(target, timeout=10) as resp:
                    report["links"][href] = resp.status
            except urllib.error.HTTPError as exc:
                report["links"][href] = exc.code
        if rel == FIGURE_PAGE:  # plotly adds its controls when it draws
            _wait_for_figure(page)
        page.wait_for_timeout(200)
        report.update(outside=list(visit.outside), failed=list(visit.failed),
                      console=list(visit.console))
        page.add_script_tag(content=_axe_source())
        report["violations"] = page.evaluate(RUN_AXE)["violations"]
    finally:
        visit.close()
    _REPORTS[rel] = report
    return report


@pytest.mark.parametrize("rel", _pages() if (SITE / "index.html").is_file() else ["<missing>"])
def test_page(browser, server, rel):
    _site_or_fail()
    report = page_report(browser, server, rel)
    n_math = report["math"]
    if n_math:
        assert report["typeset"] >= 1, f"{rel}: {n_math} math elements but nothing typeset"
    assert report["merror"] == 0, f"{rel}: {report['merror']} MathJax error nodes"
    # raw TeX left as text in the visible content (code cells excluded)
    leftover = report["leftover"]
    match = RAW_TEX.search(leftover)
    assert match is None, (
        f"{rel}: raw TeX left untypeset near "
        f"{leftover[max(0, match.start() - 60) : match.end() + 60]!r}"
    )
    # images: loaded and described
    for img in report["images"]:
        assert img["ok"], f"{rel}: image did not load: {img['src']}"
        assert img["alt"], f"{rel}: image without alt text: {img['src']}"
    # internal links resolve (fetched from the local server, fragments dropped)
    broken = {href: status for href, status in report["links"].items() if status != 200}
    assert not broken, f"{rel}: broken internal links {broken}"
    assert not report["outside"], f"{rel}: requests left the machine: {report['outside']}"
    assert not report["failed"], f"{rel}: failed requests: {report['failed']}"
    assert not report["console"], f"{rel}: console errors: {report['console']}"


def test_every_page_has_content():
    pages = _pages()
    assert "book/intro.html" in pages
    assert len(pages) >= 2


def test_search_finds_points_at_infinity(browser, server):
    visit = _Visit(browser, server)
    try:
        page = visit.open("search.html?q=point+at+infinity")
        page.wait_for_selector("#search-results li", timeout=30000)
        hrefs = page.evaluate(
            "() => Array.from(document.querySelectorAll('#search-results li a'))"
            ".map(a => a.getAttribute('href'))"
        )
        assert any("points_at_infinity" in (h or "") for h in hrefs), hrefs
        assert not visit.outside, f"search: requests left the machine: {visit.outside}"
        assert not visit.console, f"search: console errors: {visit.console}"
    finally:
        visit.close()
