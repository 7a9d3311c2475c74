"""Sphinx extension: serve plotly.js from the site itself, on the pages that use it.

A chapter draws an interactive figure with ``plotly`` and displays
``fig.to_html(include_plotlyjs=False, full_html=False)``: the figure's div and a
script that calls ``Plotly.newPlot``, but not the library.  This extension copies the
``plotly.min.js`` shipped inside the installed ``plotly`` package to
``_static/plotly/plotly.min.js`` and adds it, as an ordinary synchronous script in the
page head, to exactly the pages whose body holds a plotly figure, so the figure works
offline and no page loads anything from a CDN (nor the 4.8 MB library needlessly).
"""

from __future__ import annotations

import shutil
from pathlib import Path

STATIC = "plotly/plotly.min.js"
MARKER = 'class="plotly-graph-div"'


def _plotly_js() -> Path:
    import plotly

    path = Path(plotly.__file__).parent / "package_data" / "plotly.min.js"
    if not path.is_file():
        raise FileNotFoundError(f"plotly.min.js is missing from the plotly package: {path}")
    return path


def _add_script(app, pagename, templatename, context, doctree):
    if MARKER in context.get("body", ""):
        app.add_js_file(STATIC)


def _copy_script(app, exception):
    if exception is not None or app.builder.format != "html":
        return
    target = Path(app.outdir) / "_static" / STATIC
    target.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(_plotly_js(), target)


def setup(app):
    """Register the two event handlers."""
    _plotly_js()  # fail at start-up, not after the build, if plotly is not installed
    app.connect("html-page-context", _add_script)
    app.connect("build-finished", _copy_script)
    return {"version": "1.0", "parallel_read_safe": True, "parallel_write_safe": True}
