"""Fixtures that the test files share: where the checkout is, and the environment in which a
test runs the course's tools (this venv's bin first on PATH, no coursecheck mode variables
leaking in from the test process)."""

from __future__ import annotations

import fcntl
import os
import shutil
import subprocess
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


@pytest.fixture(scope="session")
def class_cache(tmp_path_factory) -> Path:
    """A folder for ``exercises_class.make_class(..., cache=)``, shared by this session's
    pytest-xdist workers (their base temporary folders' parent is the session's) and by every
    test file that builds a synthetic class: the expectation is computed once per session."""
    base = tmp_path_factory.getbasetemp()
    shared = base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base
    return shared / "exercises_class_cache"


@pytest.fixture(scope="session")
def tiny_released(tmp_path_factory) -> Path:
    """The tiny course (``tests/tiny_course.py``) released with its default config: a template
    for ``tiny_course.released_course``, which a test copies instead of releasing its own.

    Built once per session and shared by its pytest-xdist workers (like :func:`class_cache`):
    the first worker to take the lock makes and releases it, exactly as the tests did
    (``make_course``, then ``autograder release`` in a subprocess with this venv's bin first on
    PATH, since nbgrader runs alembic as a subprocess); the others wait on the lock and reuse
    it. Tests must copy it, never write in it.
    """
    import tiny_course as T

    base = tmp_path_factory.getbasetemp()
    shared = base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base
    template = shared / "tiny_released"
    # Written last, outside the template (a copy would carry it): a worker that died while
    # building leaves no marker, and the next one starts over.
    done = shared / "tiny_released.done"
    with open(shared / "tiny_released.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            if not done.exists():
                if template.exists():
                    shutil.rmtree(template)
                T.make_course(template)
                env = {**os.environ,
                       "PATH": f"{Path(sys.executable).parent}{os.pathsep}"
                               f"{os.environ.get('PATH', '')}"}
                proc = subprocess.run(
                    [sys.executable, "-m", "autograder", "--course", str(template),
                     "--no-progress", "release", T.ASSIGNMENT],
                    capture_output=True, text=True, env=env, timeout=900)
                # The tests asserted the release's exit status: it is asserted here, once.
                assert proc.returncode == 0, f"release:\n{proc.stdout}\n{proc.stderr}"
                done.write_text("released\n", encoding="utf-8")
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)
    return template


#: The test tiers (``pytest -m lib`` ...), by what a test needs, so a change can be checked by the
#: tier it touches: ``make test-fast`` runs lib and course. A file's tier follows from its name,
#: or a test's from ``@pytest.mark.tier(name)``; the library's doctests (collected from
#: ``lib/``) are lib.
TIERS = {
    "lib": "the reference library: numpy/sympy only, no tools",
    "course": "the exercises and their checker, one notebook at a time, without the built site",
    "class": "the synthetic class end to end: stock nbgrader over every submission, every "
             "catalogued mistake on every one of 20 hidden seeds (most of the course's CPU)",
    "book": "the built site (_build/html from make book), Chromium for the browser tests",
    "grader": "the autograder in real bubblewrap jails",
    "servers": "the autograder with throwaway PostgreSQL and Dask servers",
}

_TIER_BY_PREFIX = (
    ("test_autograder_postgres", "servers"),
    ("test_autograder_cluster", "servers"),
    ("test_autograder_", "grader"),
    ("test_exercises_nbgrader", "class"),
    ("test_book_", "book"),
    ("test_course_links", "book"),
    ("test_lone_notebook", "book"),
    ("test_exercises_", "course"),
    ("test_mistakes", "course"),
)


def tier_of(path: Path) -> str:
    """The tier of the test file at ``path`` (see :data:`TIERS`)."""
    for prefix, tier in _TIER_BY_PREFIX:
        if path.name.startswith(prefix):
            return tier
    return "lib"


def pytest_configure(config):
    for tier, needs in TIERS.items():
        config.addinivalue_line("markers", f"{tier}: {needs}")
    config.addinivalue_line("markers", "tier(name): put a test in another tier than its file's")
    # The source folders' shared copies (selfcheck.py, nbgrader_config.py) are not committed:
    # written here as `make release` writes them, for the tests that read a source folder.
    sys.path.insert(0, str(ROOT / "exercises"))
    import build_source

    build_source.write_generated()


def _shares_a_file_fixture(item) -> bool:
    """Whether the test uses a module- or session-scoped fixture defined in its own file (a
    graded course, a server): such a file's tests stay on one xdist worker, which builds the
    fixture once; every other test goes wherever a worker is free."""
    info = getattr(item, "_fixtureinfo", None)
    if info is None:  # a doctest
        return False
    here = item.nodeid.split("::", 1)[0]
    return any(d.scope != "function" and d.baseid == here
               for defs in info.name2fixturedefs.values() for d in defs)


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(config, items):
    for item in items:
        path = Path(str(item.fspath))
        explicit = item.get_closest_marker("tier")
        tier = explicit.args[0] if explicit else tier_of(path)
        if tier not in TIERS:
            raise pytest.UsageError(f"{item.nodeid}: expected a tier of {sorted(TIERS)}, got "
                                    f"{tier!r}")
        item.add_marker(getattr(pytest.mark, tier))
        # read by `pytest --dist loadgroup` (make test); ignored otherwise
        if _shares_a_file_fixture(item) and item.get_closest_marker("xdist_group") is None:
            item.add_marker(pytest.mark.xdist_group(path.stem))  # a group the file names wins
