"""Benchmark the book's pages in Chromium (a script, not collected by pytest).

Run with ``python tests/bench/bench_book_pages.py [--repeats 3]`` after ``python book/build.py``.
It serves ``_build/html`` on 127.0.0.1 (a random port), opens every page in headless Chromium
(Debian's ``/usr/bin/chromium``) with a fresh cache and prints, per page, the best of the
repeats of

* DOMContentLoaded (``domContentLoadedEventEnd`` of the navigation entry),
* math typeset: when the last formula MathJax typeset entered the page (0 for a page without
  math),
* when plotly.js was requested (only the page with the interactive figure),

all in ms from the start of the navigation, against the budgets of issue 21 (DOMContentLoaded
<= 1000 ms, math typeset <= 3000 ms). It exits with 1 when a page is over a budget.
"""

from __future__ import annotations

import argparse
import functools
import http.server
import os
import sys
import threading
from pathlib import Path

from playwright.sync_api import sync_playwright

ROOT = Path(__file__).resolve().parents[2]
SITE = ROOT / "_build" / "html"
CHROMIUM = "/usr/bin/chromium"
BUDGET_READY_MS = 1000.0
BUDGET_MATH_MS = 3000.0

#: Before the page's scripts: the time of the last typeset formula.
LAST_MATH = """
window.__lastMath = 0;
new MutationObserver(records => {
    for (const record of records) {
        for (const node of record.addedNodes) {
            if (node.nodeName === 'MJX-CONTAINER') { window.__lastMath = performance.now(); }
        }
    }
}).observe(document, {childList: true, subtree: true});
"""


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
    """One visit with an empty cache: DOMContentLoaded, math typeset, plotly's request (ms)."""
    context = browser.new_context()
    context.add_init_script(LAST_MATH)
    page = context.new_page()
    try:
        page.goto(f"{base}/{rel}", wait_until="load")
        has_math = page.evaluate("() => document.querySelectorAll('.math').length > 0")
        if has_math:
            page.wait_for_function("() => window.MathJax && MathJax.startup "
                                   "&& MathJax.startup.promise", timeout=60000)
            page.evaluate("() => MathJax.startup.promise")
        if page.evaluate("() => document.querySelector('script[data-plotly]') !== null"):
            page.wait_for_function("() => document.querySelector('.plotly-graph-div canvas')",
                                   timeout=60000)
        return page.evaluate(
            """() => {
                const nav = performance.getEntriesByType('navigation')[0];
                const lib = performance.getEntriesByType('resource').find(
                    e => e.name.split('?')[0].endsWith('/plotly.min.js'));
                return {ready: nav.domContentLoadedEventEnd, math: window.__lastMath,
                        plotly: lib ? lib.startTime : null};
            }""")
    finally:
        context.close()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    if not (SITE / "index.html").is_file():
        print(f"{SITE} is missing: run python book/build.py first", file=sys.stderr)
        return 2
    handler = functools.partial(_Quiet, directory=str(SITE))
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=httpd.serve_forever, daemon=True).start()
    base = f"http://127.0.0.1:{httpd.server_address[1]}"
    print(f"cores: {os.cpu_count()}, load average: {os.getloadavg()[0]:.1f}, "
          f"best of {args.repeats}")
    print(f"{'page':40} {'DOMContentLoaded':>17} {'math typeset':>13} {'plotly at':>10}")
    over = []
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, headless=True,
                                     args=["--no-sandbox", "--disable-gpu"])
        try:
            for rel in pages():
                runs = [measure(browser, base, rel) for _ in range(args.repeats)]
                ready = min(r["ready"] for r in runs)
                math = min(r["math"] for r in runs)
                plotly = min((r["plotly"] for r in runs if r["plotly"] is not None),
                             default=None)
                shown = "-" if plotly is None else f"{plotly:.0f}"
                print(f"{rel:40} {ready:14.0f} ms {math:10.0f} ms {shown:>10}")
                if ready > BUDGET_READY_MS or math > BUDGET_MATH_MS:
                    over.append(rel)
        finally:
            browser.close()
            httpd.shutdown()
    print(f"over budget (DOMContentLoaded {BUDGET_READY_MS:.0f} ms, math "
          f"{BUDGET_MATH_MS:.0f} ms): {', '.join(over) or 'none'}")
    return 1 if over else 0


if __name__ == "__main__":
    sys.exit(main())
