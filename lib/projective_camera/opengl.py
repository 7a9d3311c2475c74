"""The OpenGL projection matrix of a calibrated camera.

OpenGL's eye coordinates look down ``-z`` with ``y`` up; the course's camera frame looks down
``+z`` with ``y`` down (pixel rows grow downwards), so ``X_gl = diag(1, -1, -1) X_cam``. The
projection matrix maps eye coordinates to clip coordinates, whose division by ``w = -z_gl``
(the depth) gives normalised device coordinates (NDC) in ``[-1, 1]^3`` for the visible
frustum; the viewport then maps ``x_ndc = -1 .. 1`` to pixel ``u = 0 .. width`` and
``y_ndc = 1 .. -1`` to ``v = 0 .. height`` (the y flip), and the depth ``near .. far`` to
``z_ndc = -1 .. 1`` (Hartley & Zisserman, Multiple View Geometry, 2nd ed., section 6.1, give
K; the depth row is OpenGL's ``glFrustum``).
"""

from __future__ import annotations

import numpy as np

from ._validation import as_scalar
from .intrinsics import check_calibration_matrix

__all__ = ["opengl_projection"]


def opengl_projection(K, width, height, near, far):
    """Return the 4x4 OpenGL projection matrix that reproduces the pixels of K.

    For a point with camera coordinates ``X_cam`` (depth ``z > 0``) and pixel ``xi ~ K X_cam``,
    ``ndc = e(M h(X_gl))`` with ``X_gl = diag(1, -1, -1) X_cam`` satisfies
    ``u = (x_ndc + 1) width / 2`` and ``v = (1 - y_ndc) height / 2``, and ``z_ndc`` runs from
    -1 at ``z = near`` to 1 at ``z = far``. Pixel coordinates are continuous with ``(0, 0)`` at
    the image's top-left corner (OpenCV puts pixel centres at integers: subtract 0.5 from
    ``p_x, p_y`` first to match a renderer's pixel centres). Skew is kept (Hartley & Zisserman,
    section 6.1).

    Parameters
    ----------
    K : array-like, shape (3, 3)
        Calibration matrix (any positive scale of ``K[2, 2]``).
    width, height : float
        Image size in pixels, positive.
    near, far : float
        Clipping depths, ``0 < near < far``.

    Returns
    -------
    M : ndarray, shape (4, 4)

    Raises
    ------
    ValueError
        For a non-positive size, ``near <= 0`` or ``far <= near``, or ``K[2, 2] <= 0``.

    See Also
    --------
    projective_camera.camera.project : The pixels it reproduces.

    Examples
    --------
    >>> K = np.array([[500.0, 0.0, 320.0], [0.0, 500.0, 240.0], [0.0, 0.0, 1.0]])
    >>> M = opengl_projection(K, 640, 480, 0.1, 100.0)
    >>> clip = M @ [0.0, 0.0, -0.1, 1.0]  # on the axis at the near plane
    >>> (clip[:3] / clip[3]).round(12) + 0.0
    array([ 0.,  0., -1.])

    """
    k = check_calibration_matrix(K)
    if not k[2, 2] > 0:
        raise ValueError(f"K[2, 2] must be positive (a camera looking forward), got {k[2, 2]}")
    k = k / k[2, 2]
    w = as_scalar(width, "width", positive=True)
    h = as_scalar(height, "height", positive=True)
    n = as_scalar(near, "near", positive=True)
    f = as_scalar(far, "far", positive=True)
    if not f > n:
        raise ValueError(f"far must be greater than near, got near = {n} and far = {f}")
    (fx, s, cx), (_, fy, cy) = k[0], k[1]
    return np.array([
        [2 * fx / w, -2 * s / w, 1 - 2 * cx / w, 0.0],
        [0.0, 2 * fy / h, 2 * cy / h - 1, 0.0],
        [0.0, 0.0, -(f + n) / (f - n), -2 * f * n / (f - n)],
        [0.0, 0.0, -1.0, 0.0],
    ])
