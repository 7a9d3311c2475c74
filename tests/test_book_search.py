"""Browser test of the book's search (issue 21, item 9): the course's key terms are found.

Through the real user interface, in headless Chromium: the search field of a chapter page
is opened (Ctrl+K, as a reader would), the term is typed and Enter pressed; the theme then
loads ``search.html?q=<term>``, whose results must include a hit linking to the chapter
that teaches the term. Adding a term is one line of ``KEY_TERMS``.
Build the site first: ``python book/build.py``.
"""

from __future__ import annotations

import pytest
from test_book_site import _Visit, browser, server  # noqa: F401

#: term -> the chapter (book/<name>.html) whose page must be among its hits
KEY_TERMS = {
    "homography": "homographies",
    "affine": "transformation_hierarchy",
    "cross-ratio": "transformation_hierarchy",
    "epipolar": "epipolar_geometry",
    "calibration": "calibration",
    "vanishing": "lines_vanishing",
    "cheirality": "epipolar_geometry",
    "fundamental": "epipolar_geometry",
    "essential": "epipolar_geometry",
    "Zhang": "calibration_practice",
    "OpenGL": "opengl_conventions",
}

#: the page the reader starts from: any chapter has the theme's search field
START = "book/homogeneous_coordinates.html"


@pytest.mark.parametrize("term", sorted(KEY_TERMS))
def test_search_field_finds_key_term(browser, server, term):  # noqa: F811
    chapter = KEY_TERMS[term]
    visit = _Visit(browser, server)
    try:
        page = visit.open(START)
        page.keyboard.press("Control+k")
        field = page.locator("#pst-search-dialog input[name=q]")
        field.wait_for(state="visible", timeout=10000)
        field.type(term)
        with page.expect_navigation(timeout=30000):
            field.press("Enter")
        assert "search.html" in page.url and f"q={term}" in page.url, page.url
        # Sphinx's searchtools fills the list in batches; wait until it says it is done
        page.wait_for_selector("#search-results p.search-summary", timeout=60000)
        hits = page.evaluate(
            """() => Array.from(document.querySelectorAll('#search-results ul.search > li'))
                .map(li => { const a = li.querySelector('a');
                             return {href: a.href, title: a.textContent.trim()}; })"""
        )
        pages = [hit["href"].split("#", 1)[0].split("?", 1)[0] for hit in hits]
        expected = f"{server}/book/{chapter}.html"
        assert expected in pages, (
            f"searching {term!r}: no hit links to {expected}; hits: "
            f"{[(hit['title'], hit['href']) for hit in hits]}"
        )
        assert not visit.outside, f"search: requests left the machine: {visit.outside}"
        assert not visit.console, f"search: console errors: {visit.console}"
    finally:
        visit.close()
