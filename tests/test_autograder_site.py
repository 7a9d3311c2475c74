"""``make site`` on a port that is already in use says so and suggests another (no traceback),
before it spends a minute building the book."""

import os
import socket
import subprocess
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def test_make_site_on_a_busy_port_says_so():
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        # Not silent: make echoes each recipe it runs, so a release or a book build before the
        # refusal would show in stdout (and would outlast the timeout).
        proc = subprocess.run(["make", "site", f"PORT={port}"], cwd=REPO,
                              capture_output=True, text=True, timeout=60,
                              env={**os.environ, "MAKEFLAGS": ""})
    assert proc.returncode != 0
    assert f"port {port} is already in use" in proc.stderr
    assert f"make site PORT={port + 1}" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert "generate_assignment" not in proc.stdout and "book/build.py" not in proc.stdout
