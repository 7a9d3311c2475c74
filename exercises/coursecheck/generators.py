"""Seeded random inputs shared by the parts' case generators and the test suite.

Every function takes a ``numpy.random.Generator`` (the parts get theirs from
:func:`coursecheck.seeding.rng_for`), so the same seed always gives the same inputs.
``tests/strategies.py`` builds its Hypothesis strategies on the same functions.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "angle",
    "calibration",
    "camera",
    "center",
    "intrinsics",
    "points_in_front",
    "portable",
    "rotation",
    "rotation_from_quaternion",
    "rounded",
    "subs_cases",
]


def rounded(x, decimals: int = 3):
    """Round for readable feedback and turn into JSON lists (or a float).

    Examples
    --------
    >>> rounded([0.12345, 2.0])
    [0.123, 2.0]
    """
    return np.round(np.asarray(x, dtype=float), decimals).tolist()


#: Significant digits :func:`portable` keeps: far below every part's tolerance (1e-9 and up), far
#: above the last-ulp noise (about 1e-16) of BLAS kernels and libm variants.
PORTABLE_DIGITS = 12


def portable(value, digits: int = PORTABLE_DIGITS):
    """Round every float of a JSON-like case (or result) to ``digits`` significant digits.

    The same seed draws the same numbers on every machine (PCG64 and ``uniform`` are exact), but
    what the generators compute from them (a norm, ``K @ R``, ``exp`` in ``normal``) goes
    through BLAS and libm, whose CPU-specific kernels may differ in the last bit. Rounding to
    a decimal grid far coarser than that makes cases and shipped results the same everywhere,
    except for a value within an ulp of a rounding boundary (a chance of about 1e-5 each),
    which then differs by one unit of the 12th digit. Integers, booleans and strings stay.

    Examples
    --------
    >>> portable({"args": [[0.1 + 0.2, 2], 1e-9 / 3, True, "x"]})
    {'args': [[0.3, 2], 3.33333333333e-10, True, 'x']}
    """
    if isinstance(value, float):
        return float(f"{value:.{digits}g}")
    if isinstance(value, dict):
        return {key: portable(item, digits) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [portable(item, digits) for item in value]
    return value


def rotation_from_quaternion(q) -> np.ndarray:
    """Return the rotation matrix of the (not necessarily unit) quaternion ``q = (w, x, y, z)``.

    Examples
    --------
    >>> np.allclose(rotation_from_quaternion([1.0, 0.0, 0.0, 0.0]), np.eye(3))
    True
    """
    w, x, y, z = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def rotation(rng: np.random.Generator) -> np.ndarray:
    """Return a uniformly distributed rotation (a normal 4-vector is a uniform unit quaternion)."""
    return rotation_from_quaternion(rng.normal(size=4))


def angle(rng: np.random.Generator, decimals: int = 4) -> float:
    """Return an angle in [-pi, pi], rounded."""
    return float(np.round(rng.uniform(-np.pi, np.pi), decimals))


def intrinsics(rng: np.random.Generator) -> dict:
    """Return the first note's intrinsic parameters ``f, m_x, m_y, p_x, p_y, s``, rounded.

    ``p_x`` and ``p_y`` never coincide and the skew is never 0, so that swapping the principal
    point or misplacing the skew always shows.
    """
    p_x = float(np.round(rng.uniform(250, 450), 1))
    p_y = float(np.round(rng.uniform(150, 240), 1))
    s = float(np.round(rng.choice([-1, 1]) * rng.uniform(0.5, 3.0), 2))
    return {
        "f": float(np.round(rng.uniform(2.0, 12.0), 2)),
        "m_x": float(np.round(rng.uniform(80.0, 160.0), 1)),
        "m_y": float(np.round(rng.uniform(80.0, 160.0), 1)),
        "p_x": p_x,
        "p_y": p_y,
        "s": s,
    }


def calibration(rng: np.random.Generator) -> np.ndarray:
    """Return the calibration matrix K of :func:`intrinsics`."""
    k = intrinsics(rng)
    return np.array([[k["f"] * k["m_x"], k["s"], k["p_x"]],
                     [0.0, k["f"] * k["m_y"], k["p_y"]],
                     [0.0, 0.0, 1.0]])


def center(rng: np.random.Generator, extent: float = 5.0) -> np.ndarray:
    """Return a camera centre in the cube ``[-extent, extent]^3``, rounded to 2 decimals."""
    return np.round(rng.uniform(-extent, extent, size=3), 2)


def points_in_front(rng, R, C, n: int, depth=(2.0, 10.0), field: float = 0.5) -> np.ndarray:
    """Return ``n`` world points (rows) in front of the camera ``(R, C)``.

    Their camera depth is uniform in ``depth`` and their camera ``x, y`` within
    ``field * depth``, so they lie inside a field of view of ``2 atan(field)``.
    """
    z = rng.uniform(depth[0], depth[1], n)
    xy = rng.uniform(-field, field, (n, 2)) * z[:, None]
    camera_frame = np.column_stack([xy, z])
    return camera_frame @ np.asarray(R) + np.asarray(C)  # rows: R^T X_c + C


def camera(rng, scale: bool = True) -> tuple[np.ndarray, ...]:
    """Return ``K, R, C, P`` of a finite camera; ``scale`` multiplies P by a random factor."""
    K, R, C = calibration(rng), rotation(rng), center(rng)
    P = K @ R @ np.hstack([np.eye(3), -C[:, None]])
    if scale:
        P = P * rng.choice([-1.0, 1.0]) * rng.uniform(0.001, 0.01)
    return K, R, C, P


def subs_cases(rng, ranges: dict, n: int = 4, decimals: int = 3) -> list:
    """Return ``n`` sympy cases ``{"subs": {name: value}}`` with values uniform in ``ranges``.

    ``ranges`` maps a symbol name to ``(low, high)``, or to ``(low, high, True)`` for a value of
    random sign.
    """
    cases = []
    for _ in range(n):
        subs = {}
        for name, (low, high, *signed) in ranges.items():
            value = rng.uniform(low, high)
            if signed and signed[0]:
                value *= rng.choice([-1, 1])
            subs[name] = float(np.round(value, decimals))
        cases.append({"subs": subs})
    return cases
