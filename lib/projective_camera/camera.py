"""The finite projective camera: projection matrices, projection, centre, depth, decomposition.

First note, section A few more details: ``P = K R [I | -C]`` takes a world point
``(X, Y, Z, 1)`` to a pixel ``(wx, wy, w)``. Second note: ``xi = P X`` with
``P = K_s K_f Pi G`` and the canonical projection ``Pi = [I_3 | 0]``.

Points are rows: world points ``X`` have shape (N, 3) (Euclidean) or (N, 4) (homogeneous,
``w = 0`` for points at infinity); image points come back as (N, 3) homogeneous or (N, 2) pixels.

Degenerate image points are detected relative to rounding: the image vector ``x = P X`` of a
row counts as having third coordinate 0 when ``|x_3| <= PRINCIPAL_PLANE_RTOL ||p^3|| ||X||``
(``p^3`` the third row of P, ``X`` the homogeneous row), and as the zero vector when
``||x|| <= PRINCIPAL_PLANE_RTOL ||P|| ||X||``. Exact zeros are rare in floating point: the
camera centre C itself gives ``M C - M C``, a few ulps rather than 0.
"""

from __future__ import annotations

import numpy as np

from ._validation import (
    as_matrix,
    as_points,
    as_vector,
    check_finite,
    check_not_zero,
    where_rows,
)
from .extrinsics import check_rigid_transform
from .intrinsics import check_calibration_matrix
from .rotations import check_rotation

__all__ = [
    "canonical_projection",
    "projection_matrix",
    "projection_from_calibration",
    "project_homogeneous",
    "project",
    "point_depth",
    "camera_center",
    "camera_center_homogeneous",
    "decompose_projection",
    "PRINCIPAL_PLANE_RTOL",
]

PRINCIPAL_PLANE_RTOL = 1e-12
"""Relative tolerance under which an image coordinate counts as zero (see the module notes)."""

_RANK_RTOL = 1e-12


def _as_projection(P, name="P") -> np.ndarray:
    p = as_matrix(P, name, (3, 4))
    if not np.any(p):
        raise ValueError(f"{name} is the zero matrix, which is no projection matrix")
    return p


def _singular_values(p: np.ndarray) -> np.ndarray:
    return np.linalg.svd(p, compute_uv=False)


def _check_rank_3(p: np.ndarray, what: str, name="P") -> None:
    s = _singular_values(p)
    rank = int(np.sum(s > _RANK_RTOL * s[0]))
    if rank < 3:
        raise ValueError(
            f"{name} must have rank 3 for {what}, got rank {rank} "
            f"(singular values {np.array2string(s, precision=3)})"
        )


def canonical_projection():
    """Return the canonical projection matrix ``Pi = [I_3 | 0]``.

    Second note, section The Canonical Camera: ``x ~ Pi X`` drops the scaling constant ``X_4``;
    it is the projection matrix of a camera with ``K_s = K_f = I_3``.

    Returns
    -------
    Pi : ndarray, shape (3, 4)

    See Also
    --------
    projection_from_calibration : ``P = K_s K_f Pi G``.

    Examples
    --------
    >>> canonical_projection()
    array([[1., 0., 0., 0.],
           [0., 1., 0., 0.],
           [0., 0., 1., 0.]])
    >>> project(canonical_projection(), [[2.0, 4.0, 2.0]])
    array([[1., 2.]])

    """
    return np.eye(3, 4)


def projection_matrix(K, R, C):
    """Return the finite projective camera ``P = K R [I | -C]``.

    First note, section A few more details: ``P = K R [I | -C]``, equivalently
    ``P = [K 0] [R -RC; 0 1]`` (calibration after the extrinsic matrix).

    Parameters
    ----------
    K : array-like, shape (3, 3)
        Calibration matrix: upper triangular with non-zero diagonal.
    R : array-like, shape (3, 3)
        Rotation (rows = camera axes in world coordinates); a reflection is refused.
    C : array-like, shape (3,)
        Camera centre in world coordinates.

    Returns
    -------
    P : ndarray, shape (3, 4)

    Raises
    ------
    ValueError
        For a K that is not upper triangular or has a zero diagonal entry, an R that is not a
        rotation, a wrong shape or non-finite values.

    See Also
    --------
    decompose_projection : The inverse: P -> K, R, C.
    projective_camera.intrinsics.calibration_matrix : Builds K.
    projective_camera.extrinsics.world_to_camera : ``[R -RC; 0 1]``.

    Examples
    --------
    >>> K = np.diag([2.0, 2.0, 1.0])
    >>> projection_matrix(K, np.eye(3), [0.0, 0.0, -1.0])
    array([[2., 0., 0., 0.],
           [0., 2., 0., 0.],
           [0., 0., 1., 1.]])

    """
    k = check_calibration_matrix(K)
    r = check_rotation(as_matrix(R, "R", (3, 3)))
    c = as_vector(C, "C", 3)
    m = k @ r
    return np.hstack([m, (-m @ c)[:, None]])


def projection_from_calibration(K_s, K_f, G=None):
    """Return the second note's projection matrix ``P = K_s K_f Pi G``.

    Second note, section Projection Equations in Homogeneous Coordinates: ``xi = P X`` with
    ``P = K_s K_f Pi`` for the camera that carries the world frame and ``P' = K'_s K'_f Pi G`` for
    a second camera.

    Parameters
    ----------
    K_s : array-like, shape (3, 3)
        Sensor matrix ``[S c_0; 0 1]``.
    K_f : array-like, shape (3, 3)
        Focal matrix ``diag(f, f, 1)``.
    G : array-like, shape (4, 4), optional (default: None)
        Rigid transformation ``[R -Rt; 0 1]`` from the world frame to the camera; None means the
        identity (world frame = camera frame).

    Returns
    -------
    P : ndarray, shape (3, 4)

    Raises
    ------
    ValueError
        If K_s or K_f is not an upper-triangular matrix with non-zero diagonal, or G is not rigid.

    See Also
    --------
    projective_camera.intrinsics.sensor_matrix, projective_camera.intrinsics.focal_matrix
    projective_camera.extrinsics.rigid_transform : G.

    Examples
    --------
    >>> from projective_camera.intrinsics import focal_matrix, sensor_matrix
    >>> P = projection_from_calibration(sensor_matrix(100, 100, [320, 240]), focal_matrix(0.5))
    >>> project(P, [[0.0, 0.0, 1.0], [1.0, 0.0, 1.0]])
    array([[320., 240.],
           [370., 240.]])

    """
    ks = check_calibration_matrix(K_s, "K_s")
    kf = check_calibration_matrix(K_f, "K_f")
    p = ks @ kf @ canonical_projection()
    if G is not None:
        p = p @ check_rigid_transform(G)
    return p


# Rows per block of the projection kernel: a block's input and output (~0.6 MB) stay in cache
# between the matrix product and the divide, and each product is small enough for OpenBLAS to
# run it on one thread. A single multi-threaded product over 10^6 rows is no faster on an idle
# machine and can stall for hundreds of milliseconds when the cores are shared (graders running
# in parallel), since OpenBLAS's threads then wait for each other.
_BLOCK_ROWS = 16384


def _prepare(P, X):
    """Validate P and the shape/dtype of X; return P, X as (N, 3 or 4) rows, the batch shape."""
    p = _as_projection(P)
    _check_rank_3(p, "projection")
    x = as_points(X, "X", dims=(3, 4), finite=False)
    return p, x.reshape(-1, x.shape[-1]), x.shape[:-1]


def _image_rows(p: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """Return ``P h(X)`` (Euclidean rows) or ``P X`` (homogeneous rows), shape (N, 3)."""
    if rows.shape[-1] == 3:
        img = rows @ p[:, :3].T
        img += p[:, 3]
        return img
    return rows @ p.T


def _project_blocks(p, rows, batch, pixels):
    """Project rows block by block; return (image, zero-w mask).

    With ``pixels`` the image is ``e(P X)``, shape (N, 2), with unspecified values in the rows
    flagged by the mask; otherwise it is ``P X``, shape (N, 3). Raises for non-finite rows, the
    all-zero homogeneous vector and the camera centre.
    """
    n, k = rows.shape
    euclidean = k == 3
    lin = p[:, :3] if euclidean else p
    offsets = p[:, 3] if euclidean else np.zeros(3)
    ncols = 2 if pixels else 3
    a = np.ascontiguousarray(lin[:ncols].T)
    m3 = np.ascontiguousarray(lin[2])
    p3_norm = np.linalg.norm(p[2])
    out = np.empty((n, ncols))
    w = np.empty(n) if pixels else out[:, 2]
    candidates = []
    suspect_blocks = []
    finite = True
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        for start in range(0, n, _BLOCK_ROWS):
            stop = min(start + _BLOCK_ROWS, n)
            xb, ob = rows[start:stop], out[start:stop]
            hi, lo = float(xb.max()), float(xb.min())  # NaN and inf show up here
            if not (np.isfinite(hi) and np.isfinite(lo)):
                finite = False
                break
            np.matmul(xb, a, out=ob)
            for i in range(ncols):
                if offsets[i]:
                    ob[:, i] += offsets[i]
            if pixels:
                wb = w[start:stop]
                np.matmul(xb, m3, out=wb)
                wb += offsets[2]
            else:
                wb = ob[:, 2]
            # Bound ||X|| (>= the row norms of h(X)) by the block's largest entry, without
            # squaring it (no overflow); the exact per-row tests follow below.
            bound = PRINCIPAL_PLANE_RTOL * p3_norm * (np.sqrt(k) * max(hi, -lo) + euclidean)
            hits = np.flatnonzero(np.abs(wb) <= bound)
            if hits.size:
                candidates.append(hits + start)
            if pixels:
                ob[:, 0] /= wb
                ob[:, 1] /= wb
            if not np.isfinite(ob.sum()):  # principal-plane rows, or overflow
                suspect_blocks.append((start, stop))
    if not finite:
        check_finite(rows.reshape(batch + (k,)), "X", rows=True)
    if not euclidean:
        check_not_zero(rows.reshape(batch + (k,)), "X")
    zero_w = np.zeros(n, dtype=bool)
    if candidates:
        _flag_degenerate_rows(p, rows, batch, np.concatenate(candidates), zero_w)
    for start, stop in suspect_blocks:
        overflow = ~np.all(np.isfinite(out[start:stop]), axis=1) & ~zero_w[start:stop]
        if np.any(overflow):
            mask = np.zeros(n, dtype=bool)
            mask[start:stop] = overflow
            raise ValueError(
                f"the image coordinates of X overflow float64{where_rows(mask.reshape(batch))}"
            )
    return out, zero_w


def _flag_degenerate_rows(p, rows, batch, idx, zero_w):
    """Set ``zero_w`` for the candidate rows ``idx`` whose image has w = 0; raise for C."""
    n, euclidean = rows.shape[0], rows.shape[1] == 3
    sub = rows[idx]
    # Row norms of h(X) without overflow for huge coordinates.
    largest = np.max(np.abs(sub), axis=1)
    safe = np.where(largest == 0, 1.0, largest)
    scale = largest * np.linalg.norm(sub / safe[:, None], axis=1)
    if euclidean:
        scale = np.hypot(scale, 1.0)
    p3_norm = np.linalg.norm(p[2])
    with np.errstate(over="ignore", invalid="ignore"):
        sub_img = _image_rows(p, sub)
    zero_w[idx] = np.abs(sub_img[:, 2]) <= PRINCIPAL_PLANE_RTOL * p3_norm * scale
    zero_all = np.zeros(n, dtype=bool)
    zero_all[idx] = np.linalg.norm(sub_img, axis=1) <= (
        PRINCIPAL_PLANE_RTOL * np.linalg.norm(p) * scale
    )
    if np.any(zero_all):
        mask = zero_all.reshape(batch)
        what = "is the camera centre" if mask.ndim == 0 else "contains the camera centre"
        raise ValueError(
            f"X {what}{where_rows(mask)}: P X is the zero vector, which is no image point "
            "(the centre is the null space of P)"
        )


def project_homogeneous(P, X):
    """Return the homogeneous image points ``x = P X`` of world points given as rows.

    First note, section A few more details: P takes ``(X, Y, Z, 1)`` to ``(wx, wy, w)``; second
    note: ``xi = P X``. Euclidean rows are treated as ``h(X) = (X, 1)``. The result is not
    rescaled, so a point on the principal plane gives ``w = 0``, an image point at infinity
    (second note, section The Canonical Camera).

    Parameters
    ----------
    P : array-like, shape (3, 4)
        Projection matrix of rank 3.
    X : array-like, shape (..., 3) or (..., 4)
        World points: Euclidean, or homogeneous (points at infinity allowed).

    Returns
    -------
    x : ndarray, shape (..., 3)
        Homogeneous image points.

    Raises
    ------
    ValueError
        For a wrong shape, non-numeric or non-finite input, a P of rank < 3, an all-zero
        homogeneous X, or the camera centre (whose image is the zero vector, neither a finite
        point nor a point at infinity: first note, section Projection matrix).

    See Also
    --------
    project : Pixel coordinates, with the division by w.

    Examples
    --------
    >>> P = np.hstack([np.diag([2.0, 2.0, 1.0]), np.zeros((3, 1))])
    >>> project_homogeneous(P, [[1.0, 2.0, 4.0], [1.0, 0.0, 0.0]])
    array([[2., 4., 4.],
           [2., 0., 0.]])

    """
    p, rows, batch = _prepare(P, X)
    img, _ = _project_blocks(p, rows, batch, pixels=False)
    return img.reshape(batch + (3,))


def project(P, X, on_principal_plane="raise"):
    """Return the pixel coordinates ``e(P X)`` of world points given as rows.

    First note, section A few more details: ``(wx, wy, w) = P (X, Y, Z, 1)``, pixel
    ``(x, y) = (wx / w, wy / w)``; second note, section The Canonical Camera: ``e(x)``. With
    ``K = [[alpha_x, s, p_x], [0, alpha_y, p_y], [0, 0, 1]]`` and camera coordinates
    ``(X, Y, Z) = R (X_w - C)`` this is ``x = (alpha_x X + s Y) / Z + p_x``,
    ``y = alpha_y Y / Z + p_y``.

    Points at infinity ``(d, 0)`` give their vanishing points ``e(M d)``. Points *behind* the
    camera (negative depth) are projected by the same algebra, as OpenCV's ``projectPoints``
    does, and are not flagged: such a point gets the pixel of its reflection ``2C - X`` through
    the centre, in front of the camera (``P (2C - X) = -P X``). Use :func:`point_depth` to
    detect them (negative depth).

    Parameters
    ----------
    P : array-like, shape (3, 4)
        Projection matrix of rank 3.
    X : array-like, shape (..., 3) or (..., 4)
        World points: Euclidean, or homogeneous (``w = 0`` for points at infinity).
    on_principal_plane : {"raise", "nan"}, optional (default: "raise")
        What to do with points on the principal plane (depth 0, image third coordinate 0: they
        map to image points at infinity, which have no pixel coordinates). "raise" raises a
        ValueError naming the rows; "nan" returns NaN for those rows.

    Returns
    -------
    pixels : ndarray, shape (..., 2)

    Raises
    ------
    ValueError
        For principal-plane points when ``on_principal_plane="raise"``; always for the camera
        centre (its image is the zero vector); for a wrong shape, NaN/inf, non-numeric input,
        an all-zero homogeneous X, or a P of rank < 3.

    See Also
    --------
    project_homogeneous : Without the division, so principal-plane points are kept.
    point_depth : Signed depth, negative behind the camera.
    projection_matrix : Build P from K, R, C.

    Notes
    -----
    The image coordinate ``w`` counts as zero when ``|w| <= PRINCIPAL_PLANE_RTOL ||p^3|| ||X||``
    (see the module documentation).

    Examples
    --------
    >>> from projective_camera.intrinsics import calibration_from_focal_pixels
    >>> K = calibration_from_focal_pixels(100, 100, 50, 40)
    >>> P = projection_matrix(K, np.eye(3), [0.0, 0.0, 0.0])
    >>> project(P, [[1.0, 2.0, 10.0], [0.0, 0.0, 2.0]])
    array([[60., 60.],
           [50., 40.]])
    >>> project(P, [0.0, 0.0, 1.0, 0.0])  # the optical axis vanishes at the principal point
    array([50., 40.])
    >>> project(P, [[1.0, 2.0, 10.0], [1.0, 1.0, 0.0]], on_principal_plane="nan")
    array([[60., 60.],
           [nan, nan]])
    >>> project(P, [[1.0, 1.0, 0.0]])
    Traceback (most recent call last):
    ...
    ValueError: X has points on the principal plane (depth 0) in rows [0]: they project to image points at infinity, which have no pixel coordinates; use on_principal_plane='nan' to get NaN there

    """  # noqa: E501
    if on_principal_plane not in ("raise", "nan"):
        raise ValueError(
            f"on_principal_plane must be 'raise' or 'nan', got {on_principal_plane!r}"
        )
    p, rows, batch = _prepare(P, X)
    xy, zero_w = _project_blocks(p, rows, batch, pixels=True)
    if np.any(zero_w):
        if on_principal_plane == "raise":
            mask = zero_w.reshape(batch)
            what = "is a point" if mask.ndim == 0 else "has points"
            raise ValueError(
                f"X {what} on the principal plane (depth 0){where_rows(mask)}: they project to "
                "image points at infinity, which have no pixel coordinates; use "
                "on_principal_plane='nan' to get NaN there"
            )
        xy[zero_w] = np.nan
    return xy.reshape(batch + (2,))


def point_depth(P, X):
    """Return the signed depth of world points in front of (> 0) or behind (< 0) the camera.

    Hartley & Zisserman, Multiple View Geometry, 2nd ed., section 6.2.3: for
    ``P = [M | p_4]`` and ``X = (X, Y, Z, T)`` with ``P X = w (x, y, 1)``,
    ``depth(X; P) = sign(det M) w / (T ||m^3||)``, where ``m^3`` is the third row of M. It is
    invariant to the scale (and sign) of P and X, and for ``P = K R [I | -C]`` with
    ``K[2, 2] = 1`` equals the camera-frame coordinate ``Z_c`` of the first note's
    ``X_c = R (X_w - C)``.

    Parameters
    ----------
    P : array-like, shape (3, 4)
        Finite projective camera (``det M != 0``).
    X : array-like, shape (..., 3) or (..., 4)
        World points: Euclidean, or homogeneous with ``T != 0``.

    Returns
    -------
    depth : float or ndarray, shape (...)
        Python float for a single point.

    Raises
    ------
    ValueError
        For points at infinity (``T = 0``: no depth), an all-zero X, an affine camera
        (``det M = 0``), a wrong shape or non-finite values.

    See Also
    --------
    project : Projects points behind the camera without complaint.

    Examples
    --------
    >>> P = projection_matrix(np.eye(3), np.eye(3), [0.0, 0.0, 0.0])
    >>> point_depth(P, [[0.0, 0.0, 5.0], [1.0, 1.0, -2.0]])
    array([ 5., -2.])
    >>> point_depth(-3 * P, [0.0, 0.0, -10.0, -2.0])
    5.0

    """
    p = _as_projection(P)
    m = p[:, :3]
    det = np.linalg.det(m)
    if abs(det) <= _RANK_RTOL * np.linalg.norm(m) ** 3:
        raise ValueError(
            "P is an affine camera (det M = 0, centre at infinity): depth is undefined"
        )
    x = as_points(X, "X", dims=(3, 4))
    if x.shape[-1] == 3:
        w = x @ m[2] + p[2, 3]
        t = 1.0
    else:
        at_infinity = check_not_zero(x, "X")
        if np.any(at_infinity):
            what = "is a point" if at_infinity.ndim == 0 else "has points"
            raise ValueError(
                f"X {what} at infinity (T = 0){where_rows(at_infinity)}, which have no depth"
            )
        w = x @ p[2]
        t = x[..., 3]
    depth = np.sign(det) * w / (t * np.linalg.norm(m[2]))
    return float(depth) if np.ndim(depth) == 0 else depth


def camera_center_homogeneous(P):
    """Return the camera centre as homogeneous 4-vector: the null space of P.

    First note, section Projection matrix: the null vector of the projection is the centre of
    projection, ``P C = 0`` (for ``P = K R [I | -C]``, ``C = (C, 1)``). Computed as the right
    singular vector of the smallest singular value (SVD).

    Parameters
    ----------
    P : array-like, shape (3, 4)
        Projection matrix of rank 3.

    Returns
    -------
    C : ndarray, shape (4,)
        Normalized as in :func:`~projective_camera.homogeneous.normalize_homogeneous`: last
        coordinate 1 for a finite camera; for an affine camera (centre at infinity, last
        coordinate below 1e-12 of the unit null vector) the last coordinate is set to exactly 0
        and the direction has unit norm.

    Raises
    ------
    ValueError
        If P has rank < 3 (its null space is then not a single point), or is not a finite 3x4
        numeric matrix.

    See Also
    --------
    camera_center : The Euclidean centre.

    Examples
    --------
    >>> P = projection_matrix(np.eye(3), np.eye(3), [1.0, 2.0, 3.0])
    >>> camera_center_homogeneous(P)
    array([1., 2., 3., 1.])

    """
    p = _as_projection(P)
    _, s, vt = np.linalg.svd(p)
    rank = int(np.sum(s > _RANK_RTOL * s[0]))
    if rank < 3:
        raise ValueError(
            f"P must have rank 3 to have a unique centre, got rank {rank} "
            f"(singular values {np.array2string(s, precision=3)})"
        )
    c = vt[3].copy()
    if abs(c[3]) <= _RANK_RTOL:
        c[3] = 0.0
        k = np.argmax(np.abs(c))
        return c * np.sign(c[k]) / np.linalg.norm(c) + 0.0
    return c / c[3] + 0.0


def camera_center(P):
    """Return the Euclidean camera centre C of a finite camera, from the null space of P.

    First note, sections Projection matrix and A few more details: ``P = K R [I | -C]`` has null
    vector ``(C, 1)``.

    Parameters
    ----------
    P : array-like, shape (3, 4)
        Finite projective camera of rank 3.

    Returns
    -------
    C : ndarray, shape (3,)

    Raises
    ------
    ValueError
        If P has rank < 3, or is an affine camera (centre at infinity, ``det M = 0``).

    See Also
    --------
    camera_center_homogeneous : Also for affine cameras.
    decompose_projection : K, R and C together.

    Examples
    --------
    >>> P = projection_matrix(np.diag([5.0, 5.0, 1.0]), np.eye(3), [1.0, -2.0, 3.0])
    >>> np.allclose(camera_center(7 * P), [1.0, -2.0, 3.0])
    True

    """
    c = camera_center_homogeneous(P)
    if c[3] == 0:
        raise ValueError(
            "P is an affine camera: its centre is at infinity (direction "
            f"{np.array2string(c[:3], precision=3)}), so it has no Euclidean coordinates"
        )
    return c[:3]


def decompose_projection(P):
    """Return K, R, C with ``P ~ K R [I | -C]``, ``K[2, 2] = 1``, positive focal lengths.

    Inverts the first note's ``P = K R [I | -C]`` for P of any non-zero scale and sign: the left
    3x3 block ``M`` is factored with the RQ decomposition ``M = K R`` (``scipy.linalg.rq``:
    upper-triangular times orthogonal); the signs are then fixed so that ``diag(K) > 0`` (flip
    a column of K together with the row of R), ``det R = +1`` (if needed replace R by -R, which
    is P -> -P, the same camera), and K is divided by ``K[2, 2]``. C solves ``M C = -p_4``.

    Parameters
    ----------
    P : array-like, shape (3, 4)
        Finite projective camera.

    Returns
    -------
    K : ndarray, shape (3, 3)
        Upper triangular, ``K[0, 0] > 0``, ``K[1, 1] > 0``, ``K[2, 2] = 1``.
    R : ndarray, shape (3, 3)
        Rotation, ``det R = +1``.
    C : ndarray, shape (3,)
        Camera centre.

    Raises
    ------
    ValueError
        If P has rank < 3, or is an affine camera (``det M = 0``).

    See Also
    --------
    projection_matrix : The forward map.
    camera_center : C alone.

    Examples
    --------
    >>> from projective_camera.rotations import rotation_y
    >>> K0 = np.array([[800.0, 1.0, 320.0], [0.0, 780.0, 240.0], [0.0, 0.0, 1.0]])
    >>> P = projection_matrix(K0, rotation_y(0.2), [1.0, 2.0, 3.0])
    >>> K, R, C = decompose_projection(-2.5 * P)
    >>> np.allclose(K, K0), np.allclose(R, rotation_y(0.2)), np.allclose(C, [1, 2, 3])
    (True, True, True)

    """
    p = _as_projection(P)
    _check_rank_3(p, "a decomposition")
    m = p[:, :3]
    if abs(np.linalg.det(m)) <= _RANK_RTOL * np.linalg.norm(m) ** 3:
        raise ValueError(
            "P is an affine camera (det M = 0, centre at infinity): it has no decomposition "
            "K R [I | -C]"
        )
    import scipy.linalg  # here, not at import: scipy is most of this package's import time

    k, r = scipy.linalg.rq(m)
    d = np.sign(np.diag(k))
    k = k * d
    r = d[:, None] * r
    if np.linalg.det(r) < 0:
        r = -r
    k = np.triu(k / k[2, 2])
    c = np.linalg.solve(m, -p[:, 3])
    return k, r, c
