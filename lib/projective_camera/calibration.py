"""Calibrating a camera from 3D-2D correspondences: the normalised DLT and its RQ step.

Each correspondence ``X <-> xi`` between a world point and its pixel gives two linear
equations in the twelve entries of P (the rows of ``h(xi) x (P h(X)) = 0``); six or more
points in general position (not all on a plane) determine P up to scale, and with noisy
pixels the least-squares solution of ``A p = 0`` with ``|p| = 1`` is the right singular vector
of A for its smallest singular value: the null-space lesson of the rank-3 chapter.

The entries of A mix pixel coordinates of ~10^3 with products of ~10^6 and ones, which makes
the least-squares solution depend on where the origin and the units happen to be. Hartley's
normalisation fixes that: move each point set so that its centroid is at the origin and scale
it so that the mean distance from there is ``sqrt(2)`` (pixels) or ``sqrt(3)`` (world
points), solve for ``P~`` in those coordinates and undo the change, ``P = T^{-1} P~ U``.

The calibration is then ``decompose_projection(P)`` (RQ of the left 3x3 block with the signs
fixed so that K has a positive diagonal and ``det R = +1``), and its quality the
*reprojection error*: the distance in pixels between each observed pixel and the projection of
its world point.
"""

from __future__ import annotations

import numpy as np

from ._validation import as_matrix, as_points
from .camera import _as_projection, decompose_projection

__all__ = [
    "calibrate_camera",
    "dlt_projection",
    "dlt_system",
    "normalization_matrix",
    "normalize_points",
    "reprojection_errors",
    "rms_reprojection_error",
    "rq_decomposition",
]

#: Fewest correspondences the DLT accepts: 11 unknowns, two equations per point.
MIN_CORRESPONDENCES = 6


def normalization_matrix(points):
    """Return Hartley's normalising similarity T of a set of points (rows).

    ``T = [[s I, -s c], [0, 1]]`` with ``c`` the centroid and ``s`` chosen so that the mean
    distance of ``T`` applied to the points from the origin is ``sqrt(n)`` (``sqrt(2)`` for
    pixels, ``sqrt(3)`` for world points): every coordinate is then of order 1.

    Parameters
    ----------
    points : array-like, shape (N, n)
        Euclidean points, ``n`` = 2 or 3, at least two of them distinct.

    Returns
    -------
    T : ndarray, shape (n + 1, n + 1)

    Raises
    ------
    ValueError
        For a wrong shape, NaN/inf, or points that all coincide (no scale exists).

    Examples
    --------
    >>> T = normalization_matrix([[0.0, 0.0], [2.0, 0.0]])
    >>> T.round(6) + 0.0  # + 0.0 turns -0.0 into 0.0
    array([[ 1.414214,  0.      , -1.414214],
           [ 0.      ,  1.414214,  0.      ],
           [ 0.      ,  0.      ,  1.      ]])

    """
    x = as_points(points, "points", dims=(2, 3))
    if x.ndim != 2:
        raise ValueError(f"points must have shape (N, 2) or (N, 3), got {x.shape}")
    n = x.shape[1]
    c = x.mean(axis=0)
    mean_distance = np.linalg.norm(x - c, axis=1).mean()
    if not mean_distance > 0:
        raise ValueError("points all coincide: they have no normalising scale")
    s = np.sqrt(n) / mean_distance
    T = np.eye(n + 1)
    T[:n, :n] *= s
    T[:n, n] = -s * c
    return T


def normalize_points(points):
    """Return the normalised points and their normalising similarity T.

    Parameters
    ----------
    points : array-like, shape (N, n)
        Euclidean points, ``n`` = 2 or 3.

    Returns
    -------
    normalized : ndarray, shape (N, n)
        ``e(T h(x))``: centroid 0, mean distance from it ``sqrt(n)``.
    T : ndarray, shape (n + 1, n + 1)
        From :func:`normalization_matrix`.

    Examples
    --------
    >>> y, T = normalize_points([[1.0, 1.0, 1.0], [3.0, 1.0, 1.0]])
    >>> y.round(6)
    array([[-1.732051,  0.      ,  0.      ],
           [ 1.732051,  0.      ,  0.      ]])

    """
    T = normalization_matrix(points)
    x = np.asarray(points, dtype=float)
    n = x.shape[1]
    return x * T[0, 0] + T[:n, n], T


def dlt_system(X, pixels):
    """Return the DLT's 2N x 12 matrix A, with ``A p = 0`` for the camera's rows p stacked.

    Each correspondence gives two rows, ``[h(X)^T, 0, -x h(X)^T]`` and
    ``[0, h(X)^T, -y h(X)^T]``: the second and (minus) the first coordinate of
    ``h(xi) x P h(X)``, whose third coordinate is a combination of these two
    (``derivations.beyond.dlt_equations``). The rows of all first equations come first.

    Parameters
    ----------
    X : array-like, shape (N, 3)
        World points.
    pixels : array-like, shape (N, 2)
        Their pixels.

    Returns
    -------
    A : ndarray, shape (2N, 12)

    Raises
    ------
    ValueError
        For mismatched shapes or NaN/inf.

    Examples
    --------
    >>> from projective_camera import projection_matrix, project
    >>> P = projection_matrix(np.diag([800.0, 800.0, 1.0]), np.eye(3), [0.0, 0.0, -5.0])
    >>> X = np.array([[0.0, 0.0, 0.0], [1.0, 2.0, 3.0]])
    >>> A = dlt_system(X, project(P, X))
    >>> A.shape, np.allclose(A @ P.ravel(), 0.0)
    ((4, 12), True)

    """
    Xw = as_points(X, "X", dims=(3,))
    xi = as_points(pixels, "pixels", dims=(2,))
    if Xw.ndim != 2 or xi.ndim != 2 or len(Xw) != len(xi):
        raise ValueError(f"X and pixels must have shapes (N, 3) and (N, 2) with the same N, "
                         f"got {Xw.shape} and {xi.shape}")
    return _dlt_system(Xw, xi)


def _dlt_system(X: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Return the 2N x 12 matrix A of ``A vec(P) = 0`` (P's rows stacked), unchecked."""
    Xh = np.hstack([X, np.ones((len(X), 1))])
    zero = np.zeros_like(Xh)
    upper = np.hstack([Xh, zero, -x[:, :1] * Xh])   # p1 X - x p3 X = 0
    lower = np.hstack([zero, Xh, -x[:, 1:] * Xh])   # p2 X - y p3 X = 0
    return np.vstack([upper, lower])


def dlt_projection(X, pixels, normalize=True):
    """Estimate the camera P from world points and their pixels by the (normalised) DLT.

    Parameters
    ----------
    X : array-like, shape (N, 3)
        World points, ``N >= 6``, not all on one plane.
    pixels : array-like, shape (N, 2)
        Their observed pixels.
    normalize : bool, optional (default: True)
        Apply Hartley's normalisation to both point sets first (``False``: the plain DLT,
        kept to show what normalisation buys).

    Returns
    -------
    P : ndarray, shape (3, 4)
        Scaled to unit Frobenius norm, with the sign that puts the points in front of the
        camera (the third coordinate of ``P h(X)`` positive for most points; for a finite
        camera that is ``det P[:, :3] > 0`` up to the points' own side).

    Raises
    ------
    ValueError
        For fewer than six correspondences, mismatched shapes, NaN/inf, or a degenerate
        configuration (coplanar or collinear world points: the null space is not 1-D).

    See Also
    --------
    calibrate_camera : The DLT followed by ``decompose_projection``.

    Examples
    --------
    >>> from projective_camera import projection_matrix, project, projectively_equal
    >>> K = np.array([[800.0, 0.0, 320.0], [0.0, 800.0, 240.0], [0.0, 0.0, 1.0]])
    >>> P0 = projection_matrix(K, np.eye(3), [0.0, 0.0, -5.0])
    >>> X = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], float)
    >>> projectively_equal(dlt_projection(X, project(P0, X)), P0)
    True

    """
    Xw = as_points(X, "X", dims=(3,))
    xi = as_points(pixels, "pixels", dims=(2,))
    if Xw.ndim != 2 or xi.ndim != 2 or len(Xw) != len(xi):
        raise ValueError(f"X and pixels must have shapes (N, 3) and (N, 2) with the same N, "
                         f"got {Xw.shape} and {xi.shape}")
    if len(Xw) < MIN_CORRESPONDENCES:
        raise ValueError(f"the DLT needs at least {MIN_CORRESPONDENCES} correspondences, "
                         f"got {len(Xw)}")
    if normalize:
        Xn, U = normalize_points(Xw)
        xn, T = normalize_points(xi)
    else:
        Xn, xn, U, T = Xw, xi, np.eye(4), np.eye(3)
    A = _dlt_system(Xn, xn)
    _, s, vt = np.linalg.svd(A)
    # Judged in normalised coordinates only: without them the ratio reflects the units too.
    if normalize and s[-2] <= 1e-9 * s[0]:
        raise ValueError("the correspondences do not determine P (the null space of the DLT "
                         "system is not one-dimensional): are the world points coplanar?")
    P = np.linalg.solve(T, vt[-1].reshape(3, 4)) @ U
    P /= np.linalg.norm(P)
    w = np.hstack([Xw, np.ones((len(Xw), 1))]) @ P[2]
    return -P if np.sum(np.sign(w)) < 0 else P


def reprojection_errors(P, X, pixels):
    """Return the distance in pixels between each observed pixel and the projection of X.

    Parameters
    ----------
    P : array-like, shape (3, 4)
        Camera.
    X : array-like, shape (N, 3)
        World points (none on the principal plane).
    pixels : array-like, shape (N, 2)
        Observed pixels.

    Returns
    -------
    errors : ndarray, shape (N,)
        ``|e(P h(X_i)) - xi_i|``.

    Raises
    ------
    ValueError
        For mismatched shapes or a point that projects to infinity.

    Examples
    --------
    >>> P = np.hstack([np.eye(3), np.zeros((3, 1))])
    >>> reprojection_errors(P, [[2.0, 4.0, 2.0]], [[4.0, 6.0]])
    array([5.])

    """
    from .camera import project

    p = _as_projection(P)
    Xw = as_points(X, "X", dims=(3,))
    xi = as_points(pixels, "pixels", dims=(2,))
    if Xw.ndim != 2 or xi.shape != (len(Xw), 2):
        raise ValueError(f"X and pixels must have shapes (N, 3) and (N, 2) with the same N, "
                         f"got {Xw.shape} and {xi.shape}")
    return np.linalg.norm(project(p, Xw) - xi, axis=1)


def rms_reprojection_error(P, X, pixels):
    """Return the root-mean-square reprojection error in pixels (one number).

    Examples
    --------
    >>> P = np.hstack([np.eye(3), np.zeros((3, 1))])
    >>> float(rms_reprojection_error(P, [[0.0, 0.0, 1.0], [0.0, 0.0, 2.0]], [[3.0, 4.0],
    ...                                                                       [0.0, 0.0]]))
    3.5355339059327378

    """
    return float(np.sqrt(np.mean(reprojection_errors(P, X, pixels) ** 2)))


def rq_decomposition(M):
    """Return ``K, Q`` with ``M = K Q``, K upper triangular (positive diagonal), Q orthogonal.

    The RQ decomposition (``scipy.linalg.rq``) is unique once the signs are fixed: flipping
    the sign of column i of K and of row i of Q leaves the product unchanged, so
    ``D = diag(sign(diag K))`` gives ``M = (K D)(D Q)``. ``det Q`` is then the sign of
    ``det M``: a camera needs ``det Q = +1``, which :func:`decompose_projection` obtains by
    replacing P by -P (the same camera).

    Parameters
    ----------
    M : array-like, shape (3, 3)
        Invertible matrix (for a camera, the left block of P).

    Returns
    -------
    K : ndarray, shape (3, 3)
        Upper triangular, positive diagonal (not normalised: ``K[2, 2]`` is whatever M gives).
    Q : ndarray, shape (3, 3)
        Orthogonal, ``det Q = sign(det M)``.

    Raises
    ------
    ValueError
        If M is singular.

    Examples
    --------
    >>> K, Q = rq_decomposition(-2.0 * np.eye(3))
    >>> np.diag(K), np.linalg.det(Q).round(12)
    (array([2., 2., 2.]), np.float64(-1.0))

    """
    m = as_matrix(M, "M", (3, 3))
    if abs(np.linalg.det(m)) <= 1e-12 * max(np.linalg.norm(m), 1e-300) ** 3:
        raise ValueError("M must be invertible for a unique RQ decomposition, got a singular "
                         "matrix")
    import scipy.linalg  # here, not at import: scipy is most of this package's import time

    k, q = scipy.linalg.rq(m)
    d = np.sign(np.diag(k))
    return np.triu(k * d), d[:, None] * q


def calibrate_camera(X, pixels):
    """Return ``K, R, C`` of the camera that took ``pixels`` of the world points ``X``.

    The normalised DLT (:func:`dlt_projection`) followed by
    :func:`~projective_camera.camera.decompose_projection`.

    Parameters
    ----------
    X : array-like, shape (N, 3)
        World points, ``N >= 6``, not coplanar.
    pixels : array-like, shape (N, 2)
        Their observed pixels.

    Returns
    -------
    K : ndarray, shape (3, 3)
        ``K[2, 2] = 1``, positive diagonal.
    R : ndarray, shape (3, 3)
        Rotation, ``det R = +1``.
    C : ndarray, shape (3,)
        Camera centre.

    Examples
    --------
    >>> from projective_camera import projection_matrix, project
    >>> K0 = np.array([[800.0, 0.0, 320.0], [0.0, 790.0, 240.0], [0.0, 0.0, 1.0]])
    >>> X = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], float)
    >>> K, R, C = calibrate_camera(X, project(projection_matrix(K0, np.eye(3), [0, 0, -5]), X))
    >>> np.allclose(K, K0), np.allclose(R, np.eye(3)), np.allclose(C, [0, 0, -5])
    (True, True, True)

    """
    return decompose_projection(dlt_projection(X, pixels))
