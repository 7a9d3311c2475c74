"""The jail's self-test: run as a kernel's one cell, it lists what a jail could learn or import.

:meth:`autograder.jail.pool.SandboxPool.self_test` sends this module's text as the cell,
followed by ``print(REPORT_PREFIX + json.dumps(leaks(forbidden, hidden)))``, and refuses the
run if the printed list is not empty. Standard library only: nothing of the grader is
importable in a jail.
"""

import importlib
import json
import os
import sys

#: The line the grader looks for in the cell's output.
REPORT_PREFIX = "SELFTEST="

#: At most this many findings are reported (the rest are counted).
MAX_REPORTED = 40

#: Files whose contents could name where the grader's packages live.
PACKAGING_FILES = (".pth", ".cfg", "direct_url.json", ".egg-link")


def leaks(forbidden, hidden, top="/"):
    """Return what a process in this jail can reach that it must not.

    Parameters
    ----------
    forbidden : list of str
        Modules that must not import here (the checker's trusted modules, the instructor's
        packages).
    hidden : list of str
        Paths no jail may name (the checkout, the grader's environment): searched for in
        ``/proc/self/mountinfo``, ``sys.path``, the environment, every file name under
        ``top`` and the packaging files that record install locations.
    top : str
        Where the walk of file names starts.

    Returns
    -------
    list of str
        One sentence per finding, at most :data:`MAX_REPORTED` and a count of the rest.

    """
    found = []
    for name in forbidden:
        try:
            importlib.import_module(name)
            found.append(f"module {name} can be imported")
        except Exception:  # noqa: BLE001, S110 - any failure to import is what we want
            pass

    def check(text, where):
        for root in hidden:
            if root in text:
                found.append(f"{where} names {root}")
                return

    try:
        with open("/proc/self/mountinfo", encoding="utf-8", errors="replace") as handle:
            check(handle.read(), "/proc/self/mountinfo")
    except OSError as exc:
        found.append(f"/proc/self/mountinfo unreadable: {exc}")
    check(json.dumps(sys.path), "sys.path")
    check(json.dumps(dict(os.environ)), "the environment")
    _walk(top, check)
    more = [f"... and {len(found) - MAX_REPORTED} more"] if len(found) > MAX_REPORTED else []
    return found[:MAX_REPORTED] + more


def _walk(folder, check):
    """Check every name under ``folder`` (and links' targets, packaging files' text)."""
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return
    for entry in entries:
        path = entry.path
        check(path, f"the file name {path}")
        try:
            if entry.is_symlink():
                check(os.readlink(path), f"the link {path}")
            elif entry.is_dir():
                if path not in ("/proc", "/sys", "/dev"):
                    _walk(path, check)
            elif entry.name.endswith(PACKAGING_FILES):
                with open(path, errors="replace") as handle:
                    check(handle.read(1 << 20), path)
        except OSError:
            pass
