"""Homogeneous coordinates: the notes' maps h and e, points at infinity, projective equality.

Points are rows: Euclidean points have shape ``(..., n)``, their homogeneous coordinates shape
``(..., n + 1)``; a last coordinate ``w = 0`` marks a point at infinity. The all-zero vector is
never a valid vector of homogeneous coordinates (second note, section Homogeneous Coordinates),
so every function here raises ``ValueError`` when it meets one.
"""

from __future__ import annotations

import numpy as np

from ._validation import as_points, check_not_zero, where_rows

__all__ = [
    "to_homogeneous",
    "from_homogeneous",
    "is_at_infinity",
    "projectively_equal",
    "normalize_homogeneous",
]


def _unit_rows(x: np.ndarray) -> np.ndarray:
    """Scale non-zero rows to unit norm without underflow for subnormal entries."""
    # Dividing by the largest magnitude first keeps the norm away from underflow and overflow.
    x = x / np.max(np.abs(x), axis=-1, keepdims=True)
    return x / np.linalg.norm(x, axis=-1, keepdims=True)


def to_homogeneous(points):
    """Append a last coordinate 1 to Euclidean points (the second note's h).

    Second note, section The Canonical Camera: ``h(x) = [x; 1]``; first note: a point
    ``(X, Y, Z)`` is written ``(X, Y, Z, 1)``.

    Parameters
    ----------
    points : array-like, shape (..., n)
        Euclidean points as rows, for example shape (N, 2) in the plane or (N, 3) in space.

    Returns
    -------
    homogeneous : ndarray, shape (..., n + 1)
        The same points with ``w = 1``.

    Raises
    ------
    ValueError
        If ``points`` is not numeric, has no last axis, or holds NaN or inf.

    See Also
    --------
    from_homogeneous : The inverse map e.

    Examples
    --------
    >>> to_homogeneous([2.0, 3.0])
    array([2., 3., 1.])
    >>> to_homogeneous([[1, 2, 3], [4, 5, 6]])
    array([[1., 2., 3., 1.],
           [4., 5., 6., 1.]])

    """
    x = as_points(points, "points")
    out = np.empty(x.shape[:-1] + (x.shape[-1] + 1,))
    out[..., :-1] = x
    out[..., -1] = 1.0
    return out


def from_homogeneous(points):
    """Divide by the last coordinate and drop it (the second note's e).

    Second note, section Homogeneous Coordinates: ``e(x) = [x_1 / x_3, x_2 / x_3]`` in the plane
    and ``e(X) = [X_1 / X_4, X_2 / X_4, X_3 / X_4]`` in space.

    Parameters
    ----------
    points : array-like, shape (..., n + 1)
        Homogeneous coordinates as rows, n + 1 >= 2.

    Returns
    -------
    euclidean : ndarray, shape (..., n)
        The Euclidean points.

    Raises
    ------
    ValueError
        For a point at infinity (``w = 0``: e is undefined there, the second note), for the
        all-zero vector, for NaN or inf, for non-numeric input, for a last axis shorter than 2.
        Batch messages list the offending row indices.

    See Also
    --------
    to_homogeneous : The map h.
    is_at_infinity : Test for ``w = 0`` before calling this function.
    normalize_homogeneous : Scale to ``w = 1`` but keep points at infinity.

    Examples
    --------
    >>> from_homogeneous([4.0, 6.0, 2.0])
    array([2., 3.])
    >>> from_homogeneous([[2, 4, 6, 2], [-1, -1, -1, -1]])
    array([[1., 2., 3.],
           [1., 1., 1.]])
    >>> from_homogeneous([[1, 2, 1], [1, 0, 0]])
    Traceback (most recent call last):
    ...
    ValueError: points has points at infinity (w = 0) in rows [1], which have no Euclidean coordinates

    """  # noqa: E501
    x = as_points(points, "points", min_dim=2)
    at_infinity = check_not_zero(x, "points")
    if np.any(at_infinity):
        what = "is a point at infinity" if at_infinity.ndim == 0 else "has points at infinity"
        raise ValueError(
            f"points {what} (w = 0){where_rows(at_infinity)}, which have no Euclidean "
            "coordinates"
        )
    with np.errstate(over="ignore"):
        out = x[..., :-1] / x[..., -1:]
    overflow = ~np.all(np.isfinite(out), axis=-1)
    if np.any(overflow):
        raise ValueError(
            f"points are too close to infinity (|w| tiny){where_rows(overflow)}: dividing by w "
            "overflows"
        )
    return out


def is_at_infinity(points, atol=0.0):
    """Tell which homogeneous points are at infinity (last coordinate ``w = 0``).

    First note, section Points at infinity: ``(X, Y, Z, 0)`` is the point at infinity in
    direction ``(X, Y, Z)``; second note: ``[a, b, 0]`` with ``(a, b) != (0, 0)``.

    Parameters
    ----------
    points : array-like, shape (..., n + 1)
        Homogeneous coordinates as rows.
    atol : float, optional (default: 0.0)
        A point counts as at infinity when ``|w| <= atol * ||points||`` (row norm). The default
        asks for an exact zero.

    Returns
    -------
    at_infinity : bool or ndarray of bool, shape (...)
        A Python bool for a single point, an array for a batch.

    Raises
    ------
    ValueError
        For the all-zero vector (neither finite nor at infinity), NaN/inf or a wrong shape.

    See Also
    --------
    from_homogeneous : Raises for the points this function flags.

    Examples
    --------
    >>> is_at_infinity([1.0, 2.0, 0.0])
    True
    >>> is_at_infinity([[1, 2, 3, 1], [1, 0, 0, 0]])
    array([False,  True])

    """
    x = as_points(points, "points", min_dim=2)
    exact = check_not_zero(x, "points")
    if atol:
        result = np.abs(x[..., -1]) <= atol * np.linalg.norm(x, axis=-1)
    else:
        result = exact
    return bool(result) if result.ndim == 0 else result


def projectively_equal(a, b, rtol=1e-9, atol=1e-12, axis=None):
    """Tell whether ``a ~ b``: ``a = alpha b`` for some ``alpha != 0`` (sign included).

    Second note, section Projection Equations in Homogeneous Coordinates:
    ``X ~ Y <=> X = alpha Y for some alpha != 0``.

    Both arguments are scaled to unit norm and the sign of ``b`` is aligned with ``a`` before an
    elementwise ``np.allclose``-style comparison, so ``rtol`` and ``atol`` are relative to the
    size of the arrays and ``x ~ -x`` holds.

    Parameters
    ----------
    a, b : array-like, same shape
        Vectors or matrices (for example two 3x4 projection matrices).
    rtol : float, optional (default: 1e-9)
        Relative tolerance on the unit-normalized entries.
    atol : float, optional (default: 1e-12)
        Absolute tolerance on the unit-normalized entries.
    axis : None or int, optional (default: None)
        None compares the whole arrays as single projective objects (one scale factor) and
        returns a Python bool: use it for a vector or a matrix. An int names the axis that holds
        the coordinates of a batch of vectors (``axis=-1`` for row points of shape (N, n)); each
        vector gets its own scale factor and the result is a bool array without that axis.

    Returns
    -------
    equal : bool or ndarray of bool
        Python bool when ``axis`` is None, else shape ``a.shape`` without ``axis``.

    Raises
    ------
    ValueError
        If the shapes differ, an input is non-numeric or non-finite, or either side is (or, for
        a batch, contains) the all-zero vector, which represents no projective point.

    See Also
    --------
    normalize_homogeneous : A canonical representative of each class.

    Examples
    --------
    >>> projectively_equal([1, 2, 3], [-2, -4, -6])
    True
    >>> projectively_equal([1, 2, 3], [1, 2, 4])
    False
    >>> P = np.arange(12.0).reshape(3, 4) + 1
    >>> projectively_equal(P, 3.7 * P)
    True
    >>> projectively_equal([[1, 0, 1], [2, 2, 1]], [[3, 0, 3], [2, 2, 2]], axis=-1)
    array([ True, False])

    """
    x = as_points(a, "a") if np.ndim(a) else as_points(np.atleast_1d(a), "a")
    y = as_points(b, "b") if np.ndim(b) else as_points(np.atleast_1d(b), "b")
    if x.shape != y.shape:
        raise ValueError(f"a and b must have the same shape, got {x.shape} and {y.shape}")
    if axis is None:
        x, y = x.reshape(-1), y.reshape(-1)
    else:
        x, y = np.moveaxis(x, axis, -1), np.moveaxis(y, axis, -1)
    check_not_zero(x, "a")
    check_not_zero(y, "b")
    xn, yn = _unit_rows(x), _unit_rows(y)
    sign = np.where(np.sum(xn * yn, axis=-1, keepdims=True) < 0, -1.0, 1.0)
    yn = sign * yn
    close = np.all(np.abs(xn - yn) <= atol + rtol * np.abs(yn), axis=-1)
    return bool(close) if close.ndim == 0 else close


def normalize_homogeneous(points):
    """Return a canonical representative of each homogeneous point.

    Finite points are divided by their last coordinate (so ``w = 1``, first note:
    ``(wX, wY, wZ, w) -> (X, Y, Z, 1)``); points at infinity are scaled to unit norm with their
    largest-magnitude coordinate positive, since they have a direction but no length (first
    note, section Points at infinity).

    Parameters
    ----------
    points : array-like, shape (..., n + 1)
        Homogeneous coordinates as rows.

    Returns
    -------
    normalized : ndarray, shape (..., n + 1)
        Projectively equal to the input, row by row.

    Raises
    ------
    ValueError
        For the all-zero vector, NaN/inf, non-numeric input or a last axis shorter than 2.

    See Also
    --------
    from_homogeneous : Drop the last coordinate as well (finite points only).
    projectively_equal : Compare up to scale without normalizing.

    Examples
    --------
    >>> normalize_homogeneous([[2, 4, 2], [0, -3, 0]])
    array([[1., 2., 1.],
           [0., 1., 0.]])

    """
    x = as_points(points, "points", min_dim=2)
    at_infinity = check_not_zero(x, "points")
    w = x[..., -1:]
    safe_w = np.where(w == 0, 1.0, w)
    with np.errstate(over="ignore"):
        finite = x / safe_w
    overflow = ~np.all(np.isfinite(finite), axis=-1)
    if np.any(overflow):
        raise ValueError(
            f"points are too close to infinity (|w| tiny){where_rows(overflow)}: dividing by w "
            "overflows"
        )
    idx = np.argmax(np.abs(x), axis=-1)[..., None]
    largest = np.take_along_axis(x, idx, axis=-1)
    direction = np.sign(largest) * _unit_rows(x)
    # Adding 0.0 turns the -0.0 that sign flips leave behind into 0.0.
    return np.where(at_infinity[..., None], direction, finite) + 0.0
