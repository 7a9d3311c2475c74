"""Jails on the workers of a Dask cluster (``autograder grade --cluster tcp://...``).

:class:`autograder.grading.grade.Grader` asks an *engine* for a pool and calls ``pool.run(notebook,
test_cells, answers, files)`` from its threads, one call per notebook; everything else
(reading submissions, drawing cases, scoring, the gradebook) stays in the trusted client.

* :class:`LocalEngine`: a :class:`autograder.jail.pool.SandboxPool` on this machine, one jail
  per job, as the grader always did.
* :class:`DaskEngine`: each ``run`` is one Dask task (``Client.submit(..., pure=False,
  retries=...)``) executed by a worker, which builds its own
  :class:`~autograder.jail.pool.SandboxPool` from the run's picklable
  :class:`~autograder.jail.pool.SandboxSettings` on its own machine (a
  :class:`autograder.grading.engines.dask_worker.SandboxPlugin`, closed when the run unregisters it)
  and returns the jail's raw response. A worker that dies mid-task has its task rerun
  elsewhere by the scheduler; the client records each submission once, when its task's
  result arrives.

Before anything is graded, every worker reports (:func:`worker_report`) its course version
(a digest of the autograder package), its Python, the versions of the packages a kernel's
results depend on, and whether it can build jails (root, bubblewrap); anything that differs
from the client stops the run with one line naming the worker.
"""

from __future__ import annotations

import hashlib
import os
import platform
import socket
import threading
import uuid
import warnings
from importlib import metadata
from pathlib import Path
from urllib.parse import urlsplit

from autograder.course.directory import CourseError
from autograder.jail.pool import (
    SandboxError,
    cgroups_on_workers,
    describe_limits,
    sandbox_available,
)

#: The autograder package, whose code the digest covers.
PACKAGE = Path(__file__).resolve().parents[2]

#: Packages whose versions must agree between client and workers: what a jailed kernel
#: imports (its results are the grades) and what carries the tasks.
PACKAGES = ("numpy", "sympy", "scipy", "ipykernel", "nbclient", "jupyter_client", "nbformat",
            "pyzmq", "dask", "distributed", "cloudpickle")

#: Seconds to wait for the scheduler to answer and for at least one worker.
CONNECT_TIMEOUT = 10


def course_version() -> str:
    """Return a digest of the autograder package's code (the jail's side of a grade)."""
    digest = hashlib.sha256()
    for path in sorted(PACKAGE.rglob("*.py")):
        digest.update(str(path.relative_to(PACKAGE)).encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()[:16]


def _versions() -> dict:
    found = {}
    for name in PACKAGES:
        try:
            found[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            found[name] = None
    return found


def worker_report() -> dict:
    """Describe this process for the check before a run (called on each worker).

    Returns
    -------
    dict
        ``host``, ``course`` (:func:`course_version`), ``python`` (version and
        implementation), ``packages`` (name -> version), ``sandbox`` (None, or why jails
        cannot be built here) and ``user``.

    """
    return {"host": socket.gethostname(), "course": course_version(),
            "python": f"{platform.python_implementation()} {platform.python_version()}",
            "packages": _versions(), "sandbox": sandbox_available(),
            "user": f"uid {os.geteuid()}"}


def compare_reports(mine: dict, reports: dict) -> list:
    """Return one line per worker whose report differs from ``mine`` (empty if none)."""
    problems = []
    for address, theirs in sorted(reports.items()):
        if not isinstance(theirs, dict):
            problems.append(f"worker {address} did not report ({theirs!r})")
            continue
        where = f"worker {address} on {theirs.get('host')}"
        said = []
        if theirs.get("sandbox"):
            said.append(f"{where} cannot build jails ({theirs.get('user')}): "
                        f"{theirs['sandbox']}; start `dask worker` as root with bubblewrap "
                        "installed")
        diffs = []
        if theirs.get("course") != mine["course"]:
            diffs.append(f"autograder {theirs.get('course')} (here {mine['course']})")
        if theirs.get("python") != mine["python"]:
            diffs.append(f"{theirs.get('python')} (here {mine['python']})")
        for name, version in mine["packages"].items():
            other = (theirs.get("packages") or {}).get(name)
            if other != version:
                diffs.append(f"{name} {other} (here {version})")
        if diffs:
            said.append(f"{where if not said else 'it'} runs another version: "
                        + ", ".join(diffs) + "; install the same checkout and packages there")
        if said:
            problems.append("; ".join(said))
    return problems



class DaskPool:
    """The pool a :class:`DaskEngine` hands to the grader: ``run`` is one Dask task."""

    def __init__(self, engine, name):
        self.engine, self.name = engine, name
        self.in_force = describe_limits(engine.settings, cgroups_on_workers(engine.settings))
        self.futures = set()
        self.lock = threading.Lock()
        self.closed = False
        self.tests = self._start_self_tests()

    def _start_self_tests(self) -> dict:
        """Submit one self-test per worker now: each builds its pool meanwhile."""
        # dask_worker imports distributed at its top: only a --cluster run pays for it.
        from autograder.grading.engines.dask_worker import self_test_on_worker

        client = self.engine.client
        return {w: client.submit(self_test_on_worker, self.name, workers=[w],
                                 allow_other_workers=False, pure=False,
                                 key=f"self-test-{uuid.uuid4().hex}")
                for w in client.scheduler_info(n_workers=-1)["workers"]}

    def run(self, notebook, test_cells, answers, files=None):
        """Run one job on some worker and wait for its response (see SandboxPool.run)."""
        if self.closed:
            raise SandboxError("the run was stopped")
        client = self.engine.client
        from autograder.grading.engines.dask_worker import run_on_worker  # distributed

        future = client.submit(run_on_worker, self.name, notebook, test_cells, answers,
                               files, pure=False,
                               retries=self.engine.retries, key=f"grade-{uuid.uuid4().hex}")
        with self.lock:
            self.futures.add(future)
        try:
            return future.result()
        except SandboxError:
            raise
        except Exception as exc:  # KilledWorker, CancelledError, a worker's own error
            raise SandboxError(f"the cluster could not run it: {type(exc).__name__}: "
                               f"{exc}") from None
        finally:
            with self.lock:
                self.futures.discard(future)

    def self_test(self):
        """Wait for the sandbox's self-test on every worker (each in its own jail).

        The tests were submitted when the pool was made (the engine makes it as soon as the
        workers passed their check), so the workers build their pools and boot their first
        jails while the client reads the course and the gradebook.
        """
        for worker, future in self.tests.items():
            try:
                future.result()
            except Exception as exc:  # noqa: BLE001 - name the worker whatever it was
                raise SandboxError(f"worker {worker}: {exc}") from None

    def close(self):
        """Cancel what is still running and close every worker's jails."""
        with self.lock:
            if self.closed:
                return
            self.closed = True
            futures = list(self.futures)
        if futures:
            self.engine.client.cancel(futures)
        self.engine.drop_plugin(self.name)


class _Borrowed:
    """The run's pool for one more job, without closing it after."""

    def __init__(self, pool):
        self.pool = pool

    def run(self, *args, **kwargs):
        return self.pool.run(*args, **kwargs)

    def close(self):
        pass


class DaskEngine:
    """Jails on the workers of a Dask cluster.

    Parameters
    ----------
    address : str
        The scheduler, e.g. ``tcp://scheduler.example.org:8786``.
    settings : SandboxSettings
    jobs : int, optional
        At most this many submissions in flight (default: the cluster's threads, plus half
        as many queued so that no worker waits for the client's scoring).
    retries : int
        Times a task that *raised* on a worker is tried again (a worker that died is handled
        by the scheduler itself, up to ``distributed.scheduler.allowed-failures``).

    Raises
    ------
    CourseError
        The scheduler does not answer, has no workers, or a worker differs from the client.

    """

    def __init__(self, address: str, settings, jobs: int | None = None, retries: int = 2):
        # distributed is heavy: imported by a --cluster run only, not by every grade.
        from distributed import Client
        from distributed.versions import VersionMismatchWarning

        self.address, self.settings, self.retries = address, settings, retries
        missing = _missing_tls_settings(address)
        if missing:
            raise CourseError(
                f"the Dask scheduler at {address} speaks TLS, and Dask's configuration has no "
                f"{' and no '.join(missing)}: set them (or the environment variables "
                f"{', '.join(_env_name(key) for key in missing)}) to this machine's CA file, "
                "certificate and key; nothing was graded")
        try:
            _probe(address)
            with warnings.catch_warnings():
                # Our own check below names the worker and the fix, in one line.
                warnings.simplefilter("ignore", VersionMismatchWarning)
                self.client = Client(address, timeout=CONNECT_TIMEOUT, set_as_default=False)
        except (OSError, TimeoutError, ValueError, TypeError) as exc:
            # TypeError: Dask's TLS connector when the credentials it was given are unusable
            tls = (" or refuses this machine's TLS certificate (is it signed by the "
                   "scheduler's CA?)" if address.startswith("tls://") else "")
            raise CourseError(f"the Dask scheduler at {address} does not answer{tls} ({exc}); "
                              "start it with `dask scheduler` and fix --cluster or "
                              "c.Autograder.cluster; nothing was graded") from None
        try:
            self._check_workers()
        except BaseException:
            self.client.close()
            raise
        threads = sum(self.client.nthreads().values())
        self.jobs = jobs or threads + max(1, threads // 2)
        self.name = f"Dask cluster {address} ({len(self.client.nthreads())} workers, " \
                    f"{threads} threads)"
        self.plugins = []
        self._last = None
        self._early = self._make_pool()  # workers start building their jails now

    def _make_pool(self):
        from autograder.grading.engines.dask_worker import SandboxPlugin  # distributed

        name = f"autograder-sandbox-{uuid.uuid4().hex[:12]}"
        self.client.register_plugin(SandboxPlugin(self.settings), name=name)
        self.plugins.append(name)
        self._last = DaskPool(self, name)
        return self._last

    def _check_workers(self):
        try:
            self.client.wait_for_workers(1, timeout=CONNECT_TIMEOUT)
        except TimeoutError:
            raise CourseError(f"the Dask scheduler at {self.address} has no workers; start "
                              "`dask worker` (as root) on the grading machines; nothing was "
                              "graded") from None
        reports = self.client.run(worker_report, on_error="return")
        problems = compare_reports(worker_report(), reports)
        if problems:
            raise CourseError("; ".join(problems) + "; nothing was graded")

    def open(self, total: int):
        """Return the run's pool (registered on every worker when the engine was made)."""
        pool, self._early = self._early, None
        return pool if pool is not None else self._make_pool()

    def one_off(self):
        """Return the run's pool for one more job (the cluster's jails are all fresh)."""
        return _Borrowed(self._last)

    def drop_plugin(self, name):
        """Unregister a run's sandbox plugin: each worker closes its jails."""
        if name in self.plugins:
            self.plugins.remove(name)
            try:
                self.client.unregister_worker_plugin(name)
            except Exception:  # noqa: BLE001 - a worker that is gone has no jails left
                pass

    def close(self):
        """Close every worker's jails and the connection to the scheduler."""
        for name in list(self.plugins):
            self.drop_plugin(name)
        self.client.close()


#: Dask's settings a client needs to reach a ``tls://`` scheduler that checks certificates.
TLS_SETTINGS = ("distributed.comm.tls.ca-file", "distributed.comm.tls.client.cert")


def _env_name(key: str) -> str:
    """Return the environment variable that sets a Dask config key."""
    return "DASK_" + key.upper().replace(".", "__").replace("-", "_")


def _missing_tls_settings(address: str) -> list:
    """Return the TLS settings a ``tls://`` address needs and Dask's config lacks."""
    if not address.startswith("tls://"):
        return []
    import dask  # heavy: only a --cluster run with tls:// imports it

    return [key for key in TLS_SETTINGS if not dask.config.get(key, None)]


def _probe(address: str):
    """Connect once to a ``tcp://`` or ``tls://HOST:PORT`` scheduler.

    Dask would retry a refused connection until its timeout; nobody listening is said at
    once (a TLS scheduler listens on TCP too).
    """
    parts = urlsplit(address if "://" in address else f"tcp://{address}")
    if parts.scheme not in ("tcp", "tls") or not parts.hostname or not parts.port:
        return  # ws://, ucx://... : Dask's own connection says what is wrong
    with socket.create_connection((parts.hostname, parts.port), timeout=CONNECT_TIMEOUT):
        pass


__all__ = ["DaskEngine", "compare_reports", "course_version", "worker_report"]
