"""The built book labels what each check is: samples, assumptions, the notes' own words.

Reads the book's sources and the built HTML (``_build/html``; build the site first with
``python book/build.py``).
"""

from __future__ import annotations

import re
from pathlib import Path

from projective_camera import derivations as d
from test_book_site import _site_or_fail

BOOK = Path(__file__).resolve().parent.parent / "book"
CELL = re.compile(r"^```\{code-cell\}[^\n]*\n(.*?)^```", re.M | re.S)
NUMERIC_ASSERT = re.compile(r"assert .*np\.|assert np", re.M)
TAG = "check-on-samples"


def _cells(path: Path) -> list[str]:
    return CELL.findall(path.read_text(encoding="utf-8"))


def _header(cell: str) -> str:
    # a cell's metadata: a ':tags:' line or a '---' YAML block at its top
    if cell.startswith("---\n"):
        return cell[: cell.index("\n---", 3)]
    return cell.split("\n", 1)[0] if cell.startswith(":") else ""


def test_every_numeric_check_cell_is_tagged_as_samples():
    untagged = [
        (path.name, cell.splitlines()[0])
        for path in sorted(BOOK.glob("*.md"))
        for cell in _cells(path)
        if NUMERIC_ASSERT.search(cell) and TAG not in _header(cell)
    ]
    assert not untagged, f"numpy checks without the {TAG} tag: {untagged}"


def test_every_tagged_cell_is_labelled_in_the_site():
    site = _site_or_fail()
    total = 0
    for path in sorted(BOOK.glob("*.md")):
        tagged = sum(1 for cell in _cells(path) if TAG in _header(cell))
        if not tagged:
            continue
        html = (site / "book" / f"{path.stem}.html").read_text(encoding="utf-8")
        cells = html.count(f"tag_{TAG}")
        labels = len(re.findall(r'<p class="sample-check-label"><strong>Check on samples', html))
        assert cells == tagged == labels, (path.name, tagged, cells, labels)
        total += tagged
    assert total >= 50


def test_assumptions_are_shown_next_to_their_identities():
    site = _site_or_fail()
    html = (site / "book" / "camera_models.html").read_text(encoding="utf-8")
    assumed = d.beyond_identities()["b_degenerate_images_on_line"].assumptions
    assert assumed and r"\text{assuming: " in html
    first_word = assumed.split()[0]
    assert re.search(r"assuming: " + re.escape(first_word), html)


def test_errata_page_quotes_every_passage_with_its_line():
    site = _site_or_fail()
    html = (site / "book" / "errata.html").read_text(encoding="utf-8")
    for err in d.errata():
        for quote in err.quotes:
            assert f"({quote.where()})" in html, (err.name, quote.where())
