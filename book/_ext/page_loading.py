"""Sphinx extension: a page's text comes first, its math next, everything else after.

What a page's ``DOMContentLoaded`` waits for is its HTML, its stylesheets and every script
that is neither ``async`` nor added later: synchronous ``<script src>`` tags in the head hold
the parser (nothing below them is parsed or shown until they are fetched and run), and
``defer`` scripts run after parsing but *before* ``DOMContentLoaded``. The theme and Sphinx
put a dozen synchronous scripts in every head, and two big deferred ones: MathJax
(``tex-chtml-full.js``, 1.3 MB) and Font Awesome's icon kit (``fontawesome.js``, 1.5 MB), whose
compilation and start-up ran before ``DOMContentLoaded`` on every page.

So, on every page:

* every external script of ``script_files`` that is neither ``async`` nor ``defer`` gets
  ``defer`` (same order, so nothing changes for scripts that rely on each other), except
  :data:`KEEP_BLOCKING`: ``documentation_options.js`` (320 bytes) must run before the inline
  ``DOCUMENTATION_OPTIONS.pagename = ...`` scripts that follow it;
* MathJax's script becomes a *late* script: an inert placeholder
  ``<script type="text/x-course-late" data-src="...">``, and a ``<link rel="preload">`` so that
  it is fetched while the page is parsed; :data:`LOADER` (inline, first in the head) turns every
  late placeholder into a real script at ``DOMContentLoaded``, in page order. MathJax then
  compiles and typesets right after the text is there, and the page's ``load`` event still
  waits for it (a script added before ``load`` delays it), so code and tests that wait for
  ``load`` and then ``MathJax.startup.promise`` are unchanged;
* ``book/_templates/layout.html`` makes the theme's ``fontawesome.js`` a late script too (the
  icons are drawn by the theme's icon font meanwhile), and leaves out the search scripts
  (``searchtools.js``, ``language_data.js``, ``searchindex.js``: 110 kB) that the theme puts on
  every page for search-as-you-type, which is off (the search dialog submits to
  ``search.html``); ``book/_templates/search.html`` defers them on the search page.

``tests/test_book_loading.py`` checks the result in the built pages and in Chromium;
``tests/bench/bench_book_pages.py`` measures the budgets (``DOMContentLoaded`` <= 1 s, math
typeset <= 3 s).
"""

from __future__ import annotations

import posixpath

#: Scripts that stay synchronous: inline scripts after them use what they define.
KEEP_BLOCKING = ("_static/documentation_options.js",)

#: The placeholder type of a late script (not JavaScript, so the browser neither runs nor
#: fetches it; the loader below does at DOMContentLoaded).
LATE = "text/x-course-late"

#: Inline, first script of every head: at DOMContentLoaded, turn the late placeholders into
#: scripts, by their ``data-late`` rank (MathJax 1, the theme's scripts 2, the icons 3) and in
#: page order within a rank; ``async = false`` runs them in that order.
LOADER = (
    "document.addEventListener('DOMContentLoaded',function(){"
    "var l=Array.prototype.slice.call(document.querySelectorAll('script[type=\"" + LATE + "\"]'));"
    "l.map(function(p,i){return [+p.getAttribute('data-late')||9,i,p];})"
    ".sort(function(a,b){return a[0]-b[0]||a[1]-b[1];}).forEach(function(r){"
    "var s=document.createElement('script');s.src=r[2].getAttribute('data-src');"
    "s.async=false;r[2].replaceWith(s);});});"
)


def _is_mathjax(app, js) -> bool:
    path = app.config.mathjax_path or ""
    return bool(js.filename) and "://" not in path and \
        str(js.filename) == posixpath.join("_static", path)


def reorder_scripts(app, pagename, templatename, context, doctree):
    """Defer the page's blocking scripts, make MathJax a late script and add the loader."""
    scripts = context.get("script_files")
    if not scripts:
        return
    make = type(scripts[0])  # sphinx.builders.html._assets._JavaScript
    out = [make("", priority=0, body=LOADER)]
    for js in scripts:
        attrs = dict(js.attributes)
        if js.filename and _is_mathjax(app, js):
            src = context["pathto"](str(js.filename), 1)
            context["metatags"] = context.get("metatags", "") + (
                f'\n<link rel="preload" as="script" href="{src}" />')
            out.append(make("", priority=js.priority, type=LATE,
                             **{"data-late": "1", "data-src": src}))
            continue
        if (js.filename and str(js.filename) not in KEEP_BLOCKING
                and not ({"async", "defer"} & attrs.keys()) and attrs.get("type") != "module"):
            attrs["defer"] = "defer"
        out.append(make(js.filename, priority=js.priority, **attrs))
    context["script_files"] = out


def _mathjax_path(app, config):
    if config.course_mathjax_path:
        config.mathjax_path = config.course_mathjax_path


def setup(app):
    """Run after every other handler of ``html-page-context`` that adds a script.

    ``course_mathjax_path`` (default: none) sets ``mathjax_path`` once every extension is set
    up: sphinx-mathjax-offline's ``setup()`` overwrites the configured ``mathjax_path``.
    """
    app.add_config_value("course_mathjax_path", None, "html", types=[str])
    app.connect("config-inited", _mathjax_path, priority=900)
    app.connect("html-page-context", reorder_scripts, priority=900)
    return {"version": "1.0", "parallel_read_safe": True, "parallel_write_safe": True}
