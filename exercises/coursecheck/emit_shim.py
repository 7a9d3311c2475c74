"""The ``coursecheck`` package as the hardened grader's sandbox sees it.

The autograder copies this file as ``coursecheck/__init__.py`` next to a copy of
``kernel.py`` (and ``autograder/protocol.py``, which ``kernel.py`` validates with); nothing else
of coursecheck (and nothing of the reference library) is present.
``check`` only evaluates the answer on the cases in ``$COURSECHECK_CASES`` and appends
``{"part": ..., "results": [...]}`` to ``$COURSECHECK_RESULTS``; scoring happens outside.
"""

from .kernel import emit as _emit
from .kernel import evaluate

__all__ = ["check", "evaluate"]


def check(part_id, answer, points=None):
    """Record the answer's results for ``part_id`` (emit mode only; see ``kernel.emit``)."""
    return _emit(part_id, answer, points)
