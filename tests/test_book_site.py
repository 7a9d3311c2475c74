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


@pytest.mark.parametrize("rel", _pages() if (SITE / "index.html").is_file() else ["<missing>"])
def test_page(browser, server, rel):
    _site_or_fail()
    visit = _Visit(browser, server)
    try:
        page = visit.open(rel)
        if rel == "index.html":  # Jupyter Book's redirect to the root page
            page.wait_for_url("**/book/intro.html", timeout=15000)
            page.wait_for_load_state("load")
        n_math = _wait_for_mathjax(page)
        if n_math:
            typeset = page.evaluate("() => document.querySelectorAll('mjx-container').length")
            assert typeset >= 1, f"{rel}: {n_math} math elements but nothing typeset"
        errors = page.evaluate("() => document.querySelectorAll('mjx-merror').length")
        assert errors == 0, f"{rel}: {errors} MathJax error nodes"
        # raw TeX left as text in the visible content (code cells excluded)
        leftover = page.evaluate(
            """() => {
                const root = document.querySelector('main') || document.body;
                const clone = root.cloneNode(true);
                clone.querySelectorAll('pre, code, script, style, mjx-container, .cell_input, '
                    + '.highlight, mjx-assistive-mml').forEach(n => n.remove());
                return clone.textContent;
            }"""
        )
        match = RAW_TEX.search(leftover)
        assert match is None, (
            f"{rel}: raw TeX left untypeset near "
            f"{leftover[max(0, match.start() - 60) : match.end() + 60]!r}"
        )
        # images: loaded and described
        images = page.evaluate(
            """() => Array.from(document.images).map(img => ({
                src: img.currentSrc || img.src, ok: img.complete && img.naturalWidth > 0,
                alt: (img.getAttribute('alt') || '').trim()}))"""
        )
        for img in images:
            assert img["ok"], f"{rel}: image did not load: {img['src']}"
            assert img["alt"], f"{rel}: image without alt text: {img['src']}"
        # internal links resolve (fetched from the local server, fragments dropped)
        links = page.evaluate(
            "() => Array.from(document.querySelectorAll('a[href]')).map(a => a.href)"
        )
        for href in sorted(set(links)):
            target = href.split("#", 1)[0]
            if not target.startswith(server):
                continue  # external links are allowed as links; requests are checked below
            try:
                with urllib.request.urlopen(target, timeout=10) as resp:
                    assert resp.status == 200, f"{rel}: {href} -> {resp.status}"
            except urllib.error.HTTPError as exc:
                pytest.fail(f"{rel}: broken internal link {href} ({exc.code})")
        page.wait_for_timeout(200)
        assert not visit.outside, f"{rel}: requests left the machine: {visit.outside}"
        assert not visit.failed, f"{rel}: failed requests: {visit.failed}"
        assert not visit.console, f"{rel}: console errors: {visit.console}"
    finally:
        visit.close()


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
