"""Browser test of the book's interactive 3D figure (the camera frustum of camera_anatomy).

It must render offline (plotly.js served by the site itself, nothing requested from
elsewhere, no console error), be described for a screen reader, and turn when dragged;
without JavaScript (or WebGL) the page shows a still picture of it instead.
Build the site first: ``python book/build.py``.
"""

from __future__ import annotations

import json

from test_book_site import (  # noqa: F401 - browser and server are fixtures
    FIGURE,
    FIGURE_PAGE,
    SITE,
    _site_or_fail,
    _Visit,
    browser,
    server,
)

PAGE = FIGURE_PAGE
SCRIPT = "_static/plotly/plotly.min.js"


def _camera_eye(page) -> dict:
    return page.evaluate(
        """id => {
            const scene = document.getElementById(id)._fullLayout.scene._scene;
            return scene.getCamera().eye;
        }""",
        FIGURE,
    )


def test_plotly_is_served_by_the_site_on_its_page_only():
    _site_or_fail()
    assert (SITE / SCRIPT).is_file()
    users = sorted(
        p.relative_to(SITE).as_posix()
        for p in SITE.rglob("*.html")
        if "plotly.min.js" in p.read_text(encoding="utf-8")
    )
    assert users == [PAGE]


def test_frustum_renders_offline_and_turns_when_dragged(browser, server):  # noqa: F811
    visit = _Visit(browser, server)
    try:
        page = visit.open(PAGE)
        page.wait_for_function(
            """id => {
                const gd = document.getElementById(id);
                return gd && gd._fullLayout && gd._fullLayout.scene
                    && gd._fullLayout.scene._scene
                    && gd.querySelector('canvas') !== null;
            }""",
            arg=FIGURE,
            timeout=30000,
        )
        scripts = page.evaluate("() => Array.from(document.scripts).map(s => s.src)")
        # Sphinx appends ?v=<checksum> once the file is in _static (an incremental build)
        assert any(
            src.startswith(server) and src.split("?", 1)[0].endswith(SCRIPT) for src in scripts
        ), scripts
        n_traces = page.evaluate("id => document.getElementById(id).data.length", FIGURE)
        assert n_traces >= 4
        label = page.evaluate(
            "id => document.getElementById(id).closest('.frustum-interactive')"
            ".getAttribute('aria-label')",
            FIGURE,
        )
        assert label and "camera" in label
        # a visible caption under the figure, as under the book's other figures
        caption = page.locator(f"figure:has(#{FIGURE}) figcaption")
        assert caption.is_visible() and "frustum" in caption.inner_text()

        before = _camera_eye(page)
        canvas = page.locator(f"#{FIGURE} canvas").first
        canvas.scroll_into_view_if_needed()  # mouse events only reach what is on screen
        box = canvas.bounding_box()
        x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
        page.mouse.move(x, y)
        page.mouse.down()
        page.mouse.move(x + 150, y + 40, steps=15)
        page.mouse.up()
        page.wait_for_timeout(500)
        after = _camera_eye(page)
        moved = max(abs(after[k] - before[k]) for k in "xyz")
        assert moved > 0.05, f"the drag did not turn the view: {json.dumps([before, after])}"

        assert not visit.outside, f"requests left the machine: {visit.outside}"
        assert not visit.failed, f"failed requests: {visit.failed}"
        assert not visit.console, f"console errors: {visit.console}"
    finally:
        visit.close()


def test_frustum_has_a_still_picture_without_javascript(browser, server):  # noqa: F811
    # without JavaScript (or WebGL) plotly draws nothing: the page shows a still picture
    context = browser.new_context(java_script_enabled=False)
    try:
        page = context.new_page()
        page.goto(f"{server}/{PAGE}", wait_until="load")
        still = page.locator(".frustum-fallback img")
        assert still.count() == 1
        assert still.is_visible()
        alt = still.get_attribute("alt") or ""
        assert "camera" in alt and "still" in alt.lower(), alt
        size = page.evaluate(
            "() => { const i = document.querySelector('.frustum-fallback img');"
            " return [i.complete, i.naturalWidth]; }"
        )
        assert size[0] and size[1] > 100, size
        assert not page.locator(f"#{FIGURE}").is_visible()
    finally:
        context.close()


def test_still_picture_is_hidden_when_the_figure_works(browser, server):  # noqa: F811
    visit = _Visit(browser, server)
    try:
        page = visit.open(PAGE)
        page.wait_for_function(
            "id => document.getElementById(id).querySelector('canvas') !== null",
            arg=FIGURE,
            timeout=30000,
        )
        assert page.locator(".frustum-fallback").count() == 1
        assert not page.locator(".frustum-fallback img").is_visible()
        assert page.locator(f"#{FIGURE}").is_visible()
        assert not visit.console, f"console errors: {visit.console}"
    finally:
        visit.close()
