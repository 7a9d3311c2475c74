"""Sphinx extension: link a chapter to its student notebook, only if it exists.

``{assignment} ps1_homogeneous`` renders a "Problem set" admonition with a
download link to a zip of the whole release folder
``exercises/release/ps1_homogeneous/`` (produced by ``nbgrader generate_assignment`` before
the book build: the notebook with the self-check files it needs), written to
``exercises/handout/ps1_homogeneous.zip`` with fixed timestamps so that it only changes when
the release does. The notebook is not offered alone: without the files next to it, its first
cell stops it (``build_source.py`` puts that cell there).  When the
notebook does not exist the directive renders nothing, so the site never has a
dead link.  A page is rebuilt when a notebook appears, disappears or changes.
"""

from __future__ import annotations

import zipfile
from pathlib import Path

from docutils import nodes
from sphinx import addnodes
from sphinx.util.docutils import SphinxDirective

RELEASE = "exercises/release/{name}/{name}.ipynb"
HANDOUT = "exercises/handout/{name}.zip"


def _write_handout(srcdir: str | Path, name: str) -> str:
    """Zip ``release/<name>/`` (``<name>/`` as its root) unless the zip is already current."""
    folder = Path(srcdir) / "exercises" / "release" / name
    target = Path(srcdir) / HANDOUT.format(name=name)
    files = sorted(p for p in folder.rglob("*") if p.is_file() and not any(
        part.startswith(".") or part == "__pycache__" for part in p.relative_to(folder).parts))
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_name(target.name + ".tmp")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as archive:
        for path in files:
            # a fixed date: the same release gives the same bytes, and no rebuild
            info = zipfile.ZipInfo(f"{name}/{path.relative_to(folder).as_posix()}",
                                   date_time=(2026, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            archive.writestr(info, path.read_bytes())
    if target.is_file() and target.read_bytes() == tmp.read_bytes():
        tmp.unlink()
    else:
        tmp.replace(target)
    return HANDOUT.format(name=name)


def _release_path(srcdir: str | Path, name: str) -> Path:
    return Path(srcdir) / RELEASE.format(name=name)


class AssignmentDirective(SphinxDirective):
    """Download link to the zip of one assignment's released folder."""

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
        para += nodes.Text("Practise this chapter with the graded problem set ")
        handout = _write_handout(self.env.srcdir, name)
        self.env.note_dependency(handout)
        ref = addnodes.download_reference(
            "",
            "",
            reftarget="/" + handout,
            refdoc=self.env.docname,
            refdomain="",
            reftype="download",
            refexplicit=True,
            refwarn=True,
        )
        ref += nodes.literal(text=f"{name}.zip")
        para += ref
        para += nodes.Text(
            f": one zip with the notebook {name}.ipynb and the files its self-checks need "
            "(selfcheck.py, selfcheck.json, nbgrader_config.py). Unzip it and open the "
            "notebook in the folder it makes; the notebook does not run without those files "
            "next to it. Keep the cell structure intact: the hidden tests of the autograder "
            "look for the answer cells by name."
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
