"""Where the submissions of a run are graded.

This machine's pool (:mod:`.local`, the default) or a Dask cluster (:mod:`.dask`, and
:mod:`.dask_worker` on each worker). Either engine gives the grader a pool with the same
``run``, ``self_test`` and ``close``; scoring, the journal and every gradebook write stay in
the client.
"""

from __future__ import annotations

from autograder.grading.engines.dask import DaskEngine
from autograder.grading.engines.local import LocalEngine


def engine_for(options, settings, jobs, zygote=None, pool_factory=None):
    """Return the engine the options ask for: a cluster if one is named, else local."""
    address = getattr(options, "cluster", "") or ""
    if address and pool_factory is None:
        if zygote is not None:
            zygote.close()
        return DaskEngine(address, settings, jobs=getattr(options, "jobs", 0) or None)
    return LocalEngine(settings, jobs, zygote, pool_factory)


__all__ = ["DaskEngine", "LocalEngine", "engine_for"]
