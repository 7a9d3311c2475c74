"""Homographies between views: the one induced by a plane, and its estimate by the DLT.

Two cameras with relative pose ``X_c2 = R X_c1 + t`` see the points of a plane
``n^T X_c1 + d = 0`` (in camera 1's frame) through one homography,
``H = K2 (R - t n^T / d) K1^{-1}``: on the plane ``-n^T X_c1 / d = 1``, so
``X_c2 = R X_c1 + t (-n^T X_c1 / d)`` is linear in ``X_c1`` (Hartley & Zisserman, Multiple
View Geometry, 2nd ed., result 13.1). With ``t = 0`` it is the rotation homography.

Four or more correspondences ``xi1 <-> xi2``, no three of them on a line, determine H: each
gives two linear equations, the rows of ``h(xi2) x H h(xi1) = 0`` (the normalised DLT,
algorithm 4.2).
"""

from __future__ import annotations

import numpy as np

from ._validation import as_matrix, as_scalar, as_vector
from .calibration import normalization_matrix
from .epipolar import RANK_RTOL, _collinear, _pixel_pairs
from .intrinsics import check_calibration_matrix
from .rotations import check_rotation

__all__ = ["homography_dlt", "plane_homography"]

#: Fewest correspondences of the DLT for H: 8 degrees of freedom, two equations per point.
MIN_HOMOGRAPHY = 4


def plane_homography(K1, K2, R, t, n, d):
    """Return ``H = K2 (R - t n^T / d) K1^{-1}``, the homography induced by a plane.

    The plane is ``n^T X_c1 + d = 0`` in camera 1's frame (Hartley & Zisserman, result 13.1):
    for a pixel ``xi1`` of a point on it, ``h(xi2) ~ H h(xi1)``.

    Parameters
    ----------
    K1, K2 : array-like, shape (3, 3)
        Calibration matrices.
    R, t : array-like, shapes (3, 3) and (3,)
        Relative pose, ``X_c2 = R X_c1 + t``.
    n : array-like, shape (3,)
        The plane's normal (any non-zero length; ``d`` is measured in its units).
    d : float
        Non-zero: a plane through camera 1's centre is seen edge-on and induces no homography.

    Returns
    -------
    H : ndarray, shape (3, 3)
        As computed (not rescaled).

    Raises
    ------
    ValueError
        For wrong shapes, a non-rotation R, ``n = 0`` or ``d = 0``.

    See Also
    --------
    homography_dlt : H from correspondences.
    projective_camera.two_view.rotation_homography : The case ``t = 0``.

    Examples
    --------
    >>> K = np.array([[500.0, 0.0, 320.0], [0.0, 500.0, 240.0], [0.0, 0.0, 1.0]])
    >>> H = plane_homography(K, K, np.eye(3), [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], -5.0)
    >>> from projective_camera import transfer_pixels
    >>> transfer_pixels(H, [[320.0, 240.0]])  # the point (0, 0, 5) seen from x = 1
    array([[220., 240.]])

    """
    k1 = check_calibration_matrix(K1, name="K1")
    k2 = check_calibration_matrix(K2, name="K2")
    r = check_rotation(as_matrix(R, "R", (3, 3)))
    tv = as_vector(t, "t", 3)
    nv = as_vector(n, "n", 3)
    if not np.any(nv):
        raise ValueError("n must be a non-zero normal vector, got (0, 0, 0)")
    dv = as_scalar(d, "d", nonzero=True)
    return k2 @ (r - np.outer(tv, nv) / dv) @ np.linalg.inv(k1)


def homography_dlt(x1, x2):
    """Estimate H with ``h(xi2) ~ H h(xi1)`` from 4 or more correspondences (normalised DLT).

    Both point sets are normalised (:func:`calibration.normalization_matrix`); each pair gives
    the two rows ``[0, -h1^T, y2 h1^T]`` and ``[h1^T, 0, -x2 h1^T]`` of
    ``h(xi2) x H h(xi1) = 0``; the SVD null vector of the 2N x 9 system is denormalised,
    ``H = T2^{-1} H~ T1`` (Hartley & Zisserman, algorithm 4.2).

    Parameters
    ----------
    x1, x2 : array-like, shape (N, 2)
        Matching pixels, ``N >= 4``.

    Returns
    -------
    H : ndarray, shape (3, 3)
        Unit Frobenius norm, ``det H > 0``.

    Raises
    ------
    ValueError
        For wrong shapes, fewer than 4 correspondences, the pixels of one image on a line, or
        a design matrix of rank below 8 (e.g. three of four points on one line).

    See Also
    --------
    plane_homography : The exact H of a plane and two known cameras.

    Examples
    --------
    >>> square = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
    >>> H = homography_dlt(square, [[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]])
    >>> (H / H[2, 2]).round(12) + 0.0
    array([[2., 0., 0.],
           [0., 2., 0.],
           [0., 0., 1.]])

    """
    a, b = _pixel_pairs(x1, x2, MIN_HOMOGRAPHY, "homography_dlt")
    for name, pts in (("x1", a), ("x2", b)):
        if _collinear(pts):
            raise ValueError(f"degenerate configuration: the pixels {name} all lie on one line, "
                             "which does not determine H")
    T1, T2 = normalization_matrix(a), normalization_matrix(b)
    h1 = np.hstack([a, np.ones((len(a), 1))]) @ T1.T
    h2 = np.hstack([b, np.ones((len(b), 1))]) @ T2.T
    zero = np.zeros_like(h1)
    A = np.vstack([
        np.hstack([zero, -h2[:, 2:] * h1, h2[:, 1:2] * h1]),
        np.hstack([h2[:, 2:] * h1, zero, -h2[:, :1] * h1]),
    ])
    _, s, vt = np.linalg.svd(A)
    if s[7] <= RANK_RTOL * s[0]:
        raise ValueError(
            f"degenerate configuration: the homography design matrix has rank "
            f"{int(np.sum(s > RANK_RTOL * s[0]))} < 8 (expected 8): e.g. three of four points "
            "on one line, or repeated correspondences")
    H = np.linalg.solve(T2, vt[-1].reshape(3, 3)) @ T1
    H /= np.linalg.norm(H)
    return H * np.sign(np.linalg.det(H))
