"""Sphinx extension: serve plotly.js from the site itself, on the pages that use it, after
the page's text and math.

A chapter draws an interactive figure with ``plotly`` and displays
``fig.to_html(include_plotlyjs=False, full_html=False)``: the figure's div and a
script that calls ``Plotly.newPlot``, but not the library.  This extension copies the
``plotly.min.js`` shipped inside the installed ``plotly`` package to
``_static/plotly/plotly.min.js``, so the figure works offline and no page loads anything from a
CDN. The library is 4.8 MB: loaded in the head it held the page blank (and its formulas raw
TeX) for seconds. So, on exactly the pages whose body holds a plotly figure, the figure's
``Plotly.newPlot`` script is made inert (``type="text/plotly-deferred"``) and a small deferred
loader, ``_static/plotly/deferred.js``, fetches the library once the page has loaded and
MathJax has typeset it, then runs those scripts. Without JavaScript nothing of it runs (the
chapter shows a still picture then).
"""

from __future__ import annotations

import re
import shutil
from pathlib import Path

STATIC = "plotly/plotly.min.js"
LOADER = "plotly/deferred.js"
MARKER = 'class="plotly-graph-div"'
INERT = "text/plotly-deferred"
_FIGURE_SCRIPT = re.compile(r'<script(?: type="text/javascript")?>((?:(?!</script>).)*?'
                            r'Plotly\.newPlot\((?:(?!</script>).)*)</script>', re.S)

#: The loader: after the load event and MathJax's first typesetting (math comes first), add
#: plotly.js (its address is the loader's data-plotly attribute) and run the inert scripts.
LOADER_JS = """// Loads plotly.js after the page and its math, then draws the page's figures.
(function () {
  "use strict";
  var loader = document.currentScript;
  function draw() {
    var library = document.createElement("script");
    library.src = loader.getAttribute("data-plotly");
    library.async = true;
    library.onload = function () {
      document.querySelectorAll('script[type="INERT"]').forEach(function (inert) {
        var run = document.createElement("script");
        run.text = inert.text;
        inert.replaceWith(run);
      });
    };
    document.head.appendChild(library);
  }
  function afterMath() {
    var startup = window.MathJax && window.MathJax.startup;
    if (startup && startup.promise) {
      startup.promise.then(draw, draw);
    } else {
      draw();
    }
  }
  if (document.readyState === "complete") {
    afterMath();
  } else {
    window.addEventListener("load", afterMath);
  }
})();
""".replace("INERT", INERT)


def _plotly_js() -> Path:
    import plotly

    path = Path(plotly.__file__).parent / "package_data" / "plotly.min.js"
    if not path.is_file():
        raise FileNotFoundError(f"plotly.min.js is missing from the plotly package: {path}")
    return path


def defer_figures(body: str) -> str:
    """Return the page body with every ``Plotly.newPlot`` script made inert (the loader runs
    them once plotly.js is there).

    Examples
    --------
    >>> defer_figures('<script>Plotly.newPlot("f", [])</script><script>other()</script>')
    '<script type="text/plotly-deferred">Plotly.newPlot("f", [])</script><script>other()</script>'
    """
    return _FIGURE_SCRIPT.sub(lambda m: f'<script type="{INERT}">{m.group(1)}</script>', body)


def _add_script(app, pagename, templatename, context, doctree):
    if MARKER not in context.get("body", ""):
        return
    context["body"] = defer_figures(context["body"])
    app.add_js_file(LOADER, loading_method="defer",
                    **{"data-plotly": context["pathto"]("_static/" + STATIC, 1)})


def _copy_script(app, exception):
    if exception is not None or app.builder.format != "html":
        return
    target = Path(app.outdir) / "_static" / STATIC
    target.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(_plotly_js(), target)
    (target.parent / Path(LOADER).name).write_text(LOADER_JS, encoding="utf-8")


def setup(app):
    """Register the two event handlers."""
    _plotly_js()  # fail at start-up, not after the build, if plotly is not installed
    app.connect("html-page-context", _add_script)
    app.connect("build-finished", _copy_script)
    return {"version": "1.1", "parallel_read_safe": True, "parallel_write_safe": True}
