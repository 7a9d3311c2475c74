"""How a returned value is compared with the reference's: entry by entry, or up to scale."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from projective_camera.homogeneous import projectively_equal

__all__ = ["Allclose", "Projective"]


@dataclass(frozen=True)
class Allclose:
    """Entry-by-entry comparison: same shape and ``np.allclose(got, expected, rtol, atol)``.

    Parameters
    ----------
    rtol : float, optional (default: 1e-6)
        Relative tolerance.
    atol : float, optional (default: 1e-8)
        Absolute tolerance.

    Examples
    --------
    >>> Allclose()([1.0, 2.0], [1.0, 2.0 + 1e-9])
    True
    >>> Allclose()([1.0, 2.0], [[1.0, 2.0]])
    False
    """

    rtol: float = 1e-6
    atol: float = 1e-8

    @property
    def describe(self) -> str:
        """Say how values are compared, for the feedback."""
        return f"entry by entry with rtol={self.rtol:g}, atol={self.atol:g}"

    def __call__(self, got, expected) -> bool:
        """Return True when ``got`` matches ``expected``."""
        a, b = np.asarray(got, dtype=float), np.asarray(expected, dtype=float)
        return a.shape == b.shape and bool(np.allclose(a, b, rtol=self.rtol, atol=self.atol))


@dataclass(frozen=True)
class Projective:
    """Comparison up to scale with ``projective_camera.projectively_equal``.

    Parameters
    ----------
    axis : None or int, optional (default: None)
        None compares the whole array as one projective object (one scale factor, for a vector
        or a matrix); ``-1`` compares a batch of row points, each with its own scale.
    rtol : float, optional (default: 1e-6)
        Relative tolerance on the unit-normalized entries.
    atol : float, optional (default: 1e-9)
        Absolute tolerance on the unit-normalized entries.

    Examples
    --------
    >>> Projective()([[1.0, 2.0], [3.0, 4.0]], [[-2.0, -4.0], [-6.0, -8.0]])
    True
    >>> Projective(axis=-1)([[1.0, 2.0], [3.0, 4.0]], [[2.0, 4.0], [-3.0, -4.0]])
    True
    >>> Projective()([0.0, 0.0], [1.0, 0.0])
    False
    """

    axis: int | None = None
    rtol: float = 1e-6
    atol: float = 1e-9

    @property
    def describe(self) -> str:
        """Say how values are compared, for the feedback."""
        what = "each row up to its own scale" if self.axis is not None else "up to scale"
        return f"{what}, by projective equality with rtol={self.rtol:g}"

    def __call__(self, got, expected) -> bool:
        """Return True when ``got`` is projectively equal to ``expected``."""
        a, b = np.asarray(got, dtype=float), np.asarray(expected, dtype=float)
        if a.shape != b.shape or a.size == 0:
            return False
        try:
            same = projectively_equal(a, b, rtol=self.rtol, atol=self.atol, axis=self.axis)
            return bool(np.all(same))
        except ValueError:  # an all-zero vector represents no projective point
            return False
