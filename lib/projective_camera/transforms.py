"""Homogeneous transformation matrices in 2D (3x3) and 3D (4x4), their composition and use.

First note, section Introduction to Homogeneous coordinates: translations, rotations, scalings
(and, in 2D, shears) all become matrix multiplications once points get a last coordinate 1.
Points are rows, so a matrix ``M`` acts on a batch ``X`` of shape (N, n + 1) as ``X @ M.T``.
"""

from __future__ import annotations

import numpy as np

from ._validation import (
    as_angles,
    as_float_array,
    as_points,
    as_square_matrices,
    check_finite,
    check_not_zero,
    where_rows,
)

__all__ = [
    "translation_matrix",
    "scaling_matrix",
    "shear_matrix_2d",
    "shear_matrix_3d",
    "rotation_matrix_2d",
    "homogeneous_from_linear",
    "compose",
    "apply_transform",
]


def _vector_2_or_3(x, name: str) -> np.ndarray:
    a = as_float_array(x, name)
    if a.ndim < 1 or a.shape[-1] not in (2, 3):
        raise ValueError(f"{name} must have shape (2,) or (3,), got {a.shape}")
    check_finite(a, name, rows=True)
    return a


def translation_matrix(t):
    """Return the homogeneous translation by t.

    First note, section Introduction to Homogeneous coordinates: ``[I t; 0 1]`` maps
    ``(X, Y, Z, 1)`` to ``(X + t_x, Y + t_y, Z + t_z, 1)``; section Homogenous coordinates in 2D
    for the 3x3 version.

    Parameters
    ----------
    t : array-like, shape (..., 2) or (..., 3)
        Translation vector(s).

    Returns
    -------
    T : ndarray, shape (..., 3, 3) or (..., 4, 4)
        3x3 for a 2D translation, 4x4 for a 3D one.

    See Also
    --------
    apply_transform : Apply T to row points.
    projective_camera.extrinsics.extrinsic_factors : The factor ``[I -C; 0 1]``.

    Examples
    --------
    >>> translation_matrix([1.0, 2.0])
    array([[1., 0., 1.],
           [0., 1., 2.],
           [0., 0., 1.]])
    >>> apply_transform(translation_matrix([1, 2, 3]), [0.0, 0.0, 0.0, 1.0])
    array([1., 2., 3., 1.])

    """
    a = _vector_2_or_3(t, "t")
    n = a.shape[-1]
    out = np.zeros(a.shape[:-1] + (n + 1, n + 1))
    out[...] = np.eye(n + 1)
    out[..., :n, n] = a
    return out


def scaling_matrix(factors):
    """Return the homogeneous scaling by the given per-axis factors.

    First note, section Introduction to Homogeneous coordinates:
    ``diag(sigma_X, sigma_Y, sigma_Z, 1)``; section Homogenous coordinates in 2D:
    ``diag(sigma_x, sigma_y, 1)``.

    Parameters
    ----------
    factors : array-like, shape (..., 2) or (..., 3)
        Non-zero scale factors (negative ones mirror the axis).

    Returns
    -------
    S : ndarray, shape (..., 3, 3) or (..., 4, 4)

    Raises
    ------
    ValueError
        If a factor is zero (the matrix would not be invertible) or not finite.

    See Also
    --------
    projective_camera.intrinsics.pixel_scaling_matrix : The scaling by ``m_x, m_y``.

    Examples
    --------
    >>> scaling_matrix([2, 3])
    array([[2., 0., 0.],
           [0., 3., 0.],
           [0., 0., 1.]])

    """
    a = _vector_2_or_3(factors, "factors")
    if np.any(a == 0):
        raise ValueError(f"factors must be non-zero, got {a.tolist()}")
    n = a.shape[-1]
    out = np.zeros(a.shape[:-1] + (n + 1, n + 1))
    idx = np.arange(n)
    out[..., idx, idx] = a
    out[..., n, n] = 1.0
    return out


def shear_matrix_2d(s):
    """Return the 2D homogeneous shear ``x -> x + s y``.

    First note, section Homogenous coordinates in 2D ("not mentioned in class"):
    ``[[1, s, 0], [0, 1, 0], [0, 0, 1]]``.

    Parameters
    ----------
    s : float
        Shear factor.

    Returns
    -------
    H : ndarray, shape (3, 3)

    See Also
    --------
    shear_matrix_3d : The 3D generalization.

    Examples
    --------
    >>> apply_transform(shear_matrix_2d(0.5), [[2.0, 4.0]])
    array([[4., 4.]])

    """
    a = as_angles(s, "s")
    if a.shape != ():
        raise ValueError(f"s must be a scalar, got shape {a.shape}")
    out = np.eye(3)
    out[0, 1] = float(a)
    return out


def shear_matrix_3d(xy=0.0, xz=0.0, yx=0.0, yz=0.0, zx=0.0, zy=0.0):
    """Return the 3D homogeneous shear ``x += xy y + xz z``, ``y += yx x + yz z``, ...

    The 3D analogue of the first note's 2D shear ``[1 s 0; 0 1 0; 0 0 1]``: the linear part is
    ``[[1, xy, xz], [yx, 1, yz], [zx, zy, 1]]``; a keyword names which coordinate changes
    (first letter) in proportion to which (second letter).

    Parameters
    ----------
    xy, xz, yx, yz, zx, zy : float, optional (default: 0.0)
        Shear factors.

    Returns
    -------
    H : ndarray, shape (4, 4)

    See Also
    --------
    shear_matrix_2d : The first note's 2D shear.

    Examples
    --------
    >>> apply_transform(shear_matrix_3d(xz=2.0), [[0.0, 0.0, 1.0]])
    array([[2., 0., 1.]])

    """
    vals = as_angles([xy, xz, yx, yz, zx, zy], "shear factors")
    out = np.eye(4)
    out[0, 1], out[0, 2], out[1, 0], out[1, 2], out[2, 0], out[2, 1] = vals
    return out


def rotation_matrix_2d(theta):
    """Return the 2D homogeneous rotation by ``theta`` (counter-clockwise, active).

    First note, section Homogenous coordinates in 2D:
    ``[[cos, -sin, 0], [sin, cos, 0], [0, 0, 1]]``.

    Parameters
    ----------
    theta : float or array-like, shape (...)
        Angle(s) in radians.

    Returns
    -------
    R : ndarray, shape (..., 3, 3)

    See Also
    --------
    projective_camera.rotations.rotation_z : The same rotation acting in 3D.

    Examples
    --------
    >>> np.round(apply_transform(rotation_matrix_2d(np.pi / 2), [1.0, 0.0]), 12)
    array([0., 1.])

    """
    t = as_angles(theta, "theta")
    c, s = np.cos(t), np.sin(t)
    out = np.zeros(t.shape + (3, 3))
    out[..., 0, 0] = c
    out[..., 0, 1] = -s
    out[..., 1, 0] = s
    out[..., 1, 1] = c
    out[..., 2, 2] = 1.0
    return out


def homogeneous_from_linear(A):
    """Embed an n x n linear map in an (n + 1) x (n + 1) homogeneous matrix ``[A 0; 0 1]``.

    First note: "Rotations matrices go into the upper-left 3x3 corner of the 4x4 matrix ...
    nothing interesting happens in the fourth row or column."

    Parameters
    ----------
    A : array-like, shape (..., n, n)
        Linear map(s), for example a rotation.

    Returns
    -------
    M : ndarray, shape (..., n + 1, n + 1)

    See Also
    --------
    projective_camera.rotations.rotation_from_axes : A typical A.

    Examples
    --------
    >>> homogeneous_from_linear([[0, -1], [1, 0]])
    array([[ 0., -1.,  0.],
           [ 1.,  0.,  0.],
           [ 0.,  0.,  1.]])

    """
    a = as_square_matrices(A, "A")
    n = a.shape[-1]
    out = np.zeros(a.shape[:-2] + (n + 1, n + 1))
    out[..., :n, :n] = a
    out[..., n, n] = 1.0
    return out


def compose(*matrices):
    """Return the product ``m0 @ m1 @ ...``: the *last* matrix is applied first.

    First note, section Camera extrinsic parameters: ``[R -RC; 0 1] = [R 0; 0 1] [I -C; 0 1]``,
    i.e. ``compose(rotation, translation)`` translates first, then rotates.

    Parameters
    ----------
    *matrices : array-like, shape (n, n) each
        At least one square matrix, all of the same size.

    Returns
    -------
    M : ndarray, shape (n, n)

    Raises
    ------
    ValueError
        With no matrix, or matrices of different sizes.

    See Also
    --------
    apply_transform : Apply the result to points.

    Examples
    --------
    >>> M = compose(scaling_matrix([2, 2]), translation_matrix([1, 0]))
    >>> apply_transform(M, [0.0, 0.0])
    array([2., 0.])

    """
    if not matrices:
        raise ValueError("compose needs at least one matrix, got none")
    mats = [as_square_matrices(m, f"matrices[{i}]") for i, m in enumerate(matrices)]
    shapes = {m.shape[-2:] for m in mats}
    if len(shapes) != 1:
        raise ValueError(
            f"matrices must all have the same size, got {[m.shape for m in mats]}"
        )
    out = mats[0]
    for m in mats[1:]:
        out = out @ m
    return out


def apply_transform(M, points):
    """Apply an (n + 1) x (n + 1) homogeneous matrix to row points.

    First note: ``M (wX) = w (M X)``, so any representative of a homogeneous point may be
    transformed. Rows ``X`` are transformed as ``X @ M.T`` (the column form ``M X`` per row).

    Parameters
    ----------
    M : array-like, shape (n + 1, n + 1)
        Homogeneous transformation (3x3 in 2D, 4x4 in 3D).
    points : array-like, shape (..., n) or (..., n + 1)
        Euclidean points (last axis n) or homogeneous points (last axis n + 1, w = 0 allowed).

    Returns
    -------
    transformed : ndarray, same shape as ``points``
        Euclidean input gives Euclidean output (divided by the new w, which is 1 for affine M);
        homogeneous input gives homogeneous output, not rescaled, so points at infinity stay at
        infinity under rotations, translations and scalings (first note, Points at infinity).

    Raises
    ------
    ValueError
        For a wrong shape, NaN/inf, an all-zero homogeneous point, or a Euclidean point that a
        projective M sends to infinity.

    See Also
    --------
    compose : Build M from factors.

    Examples
    --------
    >>> T = translation_matrix([1.0, 2.0, 3.0])
    >>> apply_transform(T, [[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]])
    array([[1., 2., 3.],
           [2., 3., 4.]])
    >>> apply_transform(T, [1.0, 0.0, 0.0, 0.0])  # a direction ignores translation
    array([1., 0., 0., 0.])

    """
    m = as_square_matrices(M, "M")
    if m.ndim != 2 or m.shape[0] < 2:
        raise ValueError(f"M must have shape (n + 1, n + 1) with n >= 1, got {m.shape}")
    n = m.shape[0] - 1
    x = as_points(points, "points", dims=(n, n + 1))
    if x.shape[-1] == n + 1:
        check_not_zero(x, "points")
        out = x @ m.T
        zero = ~np.any(out != 0, axis=-1)
        if np.any(zero):
            # Only a singular M can do this; the zero vector is no homogeneous point.
            raise ValueError(
                f"M maps points to the all-zero vector{where_rows(zero)}, which is not a valid "
                "vector of homogeneous coordinates"
            )
        return out
    out = x @ m[:n, :n].T + m[:n, n]
    bottom = m[n]
    if np.array_equal(bottom, np.eye(n + 1)[n]):
        return out
    w = x @ bottom[:n] + bottom[n]
    if np.any(w == 0):
        raise ValueError(
            f"M sends points to infinity (w = 0){where_rows(w == 0)}; pass homogeneous points "
            "to keep them"
        )
    return out / w[..., None]
