"""Camera intrinsic parameters: the calibration matrix K and its factors.

First note, section Camera intrinsic (or internal) parameters:
``K = [[f m_x, s, p_x], [0, f m_y, p_y], [0, 0, 1]] = [[alpha_x, s, p_x], [0, alpha_y, p_y],
[0, 0, 1]]``, obtained as principal-point translation x pixel scaling x perspective projection.
Second note, section Projection Equations in Homogeneous Coordinates: ``K_s = [S c_0; 0 1]`` with
``S = diag(s_1, s_2)`` and ``K_f = diag(f, f, 1)``.
"""

from __future__ import annotations

import numpy as np

from ._validation import as_matrix, as_scalar, as_vector, describe_indices

__all__ = [
    "calibration_matrix",
    "calibration_from_focal_pixels",
    "perspective_projection_matrix",
    "pixel_scaling_matrix",
    "principal_point_matrix",
    "focal_matrix",
    "sensor_matrix",
    "check_calibration_matrix",
]


def calibration_matrix(f, m_x, m_y, p_x, p_y, s=0.0):
    """Return the calibration matrix ``K = [[f m_x, s, p_x], [0, f m_y, p_y], [0, 0, 1]]``.

    First note, section A few more details: K with the skew parameter s in ``K[0, 1]``.

    Parameters
    ----------
    f : float
        Focal length (for example in mm), positive.
    m_x, m_y : float
        Pixels per unit length along x and y, positive.
    p_x, p_y : float
        Principal point in pixel coordinates.
    s : float, optional (default: 0.0)
        Skew.

    Returns
    -------
    K : ndarray, shape (3, 3)

    Raises
    ------
    ValueError
        If f, m_x or m_y is not positive, or any parameter is not a finite number.

    See Also
    --------
    calibration_from_focal_pixels : K from ``alpha_x = f m_x`` and ``alpha_y = f m_y``.
    principal_point_matrix, pixel_scaling_matrix, perspective_projection_matrix : The factors.

    Examples
    --------
    >>> calibration_matrix(2.0, 100.0, 110.0, 320.0, 240.0)
    array([[200.,   0., 320.],
           [  0., 220., 240.],
           [  0.,   0.,   1.]])

    """
    f = as_scalar(f, "f", positive=True)
    m_x = as_scalar(m_x, "m_x", positive=True)
    m_y = as_scalar(m_y, "m_y", positive=True)
    return calibration_from_focal_pixels(f * m_x, f * m_y, p_x, p_y, s)


def calibration_from_focal_pixels(alpha_x, alpha_y, p_x, p_y, s=0.0):
    """Return ``K = [[alpha_x, s, p_x], [0, alpha_y, p_y], [0, 0, 1]]``.

    First note, section A few more details: "alpha_x and alpha_y is the focal length, expressed
    in horizontal and vertical pixel units".

    Parameters
    ----------
    alpha_x, alpha_y : float
        Focal length in pixel units, positive.
    p_x, p_y : float
        Principal point in pixels.
    s : float, optional (default: 0.0)
        Skew.

    Returns
    -------
    K : ndarray, shape (3, 3)

    Raises
    ------
    ValueError
        If a focal length is not positive or a parameter is not finite.

    See Also
    --------
    calibration_matrix : K from f, m_x, m_y.

    Examples
    --------
    >>> calibration_from_focal_pixels(800, 810, 320, 240, s=2)
    array([[800.,   2., 320.],
           [  0., 810., 240.],
           [  0.,   0.,   1.]])

    """
    a_x = as_scalar(alpha_x, "alpha_x", positive=True)
    a_y = as_scalar(alpha_y, "alpha_y", positive=True)
    c_x = as_scalar(p_x, "p_x")
    c_y = as_scalar(p_y, "p_y")
    skew = as_scalar(s, "s")
    return np.array([[a_x, skew, c_x], [0.0, a_y, c_y], [0.0, 0.0, 1.0]])


def perspective_projection_matrix(f):
    """Return the 3x4 perspective projection ``[[f, 0, 0, 0], [0, f, 0, 0], [0, 0, 1, 0]]``.

    First note, section Projection matrix (3D to 2D): ``(fX, fY, Z) = [f 0 0 0; 0 f 0 0;
    0 0 1 0] (X, Y, Z, 1)``, i.e. ``(x, y) = (f X / Z, f Y / Z)``. Its null space is the
    centre of projection ``(0, 0, 0, 1)``.

    Parameters
    ----------
    f : float
        Focal length, positive.

    Returns
    -------
    P_f : ndarray, shape (3, 4)

    See Also
    --------
    focal_matrix : The second note's ``K_f = diag(f, f, 1)``, with ``P_f = K_f Pi``.
    pixel_scaling_matrix : The next factor of K.

    Examples
    --------
    >>> perspective_projection_matrix(2.0) @ [1.0, 2.0, 4.0, 1.0]
    array([2., 4., 4.])

    """
    f = as_scalar(f, "f", positive=True)
    out = np.zeros((3, 4))
    out[0, 0] = out[1, 1] = f
    out[2, 2] = 1.0
    return out


def pixel_scaling_matrix(m_x, m_y):
    """Return ``diag(m_x, m_y, 1)``, the conversion from length units to pixels.

    First note, section Camera intrinsic parameters:
    ``[f m_x 0 0 0; 0 f m_y 0 0; 0 0 1 0] = diag(m_x, m_y, 1) [f 0 0 0; 0 f 0 0; 0 0 1 0]``.

    Parameters
    ----------
    m_x, m_y : float
        Pixels per unit length, positive.

    Returns
    -------
    M : ndarray, shape (3, 3)

    See Also
    --------
    principal_point_matrix : The translation applied after it.

    Examples
    --------
    >>> pixel_scaling_matrix(100, 110)
    array([[100.,   0.,   0.],
           [  0., 110.,   0.],
           [  0.,   0.,   1.]])

    """
    return np.diag(
        [as_scalar(m_x, "m_x", positive=True), as_scalar(m_y, "m_y", positive=True), 1.0]
    )


def principal_point_matrix(p_x, p_y):
    """Return the 2D homogeneous translation by the principal point ``(p_x, p_y)``.

    First note, section Camera intrinsic parameters:
    ``[f m_x 0 p_x 0; ...] = [1 0 p_x; 0 1 p_y; 0 0 1] [f m_x 0 0 0; ...]``, so that
    ``K = principal_point_matrix @ pixel_scaling_matrix @ diag(f, f, 1)`` when s = 0.

    Parameters
    ----------
    p_x, p_y : float
        Principal point in pixels.

    Returns
    -------
    T : ndarray, shape (3, 3)

    See Also
    --------
    calibration_matrix : The product of the factors.

    Examples
    --------
    >>> T = principal_point_matrix(320, 240)
    >>> S = pixel_scaling_matrix(100, 110)
    >>> np.allclose(T @ S @ perspective_projection_matrix(2.0),
    ...             np.hstack([calibration_matrix(2.0, 100, 110, 320, 240), np.zeros((3, 1))]))
    True

    """
    out = np.eye(3)
    out[0, 2] = as_scalar(p_x, "p_x")
    out[1, 2] = as_scalar(p_y, "p_y")
    return out


def focal_matrix(f):
    """Return the second note's ``K_f = diag(f, f, 1)``.

    Second note, section Projection Equations in Homogeneous Coordinates:
    ``xi ~ K_s K_f x`` with ``K_f = [f 0 0; 0 f 0; 0 0 1]``.

    Parameters
    ----------
    f : float
        Focal distance, positive.

    Returns
    -------
    K_f : ndarray, shape (3, 3)

    See Also
    --------
    sensor_matrix : ``K_s``.
    perspective_projection_matrix : ``K_f Pi`` in the first note's notation.

    Examples
    --------
    >>> focal_matrix(2.5)
    array([[2.5, 0. , 0. ],
           [0. , 2.5, 0. ],
           [0. , 0. , 1. ]])

    """
    f = as_scalar(f, "f", positive=True)
    return np.diag([f, f, 1.0])


def sensor_matrix(s_1, s_2, c_0):
    """Return the second note's ``K_s = [S c_0; 0 1]`` with ``S = diag(s_1, s_2)``.

    Second note, section Projection Equations in Homogeneous Coordinates: converts canonical
    coordinates scaled by f into pixels, ``eta = S y + c_0``.

    Parameters
    ----------
    s_1, s_2 : float
        Pixels per unit length, positive.
    c_0 : array-like, shape (2,)
        Image coordinates of the principal point.

    Returns
    -------
    K_s : ndarray, shape (3, 3)

    See Also
    --------
    focal_matrix : ``K_f``; ``K_s K_f`` is the zero-skew calibration matrix.

    Examples
    --------
    >>> sensor_matrix(100, 110, [320, 240]) @ focal_matrix(2.0)
    array([[200.,   0., 320.],
           [  0., 220., 240.],
           [  0.,   0.,   1.]])

    """
    a = as_scalar(s_1, "s_1", positive=True)
    b = as_scalar(s_2, "s_2", positive=True)
    c = as_vector(c_0, "c_0", 2)
    return np.array([[a, 0.0, c[0]], [0.0, b, c[1]], [0.0, 0.0, 1.0]])


def check_calibration_matrix(K, name="K"):
    """Return K as a float array if it is a usable calibration matrix, else raise.

    A calibration matrix is upper triangular (first note, section A few more details) with a
    non-zero diagonal; ``K[2, 2]`` is 1 in the notes but any non-zero value is accepted since K
    only matters up to scale.

    Parameters
    ----------
    K : array-like, shape (3, 3)
        Candidate calibration matrix.
    name : str, optional (default: "K")
        How the message refers to the matrix.

    Returns
    -------
    K : ndarray, shape (3, 3)

    Raises
    ------
    ValueError
        If K is not 3x3, not finite, not upper triangular, or has a zero on its diagonal.

    See Also
    --------
    calibration_matrix : Builds a valid K.

    Examples
    --------
    >>> check_calibration_matrix([[800, 0, 320], [5, 800, 240], [0, 0, 1]])
    Traceback (most recent call last):
    ...
    ValueError: K must be upper triangular, got non-zero entries below the diagonal at [(1, 0)]

    """
    k = as_matrix(K, name, (3, 3))
    below = np.tril(np.ones((3, 3), dtype=bool), -1) & (
        np.abs(k) > 1e-12 * np.max(np.abs(k))
    )
    if np.any(below):
        raise ValueError(
            f"{name} must be upper triangular, got non-zero entries below the diagonal at "
            f"{describe_indices(below)}"
        )
    diag = np.diag(k)
    if np.any(diag == 0):
        raise ValueError(f"{name} must have a non-zero diagonal, got {diag.tolist()}")
    return k
