"""Benchmark the book's pages in Chromium (a script, not collected by pytest).

Run with ``python tests/bench/bench_book_pages.py [--repeats 3] [PAGE ...]`` after
``python book/build.py``. It serves ``_build/html`` on 127.0.0.1 (a random port), opens every
page (or the PAGEs given, e.g. ``book/errata.html``) in headless Chromium (Debian's
``/usr/bin/chromium``) with a fresh cache, ``--repeats`` times (pages interleaved, so that a
burst of load on the machine does not hit one page's every visit), and prints per page the
median and the maximum of

* DOMContentLoaded (``domContentLoadedEventEnd`` of the navigation entry),
* math typeset: when the last formula MathJax typeset entered the page (``-`` for a page
  without math),
* first contentful paint, and when plotly.js was requested (only the page with the
  interactive figure),

all in ms from the start of the navigation, with the 1-minute load average when the page's
last visit began, against the budgets of issue 21, item 8 (DOMContentLoaded <= 1000 ms, math
typeset <= 3000 ms). A page passes (``ok``) when its maximum is within both budgets,
``median`` when only its median is; it fails otherwise. A script that held a page's parser
(Chromium's ``renderBlockingStatus``) other than ``documentation_options.js`` is named.
Exit status 1 when a page's median is over a budget. The load average matters: on this 2-core
machine other jobs (test suites, builds) slow Chromium down several times over.
"""

from __future__ import annotations

import argparse
import functools
import http.server
import os
import statistics
import sys
import threading
from pathlib import Path

from playwright.sync_api import sync_playwright

ROOT = Path(__file__).resolve().parents[2]
SITE = ROOT / "_build" / "html"
CHROMIUM = "/usr/bin/chromium"
LAUNCH_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking",
               "--disable-component-update"]
BUDGET_READY_MS = 1000.0
BUDGET_MATH_MS = 3000.0
BLOCKING_ALLOWED = ("/_static/documentation_options.js",)
WAIT_MS = 120_000

#: Before the page's scripts: the time of the last typeset formula.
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

TIMING = """() => {
    const nav = performance.getEntriesByType('navigation')[0];
    const res = performance.getEntriesByType('resource');
    const lib = res.find(e => e.name.split('?')[0].endsWith('/plotly.min.js'));
    const paint = performance.getEntriesByName('first-contentful-paint')[0];
    return {ready: nav.domContentLoadedEventEnd, math: window.__lastMath,
            paint: paint ? paint.startTime : null, plotly: lib ? lib.startTime : null,
            blocking: res.filter(e => e.renderBlockingStatus === 'blocking'
                                      && e.initiatorType === 'script').map(e => e.name)};
}"""


class _Quiet(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format, *args):  # noqa: A002
        pass


def pages() -> list[str]:
    """The site's pages, as test_book_site.py lists them, but the root's ``index.html`` (a
    redirect to ``book/intro.html``, which is measured itself)."""
    return [p.relative_to(SITE).as_posix() for p in sorted(SITE.rglob("*.html"))
            if p != SITE / "index.html" and not p.relative_to(SITE).as_posix().startswith(
                ("_static/", "_sources/", "reports/"))]


def measure(browser, base: str, rel: str) -> dict:
    """One visit with an empty cache: DOMContentLoaded, math typeset, first paint, plotly's
    request (ms) and the render-blocking scripts."""
    context = browser.new_context()
    context.add_init_script(LAST_MATH)
    page = context.new_page()
    try:
        # up to 2 minutes a step: a page under heavy load is measured, not skipped
        page.goto(f"{base}/{rel}", wait_until="domcontentloaded", timeout=WAIT_MS)
        if page.evaluate("() => document.querySelectorAll('.math').length > 0"):
            page.wait_for_function("() => window.MathJax && MathJax.startup "
                                   "&& MathJax.startup.promise", timeout=WAIT_MS)
            page.evaluate("() => MathJax.startup.promise")
        if page.evaluate("() => document.querySelector('script[data-plotly]') !== null"):
            page.wait_for_function("() => document.querySelector('.plotly-graph-div canvas')",
                                   timeout=WAIT_MS)
        return page.evaluate(TIMING)
    finally:
        context.close()


def _fmt(values: list[float | None]) -> str:
    got = [v for v in values if v is not None]
    if not got:
        return f"{'-':>13}"
    return f"{statistics.median(got):6.0f} {max(got):6.0f}"


def verdict(ready: list[float], math: list[float | None]) -> str:
    """``ok`` (every visit within both budgets), ``median`` (the medians are) or ``FAIL``."""
    math = [m for m in math if m is not None] or [0.0]
    if max(ready) <= BUDGET_READY_MS and max(math) <= BUDGET_MATH_MS:
        return "ok"
    if statistics.median(ready) <= BUDGET_READY_MS and statistics.median(math) <= BUDGET_MATH_MS:
        return "median"
    return "FAIL"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("page", nargs="*", help="pages to measure (default: all)")
    args = parser.parse_args(argv)
    if not (SITE / "index.html").is_file():
        print(f"{SITE} is missing: run python book/build.py first", file=sys.stderr)
        return 2
    todo = args.page or pages()
    handler = functools.partial(_Quiet, directory=str(SITE))
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=httpd.serve_forever, daemon=True).start()
    base = f"http://127.0.0.1:{httpd.server_address[1]}"
    runs: dict[str, list[dict]] = {rel: [] for rel in todo}
    loads: dict[str, float] = {}
    load_start = os.getloadavg()[0]
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, headless=True, args=LAUNCH_ARGS)
        try:
            measure(browser, base, todo[0])  # warm up Chromium and the server, not counted
            for visit in range(args.repeats):
                for rel in todo:
                    loads[rel] = os.getloadavg()[0]
                    runs[rel].append(measure(browser, base, rel))
                    got = runs[rel][-1]
                    print(f"visit {visit + 1}: {rel} DOMContentLoaded {got['ready']:.0f} ms, "
                          f"math {got['math'] or 0:.0f} ms, load {loads[rel]:.1f}",
                          file=sys.stderr, flush=True)
        finally:
            browser.close()
            httpd.shutdown()
    print(f"cores: {os.cpu_count()}, load average at the start {load_start:.1f}, at the end "
          f"{os.getloadavg()[0]:.1f}; {args.repeats} visits per page; median and max in ms; "
          f"budgets DOMContentLoaded {BUDGET_READY_MS:.0f} ms, math {BUDGET_MATH_MS:.0f} ms")
    print(f"{'page':34} {'DOMContentLoaded':>16} {'math typeset':>13} {'first paint':>13} "
          f"{'plotly at':>13} {'load':>5}  verdict")
    over, medians_only = [], []
    for rel in todo:
        visits = runs[rel]
        ready = [v["ready"] for v in visits]
        math = [v["math"] for v in visits]
        result = verdict(ready, math)
        print(f"{rel:34} {_fmt(ready):>16} {_fmt(math):>13} "
              f"{_fmt([v['paint'] for v in visits]):>13} "
              f"{_fmt([v['plotly'] for v in visits]):>13} {loads[rel]:5.1f}  {result}")
        blocking = sorted({name.split("?")[0] for v in visits for name in v["blocking"]
                           if not name.split("?")[0].endswith(BLOCKING_ALLOWED)})
        if blocking:
            print(f"{'':34} scripts that held the parser: {', '.join(blocking)}")
        if result == "FAIL":
            over.append(rel)
        elif result == "median":
            medians_only.append(rel)
    print(f"every visit within budget: {len(todo) - len(over) - len(medians_only)} of "
          f"{len(todo)} pages; only the median: {', '.join(medians_only) or 'none'}; "
          f"over budget: {', '.join(over) or 'none'}")
    return 1 if over else 0


if __name__ == "__main__":
    sys.exit(main())
