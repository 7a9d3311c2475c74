"""The worker's side of grading on a Dask cluster.

Imported on the workers, and by the client only when a cluster is named (it imports
``distributed``, which an ordinary run does not need).
"""

from __future__ import annotations

import asyncio
import threading

from distributed import WorkerPlugin, get_worker

from autograder.grading.engines.local import build_pool
from autograder.jail.pool import SandboxError, SandboxPool, sandbox_available


class SandboxPlugin(WorkerPlugin):
    """Dask worker plugin: the worker's own :class:`SandboxPool`, built on first use.

    The pool is built in the first task's thread (building the jail image and booting jails
    takes seconds, which must not block the worker's event loop), kept for the run, and
    closed when the client unregisters the plugin, or the worker ends.

    Parameters
    ----------
    settings : SandboxSettings
        The run's settings (picklable).

    """

    def __init__(self, settings):
        self.settings = settings
        self.pool = None
        self.lock = None
        self.worker = None

    def setup(self, worker):
        """Remember the worker; the pool waits for the first task."""
        self.worker = worker
        self.lock = threading.Lock()

    def get_pool(self) -> SandboxPool:
        """Return the worker's pool, building it if this is the first task."""
        with self.lock:
            if self.pool is None:
                problem = sandbox_available()
                if problem:
                    raise SandboxError(f"worker {self.worker.address} cannot build jails: "
                                       f"{problem}")
                warm = max(1, int(getattr(self.worker.state, "nthreads", 1) or 1))
                self.pool = build_pool(self.settings, warm, 10**9)
            return self.pool

    async def teardown(self, worker):
        """Kill the worker's jails (in a thread: closing takes a second or two)."""
        pool, self.pool = self.pool, None
        if pool is not None:
            await asyncio.to_thread(pool.close)


def _plugin(name) -> SandboxPlugin:
    worker = get_worker()
    plugin = worker.plugins.get(name)
    if plugin is None:
        raise SandboxError(f"worker {worker.address} has no sandbox for this run")
    return plugin


def run_on_worker(name, notebook, test_cells, answers, files):
    """Dask task: run one job in a jail of this worker's pool; return the raw response."""
    return _plugin(name).get_pool().run(notebook, test_cells, answers, files)


def self_test_on_worker(name):
    """Dask task: :meth:`SandboxPool.self_test` in this worker's pool; return its address."""
    plugin = _plugin(name)
    plugin.get_pool().self_test()
    return plugin.worker.address
