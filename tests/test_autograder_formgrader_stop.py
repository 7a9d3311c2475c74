"""``autograder formgrader`` ends with its children, and says the exchange warning once.

The server (and a kernel it started) must be gone, and its port free, after SIGTERM to the
``autograder`` process alone (what ``kill PID``, systemd or a closed terminal send), and also
after SIGKILL, which no handler sees (the server gets SIGTERM from PR_SET_PDEATHSIG). Requests
to formgrader do not log nbgrader's "Unwritable directory" line each time: the command says it
once, with what to do.
"""

import json
import os
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest
import tiny_course as T

PATH = f"{Path(sys.executable).parent}:{os.environ.get('PATH', '')}"
TOKEN = "formgrader-stop-test"


def _children():
    """pid -> parent pid of every process (from /proc)."""
    parents = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            parents[int(entry.name)] = int(stat.rsplit(")", 1)[1].split()[1])
    return parents


def _descendants(pid):
    parents, found, todo = _children(), set(), [pid]
    while todo:
        current = todo.pop()
        for child, parent in parents.items():
            if parent == current and child not in found:
                found.add(child)
                todo.append(child)
    return found


def _alive(pid):
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def _in_course(course):
    """Processes whose command line or working directory is the course's."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        try:
            cmdline = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode()
            cwd = os.readlink(entry / "cwd")
        except OSError:
            continue
        if (str(course) in cmdline or cwd == str(course)) and _alive(int(entry.name)):
            found.append((entry.name, cmdline))
    return found


def _request(base, path, method="GET"):
    request = urllib.request.Request(f"{base}{path}", method=method, data=b"{}" if method ==
                                     "POST" else None,
                                     headers={"Authorization": f"token {TOKEN}"})
    with urllib.request.urlopen(request, timeout=60) as reply:
        return reply.read()


def _port_free(port):
    """Nothing listens on ``port``: a new server can bind it (as Jupyter does, SO_REUSEADDR:
    the closed connections' TIME_WAIT entries do not count) and a connection is refused."""
    with socket.socket() as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            probe.bind(("127.0.0.1", port))
        except OSError:
            return False
    try:
        socket.create_connection(("127.0.0.1", port), timeout=5).close()
    except ConnectionRefusedError:
        return True
    return False


@pytest.mark.parametrize("stop", [signal.SIGTERM, signal.SIGKILL], ids=["sigterm", "sigkill"])
def test_formgrader_ends_with_its_children(tmp_path, stop):
    course = T.make_course(tmp_path / "course")
    # An exchange folder that cannot be used (it does not exist), whoever runs the test.
    config = course / "nbgrader_config.py"
    config.write_text(config.read_text() + f"c.Exchange.root = '{tmp_path / 'no-exchange'}'\n",
                      encoding="utf-8")
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    log = tmp_path / "formgrader.log"
    with open(log, "wb") as out:
        # A session of its own, so that a failing test can still clean up the whole group.
        command = subprocess.Popen(
            [sys.executable, "-m", "autograder", "--course", str(course), "formgrader", "--",
             "server", "--no-browser", f"--port={port}", "--ServerApp.ip=127.0.0.1",
             f"--IdentityProvider.token={TOKEN}", "--ServerApp.allow_root=True"],
            env={**os.environ, "PATH": PATH}, stdout=out, stderr=subprocess.STDOUT,
            start_new_session=True)
    base = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 120
        while True:
            try:
                _request(base, "/api/status")
                break
            except OSError:
                assert time.monotonic() < deadline and command.poll() is None, log.read_text()
                time.sleep(0.5)
        kernel = json.loads(_request(base, "/api/kernels", "POST"))
        assert kernel["id"]
        for _ in range(2):
            _request(base, "/formgrader/manage_assignments")
            _request(base, "/formgrader/api/assignments")
        children = _descendants(command.pid)
        assert children, "the server is a child of the command"

        os.kill(command.pid, stop)
        command.wait(timeout=90)
        deadline = time.monotonic() + 90
        while any(_alive(pid) for pid in children) and time.monotonic() < deadline:
            time.sleep(0.5)
        assert not [pid for pid in children if _alive(pid)], _in_course(course)
        assert not _in_course(course)
        assert _port_free(port)
        if stop == signal.SIGTERM:
            assert command.returncode == 128 + signal.SIGTERM
    finally:
        try:
            os.killpg(command.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        command.wait(timeout=30)

    said = log.read_text(encoding="utf-8", errors="replace")
    assert "Unwritable directory" not in said, said
    assert "not serializable" not in said, said
    assert said.count("exchange folder") == 1, said
    assert "c.Exchange.root" in said and "autograder collect" in said
