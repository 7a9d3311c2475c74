"""Radial lens distortion with two coefficients ``k = (k1, k2)``.

A real lens bends rays by an amount that grows with the distance from the axis: the ideal
canonical coordinates ``x = K^{-1} h(xi)`` become ``x (1 + k1 r^2 + k2 r^4)`` with
``r^2 = x^2 + y^2`` before K maps them to pixels (Hartley & Zisserman, Multiple View Geometry,
2nd ed., section 7.4; OpenCV's model with only k1, k2). Barrel distortion (``k1 < 0``) bows
straight lines outward from the centre, pincushion (``k1 > 0``) inward. Undistorting inverts the
radial map, which has no closed form: it is solved for r by Newton's method.
"""

from __future__ import annotations

import numpy as np

from ._validation import as_points, as_vector
from .intrinsics import check_calibration_matrix

__all__ = ["distort", "undistort"]

_NEWTON_STEPS = 50


def _canonical(K, pixels):
    k = check_calibration_matrix(K)
    xi = as_points(pixels, "pixels", dims=(2,))
    if xi.ndim != 2:
        raise ValueError(f"pixels must have shape (N, 2), got {xi.shape}")
    x = np.linalg.solve(k, np.hstack([xi, np.ones((len(xi), 1))]).T).T
    return k, x[:, :2] / x[:, 2:]


def _pixels(k, x):
    return (np.hstack([x, np.ones((len(x), 1))]) @ k.T)[:, :2] / k[2, 2]


def distort(K, k, pixels):
    """Return where a lens with radial coefficients ``(k1, k2)`` puts ideal pixels.

    ``xi_d = K h(x (1 + k1 r^2 + k2 r^4))`` with ``x = e(K^{-1} h(xi))``, ``r = |x|``
    (Hartley & Zisserman, section 7.4). OpenCV's ``projectPoints`` with distortion
    ``(k1, k2, 0, 0)`` does the same for a K without skew.

    Parameters
    ----------
    K : array-like, shape (3, 3)
        Calibration matrix.
    k : array-like, shape (2,)
        Radial coefficients ``(k1, k2)``.
    pixels : array-like, shape (N, 2)
        Ideal (undistorted) pixels.

    Returns
    -------
    distorted : ndarray, shape (N, 2)

    See Also
    --------
    undistort : The inverse.

    Examples
    --------
    >>> K = np.array([[100.0, 0.0, 0.0], [0.0, 100.0, 0.0], [0.0, 0.0, 1.0]])
    >>> distort(K, [0.1, 0.0], [[100.0, 0.0], [0.0, 0.0]])
    array([[110.,   0.],
           [  0.,   0.]])

    """
    kk, x = _canonical(K, pixels)
    k1, k2 = as_vector(k, "k", 2)
    r2 = (x * x).sum(axis=1, keepdims=True)
    return _pixels(kk, x * (1.0 + k1 * r2 + k2 * r2 * r2))


def undistort(K, k, pixels):
    """Return the ideal pixels that the lens ``(k1, k2)`` maps to the given distorted pixels.

    The direction of ``x_d = e(K^{-1} h(xi_d))`` is kept and its length ``r_d`` is solved for
    ``r (1 + k1 r^2 + k2 r^4) = r_d`` by Newton's method from ``r = r_d`` (Hartley & Zisserman,
    section 7.4).

    Parameters
    ----------
    K : array-like, shape (3, 3)
        Calibration matrix.
    k : array-like, shape (2,)
        Radial coefficients ``(k1, k2)``.
    pixels : array-like, shape (N, 2)
        Distorted (observed) pixels.

    Returns
    -------
    undistorted : ndarray, shape (N, 2)

    Raises
    ------
    ValueError
        If a pixel lies beyond the radius where the distortion folds back (the radial map
        stops increasing, so the pixel has no unique ideal position) or Newton's method does
        not converge.

    See Also
    --------
    distort : The forward model.

    Examples
    --------
    >>> K = np.array([[100.0, 0.0, 0.0], [0.0, 100.0, 0.0], [0.0, 0.0, 1.0]])
    >>> undistort(K, [0.1, 0.0], [[110.0, 0.0]]).round(12)
    array([[100.,   0.]])

    """
    kk, xd = _canonical(K, pixels)
    k1, k2 = as_vector(k, "k", 2)
    rd = np.linalg.norm(xd, axis=1)
    r = rd.copy()
    for _ in range(_NEWTON_STEPS):
        value = r * (1.0 + k1 * r**2 + k2 * r**4) - rd
        slope = 1.0 + 3.0 * k1 * r**2 + 5.0 * k2 * r**4
        if np.any(slope <= 0):
            bad = np.flatnonzero(slope <= 0).tolist()
            raise ValueError(f"pixels in rows {bad} lie beyond the radius where the distortion "
                             f"k = ({k1}, {k2}) folds back: they have no unique ideal pixel")
        step = value / slope
        r = r - step
        if np.all(np.abs(step) <= 1e-15 * np.maximum(r, 1.0)):
            break
    else:
        raise ValueError(f"undistort did not converge in {_NEWTON_STEPS} Newton steps for "
                         f"k = ({k1}, {k2})")
    scale = np.divide(r, rd, out=np.ones_like(r), where=rd > 0)
    return _pixels(kk, xd * scale[:, None])
