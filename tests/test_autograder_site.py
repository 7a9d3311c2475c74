"""``make site`` on a port that is already in use says so and suggests another (no traceback)."""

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
        # -o book: the book is taken as built (this checks the port, not the build).
        proc = subprocess.run(["make", "-s", "-o", "book", "site", f"PORT={port}"], cwd=REPO,
                              capture_output=True, text=True, timeout=60,
                              env={**os.environ, "MAKEFLAGS": ""})
    assert proc.returncode != 0
    assert f"port {port} is already in use" in proc.stderr
    assert f"make site PORT={port + 1}" in proc.stderr
    assert "Traceback" not in proc.stderr
