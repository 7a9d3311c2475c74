"""Jails on this machine: the default engine, a :class:`~autograder.jail.pool.SandboxPool`.

:class:`autograder.grading.grade.Grader` asks an *engine* for a pool and calls ``pool.run(notebook,
test_cells, answers, files)`` from its threads, one call per notebook; everything else
(reading submissions, drawing cases, scoring, the gradebook) stays in the trusted client.
"""

from __future__ import annotations

from autograder.jail.pool import SandboxPool, Zygote


def build_pool(settings, warm: int, total: int, zygote=None) -> SandboxPool:
    """Return a :class:`SandboxPool` on this machine, closing the zygote if it cannot be built.

    Two runs (or two workers on one machine) that start together both build the same jail
    image; :func:`autograder.jail.image.build_image` takes the loser's failed rename (ENOTEMPTY) for
    "built meanwhile" and uses the winner's image.
    """
    zygote = zygote or Zygote()
    try:
        return SandboxPool(settings, warm=warm, total=total, zygote=zygote)
    except BaseException:
        zygote.close()
        raise


class LocalEngine:
    """Jails on this machine: a :class:`SandboxPool` of ``jobs`` warm jails.

    Parameters
    ----------
    settings : SandboxSettings
    jobs : int
        Submissions graded at once.
    zygote : autograder.jail.pool.Zygote, optional
        Started earlier (the pool closes it).
    pool_factory : callable, optional
        ``pool_factory(settings, warm, total)`` instead of a real pool (tests of the trusted
        side).

    """

    def __init__(self, settings, jobs: int, zygote=None, pool_factory=None):
        self.settings, self.jobs = settings, jobs
        self.zygote, self.pool_factory = zygote, pool_factory
        self.name = f"{jobs} local job(s)"

    def _pool(self, warm, total, zygote=None):
        if self.pool_factory is not None:
            return self.pool_factory(self.settings, warm, total)
        return build_pool(self.settings, warm, total, zygote)

    def open(self, total: int):
        """Return the run's pool (``run``, ``self_test``, ``close``) for ``total`` jobs."""
        zygote, self.zygote = self.zygote, None
        return self._pool(self.jobs, total, zygote)

    def one_off(self):
        """Return a pool for one extra job (closed by the caller)."""
        return self._pool(1, 1)

    def close(self):
        """Release what :meth:`open` did not take."""
        if self.zygote is not None:
            self.zygote.close()
            self.zygote = None
