"""Canonical image coordinates: pixels with the calibration K undone.

Second note, section The Canonical Camera: ``xi ~ K x`` with ``K = K_s K_f``, so the canonical
coordinates are ``x ~ K^{-1} xi``. They are the image coordinates of a camera with focal
distance 1 measured from the principal point, and -- the note's "convenient coincidence" --
``(x_1, x_2, 1)`` is also the Euclidean 3-vector from the centre of projection to the image
point in the camera frame.

Both functions return the same kind of coordinates as they receive: Euclidean rows (N, 2) give
Euclidean rows, homogeneous rows (N, 3) give homogeneous rows (not rescaled).
"""

from __future__ import annotations

import numpy as np

from ._validation import as_points, check_not_zero
from .intrinsics import check_calibration_matrix
from .transforms import apply_transform

__all__ = ["canonical_image_coordinates", "pixels_from_canonical"]


def _apply_rows(A: np.ndarray, x: np.ndarray, name: str) -> np.ndarray:
    # Name the caller's argument in the all-zero error; apply_transform does the rest (an
    # invertible upper-triangular A never sends a point to infinity or to zero).
    if x.shape[-1] == 3:
        check_not_zero(x, name)
    return apply_transform(A, x)


def canonical_image_coordinates(K, pixels):
    """Return canonical image coordinates ``x ~ K^{-1} xi`` of pixel coordinates ``xi``.

    Second note, section The Canonical Camera: the canonical camera has ``K_s = K_f = I_3``;
    from ``xi ~ K_s K_f x`` one gets ``x ~ (K_s K_f)^{-1} xi``. K is inverted by triangular
    back-substitution (``scipy.linalg.solve_triangular``).

    Parameters
    ----------
    K : array-like, shape (3, 3)
        Calibration matrix (upper triangular, non-zero diagonal).
    pixels : array-like, shape (..., 2) or (..., 3)
        Pixel coordinates, Euclidean or homogeneous.

    Returns
    -------
    x : ndarray, same shape as ``pixels``
        Canonical coordinates; Euclidean ``(x_1 / x_3, x_2 / x_3)`` for Euclidean input, the
        homogeneous vector ``K^{-1} xi`` for homogeneous input.

    Raises
    ------
    ValueError
        For an invalid K, a wrong shape, NaN/inf or the all-zero homogeneous vector.

    See Also
    --------
    pixels_from_canonical : The inverse, ``xi ~ K x``.
    projective_camera.camera.canonical_projection : ``Pi``, which produces canonical coordinates.

    Examples
    --------
    >>> K = np.array([[100.0, 0.0, 50.0], [0.0, 100.0, 40.0], [0.0, 0.0, 1.0]])
    >>> canonical_image_coordinates(K, [[60.0, 60.0], [50.0, 40.0]])
    array([[0.1, 0.2],
           [0. , 0. ]])

    """
    k = check_calibration_matrix(K)
    import scipy.linalg  # here, not at import: scipy is most of this package's import time

    k_inv = scipy.linalg.solve_triangular(k, np.eye(3))
    x = as_points(pixels, "pixels", dims=(2, 3))
    return _apply_rows(k_inv, x, "pixels")


def pixels_from_canonical(K, x):
    """Return pixel coordinates ``xi ~ K x`` of canonical image coordinates x.

    Second note, section Projection Equations in Homogeneous Coordinates: ``xi ~ K_s K_f x``.

    Parameters
    ----------
    K : array-like, shape (3, 3)
        Calibration matrix.
    x : array-like, shape (..., 2) or (..., 3)
        Canonical coordinates, Euclidean or homogeneous.

    Returns
    -------
    pixels : ndarray, same shape as ``x``

    Raises
    ------
    ValueError
        For an invalid K, a wrong shape, NaN/inf or the all-zero homogeneous vector.

    See Also
    --------
    canonical_image_coordinates : The inverse.

    Examples
    --------
    >>> K = np.array([[100.0, 0.0, 50.0], [0.0, 100.0, 40.0], [0.0, 0.0, 1.0]])
    >>> pixels_from_canonical(K, [0.1, 0.2])
    array([60., 60.])

    """
    k = check_calibration_matrix(K)
    pts = as_points(x, "x", dims=(2, 3))
    return _apply_rows(k, pts, "x")
