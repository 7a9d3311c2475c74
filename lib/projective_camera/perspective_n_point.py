"""Perspective-n-point: the pose of a calibrated camera from known world points and their pixels.

With K known, the canonical coordinates ``x = K^{-1} h(xi)`` are images of the camera
``[R | t]``; the normalised DLT (:func:`calibration.dlt_projection`) estimates that 3x4 matrix
up to scale, the closest rotation to its left block (by SVD) fixes R and the scale, and the
reprojection error in pixels is then minimised over ``(R, t)`` with
``scipy.optimize.least_squares`` (Levenberg-Marquardt; R as a rotation vector). Hartley &
Zisserman, Multiple View Geometry, 2nd ed., section 7.1 and the "Gold Standard" of 7.2.
"""

from __future__ import annotations

import numpy as np

from ._validation import as_points
from .calibration import dlt_projection
from .intrinsics import check_calibration_matrix

__all__ = ["pnp"]


def _project(K: np.ndarray, R: np.ndarray, t: np.ndarray, X: np.ndarray) -> np.ndarray:
    """Return the pixels of world points X for ``x_cam = R X + t`` (unchecked)."""
    x = (X @ R.T + t) @ K.T
    return x[:, :2] / x[:, 2:]


def _closest_rotation(M: np.ndarray) -> tuple[np.ndarray, float]:
    """Return the rotation closest to ``M`` (det M > 0) and M's mean singular value."""
    u, s, vt = np.linalg.svd(M)
    return u @ vt, float(s.mean())


def _refine_pose(K, R, t, X, pixels):
    """Minimise the pixel reprojection error over (rotation vector, t) from (R, t)."""
    import scipy.optimize  # here, not at import: scipy is most of this package's import time
    from scipy.spatial.transform import Rotation

    def residuals(params):
        return (_project(K, Rotation.from_rotvec(params[:3]).as_matrix(), params[3:], X)
                - pixels).ravel()

    start = np.concatenate([Rotation.from_matrix(R).as_rotvec(), t])
    fit = scipy.optimize.least_squares(residuals, start, method="lm", xtol=1e-15, ftol=1e-15)
    return Rotation.from_rotvec(fit.x[:3]).as_matrix(), fit.x[3:]


def pnp(K, X, pixels):
    """Return the pose ``(R, t)``, ``x_cam = R X + t``, of a camera with known K.

    Linear first (the normalised DLT on canonical coordinates, then the closest rotation),
    then refined by Levenberg-Marquardt on the reprojection error (Hartley & Zisserman,
    sections 7.1-7.2). ``t = -R C`` for the camera centre C.

    Parameters
    ----------
    K : array-like, shape (3, 3)
        Calibration matrix.
    X : array-like, shape (N, 3)
        World points, ``N >= 6``, not all on one plane (the linear step needs it).
    pixels : array-like, shape (N, 2)
        Their pixels.

    Returns
    -------
    R : ndarray, shape (3, 3)
    t : ndarray, shape (3,)

    Raises
    ------
    ValueError
        For wrong shapes, fewer than six points, or coplanar points (from the DLT).

    See Also
    --------
    projective_camera.calibration.dlt_projection : The linear step, K unknown.

    Examples
    --------
    >>> from projective_camera import rotation_y
    >>> K = np.array([[500.0, 0.0, 320.0], [0.0, 500.0, 240.0], [0.0, 0.0, 1.0]])
    >>> X = np.random.default_rng(1).uniform(-1, 1, (8, 3))
    >>> R0, t0 = rotation_y(0.3), np.array([0.1, -0.2, 5.0])
    >>> x = X @ R0.T + t0
    >>> R, t = pnp(K, X, (x @ K.T)[:, :2] / x[:, 2:])
    >>> np.allclose(R, R0), np.allclose(t, t0)
    (True, True)

    """
    k = check_calibration_matrix(K)
    Xw = as_points(X, "X", dims=(3,))
    xi = as_points(pixels, "pixels", dims=(2,))
    if Xw.ndim != 2 or xi.ndim != 2 or len(Xw) != len(xi):
        raise ValueError(f"X and pixels must have shapes (N, 3) and (N, 2) with the same N, "
                         f"got {Xw.shape} and {xi.shape}")
    canonical = np.linalg.solve(k, np.hstack([xi, np.ones((len(xi), 1))]).T).T
    # dlt_projection signs P to put the points in front, so P ~ +[R | t] has det > 0.
    P = dlt_projection(Xw, canonical[:, :2] / canonical[:, 2:])
    if not np.linalg.det(P[:, :3]) > 0:
        raise ValueError("no camera [R | t] with det R = +1 puts the points in front of it: "
                         "are the pixels mirrored or the points behind the camera?")
    R, scale = _closest_rotation(P[:, :3])
    return _refine_pose(k, R, P[:, 3] / scale, Xw, xi)
