"""Epipolar geometry: the essential and fundamental matrices, epipoles, the eight-point algorithm.

Two cameras with the relative pose ``(R, t)`` of :func:`two_view.relative_pose`,
``X_c2 = R X_c1 + t`` (camera 1's frame to camera 2's, ``t`` camera 1's centre seen from
camera 2), see one world point along two rays that lie in one plane with the baseline. That
coplanarity is ``x2^T E x1 = 0`` for canonical coordinates ``x = K^{-1} h(xi)`` with the
*essential matrix* ``E = [t]x R``, and ``h(xi2)^T F h(xi1) = 0`` for pixels with the
*fundamental matrix* ``F = K2^{-T} E K1^{-1}`` (Hartley & Zisserman, Multiple View Geometry,
2nd ed., chapter 9). ``F h(xi1)`` is the *epipolar line* of ``xi1`` in image 2, every such
line passes through the *epipole* ``e2`` (the image of camera 1's centre), and ``F`` has
rank 2.

Points are rows: pixels ``(N, 2)``, lines and homogeneous points ``(N, 3)``.
"""

from __future__ import annotations

import numpy as np

from ._validation import as_matrix, as_points, as_vector
from .calibration import normalization_matrix
from .camera import _as_projection, camera_center_homogeneous
from .homogeneous import normalize_homogeneous
from .intrinsics import check_calibration_matrix
from .rotations import check_rotation
from .two_view import _triangulate_homogeneous

__all__ = [
    "eight_point",
    "epipolar_lines",
    "epipoles",
    "essential_matrix",
    "essential_poses",
    "fundamental_from_projections",
    "fundamental_matrix",
    "pose_from_essential",
]

#: Fewest correspondences of the eight-point algorithm: F has 8 degrees of freedom up to scale.
MIN_EIGHT_POINT = 8
#: A singular value below this fraction of the largest counts as zero (rank tests).
RANK_RTOL = 1e-9


def skew_matrix(v: np.ndarray) -> np.ndarray:
    """Return ``[v]x``, the matrix of the cross product: ``[v]x w = v x w`` (private helper)."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _pixel_pairs(x1, x2, minimum: int, what: str):
    a = as_points(x1, "x1", dims=(2,))
    b = as_points(x2, "x2", dims=(2,))
    if a.ndim != 2 or a.shape != b.shape:
        raise ValueError(f"x1 and x2 must both have shape (N, 2) with the same N, "
                         f"got {a.shape} and {b.shape}")
    if len(a) < minimum:
        raise ValueError(f"{what} needs at least {minimum} correspondences, got {len(a)}")
    return a, b


def _collinear(points: np.ndarray) -> bool:
    """Tell whether the points lie on one line (their centred scatter has rank < 2)."""
    s = np.linalg.svd(points - points.mean(axis=0), compute_uv=False)
    return bool(s[1] <= 1e-9 * max(s[0], 1e-300))


def _unit_with_sign(M: np.ndarray) -> np.ndarray:
    """Scale M to unit Frobenius norm with its largest-magnitude entry positive."""
    M = M / np.linalg.norm(M)
    return M * np.sign(M.flat[np.argmax(np.abs(M))])


def essential_matrix(R, t):
    """Return the essential matrix ``E = [t]x R`` of the relative pose ``(R, t)``.

    With ``X_c2 = R X_c1 + t``, the vectors ``X_c2``, ``t`` and ``R X_c1`` are coplanar, so
    ``X_c2 . (t x R X_c1) = 0``, i.e. ``x2^T E x1 = 0`` for the canonical coordinates of a
    point's two images (Hartley & Zisserman, section 9.6).

    Parameters
    ----------
    R : array-like, shape (3, 3)
        Relative rotation, camera 1's frame to camera 2's.
    t : array-like, shape (3,)
        Relative translation (``X_c2 = R X_c1 + t``); any length, zero gives ``E = 0``.

    Returns
    -------
    E : ndarray, shape (3, 3)

    Raises
    ------
    ValueError
        If R is not a rotation or a shape is wrong.

    See Also
    --------
    fundamental_matrix : The same constraint in pixels.
    essential_poses : Back from E to the four poses.

    Examples
    --------
    >>> essential_matrix(np.eye(3), [1.0, 0.0, 0.0])
    array([[ 0.,  0.,  0.],
           [ 0.,  0., -1.],
           [ 0.,  1.,  0.]])

    """
    r = check_rotation(as_matrix(R, "R", (3, 3)))
    return skew_matrix(as_vector(t, "t", 3)) @ r


def fundamental_matrix(K1, K2, R, t):
    """Return ``F = K2^{-T} [t]x R K1^{-1}``: ``h(xi2)^T F h(xi1) = 0`` for matching pixels.

    Substituting ``x = K^{-1} h(xi)`` in ``x2^T E x1 = 0`` (Hartley & Zisserman, section 9.6).

    Parameters
    ----------
    K1, K2 : array-like, shape (3, 3)
        Calibration matrices of the two cameras.
    R, t : array-like, shapes (3, 3) and (3,)
        Relative pose, ``X_c2 = R X_c1 + t``.

    Returns
    -------
    F : ndarray, shape (3, 3)
        As computed (not rescaled); rank 2 for ``t != 0``.

    See Also
    --------
    essential_matrix, fundamental_from_projections, eight_point

    Examples
    --------
    >>> K = np.array([[500.0, 0.0, 320.0], [0.0, 500.0, 240.0], [0.0, 0.0, 1.0]])
    >>> F = fundamental_matrix(K, K, np.eye(3), [1.0, 0.0, 0.0])
    >>> bool(abs(np.array([100.0, 50.0, 1.0]) @ F @ np.array([300.0, 50.0, 1.0])) < 1e-12)
    True

    """
    k1 = check_calibration_matrix(K1, name="K1")
    k2 = check_calibration_matrix(K2, name="K2")
    E = essential_matrix(R, t)
    return np.linalg.solve(k2.T, E) @ np.linalg.inv(k1)


def fundamental_from_projections(P1, P2):
    """Return ``F = [e2]x P2 P1^+`` of two projection matrices, unit norm, largest entry > 0.

    ``P1^+ h(xi1)`` is a point on the ray of ``xi1``, its image ``P2 P1^+ h(xi1)`` lies on the
    epipolar line, and so does the epipole ``e2 = P2 C1``; the line through both is their cross
    product (Hartley & Zisserman, section 9.2.2, result 9.9).

    Parameters
    ----------
    P1, P2 : array-like, shape (3, 4)
        Two cameras of rank 3 with distinct centres.

    Returns
    -------
    F : ndarray, shape (3, 3)

    Raises
    ------
    ValueError
        If a P is not of rank 3 or the two cameras share their centre (``e2 = 0``, no F).

    See Also
    --------
    fundamental_matrix : F from K1, K2, R and t.

    Examples
    --------
    >>> P1 = np.hstack([np.eye(3), np.zeros((3, 1))])
    >>> P2 = np.hstack([np.eye(3), [[-1.0], [0.0], [0.0]]])
    >>> fundamental_from_projections(P1, P2).round(6) + 0.0
    array([[ 0.      ,  0.      ,  0.      ],
           [ 0.      ,  0.      ,  0.707107],
           [ 0.      , -0.707107,  0.      ]])

    """
    p1, p2 = _as_projection(P1, "P1"), _as_projection(P2, "P2")
    c1 = camera_center_homogeneous(p1)
    _ = camera_center_homogeneous(p2)  # validates the rank of P2 the same way
    e2 = p2 @ c1
    if np.linalg.norm(e2) <= RANK_RTOL * np.linalg.norm(p2) * np.linalg.norm(c1):
        raise ValueError("P1 and P2 have the same centre (P2 C1 = 0): two views from one "
                         "centre have no fundamental matrix (use rotation_homography)")
    return _unit_with_sign(skew_matrix(e2) @ p2 @ np.linalg.pinv(p1))


def _check_rank_2(F: np.ndarray, name: str = "F") -> None:
    s = np.linalg.svd(F, compute_uv=False)
    if not s[0] > 0 or s[1] <= RANK_RTOL * s[0]:
        raise ValueError(f"{name} must have rank 2, got singular values {s.tolist()} "
                         "(rank below 2)")
    if s[2] > 1e-6 * s[0]:
        raise ValueError(f"{name} must have rank 2 (a fundamental matrix), got singular values "
                         f"{s.tolist()}: the third is not zero (enforce rank 2 first)")


def epipoles(F):
    """Return the epipoles ``(e1, e2)`` of F: ``F e1 = 0`` and ``F^T e2 = 0``, homogeneous.

    ``e1`` is camera 2's centre seen in image 1 and ``e2`` camera 1's centre in image 2; every
    epipolar line of an image passes through its epipole (Hartley & Zisserman, section 9.2.4).
    Both are returned by :func:`normalize_homogeneous` (``w = 1``, or unit norm with the largest
    entry positive for an epipole at infinity, e.g. a sideways motion).

    Parameters
    ----------
    F : array-like, shape (3, 3)
        A fundamental (or essential) matrix of rank 2 (third singular value below ``1e-6``
        times the first).

    Returns
    -------
    e1, e2 : ndarray, shape (3,)

    Raises
    ------
    ValueError
        If F does not have rank 2.

    See Also
    --------
    epipolar_lines

    Examples
    --------
    >>> P1 = np.hstack([np.eye(3), np.zeros((3, 1))])
    >>> P2 = np.hstack([np.eye(3), [[0.0], [0.0], [-1.0]]])  # moving forward
    >>> e1, e2 = epipoles(fundamental_from_projections(P1, P2))
    >>> e1.round(12) + 0.0, e2.round(12) + 0.0
    (array([0., 0., 1.]), array([0., 0., 1.]))

    """
    f = as_matrix(F, "F", (3, 3))
    _check_rank_2(f)
    u, _, vt = np.linalg.svd(f)
    return normalize_homogeneous(vt[2]), normalize_homogeneous(u[:, 2])


def epipolar_lines(F, pixels):
    """Return the epipolar lines ``l2 = F h(xi1)`` in image 2 of pixels of image 1.

    A line ``(a, b, c)`` holds the pixels with ``a x + b y + c = 0``; each is scaled so that
    ``a^2 + b^2 = 1``, so ``l . h(xi2)`` is the signed distance in pixels of ``xi2`` from it
    (Hartley & Zisserman, section 9.2.3). For the lines in image 1 of pixels of image 2 pass
    ``F.T``.

    Parameters
    ----------
    F : array-like, shape (3, 3)
        Fundamental matrix (``h(xi2)^T F h(xi1) = 0``).
    pixels : array-like, shape (N, 2)
        Pixels of image 1.

    Returns
    -------
    lines : ndarray, shape (N, 3)

    Raises
    ------
    ValueError
        For wrong shapes, or a pixel that is the epipole (``F h(xi1) = 0``: no line).

    See Also
    --------
    epipoles : Where all the lines meet.

    Examples
    --------
    >>> K = np.array([[500.0, 0.0, 320.0], [0.0, 500.0, 240.0], [0.0, 0.0, 1.0]])
    >>> F = fundamental_matrix(K, K, np.eye(3), [1.0, 0.0, 0.0])  # sideways: rows are lines
    >>> epipolar_lines(F, [[100.0, 50.0]]).round(6) + 0.0
    array([[ 0., -1., 50.]])

    """
    f = as_matrix(F, "F", (3, 3))
    xi = as_points(pixels, "pixels", dims=(2,))
    if xi.ndim != 2:
        raise ValueError(f"pixels must have shape (N, 2), got {xi.shape}")
    lines = np.hstack([xi, np.ones((len(xi), 1))]) @ f.T
    norm = np.linalg.norm(lines[:, :2], axis=1)
    bad = norm <= RANK_RTOL * np.linalg.norm(f) * np.linalg.norm(xi, axis=1).clip(1.0)
    if np.any(bad):
        raise ValueError("F h(xi) has no line direction (the pixel is the epipole) in rows "
                         f"{np.flatnonzero(bad).tolist()}")
    return lines / norm[:, None]


def eight_point(x1, x2):
    """Estimate F from 8 or more pixel correspondences: Hartley's normalised eight-point algorithm.

    Each pair gives one linear equation ``h(xi2)^T F h(xi1) = 0`` in the nine entries of F.
    Both point sets are first normalised (:func:`calibration.normalization_matrix`), the
    least-squares null vector of the N x 9 design matrix is taken by SVD, its smallest
    singular value is set to zero (rank 2: the closest rank-2 matrix in Frobenius norm), and
    the normalisation is undone, ``F = T2^T F~ T1`` (Hartley & Zisserman, algorithm 11.1).

    Parameters
    ----------
    x1, x2 : array-like, shape (N, 2)
        Matching pixels in images 1 and 2, ``N >= 8``.

    Returns
    -------
    F : ndarray, shape (3, 3)
        Rank 2, unit Frobenius norm, largest-magnitude entry positive.

    Raises
    ------
    ValueError
        For wrong shapes, fewer than 8 correspondences, or a degenerate configuration whose
        design matrix has rank below 8: the pixels of one image on one line, or world points on
        one plane (then the two images are related by a homography and F is not determined).

    See Also
    --------
    fundamental_matrix : The exact F of known cameras.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> K = np.array([[500.0, 0.0, 320.0], [0.0, 500.0, 240.0], [0.0, 0.0, 1.0]])
    >>> X = rng.uniform(-1, 1, (12, 3)) + [0.0, 0.0, 5.0]
    >>> x1 = (X @ K.T)[:, :2] / X[:, 2:]
    >>> X2 = X + [-1.0, 0.0, 0.0]
    >>> x2 = (X2 @ K.T)[:, :2] / X2[:, 2:]
    >>> F = eight_point(x1, x2)
    >>> from projective_camera import projectively_equal
    >>> projectively_equal(F, fundamental_matrix(K, K, np.eye(3), [-1.0, 0.0, 0.0]))
    True

    """
    a, b = _pixel_pairs(x1, x2, MIN_EIGHT_POINT, "the eight-point algorithm")
    for name, pts in (("x1", a), ("x2", b)):
        if _collinear(pts):
            raise ValueError(f"degenerate configuration: the pixels {name} all lie on one line, "
                             "which does not determine F")
    T1, T2 = normalization_matrix(a), normalization_matrix(b)
    h1 = np.hstack([a, np.ones((len(a), 1))]) @ T1.T
    h2 = np.hstack([b, np.ones((len(b), 1))]) @ T2.T
    A = (h2[:, :, None] * h1[:, None, :]).reshape(len(a), 9)  # row: vec(h2 h1^T), F row-major
    _, s, vt = np.linalg.svd(A)
    if s[7] <= RANK_RTOL * s[0]:
        raise ValueError(
            f"degenerate configuration: the eight-point design matrix has rank "
            f"{int(np.sum(s > RANK_RTOL * s[0]))} < 8 (expected 8): e.g. the world points lie "
            "on one plane (the views are related by a homography) or correspondences repeat")
    u, sv, wt = np.linalg.svd(vt[-1].reshape(3, 3))
    F_normalized = u @ np.diag([sv[0], sv[1], 0.0]) @ wt  # closest rank 2 matrix
    return _unit_with_sign(T2.T @ F_normalized @ T1)


def essential_poses(E):
    """Return the four relative poses ``(R, t)`` with ``[t]x R ~ E``, ``|t| = 1``.

    With ``E = U diag(1, 1, 0) V^T`` (det U, det V = +1) and ``W`` the rotation by 90 degrees
    about z, ``R`` is ``U W V^T`` or ``U W^T V^T`` and ``t = +-u3`` (Hartley & Zisserman,
    result 9.19). A matrix whose two largest singular values differ (an estimate) is treated as
    its closest essential matrix. Only one of the four puts points in front of both cameras
    (:func:`pose_from_essential`).

    Parameters
    ----------
    E : array-like, shape (3, 3)
        Essential matrix, any scale and sign, rank at least 2.

    Returns
    -------
    poses : list of 4 (R, t)
        In the order (U W V^T, u3), (U W V^T, -u3), (U W^T V^T, u3), (U W^T V^T, -u3).

    Raises
    ------
    ValueError
        If E has rank below 2.

    See Also
    --------
    essential_matrix

    Examples
    --------
    >>> from projective_camera import rotation_y
    >>> E = essential_matrix(rotation_y(0.2), [1.0, 0.0, 0.0])
    >>> any(np.allclose(R, rotation_y(0.2)) and np.allclose(t, [1.0, 0.0, 0.0])
    ...     for R, t in essential_poses(E))
    True

    """
    e = as_matrix(E, "E", (3, 3))
    u, s, vt = np.linalg.svd(e)
    if not s[0] > 0 or s[1] <= RANK_RTOL * s[0]:
        raise ValueError(f"E must have rank 2, got singular values {s.tolist()}")
    u = u * np.sign(np.linalg.det(u))  # a sign of E is a sign of U: both give the same E ~
    vt = vt * np.sign(np.linalg.det(vt))
    W = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    ra, rb = u @ W @ vt, u @ W.T @ vt
    t = u[:, 2]
    return [(ra, t.copy()), (ra, -t), (rb, t.copy()), (rb, -t)]


def pose_from_essential(E, K1, K2, x1, x2):
    """Return the pose ``(R, t)`` of E that puts the matched points in front of both cameras.

    Each of the four :func:`essential_poses` is tried: the points are triangulated with
    ``P1 = K1 [I | 0]`` and ``P2 = K2 [R | t]`` and counted where both depths are positive
    (cheirality, Hartley & Zisserman, section 9.6.3); the pose with most such points wins.

    Parameters
    ----------
    E : array-like, shape (3, 3)
        Essential matrix (``x2^T E x1 = 0`` for canonical coordinates).
    K1, K2 : array-like, shape (3, 3)
        Calibration matrices.
    x1, x2 : array-like, shape (N, 2)
        Matching pixels, ``N >= 1``.

    Returns
    -------
    R : ndarray, shape (3, 3)
    t : ndarray, shape (3,)
        Unit length, ``X_c2 = R X_c1 + t``.

    Raises
    ------
    ValueError
        For wrong shapes, or when no pose puts any point in front of both cameras, or two
        poses do equally well (the points do not decide).

    See Also
    --------
    essential_poses, projective_camera.two_view.triangulate

    Examples
    --------
    >>> from projective_camera import rotation_y
    >>> K = np.array([[500.0, 0.0, 320.0], [0.0, 500.0, 240.0], [0.0, 0.0, 1.0]])
    >>> R0, t0 = rotation_y(0.1), np.array([-1.0, 0.0, 0.0])
    >>> X = np.array([[0.0, 0.0, 5.0], [1.0, -1.0, 6.0], [-1.0, 0.5, 4.0]])
    >>> X2 = X @ R0.T + t0
    >>> x1, x2 = (X @ K.T)[:, :2] / X[:, 2:], (X2 @ K.T)[:, :2] / X2[:, 2:]
    >>> R, t = pose_from_essential(essential_matrix(R0, t0), K, K, x1, x2)
    >>> np.allclose(R, R0), np.allclose(t, t0)
    (True, True)

    """
    k1 = check_calibration_matrix(K1, name="K1")
    k2 = check_calibration_matrix(K2, name="K2")
    a, b = _pixel_pairs(x1, x2, 1, "choosing the pose")
    poses = essential_poses(E)
    p1 = k1 @ np.hstack([np.eye(3), np.zeros((3, 1))])
    counts = []
    for R, t in poses:
        p2 = k2 @ np.hstack([R, t[:, None]])
        X = _triangulate_homogeneous(p1, p2, a, b)
        # Depth sign of a homogeneous point: w times the third coordinate of P X, times the
        # sign of det M (M = K R, whose det has the sign of K's diagonal product).
        depth1 = (X @ p1.T)[:, 2] * X[:, 3] * np.sign(np.linalg.det(p1[:, :3]))
        depth2 = (X @ p2.T)[:, 2] * X[:, 3] * np.sign(np.linalg.det(p2[:, :3]))
        counts.append(int(np.sum((depth1 > 0) & (depth2 > 0))))
    order = np.argsort(counts)[::-1]
    best, second = counts[order[0]], counts[order[1]]
    if best == 0:
        raise ValueError("no pose of E puts any point in front of both cameras "
                         f"(counts in front per pose: {counts})")
    if best == second:
        raise ValueError(f"two poses of E put equally many points in front ({counts}): the "
                         "points do not decide the pose")
    R, t = poses[order[0]]
    return R, t
