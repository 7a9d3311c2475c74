"""The GitHub Pages workflow publishes the book that ``make site`` builds (issue 21, item 10).

``.github/workflows/pages.yml`` follows the Jupyter Book convention (checkout, Python 3.11,
the build, upload-pages-artifact of ``_build/html``, deploy-pages); its build is ``make book``
with ``COURSE_BOOK_URL`` set to the Pages address. The test stamps a copy of the released
problem sets the way that build's release step does, with the workflow's own environment
(the Pages address filled in), and checks that every link a released self-check prints starts
with that address and, under the address's path, names a page and an anchor of the built site
(the artifact's root). Build the site first (``make book``).
"""

from __future__ import annotations

import re
import shutil
import sys
import urllib.parse

import yaml
from test_course_links import ROOT, _built_site, _released, dead_link, self_check_links

WORKFLOW = ROOT / ".github" / "workflows" / "pages.yml"
#: what configure-pages' base_url is for a project site (no trailing slash)
PAGES_BASE_URL = "https://course-team.github.io/projective-camera"
EXPRESSION = re.compile(r"\$\{\{\s*steps\.pages\.outputs\.base_url\s*\}\}")


def _build_steps() -> list[dict]:
    workflow = yaml.safe_load(WORKFLOW.read_text(encoding="utf-8"))
    return workflow["jobs"]["build"]["steps"]


def _uses(steps: list[dict], action: str) -> dict:
    found = [step for step in steps if step.get("uses", "").split("@")[0] == action]
    assert len(found) == 1, f"{WORKFLOW}: expected one step using {action}, found {found}"
    return found[0]


def test_workflow_follows_the_jupyter_book_pages_convention():
    steps = _build_steps()
    workflow = yaml.safe_load(WORKFLOW.read_text(encoding="utf-8"))
    assert _uses(steps, "actions/checkout")
    assert str(_uses(steps, "actions/setup-python")["with"]["python-version"]) == "3.11"
    assert _uses(steps, "actions/upload-pages-artifact")["with"]["path"] == "_build/html"
    deploy = workflow["jobs"]["deploy"]
    assert deploy["needs"] == "build"
    assert [step["uses"].split("@")[0] for step in deploy["steps"]] == ["actions/deploy-pages"]
    assert workflow["permissions"] == {"contents": "read", "pages": "write", "id-token": "write"}
    runs = [step["run"].strip() for step in steps if "run" in step]
    # the same build as make site, without serving it
    assert runs == ["make book"], runs


def test_released_links_land_under_the_pages_address(tmp_path, monkeypatch):
    _built_site()
    build = next(step for step in _build_steps() if "run" in step)
    env = {name: EXPRESSION.sub(PAGES_BASE_URL, str(value))
           for name, value in build.get("env", {}).items()}
    address = env.get("COURSE_BOOK_URL")
    assert address == PAGES_BASE_URL + "/", f"{WORKFLOW}: the build's env is {build.get('env')}"

    # the release step of make book (build_source.py --stamp-release), on a copy
    release = tmp_path / "release"
    shutil.copytree(_released("ps1_homogeneous"), release / "ps1_homogeneous")
    for name, value in env.items():
        monkeypatch.setenv(name, value)
    sys.path.insert(0, str(ROOT / "exercises"))
    import build_source

    assert build_source.stamp_release(release) == [release / "ps1_homogeneous" / "selfcheck.json"]
    monkeypatch.setattr(sys.modules["test_course_links"], "RELEASE", release)
    links = set().union(*self_check_links("ps1_homogeneous").values())
    assert links, "the released self-check printed no link"
    site_path = urllib.parse.urlsplit(address).path  # the artifact is served from here
    for link in sorted(links):
        assert urllib.parse.urlsplit(link).path.startswith(site_path), link
        assert dead_link(link, address) is None, dead_link(link, address)
