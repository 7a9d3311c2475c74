"""The image of the absolute conic, and the calibration it gives from vanishing points.

The absolute conic (the points ``X^T X = 0`` of the plane at infinity) is fixed by every rigid
motion, so its image depends on K alone: ``omega = (K K^T)^{-1} = K^{-T} K^{-1}``; its dual is
``omega* = K K^T`` (Hartley & Zisserman, Multiple View Geometry, 2nd ed., section 8.5). Two
vanishing points ``v1, v2`` of orthogonal directions satisfy ``h(v1)^T omega h(v2) = 0``; with
square pixels and zero skew omega has four entries up to scale, so three mutually orthogonal
vanishing points determine it, and with it K (example 8.27).
"""

from __future__ import annotations

import numpy as np

from ._validation import as_vector
from .epipolar import _collinear
from .intrinsics import check_calibration_matrix

__all__ = ["calibration_from_vanishing_points", "image_of_absolute_conic"]


def image_of_absolute_conic(K):
    """Return ``omega = (K K^T)^{-1}``, the image of the absolute conic.

    A pixel ``xi`` lies on it when ``h(xi)^T omega h(xi) = 0``: it has no real points, since
    omega is positive definite (Hartley & Zisserman, section 8.5.1).

    Parameters
    ----------
    K : array-like, shape (3, 3)
        Calibration matrix.

    Returns
    -------
    omega : ndarray, shape (3, 3)
        Symmetric, positive definite.

    See Also
    --------
    calibration_from_vanishing_points : K back from omega's orthogonality constraints.

    Examples
    --------
    >>> image_of_absolute_conic(np.diag([2.0, 2.0, 1.0]))
    array([[0.25, 0.  , 0.  ],
           [0.  , 0.25, 0.  ],
           [0.  , 0.  , 1.  ]])

    """
    k = check_calibration_matrix(K)
    k_inv = np.linalg.inv(k)
    omega = k_inv.T @ k_inv
    return 0.5 * (omega + omega.T)  # symmetric to the last bit


def calibration_from_vanishing_points(v1, v2, v3):
    """Return K from the vanishing points of three mutually orthogonal directions.

    With square pixels and zero skew, ``omega ~ [[w1, 0, w2], [0, w1, w3], [w2, w3, w4]]``; the
    three constraints ``h(vi)^T omega h(vj) = 0`` (i < j) give its null vector, and then
    ``p = -(w2, w3) / w1`` and ``f^2 = w4 / w1 - |p|^2`` (Hartley & Zisserman, example 8.27).
    The principal point is the orthocentre of the triangle of the three points.

    Parameters
    ----------
    v1, v2, v3 : array-like, shape (2,)
        Finite vanishing points in pixels.

    Returns
    -------
    K : ndarray, shape (3, 3)
        ``[[f, 0, p_x], [0, f, p_y], [0, 0, 1]]`` with ``f > 0``.

    Raises
    ------
    ValueError
        For wrong shapes, vanishing points on one line or coincident (the constraints have no
        unique solution), or points that no orthogonal directions can have (``f^2 <= 0``:
        the triangle is not acute).

    See Also
    --------
    image_of_absolute_conic

    Examples
    --------
    >>> K = np.array([[800.0, 0.0, 320.0], [0.0, 800.0, 240.0], [0.0, 0.0, 1.0]])
    >>> R = np.array([[0.8, 0.0, 0.6], [0.36, 0.8, -0.48], [-0.48, 0.6, 0.64]])
    >>> v = R.T @ K.T  # rows: K r_i, the images of the world axes r_i
    >>> calibration_from_vanishing_points(*(v[:, :2] / v[:, 2:])).round(6) + 0.0
    array([[800.,   0., 320.],
           [  0., 800., 240.],
           [  0.,   0.,   1.]])

    """
    pts = np.array([as_vector(v, name, 2) for v, name in ((v1, "v1"), (v2, "v2"), (v3, "v3"))])
    if _collinear(pts):
        raise ValueError("degenerate vanishing points: they are collinear or coincide, so "
                         "they cannot be the images of three orthogonal directions")
    h = np.hstack([pts, np.ones((3, 1))])
    rows = []
    for i, j in ((0, 1), (0, 2), (1, 2)):
        a, b = h[i], h[j]
        # a^T omega b in the unknowns (w1, w2, w3, w4).
        rows.append([a[0] * b[0] + a[1] * b[1], a[0] * b[2] + a[2] * b[0],
                     a[1] * b[2] + a[2] * b[1], a[2] * b[2]])
    A = np.array(rows)
    A /= np.linalg.norm(A, axis=1, keepdims=True)
    _, s, vt = np.linalg.svd(A, full_matrices=True)
    if s[2] <= 1e-9 * s[0]:
        raise ValueError("degenerate vanishing points: they are collinear or coincide, so the "
                         f"constraints on omega have rank {int(np.sum(s > 1e-9 * s[0]))} < 3")
    w1, w2, w3, w4 = vt[-1]
    if w1 == 0:
        raise ValueError("degenerate vanishing points: omega[0, 0] = 0 (no finite K)")
    p = -np.array([w2, w3]) / w1
    f2 = w4 / w1 - p @ p
    if not f2 > 0:
        raise ValueError("the vanishing points cannot be those of orthogonal directions "
                         f"(expected an acute triangle around the principal point), got "
                         f"f^2 = {f2:.6g} <= 0")
    f = np.sqrt(f2)
    return np.array([[f, 0.0, p[0]], [0.0, f, p[1]], [0.0, 0.0, 1.0]])
