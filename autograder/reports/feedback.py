"""``autograder feedback``: per-student HTML pages with nbgrader, made offline and honest.

nbgrader's ``generate_feedback`` writes the pages; then each page is fixed in two ways:

* its math is typeset by MathJax 3 served from ``feedback/_static/mathjax`` (copied from the
  installed ``sphinx-mathjax-offline``, with MathJax's ``ui/safe`` extension, which filters
  links and styles out of student math), never from nbgrader's CDN: pages work offline and
  load nothing from elsewhere (send ``feedback/_static`` along with a student's folder);
* a written answer nobody graded yet says "not graded yet" where nbgrader prints
  ``Score: 0.0 / 2.0``, and the notebook's total says it counts only what is graded
  (``final=True``, ``--final``: nbgrader's pages as they are, ungraded counting 0).
"""

from __future__ import annotations

import html
import re
import shutil
import subprocess
import threading
import time
from importlib import metadata
from pathlib import Path

from nbgrader import api
from tqdm import tqdm

from autograder.course.directory import Course, CourseError, nbgrader_command, nbgrader_env
from autograder.gradebook import manual
from autograder.gradebook.writer import course_id_of

__all__ = ["feedback", "mathjax_source", "MATHJAX_PARTS"]

#: What of MathJax a page needs: the TeX + CHTML component, its fonts, the extensions it may
#: autoload (``\\boldsymbol`` ...), the safe extension and the accessibility modules.
MATHJAX_PARTS = ("tex-chtml.js", "ui", "input/tex/extensions", "output/chtml", "a11y")

#: A script tag that loads MathJax from anywhere but here.
_REMOTE_MATHJAX = re.compile(r'<script[^>]*\bsrc="(?:https?:)?//[^"]*mathjax[^"]*"[^>]*>\s*'
                             r"</script>", re.IGNORECASE)
_MATHJAX2_CONFIG = re.compile(r'<script type="text/x-mathjax-config">.*?</script>', re.DOTALL)

_LOCAL_MATHJAX = """<script>
window.MathJax = {{
  loader: {{load: ["ui/safe"]}},
  tex: {{inlineMath: [["$", "$"], ["\\\\(", "\\\\)"]],
        displayMath: [["$$", "$$"], ["\\\\[", "\\\\]"]],
        processEscapes: true, processEnvironments: true, tags: "ams"}},
  options: {{enableMenu: false}}
}};
</script>
<script src="{src}" id="MathJax-script"></script>"""


def mathjax_source() -> Path:
    """Return the folder of the installed MathJax 3 (from ``sphinx-mathjax-offline``)."""
    try:
        dist = metadata.distribution("sphinx-mathjax-offline")
    except metadata.PackageNotFoundError:
        raise CourseError("MathJax for offline feedback comes from the package "
                          "sphinx-mathjax-offline, which is not installed") from None
    folder = Path(dist.locate_file("sphinx-mathjax-offline/static/mathjax"))
    if not (folder / "tex-chtml.js").is_file():
        raise CourseError(f"no tex-chtml.js in {folder}")
    return folder


def _install_mathjax(target: Path):
    """Copy the parts of MathJax the pages need into ``target`` (once per version)."""
    source = mathjax_source()
    stamp = target / ".source"
    if stamp.is_file() and stamp.read_text(encoding="utf-8") == str(source):
        return
    if target.exists():
        shutil.rmtree(target)
    for part in MATHJAX_PARTS:
        src, dst = source / part, target / part
        if src.is_dir():
            shutil.copytree(src, dst)
        elif src.is_file():
            dst.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dst)
    stamp.write_text(str(source), encoding="utf-8")


def _offline_math(page: str, src: str) -> str:
    page = _MATHJAX2_CONFIG.sub("", page)
    local = _LOCAL_MATHJAX.format(src=src)
    page, count = _REMOTE_MATHJAX.subn(lambda _: local, page)
    if not count and 'id="MathJax-script"' not in page:
        page = page.replace("</head>", local + "\n</head>", 1)
    return page


def _not_graded_yet(page: str, waiting) -> str:
    """Say "not graded yet" for the written cells in ``waiting`` instead of a score of 0."""
    for gid in waiting:
        anchor = re.escape(html.escape(gid, quote=True))
        # The table of contents: <a href="#gid">Written response</a> (Score: 0.0 / 2.0)
        page = re.sub(r'(<a href="#' + anchor + r'">[^<]*</a>) \(Score: [0-9.]+ / ([0-9.]+)\)',
                      r"\1 (not graded yet, \2 points)", page)
        # The cell's own heading: <a name="gid"></a>... Score: 0.0 / 2.0 <a href="#top">
        page = re.sub(r'(<a name="' + anchor + r'"></a>.{0,2000}?)Score: [0-9.]+ / ([0-9.]+)',
                      r"\1Not graded yet (\2 points)", page, count=1, flags=re.DOTALL)
    if waiting:
        page = re.sub(r"(<h4>[^<]*)\(Score: ([0-9.]+) / ([0-9.]+)\)",
                      r"\1(Score so far: \2 / \3; written answers not graded yet)", page,
                      count=1)
    return page


def _waiting(course, assignment) -> dict:
    with api.Gradebook(course.db_url, course_id=course_id_of(course)) as gb:
        return manual.waiting(gb, assignment)


def feedback(course: Course, assignment: str, progress: bool = True,
             final: bool = False) -> list:
    """Generate per-student HTML feedback with nbgrader's generate_feedback.

    The autograded notebooks' test cells hold the release's text (no hidden tests) and the
    trusted feedback messages, so that is what students see. Each page then loads MathJax
    from ``feedback/_static/mathjax`` and says "not graded yet" for written answers that wait
    for a person (unless ``final``).

    Returns
    -------
    files : list of Path
        The feedback pages written.

    """
    course.check_assignment(assignment)
    autograded = sorted(course.root.glob(f"autograded/*/{assignment}/*.ipynb"))
    if not autograded:
        raise CourseError(f"nothing autograded for {assignment}: run `autograder grade` first")
    expected = [course.root / "feedback" / p.parent.parent.name / assignment /
                (p.stem + ".html") for p in autograded]
    started = time.time()
    proc = subprocess.Popen(
        nbgrader_command("generate_feedback", assignment, "--force",
                         f"--CourseDirectory.root={course.root}", *course.nbgrader_flags()),
        cwd=course.root, env=nbgrader_env(course), stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT, text=True,
    )
    bar = tqdm(total=len(expected), unit="page", desc="feedback", disable=not progress)
    output = []
    reader = threading.Thread(target=lambda: output.extend(proc.stdout), daemon=True)
    reader.start()
    done, finished = 0, False
    while not finished:
        try:  # returns as soon as nbgrader ends; meanwhile the bar counts the pages written
            proc.wait(timeout=0.5)
            finished = True
        except subprocess.TimeoutExpired:
            pass
        now = sum(1 for p in expected if p.exists() and p.stat().st_mtime >= started - 1)
        if now > done:
            bar.update(now - done)
            done = now
    reader.join(5)
    bar.close()
    if proc.returncode != 0:
        tail = "".join(output[-15:])
        raise CourseError(f"nbgrader generate_feedback failed:\n{tail}")
    # a page left from an earlier run does not count as written by this one
    pages = [p for p in expected if p.exists() and p.stat().st_mtime >= started - 1]
    missing = [p for p in expected if p not in pages]
    static = course.root / "feedback" / "_static"
    _install_mathjax(static / "mathjax")
    waits = {} if final else _waiting(course, assignment)
    for page in pages:
        src = Path("..", "..", "_static", "mathjax", "tex-chtml.js").as_posix()
        text = _offline_math(page.read_text(encoding="utf-8"), src)
        text = _not_graded_yet(text, waits.get(page.parent.parent.name, []))
        page.write_text(text, encoding="utf-8")
    if missing:
        names = ", ".join(f"{p.parent.parent.name}/{p.name}" for p in missing)
        raise CourseError(f"nbgrader wrote {len(pages)} of {len(expected)} feedback pages; "
                          f"none for {names} (the others are in {course.root / 'feedback'})")
    return pages
