"""``autograder formgrader``: JupyterLab on the course, with formgrader's math typeset offline.

nbgrader's formgrader renders a submission with nbconvert's ``mathjax()`` macro, which loads
MathJax 2 from a CDN. This command starts ``jupyter lab`` in the course directory with

* ``JUPYTER_PATH`` led by ``.autograder/jupyter``, holding a ``base/mathjax.html.j2`` that
  nbconvert finds before its own: the macro loads MathJax 3 from the server itself;
* the installed MathJax (``sphinx-mathjax-offline``) served by Jupyter at ``static/mathjax/``
  (``ServerApp.extra_static_paths``).

Then open formgrader from JupyterLab's menu Nbgrader > Formgrader (the course is the folder the
server started in; "Formgrader (local)" is not needed).
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from .course import Course, CourseError, atomic_write
from .database import describe
from .feedback import mathjax_source

__all__ = ["MACRO", "prepare", "command", "run"]

#: nbconvert's mathjax() macro, served locally: the script's URL is found from the page's own
#: (everything before /formgrader/), so any base_url works.
MACRO = """{%- macro mathjax(url="") -%}
<script>
window.MathJax = {
  loader: {load: ["ui/safe"]},
  tex: {inlineMath: [["$", "$"], ["\\\\(", "\\\\)"]],
        displayMath: [["$$", "$$"], ["\\\\[", "\\\\]"]],
        processEscapes: true, processEnvironments: true, tags: "ams"},
  options: {enableMenu: false}
};
(function () {
  var base = window.location.pathname.split("/formgrader/")[0].replace(/\\/$/, "");
  var script = document.createElement("script");
  script.id = "MathJax-script";
  script.src = base + "/static/mathjax/tex-chtml.js";
  document.head.appendChild(script);
})();
</script>
{%- endmacro %}
"""


def prepare(course: Course) -> Path:
    """Write the template override; return the folder to put first on ``JUPYTER_PATH``."""
    root = course.state / "jupyter"
    target = root / "nbconvert" / "templates" / "base" / "mathjax.html.j2"
    target.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(target, MACRO.encode("utf-8"))
    return root


def _session_config(course: Course) -> Path:
    """Return the server config file that hands formgrader this command's gradebook URL."""
    return course.state / "jupyter-config" / "jupyter_server_config.py"


def command(course: Course, extra=()) -> tuple:
    """Return ``(argv, env)`` of the JupyterLab server (``app``: ``lab`` or ``server``).

    Raises
    ------
    CourseError
        If the gradebook this command resolved (``--db``, ``c.Autograder.db_url``) is not
        the one nbgrader_config.py gives nbgrader: formgrader reloads that file on every
        request, so a server flag cannot point it elsewhere, and a teaching assistant would
        grade in another gradebook than the grading run writes.

    """
    own = course.nbgrader_db_url
    if own is not None and own != course.db_url:
        raise CourseError(
            f"formgrader reads its gradebook from c.CourseDirectory.db_url in "
            f"{course.root / 'nbgrader_config.py'} ({describe(own)}), not "
            f"{describe(course.db_url)}: set c.CourseDirectory.db_url there to the gradebook "
            "you grade into (driver spelled out, e.g. postgresql+psycopg2://) and drop --db "
            "and c.Autograder.db_url")
    app, *rest = list(extra) or ["lab"]
    if app not in ("lab", "server"):
        app, rest = "lab", list(extra)
    path = prepare(course)
    env = dict(os.environ)
    env["JUPYTER_PATH"] = os.pathsep.join(p for p in (str(path), env.get("JUPYTER_PATH"))
                                          if p)
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    static = mathjax_source().parent
    # The gradebook this command resolved (--db, c.Autograder.db_url): formgrader is
    # nbgrader's and reads only c.CourseDirectory.db_url. A server config file (mode 600)
    # sets it rather than a flag, which would show a database password to `ps` for as
    # long as the server runs.
    settings = _session_config(course)
    config = settings.parent
    if course.overrides_nbgrader_db:
        config.mkdir(parents=True, exist_ok=True)
        fd = os.open(settings, os.O_WRONLY | os.O_CREAT | os.O_TRUNC | os.O_NOFOLLOW, 0o600)
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            os.fchmod(handle.fileno(), 0o600)
            handle.write(f"c.CourseDirectory.db_url = {course.db_url!r}\n")
        env["JUPYTER_CONFIG_PATH"] = os.pathsep.join(
            p for p in (str(config), env.get("JUPYTER_CONFIG_PATH")) if p)
    else:
        settings.unlink(missing_ok=True)
    argv = [sys.executable, "-m", "jupyter", app, f"--ServerApp.root_dir={course.root}",
            f"--ServerApp.extra_static_paths=['{static}']", *rest]
    return argv, env


def run(course: Course, extra=()) -> int:
    """Start the server in the course directory (until Ctrl-C); return its exit status."""
    argv, env = command(course, extra)
    print(f"formgrader: open JupyterLab's menu Nbgrader > Formgrader ({' '.join(argv[2:4])})",
          file=sys.stderr)
    try:
        return subprocess.call(argv, cwd=course.root, env=env)
    except KeyboardInterrupt:
        return 130
    finally:
        # the server read it at start; a --db URL given for one session leaves no copy
        _session_config(course).unlink(missing_ok=True)
