"""Fixtures that the test files share: where the checkout is, and the environment in which a
test runs the course's tools (this venv's bin first on PATH, no coursecheck mode variables
leaking in from the test process)."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def repo() -> Path:
    """The checkout's root folder."""
    return ROOT


@pytest.fixture(scope="session")
def tool_env() -> dict:
    """The environment for a subprocess that runs nbgrader, build_source or the course's code.

    A fresh copy per use is the caller's (``dict(tool_env)``): the fixture is shared.
    """
    env = {k: v for k, v in os.environ.items() if not k.startswith("COURSECHECK_")}
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    return env
