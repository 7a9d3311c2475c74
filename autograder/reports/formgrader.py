"""``autograder formgrader``: JupyterLab on the course, with formgrader's math typeset offline.

nbgrader's formgrader renders a submission with nbconvert's ``mathjax()`` macro, which loads
MathJax 2 from a CDN. This command starts ``jupyter lab`` in the course directory with

* ``JUPYTER_PATH`` led by ``.autograder/jupyter``, holding a ``base/mathjax.html.j2`` that
  nbconvert finds before its own: the macro loads MathJax 3 from the server itself;
* the installed MathJax (``sphinx-mathjax-offline``) served by Jupyter at ``static/mathjax/``
  (``ServerApp.extra_static_paths``).

Then open formgrader from JupyterLab's menu Nbgrader > Formgrader (the course is the folder the
server started in; "Formgrader (local)" is not needed).

The server is a child that ends with this command: it gets SIGTERM when this process dies
(``PR_SET_PDEATHSIG``, even on SIGKILL), and SIGTERM, SIGHUP or Ctrl-C here stop it and wait
for it (killed after :data:`STOP_SECONDS`). nbgrader's exchange (formgrader's Release and
Collect buttons, for a shared JupyterHub) is not what the autograder uses; when its folder is
not writable, this command says so once, and the server's exchange lister
(:class:`QuietExchangeList`) no longer logs it as critical on every request.
"""

from __future__ import annotations

import ctypes
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from nbgrader.exchange import ExchangeError
from nbgrader.exchange.default.list import ExchangeList
from nbgrader.utils import check_directory

from autograder.course.directory import Course, CourseError, atomic_write
from autograder.gradebook.database import describe
from autograder.reports.feedback import mathjax_source

__all__ = ["MACRO", "prepare", "command", "run", "exchange_warning", "QuietExchangeList",
           "STOP_SECONDS"]

#: Seconds the server has to shut down (its kernels too) after SIGTERM before SIGKILL.
STOP_SECONDS = 30

#: nbgrader's default exchange folder (``c.Exchange.root``).
DEFAULT_EXCHANGE = "/usr/local/share/nbgrader/exchange"

_PR_SET_PDEATHSIG = 1


class QuietExchangeList(ExchangeList):
    """nbgrader's exchange lister, refusing a missing or unwritable exchange without a log line.

    formgrader builds an ``NbGraderAPI`` per request, whose lister checks the exchange and logs
    "Unwritable directory, please contact your instructor" as critical every time; formgrader
    still shows its own notice on the Manage Assignments page, and ``autograder formgrader``
    says it once at start (:func:`exchange_warning`).
    """

    def ensure_root(self):
        """Raise ExchangeError (unlogged) if the exchange folder is not usable."""
        if not check_directory(self.root, write=True, execute=True):
            raise ExchangeError(f"the exchange folder {self.root} is not writable")


#: nbconvert's mathjax() macro, served locally: the script's URL is found from the page's own
#: (everything before /formgrader/), so any base_url works. formgrade.js was written for
#: MathJax 2: it calls ``MathJax.Hub.Startup.signal.Interest`` (without it the page stops with
#: "Cannot read properties of undefined (reading 'Startup')" before it selects the first cell);
#: the macro gives MathJax 3 that one call, answered with "End" once typesetting is done.
MACRO = """{%- macro mathjax(url="") -%}
<script>
(function () {
  var waiting = [], ended = false;
  var hub = {Startup: {signal: {Interest: function (callback) {
    if (ended) { callback("End"); } else { waiting.push(callback); }
  }}}};
  window.MathJax = {
    Hub: hub,
    loader: {load: ["ui/safe"]},
    tex: {inlineMath: [["$", "$"], ["\\\\(", "\\\\)"]],
          displayMath: [["$$", "$$"], ["\\\\[", "\\\\]"]],
          processEscapes: true, processEnvironments: true, tags: "ams"},
    options: {enableMenu: false},
    startup: {ready: function () {
      MathJax.startup.defaultReady();
      MathJax.Hub = hub;  // MathJax 3 replaced the configuration object with its own
      MathJax.startup.promise.then(function () {
        ended = true;
        waiting.splice(0).forEach(function (callback) { callback("End"); });
      });
    }}
  };
})();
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
    """Return the server config file that hands formgrader this command's settings."""
    return course.state / "jupyter-config" / "jupyter_server_config.py"


def exchange_warning(course: Course) -> str:
    """Return the one warning about nbgrader's exchange folder (empty if it is writable)."""
    root = str(course.config().Exchange.get("root", DEFAULT_EXCHANGE))
    if check_directory(root, write=True, execute=True):
        return ""
    return (f"formgrader: nbgrader's exchange folder {root} is not writable, so formgrader's "
            "Release and Collect buttons will not work (its Manage Assignments page says so "
            "too). The autograder does not need them: hand out with `autograder release`, "
            "take in the LMS's download with `autograder collect`, give feedback back with "
            "`autograder handback`. To use nbgrader's exchange instead, set c.Exchange.root "
            f"in {course.root / 'nbgrader_config.py'} to a folder you can write.")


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
    # The exchange is checked once, by this command (exchange_warning), not logged on every
    # request; formgrader's debug panel (on by default) would print the whole config, a
    # gradebook password included, on its Manage Assignments page and warn on every visit
    # that it cannot.
    lines = [f"c.ExchangeFactory.list = {QuietExchangeList.__module__ + '.QuietExchangeList'!r}",
             "c.FormgradeExtension.debug = False"]
    # The gradebook this command resolved (--db, c.Autograder.db_url): formgrader is
    # nbgrader's and reads only c.CourseDirectory.db_url. A server config file (mode 600)
    # sets it rather than a flag, which would show a database password to `ps` for as
    # long as the server runs.
    if course.overrides_nbgrader_db:
        lines.append(f"c.CourseDirectory.db_url = {course.db_url!r}")
    settings = _session_config(course)
    config = settings.parent
    config.mkdir(parents=True, exist_ok=True)
    fd = os.open(settings, os.O_WRONLY | os.O_CREAT | os.O_TRUNC | os.O_NOFOLLOW, 0o600)
    with os.fdopen(fd, "w", encoding="utf-8") as handle:
        os.fchmod(handle.fileno(), 0o600)
        handle.write("".join(line + "\n" for line in lines))
    env["JUPYTER_CONFIG_PATH"] = os.pathsep.join(
        p for p in (str(config), env.get("JUPYTER_CONFIG_PATH")) if p)
    argv = [sys.executable, "-m", "jupyter", app, f"--ServerApp.root_dir={course.root}",
            f"--ServerApp.extra_static_paths=['{static}']", *rest]
    return argv, env


def _ends_with(parent: int):
    """Return the child's pre-exec hook: SIGTERM when ``parent`` dies, even by SIGKILL."""
    libc = ctypes.CDLL(None, use_errno=True)  # loaded before the fork

    def hook():
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0)
        if os.getppid() != parent:  # the parent died before the prctl: no signal will come
            os._exit(1)
    return hook


def run(course: Course, extra=()) -> int:
    """Start the server in the course directory; return its exit status.

    SIGTERM, SIGHUP or Ctrl-C stop the server (SIGTERM, then SIGKILL after
    :data:`STOP_SECONDS`) and return ``128 + signal``; the server dies with this process in
    any case.
    """
    argv, env = command(course, extra)
    print(f"formgrader: open JupyterLab's menu Nbgrader > Formgrader ({' '.join(argv[2:4])})",
          file=sys.stderr)
    warning = exchange_warning(course)
    if warning:
        print(warning, file=sys.stderr)
    stopped = []

    def stop(signum, _frame=None):
        if not stopped:
            stopped.append((signum, time.monotonic()))
            server.send_signal(signal.SIGTERM)

    previous = {}
    try:
        server = subprocess.Popen(argv, cwd=course.root, env=env,
                                  preexec_fn=_ends_with(os.getpid()))
        previous = {s: signal.signal(s, stop) for s in (signal.SIGTERM, signal.SIGHUP)}
        while True:
            try:
                status = server.wait(timeout=1)
                break
            except subprocess.TimeoutExpired:
                if stopped and time.monotonic() > stopped[0][1] + STOP_SECONDS:
                    server.kill()
            except KeyboardInterrupt:
                stop(signal.SIGINT)
        return 128 + stopped[0][0] if stopped else status
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
        # the server read it at start; a --db URL given for one session leaves no copy
        _session_config(course).unlink(missing_ok=True)
