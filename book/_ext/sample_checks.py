"""Sphinx extension: label the code cells that check facts on samples (numbers).

The book marks every identity as a proof, a check on samples or a definition
(``projective_camera.derivations.show`` prints the kind next to each identity).  The
numpy cells that assert a fact for particular numbers are checks on samples too; a
chapter tags them ``check-on-samples``, and this extension puts a visible label in front
of each such cell, so that a reader never takes an ``assert np.allclose`` on a few
numbers for a proof.
"""

from __future__ import annotations

from docutils import nodes

TAG = "check-on-samples"
LABEL = "Check on samples"
TEXT = (
    ": the numpy assertions in the next cell hold for the particular numbers it uses; "
    "they check, they do not prove (the proofs are the SymPy identities marked [proof])."
)


def _label_cells(app, doctree):
    for cell in list(doctree.findall(nodes.container)):
        if f"tag_{TAG}" not in cell.get("classes", []) or cell.parent is None:
            continue
        para = nodes.paragraph(classes=["sample-check-label"])
        para += nodes.strong(text=LABEL)
        para += nodes.Text(app.config.sample_checks_text)
        cell.parent.insert(cell.parent.index(cell), para)


def setup(app):
    """Register the label's text (a change re-reads every page) and the doctree transform."""
    app.add_config_value("sample_checks_text", TEXT, "env")
    app.connect("doctree-read", _label_cells)
    return {"version": "1.0", "parallel_read_safe": True, "parallel_write_safe": True}
