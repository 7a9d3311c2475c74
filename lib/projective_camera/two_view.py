"""Two cameras: their relative pose, the homography of a pure rotation, rays and triangulation.

A camera ``(K, R, C)`` maps world points to its own frame by ``X_c = R (X - C)`` (the first
note's extrinsics). Two cameras therefore see each other's frames through one rigid motion, the
*relative pose*; when they share a centre that motion is a rotation and the two images are
related by the homography ``H = K2 R K1^{-1}`` whatever the scene. A pixel defines a *ray*, the
set of world points it can be the image of: it starts at the centre and runs along
``R^T K^{-1} h(xi)``. Two rays of the same world point meet there; with noisy pixels they miss
each other, and the point is estimated as the midpoint of their closest approach or by linear
(DLT) triangulation.

Points are rows: pixels ``(N, 2)``, world points and directions ``(N, 3)``.
"""

from __future__ import annotations

import numpy as np

from ._validation import as_matrix, as_points, as_vector
from .camera import _as_projection
from .intrinsics import check_calibration_matrix
from .rotations import check_rotation

__all__ = [
    "back_project",
    "ray_midpoint",
    "relative_pose",
    "rotation_homography",
    "transfer_pixels",
    "triangulate",
]

#: Rays whose directions are closer to parallel than this (sine of the angle between them)
#: have no well-defined closest approach.
PARALLEL_RAYS_SINE = 1e-12


def _pose(R, C, index: int):
    return (check_rotation(as_matrix(R, f"R{index}", (3, 3)), name=f"R{index}"),
            as_vector(C, f"C{index}", 3))


def relative_pose(R1, C1, R2, C2):
    """Return the 4x4 rigid transform from camera 1's frame to camera 2's frame.

    With ``X_c1 = R1 (X - C1)`` and ``X_c2 = R2 (X - C2)``, eliminating the world point X
    gives ``X_c2 = R X_c1 + t`` with ``R = R2 R1^T`` and ``t = R2 (C1 - C2)``: camera 1's
    centre seen from camera 2.

    Parameters
    ----------
    R1, R2 : array-like, shape (3, 3)
        Rotations of the two cameras (rows: the camera's axes in world coordinates).
    C1, C2 : array-like, shape (3,)
        Their centres in world coordinates.

    Returns
    -------
    G : ndarray, shape (4, 4)
        ``[[R, t], [0, 0, 0, 1]]`` (cam1 to cam2).

    Raises
    ------
    ValueError
        If a rotation is not one (``check_rotation``) or a shape is wrong.

    See Also
    --------
    projective_camera.extrinsics.world_to_camera : Each camera's own ``[R -RC; 0 1]``.

    Examples
    --------
    >>> from projective_camera.rotations import rotation_y
    >>> G = relative_pose(np.eye(3), [0.0, 0.0, 0.0], rotation_y(0.3), [1.0, 0.0, 0.0])
    >>> np.allclose(G[:3, :3], rotation_y(0.3)), np.allclose(G[:3, 3], -rotation_y(0.3)[:, 0])
    (True, True)

    """
    r1, c1 = _pose(R1, C1, 1)
    r2, c2 = _pose(R2, C2, 2)
    G = np.eye(4)
    G[:3, :3] = r2 @ r1.T
    G[:3, 3] = r2 @ (c1 - c2)
    return G


def rotation_homography(K1, K2, R):
    """Return ``H = K2 R K1^{-1}``, the homography between two cameras with the same centre.

    If camera 2 is camera 1 rotated about its centre (``X_c2 = R X_c1``, ``R`` the relative
    rotation of :func:`relative_pose`), a pixel ``xi1 ~ K1 X_c1`` of any world point, near or
    far, appears in camera 2 at ``xi2 ~ K2 R X_c1 = K2 R K1^{-1} xi1``. Depth drops out because
    both rays start at the same centre.

    Parameters
    ----------
    K1, K2 : array-like, shape (3, 3)
        Calibration matrices (upper triangular, non-zero diagonal).
    R : array-like, shape (3, 3)
        Relative rotation from camera 1's frame to camera 2's.

    Returns
    -------
    H : ndarray, shape (3, 3)
        Defined up to scale; returned as computed (``H[2, 2]`` is not normalised).

    See Also
    --------
    transfer_pixels : Apply H to pixels.

    Examples
    --------
    >>> K = np.array([[500.0, 0.0, 320.0], [0.0, 500.0, 240.0], [0.0, 0.0, 1.0]])
    >>> np.allclose(rotation_homography(K, K, np.eye(3)), np.eye(3))
    True

    """
    k1 = check_calibration_matrix(K1, name="K1")
    k2 = check_calibration_matrix(K2, name="K2")
    r = check_rotation(as_matrix(R, "R", (3, 3)))
    return k2 @ r @ np.linalg.inv(k1)


def transfer_pixels(H, pixels):
    """Map pixels through a homography: ``e(H h(xi))`` for every row ``xi``.

    Parameters
    ----------
    H : array-like, shape (3, 3)
        An invertible homography.
    pixels : array-like, shape (N, 2)
        Pixel coordinates.

    Returns
    -------
    mapped : ndarray, shape (N, 2)

    Raises
    ------
    ValueError
        If H is singular or a pixel is sent to infinity (its image is not a pixel).

    Examples
    --------
    >>> transfer_pixels(2 * np.eye(3), [[1.0, 2.0]])
    array([[1., 2.]])

    """
    h = as_matrix(H, "H", (3, 3))
    if abs(np.linalg.det(h)) <= 1e-12 * np.linalg.norm(h) ** 3:
        raise ValueError("H must be invertible (a homography), got a singular matrix")
    xi = as_points(pixels, "pixels", dims=(2,))
    mapped = np.hstack([xi, np.ones(xi.shape[:-1] + (1,))]) @ h.T
    w = mapped[..., 2:]
    if np.any(np.abs(w) <= 1e-12 * np.linalg.norm(mapped, axis=-1, keepdims=True)):
        raise ValueError("a pixel is sent to the line at infinity by H: it has no image pixel")
    return mapped[..., :2] / w


def back_project(K, R, C, pixels):
    """Return the rays of pixels: the camera centre and unit world directions.

    The world points that project to ``xi`` are ``C + s d`` with ``d ~ R^T K^{-1} h(xi)``:
    ``K^{-1} h(xi)`` is the pixel's canonical coordinate vector, the ray's direction in the
    camera frame, and ``R^T`` turns it into world coordinates. The direction is scaled to unit
    length with positive depth (``s > 0`` is in front of the camera).

    Parameters
    ----------
    K : array-like, shape (3, 3)
        Calibration matrix.
    R : array-like, shape (3, 3)
        Rotation of the camera.
    C : array-like, shape (3,)
        Its centre.
    pixels : array-like, shape (N, 2)
        Pixel coordinates.

    Returns
    -------
    centre : ndarray, shape (3,)
        Where every ray starts (C).
    directions : ndarray, shape (N, 3)
        Unit vectors, ``R @ d`` has a positive third coordinate.

    See Also
    --------
    projective_camera.canonical.canonical_image_coordinates : ``K^{-1} xi``.
    ray_midpoint, triangulate : Where two rays meet.

    Examples
    --------
    >>> K = np.array([[500.0, 0.0, 320.0], [0.0, 500.0, 240.0], [0.0, 0.0, 1.0]])
    >>> c, d = back_project(K, np.eye(3), [1.0, 2.0, 3.0], [[320.0, 240.0]])
    >>> c, d
    (array([1., 2., 3.]), array([[0., 0., 1.]]))

    """
    k = check_calibration_matrix(K)
    r = check_rotation(as_matrix(R, "R", (3, 3)))
    c = as_vector(C, "C", 3)
    xi = as_points(pixels, "pixels", dims=(2,))
    # K^-1 h(xi) by a triangular solve; the third entry is 1 / K[2, 2] for every pixel, so the
    # ray points forward when K[2, 2] > 0 and backward otherwise: flip by that sign.
    camera = np.linalg.solve(k, np.hstack([xi, np.ones((len(xi), 1))]).T).T
    camera *= np.sign(k[2, 2])
    d = camera @ r  # rows: R^T x_c
    return c, d / np.linalg.norm(d, axis=1, keepdims=True)


def ray_midpoint(C1, d1, C2, d2):
    """Return the midpoints of the closest approach of pairs of rays ``C1 + s d1``, ``C2 + t d2``.

    ``s`` and ``t`` solve the 2x2 normal equations that make the segment between the two
    points perpendicular to both directions; the estimate is the segment's midpoint. Exact
    rays of one world point meet there; noisy ones miss by the segment's length.

    Parameters
    ----------
    C1, C2 : array-like, shape (3,)
        Where the rays start.
    d1, d2 : array-like, shape (N, 3)
        Their directions (any non-zero length).

    Returns
    -------
    X : ndarray, shape (N, 3)

    Raises
    ------
    ValueError
        For parallel rays (no unique closest approach) or zero directions.

    Examples
    --------
    >>> ray_midpoint([0.0, 0.0, 0.0], [[1.0, 0.0, 0.0]], [0.0, 1.0, 2.0], [[0.0, 0.0, 1.0]])
    array([[0. , 0.5, 0. ]])

    """
    c1, c2 = as_vector(C1, "C1", 3), as_vector(C2, "C2", 3)
    a = as_points(d1, "d1", dims=(3,))
    b = as_points(d2, "d2", dims=(3,))
    if a.ndim != 2 or a.shape != b.shape:
        raise ValueError(f"d1 and d2 must both have shape (N, 3), got {a.shape} and {b.shape}")
    na, nb = np.linalg.norm(a, axis=1), np.linalg.norm(b, axis=1)
    if np.any(na == 0) or np.any(nb == 0):
        raise ValueError("ray directions must be non-zero")
    sine = np.linalg.norm(np.cross(a, b), axis=1) / (na * nb)
    if np.any(sine <= PARALLEL_RAYS_SINE):
        raise ValueError("parallel rays have no unique closest approach "
                         f"(rows {np.flatnonzero(sine <= PARALLEL_RAYS_SINE).tolist()})")
    w = c1 - c2
    aa, bb, ab = (a * a).sum(1), (b * b).sum(1), (a * b).sum(1)
    aw, bw = a @ w, b @ w
    den = aa * bb - ab * ab
    s = (ab * bw - bb * aw) / den
    t = (aa * bw - ab * aw) / den
    return 0.5 * ((c1 + s[:, None] * a) + (c2 + t[:, None] * b))


def triangulate(P1, P2, x1, x2):
    """Return world points from their pixels in two cameras by linear (DLT) triangulation.

    Each view gives two linear equations in ``h(X)``: ``x p3^T X - p1^T X = 0`` and
    ``y p3^T X - p2^T X = 0`` (the rows of ``xi x (P X) = 0``); the four equations of a point
    are solved in the least-squares sense by the right singular vector of the smallest singular
    value, then dehomogenised.

    Parameters
    ----------
    P1, P2 : array-like, shape (3, 4)
        The two cameras.
    x1, x2 : array-like, shape (N, 2)
        Pixels of the same N points in each camera.

    Returns
    -------
    X : ndarray, shape (N, 3)

    Raises
    ------
    ValueError
        For wrong shapes, or a solution at infinity (``w = 0``: rays parallel, e.g. a pixel
        pair that is consistent only with a point at infinity).

    See Also
    --------
    ray_midpoint : The geometric alternative on back-projected rays.

    Examples
    --------
    >>> P1 = np.hstack([np.eye(3), np.zeros((3, 1))])
    >>> P2 = np.hstack([np.eye(3), [[-1.0], [0.0], [0.0]]])
    >>> triangulate(P1, P2, [[0.25, 0.5]], [[0.0, 0.5]]).round(12)
    array([[1., 2., 4.]])

    """
    p1, p2 = _as_projection(P1), _as_projection(P2)
    a = as_points(x1, "x1", dims=(2,))
    b = as_points(x2, "x2", dims=(2,))
    if a.ndim != 2 or a.shape != b.shape:
        raise ValueError(f"x1 and x2 must both have shape (N, 2), got {a.shape} and {b.shape}")
    X = _triangulate_homogeneous(p1, p2, a, b)
    w = X[:, 3]
    if np.any(np.abs(w) <= 1e-12 * np.linalg.norm(X, axis=1)):
        raise ValueError("a triangulated point is at infinity (w = 0): its rays are parallel")
    return X[:, :3] / w[:, None]


def _triangulate_homogeneous(p1: np.ndarray, p2: np.ndarray, a: np.ndarray,
                             b: np.ndarray) -> np.ndarray:
    """Return the (N, 4) homogeneous DLT solutions, unchecked; w may be 0 or negative.

    Shared with ``epipolar.pose_from_essential``, which needs the sign of w for cheirality.
    """
    A = np.stack([
        a[:, :1] * p1[2] - p1[0], a[:, 1:] * p1[2] - p1[1],
        b[:, :1] * p2[2] - p2[0], b[:, 1:] * p2[2] - p2[1],
    ], axis=1)  # (N, 4, 4)
    # Scale each equation to unit norm so that neither view dominates by its pixel units.
    A = A / np.linalg.norm(A, axis=2, keepdims=True)
    return np.linalg.svd(A)[2][:, -1, :]
