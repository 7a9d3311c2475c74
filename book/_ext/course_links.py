"""Sphinx extension: link a chapter to its student notebook, only if it exists.

``{assignment} ps1_homogeneous`` renders a "Problem set" admonition with a
download link to ``exercises/release/ps1_homogeneous/ps1_homogeneous.ipynb``
(produced by ``nbgrader generate_assignment`` before the book build).  When the
notebook does not exist the directive renders nothing, so the site never has a
dead link.  A page is rebuilt when a notebook appears, disappears or changes.
"""

from __future__ import annotations

from pathlib import Path

from docutils import nodes
from sphinx import addnodes
from sphinx.util.docutils import SphinxDirective

RELEASE = "exercises/release/{name}/{name}.ipynb"


def _release_path(srcdir: str | Path, name: str) -> Path:
    return Path(srcdir) / RELEASE.format(name=name)


class AssignmentDirective(SphinxDirective):
    """Download link to the released student notebook of one assignment."""

    required_arguments = 1
    has_content = True

    def run(self):
        name = self.arguments[0]
        path = _release_path(self.env.srcdir, name)
        state = self.env.__dict__.setdefault("course_assignments", {})
        state.setdefault(self.env.docname, {})[name] = path.is_file()
        if not path.is_file():
            return []
        rel = RELEASE.format(name=name)
        self.env.note_dependency(rel)
        title = nodes.title(text=f"Problem set: {name}")
        para = nodes.paragraph()
        para += nodes.Text("Practise this chapter with the graded notebook ")
        ref = addnodes.download_reference(
            "",
            "",
            reftarget="/" + rel,
            refdoc=self.env.docname,
            refdomain="",
            reftype="download",
            refexplicit=True,
            refwarn=True,
        )
        ref += nodes.literal(text=f"{name}.ipynb")
        para += ref
        para += nodes.Text(
            " (download it, open it in Jupyter, and keep the cell structure intact: "
            "the hidden tests of the autograder look for the answer cells by name)."
        )
        admonition = nodes.admonition(classes=["tip", "assignment"])
        admonition += title
        admonition += para
        if self.content:
            self.state.nested_parse(self.content, self.content_offset, admonition)
        return [admonition]


def _purge(app, env, docname):
    env.__dict__.get("course_assignments", {}).pop(docname, None)


def _merge(app, env, docnames, other):
    mine = env.__dict__.setdefault("course_assignments", {})
    for docname in docnames:
        if docname in other.__dict__.get("course_assignments", {}):
            mine[docname] = other.course_assignments[docname]


def _outdated(app, env, added, changed, removed):
    """Re-read a page whose notebook appeared or disappeared since the last build."""
    stale = []
    for docname, names in env.__dict__.get("course_assignments", {}).items():
        if docname in removed:
            continue
        for name, existed in names.items():
            if _release_path(env.srcdir, name).is_file() != existed:
                stale.append(docname)
                break
    return stale


def setup(app):
    # the book's other small extension, loaded from here so that _config.yml need not
    # change: it labels the numpy cells tagged check-on-samples
    app.setup_extension("sample_checks")
    app.add_directive("assignment", AssignmentDirective)
    app.connect("env-purge-doc", _purge)
    app.connect("env-merge-info", _merge)
    app.connect("env-get-outdated", _outdated)
    return {"version": "0.1", "parallel_read_safe": True, "parallel_write_safe": True}
