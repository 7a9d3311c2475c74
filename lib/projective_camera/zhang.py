"""Zhang's planar calibration: K and every view's pose from three or more views of a plane.

A plane ``Z = 0`` is imaged by ``H = K [r1 r2 t]`` (up to scale). Since ``r1, r2`` are
orthonormal, ``h1^T B h2 = 0`` and ``h1^T B h1 = h2^T B h2`` with ``B = K^{-T} K^{-1}`` (the
image of the absolute conic): two linear equations per view in B's six entries, so three views
determine B up to scale, K follows from its Cholesky factor, and each view's
``r1, r2, t ~ K^{-1} h1, K^{-1} h2, K^{-1} h3`` (Zhang, "A flexible new technique for camera
calibration", 2000; Hartley & Zisserman, Multiple View Geometry, 2nd ed., section 8.8). The
closed form is then refined by minimising the reprojection error over K and all poses with
``scipy.optimize.least_squares`` (Levenberg-Marquardt).
"""

from __future__ import annotations

import numpy as np

from ._validation import as_points
from .homography import homography_dlt
from .perspective_n_point import _closest_rotation, _project

__all__ = ["calibrate_planar"]

#: Fewest views: each gives two constraints on B's five degrees of freedom.
MIN_VIEWS = 3


def _constraint(H: np.ndarray, i: int, j: int) -> np.ndarray:
    """Return v_ij with ``h_i^T B h_j = v_ij . (B11, B12, B22, B13, B23, B33)``."""
    a, b = H[:, i], H[:, j]
    return np.array([a[0] * b[0], a[0] * b[1] + a[1] * b[0], a[1] * b[1],
                     a[2] * b[0] + a[0] * b[2], a[2] * b[1] + a[1] * b[2], a[2] * b[2]])


def _closed_form(homographies: list[np.ndarray]):
    V = np.array([row for H in homographies
                  for row in (_constraint(H, 0, 1), _constraint(H, 0, 0) - _constraint(H, 1, 1))])
    V /= np.linalg.norm(V, axis=1, keepdims=True)
    _, s, vt = np.linalg.svd(V)
    if s[4] <= 1e-9 * s[0]:
        raise ValueError("degenerate views: the constraints on B = K^-T K^-1 have rank "
                         f"{int(np.sum(s > 1e-9 * s[0]))} < 5 (expected 5): are the planes "
                         "parallel in all views, or a view repeated?")
    b11, b12, b22, b13, b23, b33 = vt[-1]
    B = np.array([[b11, b12, b13], [b12, b22, b23], [b13, b23, b33]])
    B = B * np.sign(b11)  # B is positive definite for the right sign
    try:
        L = np.linalg.cholesky(B)  # B = L L^T = K^-T K^-1, so K^-1 = L^T
    except np.linalg.LinAlgError:
        raise ValueError("the views give a B = K^-T K^-1 that is not positive definite: the "
                         "homographies are too noisy or the views too alike for a K") from None
    K = np.linalg.inv(L.T)
    K /= K[2, 2]
    k_inv = np.linalg.inv(K)
    poses = []
    for H in homographies:
        r1, r2, t = (k_inv @ H).T
        scale = 1.0 / np.linalg.norm(r1)
        if t[2] * scale < 0:  # the plane is in front of the camera
            scale = -scale
        R, _ = _closest_rotation(np.column_stack([r1 * scale, r2 * scale,
                                                  np.cross(r1 * scale, r2 * scale)]))
        poses.append((R, t * scale))
    return K, poses


def calibrate_planar(model_points, image_points):
    """Return K and each view's pose from views of a planar target (Zhang's method).

    The target's points are ``(X, Y, 0)`` in its own frame; view i sees them at
    ``x_cam = R_i X + t_i``. Closed form first (homographies by :func:`homography_dlt`, B by
    SVD, K by Cholesky, poses from ``K^{-1} H``), then Levenberg-Marquardt on the reprojection
    error over the five intrinsics (with skew) and every pose (Hartley & Zisserman, section
    8.8; Zhang 2000).

    Parameters
    ----------
    model_points : array-like, shape (N, 2)
        The target's points on its plane, ``N >= 4``, not all on a line.
    image_points : sequence of array-like, shape (N, 2) each
        Their pixels in each view, at least three views.

    Returns
    -------
    K : ndarray, shape (3, 3)
        ``K[2, 2] = 1``.
    poses : list of (R, t)
        One per view, ``x_cam = R (X, Y, 0) + t``.

    Raises
    ------
    ValueError
        For wrong shapes, fewer than three views, views the homographies cannot be estimated
        from, or views that do not determine K (e.g. the target parallel in all of them).

    See Also
    --------
    projective_camera.calibration.calibrate_camera : Calibration from a 3D target.
    projective_camera.perspective_n_point.pnp : The pose alone, K known.

    Examples
    --------
    >>> from projective_camera import rotation_x, rotation_y
    >>> K0 = np.array([[800.0, 0.0, 320.0], [0.0, 780.0, 240.0], [0.0, 0.0, 1.0]])
    >>> grid = np.array([[x, y] for x in range(5) for y in range(4)], dtype=float) * 0.1
    >>> views = []
    >>> for R in (rotation_x(0.3), rotation_y(0.4), rotation_x(-0.2) @ rotation_y(-0.3)):
    ...     x = np.hstack([grid, np.zeros((20, 1))]) @ R.T + [-0.2, -0.15, 2.0]
    ...     views.append((x @ K0.T)[:, :2] / x[:, 2:])
    >>> K, poses = calibrate_planar(grid, views)
    >>> np.allclose(K, K0), len(poses)
    (True, 3)

    """
    model = as_points(model_points, "model_points", dims=(2,))
    if model.ndim != 2:
        raise ValueError(f"model_points must have shape (N, 2), got {model.shape}")
    if isinstance(image_points, np.ndarray) and image_points.ndim == 2:
        raise ValueError("image_points must be a sequence of (N, 2) arrays, one per view, "
                         f"got one array of shape {image_points.shape}")
    views = [as_points(v, f"image_points[{i}]", dims=(2,)) for i, v in enumerate(image_points)]
    if len(views) < MIN_VIEWS:
        raise ValueError(f"calibrate_planar needs at least {MIN_VIEWS} views, got {len(views)}")
    for i, v in enumerate(views):
        if v.shape != model.shape:
            raise ValueError(f"image_points[{i}] must have the shape of model_points "
                             f"{model.shape}, got {v.shape}")
    import scipy.optimize  # here, not at import: scipy is most of this package's import time
    from scipy.spatial.transform import Rotation

    K, poses = _closed_form([homography_dlt(model, v) for v in views])
    X = np.hstack([model, np.zeros((len(model), 1))])

    def unpack(params):
        fx, s, cx, fy, cy = params[:5]
        k = np.array([[fx, s, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])
        pose = params[5:].reshape(-1, 6)
        return k, [(Rotation.from_rotvec(p[:3]).as_matrix(), p[3:]) for p in pose]

    def residuals(params):
        k, pose = unpack(params)
        return np.concatenate([(_project(k, R, t, X) - v).ravel()
                               for (R, t), v in zip(pose, views, strict=True)])

    start = np.concatenate([[K[0, 0], K[0, 1], K[0, 2], K[1, 1], K[1, 2]]]
                           + [np.concatenate([Rotation.from_matrix(R).as_rotvec(), t])
                              for R, t in poses])
    fit = scipy.optimize.least_squares(residuals, start, method="lm", xtol=1e-15, ftol=1e-15)
    return unpack(fit.x)
