"""The registry of autograded parts: one module per assignment, named after it.

The assignments are the authoring files ``exercises/authoring/<assignment>.md`` (the one list:
``build_source.py`` and the Makefile read the same folder); each has a module
``coursecheck.parts.<assignment>`` whose :class:`~coursecheck.parts._notebook.Notebook` holds the
reference model of the notebook and its parts. Every part id equals the ``grade_id`` of the test
cell that checks it and starts with the assignment's prefix (``ps1_`` ... ``ps7_``).
"""

from __future__ import annotations

import importlib
import pkgutil
from pathlib import Path

from ..compare import Allclose, Projective
from ..mistakes import mistake_description
from ._notebook import Notebook, Part

__all__ = [
    "ASSIGNMENTS",
    "PARTS",
    "Allclose",
    "Notebook",
    "Part",
    "Projective",
    "mistake_description",
    "notebook_of",
    "parts_of",
]

#: Where the assignments are authored (present in a checkout, which is what grades).
AUTHORING = Path(__file__).resolve().parents[2] / "authoring"


def _assignments() -> tuple:
    if AUTHORING.is_dir():
        return tuple(sorted(p.stem for p in AUTHORING.glob("*.md")))
    # An installed copy without the authoring folder: the parts modules name the same set.
    return tuple(sorted(m.name for m in pkgutil.iter_modules(__path__) if m.name[0] != "_"))


#: The assignments, in course order (their ids sort in that order).
ASSIGNMENTS: tuple = _assignments()

_NOTEBOOKS: dict[str, Notebook] = {
    a: importlib.import_module(f"{__name__}.{a}").NOTEBOOK for a in ASSIGNMENTS
}


def _all_parts() -> dict:
    found: dict = {}
    for notebook in _NOTEBOOKS.values():
        for pid, part in notebook.parts.items():
            if pid in found:
                raise ValueError(f"duplicate part id {pid}")
            found[pid] = part
    return found


#: Part id -> :class:`Part`, every assignment's parts in notebook order.
PARTS: dict[str, Part] = _all_parts()


def notebook_of(assignment_id: str) -> Notebook:
    """Return the reference model of one assignment's notebook."""
    return _NOTEBOOKS[assignment_id]


def parts_of(assignment_id: str) -> dict[str, Part]:
    """Return the parts of one assignment, in notebook order.

    Parameters
    ----------
    assignment_id : str
        For example ``"ps4_projection_matrix"``.

    Returns
    -------
    parts : dict
        Part id -> :class:`Part` (empty for an unknown assignment).

    Examples
    --------
    >>> list(parts_of("ps1_homogeneous"))[:2]
    ['ps1_to_homogeneous', 'ps1_from_homogeneous']
    """
    return {pid: p for pid, p in PARTS.items() if p.assignment == assignment_id}
