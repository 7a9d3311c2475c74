"""The catalogue of classic mistakes, one module per topic; each mistake is written once here.

A :class:`Mistake` is a name, the sentence shown as feedback and its *variants*: for each
notebook function the mistake corrupts, the wrong function a student would write: the same
parameters as the notebook's function, and nothing but ``np`` from outside. Everything else
follows from that one definition:

* a part whose reference uses a corrupted function (``Part.uses``) recomputes its reference with
  the variant substituted, and names the mistake when a student's answer matches it
  (:mod:`coursecheck.parts`);
* the synthetic class of the tests writes the variant's source into the notebook's solution
  cell (:func:`variant_source`).

A sympy answer (a variable the notebook assigns) has variants too: functions without
parameters that build the wrong expression (:mod:`coursecheck.mistakes.symbolic`).

Adding a mistake: define it in the topic module where it belongs (or a new module in this
package; modules are found by themselves) and test it in ``tests/test_mistakes.py``::

    forgot_minus = Mistake("forgot_minus", "uses R C instead of -R C in [R -RC; 0 1]")

    @forgot_minus.replaces("world_to_camera")
    def world_to_camera_forgot_minus(R, C):
        ...
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import textwrap
from collections.abc import Callable
from dataclasses import dataclass, field

__all__ = ["MISTAKES", "Mistake", "mistake_description", "variant_source"]


@dataclass(frozen=True)
class Mistake:
    """A named classic mistake and its wrong variants of notebook functions.

    Parameters
    ----------
    name : str
        Identifier, also the key in :data:`MISTAKES`.
    description : str
        The sentence shown as feedback, e.g. "uses +RC instead of -RC in the extrinsic matrix".
    variants : dict, optional
        Notebook function name -> the wrong implementation (filled by :meth:`replaces`).

    Examples
    --------
    >>> import numpy as np
    >>> m = MISTAKES["plus_RC"]
    >>> sorted(m.variants)
    ['world_to_camera']
    >>> m.variants["world_to_camera"](np.eye(3), [1.0, 2.0, 3.0])[:3, 3]
    array([1., 2., 3.])
    """

    name: str
    description: str
    variants: dict = field(default_factory=dict, compare=False)

    def replaces(self, function: str) -> Callable:
        """Register the decorated function as this mistake's wrong ``function``."""

        def register(wrong: Callable) -> Callable:
            if function in self.variants:
                raise ValueError(f"{self.name} already has a variant of {function}")
            self.variants[function] = wrong
            return wrong

        return register


def variant_source(mistake: str, function: str) -> str:
    """Return the source of a variant as the notebook cell that defines ``function``.

    Parameters
    ----------
    mistake : str
        A key of :data:`MISTAKES`.
    function : str
        A notebook function the mistake has a variant of.

    Returns
    -------
    source : str
        ``def function(...):`` and the variant's body, without the decorator.

    Examples
    --------
    >>> print(variant_source("drop_w_without_dividing", "from_homogeneous"))
    def from_homogeneous(points):
        points = np.asarray(points, dtype=float)
        return points[:, :-1]
    """
    wrong = MISTAKES[mistake].variants[function]
    lines = textwrap.dedent(inspect.getsource(wrong)).splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("def "))
    if not inspect.signature(wrong).parameters:
        # a sympy answer: the body, run as a cell, assigns the variable instead of returning
        body = textwrap.dedent("\n".join(lines[start + 1:])).splitlines()
        body[-1] = body[-1].replace("return ", f"{function} = ", 1)
        return "\n".join(body)
    lines[start] = lines[start].replace(f"def {wrong.__name__}(", f"def {function}(", 1)
    return "\n".join(lines[start:])


def _catalogue() -> dict:
    found: dict = {}
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        module = importlib.import_module(f"{__name__}.{info.name}")
        for value in vars(module).values():
            if isinstance(value, Mistake):
                if found.get(value.name, value) is not value:
                    raise ValueError(f"two mistakes are named {value.name}")
                found[value.name] = value
    return found


MISTAKES: dict[str, Mistake] = _catalogue()
"""The catalogue: mistake name -> :class:`Mistake`, from every module of this package."""


def mistake_description(name: str) -> str:
    """Return the catalogued description of a mistake.

    Examples
    --------
    >>> mistake_description("plus_RC")
    'uses +RC instead of -RC in the extrinsic matrix [R -RC; 0 1]'
    """
    return MISTAKES[name].description
