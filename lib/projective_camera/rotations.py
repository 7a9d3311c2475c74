"""Rotation matrices: about the coordinate axes, from camera axes, and checks.

All rotations here are *active* and right-handed: ``rotation_z(theta)`` turns the vector
``(1, 0, 0)`` towards ``(0, 1, 0)`` by ``theta`` (counter-clockwise seen from +z), the same
matrix as ``pytransform3d.rotations.active_matrix_from_angle(2, theta)`` and the 2D block of the
first note's ``[cos -sin; sin cos]``. A rotation satisfies ``R^T R = I`` and ``det R = +1`` (second
note, eq. (2)); an orthogonal matrix with ``det R = -1`` is a reflection, which the first note
flags ("consider reflections too!") and these functions tell apart.
"""

from __future__ import annotations

import numpy as np

from ._validation import as_angles, as_square_matrices, as_vector, where_rows

__all__ = [
    "rotation_x",
    "rotation_y",
    "rotation_z",
    "rotation_from_axes",
    "rotation_about_axis",
    "is_rotation",
    "is_reflection",
    "check_rotation",
]


def _axis_rotation(theta, axis: int):
    t = as_angles(theta, "theta")
    c, s = np.cos(t), np.sin(t)
    out = np.zeros(t.shape + (3, 3))
    i, j = [k for k in range(3) if k != axis]
    out[..., axis, axis] = 1.0
    out[..., i, i] = c
    out[..., j, j] = c
    # The (j, i) entry carries +sin for an active right-handed rotation; for the y axis the
    # cyclic order (z, x) makes i = 0, j = 2 the "wrong way round", hence the sign flip.
    sign = -1.0 if axis == 1 else 1.0
    out[..., j, i] = sign * s
    out[..., i, j] = -sign * s
    return out


def rotation_x(theta):
    """Return the active rotation by ``theta`` about the x axis.

    ``[[1, 0, 0], [0, cos, -sin], [0, sin, cos]]``: the first note's rotations "about the X, Y,
    Z axes" of the previous lecture, in the upper-left 3x3 corner of the 4x4 matrix of the first
    note's section Introduction to Homogeneous coordinates.

    Parameters
    ----------
    theta : float or array-like, shape (...)
        Angle(s) in radians.

    Returns
    -------
    R : ndarray, shape (..., 3, 3)
        Rotation matrices.

    See Also
    --------
    rotation_y, rotation_z : The other two axes.
    projective_camera.transforms.homogeneous_from_linear : Embed R in a 4x4 matrix.

    Examples
    --------
    >>> np.round(rotation_x(np.pi / 2) @ [0.0, 1.0, 0.0], 12)
    array([0., 0., 1.])

    """
    return _axis_rotation(theta, 0)


def rotation_y(theta):
    """Return the active rotation by ``theta`` about the y axis.

    ``[[cos, 0, sin], [0, 1, 0], [-sin, 0, cos]]`` (first note, rotations about the axes).

    Parameters
    ----------
    theta : float or array-like, shape (...)
        Angle(s) in radians.

    Returns
    -------
    R : ndarray, shape (..., 3, 3)
        Rotation matrices.

    See Also
    --------
    rotation_x, rotation_z : The other two axes.

    Examples
    --------
    >>> np.round(rotation_y(np.pi / 2) @ [0.0, 0.0, 1.0], 12)
    array([1., 0., 0.])

    """
    return _axis_rotation(theta, 1)


def rotation_z(theta):
    """Return the active rotation by ``theta`` about the z axis.

    ``[[cos, -sin, 0], [sin, cos, 0], [0, 0, 1]]``: the first note's 2D rotation
    ``[cos -sin; sin cos]`` acting on (x, y), with z left alone.

    Parameters
    ----------
    theta : float or array-like, shape (...)
        Angle(s) in radians.

    Returns
    -------
    R : ndarray, shape (..., 3, 3)
        Rotation matrices.

    See Also
    --------
    rotation_x, rotation_y : The other two axes.
    projective_camera.transforms.rotation_matrix_2d : The 2D homogeneous version.

    Examples
    --------
    >>> np.round(rotation_z(np.pi / 2) @ [1.0, 0.0, 0.0], 12)
    array([0., 1., 0.])
    >>> rotation_z([0.0, 0.1]).shape
    (2, 3, 3)

    """
    return _axis_rotation(theta, 2)


def rotation_from_axes(u, v, n):
    """Return the rotation whose *rows* are the camera axes u, v, n in world coordinates.

    First note, section Rotation matrices: ``R = [u; v; n]`` (rows), which maps u, v, n to
    (1, 0, 0), (0, 1, 0), (0, 0, 1); n is the optical axis. Second note: "The rows of R are the
    unit vectors along the positive axes of D in the reference frame of C."

    Parameters
    ----------
    u, v, n : array-like, shape (3,)
        Orthonormal, right-handed (``u x v = n``) camera x, y and optical axes.

    Returns
    -------
    R : ndarray, shape (3, 3)
        ``np.vstack([u, v, n])``.

    Raises
    ------
    ValueError
        If the axes are not orthonormal, or are left-handed (then R would be a reflection).

    See Also
    --------
    check_rotation : The check applied to the result.
    projective_camera.extrinsics.world_to_camera : Uses this R.

    Examples
    --------
    >>> R = rotation_from_axes([0, 1, 0], [0, 0, 1], [1, 0, 0])
    >>> R @ [1.0, 0.0, 0.0]
    array([0., 0., 1.])

    """
    rows = [as_vector(a, name, 3) for a, name in ((u, "u"), (v, "v"), (n, "n"))]
    R = np.vstack(rows)
    return check_rotation(R, name="the matrix with rows u, v, n")


def rotation_about_axis(axis, theta):
    """Return the active rotation by ``theta`` about the direction ``axis`` (Rodrigues).

    ``R = I + sin(theta) [k]_x + (1 - cos(theta)) [k]_x^2`` with ``k = axis / |axis|`` and
    ``[k]_x`` the cross-product matrix (``[k]_x v = k x v``): the part of a vector along
    ``k`` stays, the part perpendicular to it turns by ``theta``, counter-clockwise when
    ``k`` points at the viewer. ``axis`` need not be a unit vector; its length is ignored.
    It generalises the first note's rotations about the coordinate axes, and it is what
    OpenCV's ``cv2.Rodrigues`` makes of the rotation vector ``theta * k``.

    Parameters
    ----------
    axis : array-like, shape (3,)
        Direction of the axis, any non-zero length.
    theta : float or array-like, shape (...)
        Angle(s) in radians.

    Returns
    -------
    R : ndarray, shape (..., 3, 3)
        Rotation matrices; ``rotation_about_axis([0, 0, 1], t)`` is ``rotation_z(t)``.

    Raises
    ------
    ValueError
        If ``axis`` is not three finite numbers or has length zero (no direction).

    See Also
    --------
    rotation_x, rotation_y, rotation_z : The coordinate axes.

    Examples
    --------
    >>> R = rotation_about_axis([0.0, 0.0, 5.0], np.pi / 2)
    >>> np.allclose(R, rotation_z(np.pi / 2))
    True
    >>> k = np.array([1.0, 1.0, 1.0])
    >>> np.allclose(rotation_about_axis(k, 2 * np.pi / 3) @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
    True

    """
    a = as_vector(axis, "axis", 3)
    length = np.linalg.norm(a)
    if not length > 0.0:
        raise ValueError("axis must be a non-zero vector (it gives the direction), got "
                         f"{a.tolist()}")
    k = a / length
    t = as_angles(theta, "theta")[..., None, None]
    cross = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + np.sin(t) * cross + (1.0 - np.cos(t)) * (cross @ cross)


def _orthonormality_error(R: np.ndarray) -> np.ndarray:
    eye = np.eye(R.shape[-1])
    return np.max(np.abs(np.swapaxes(R, -1, -2) @ R - eye), axis=(-2, -1))


def is_rotation(R, atol=1e-9):
    """Tell whether R is a rotation: ``R^T R = I`` and ``det R = +1`` (second note, eq. (2)).

    Parameters
    ----------
    R : array-like, shape (..., n, n)
        Square matrix or stack of them.
    atol : float, optional (default: 1e-9)
        Tolerance on ``max |R^T R - I|``.

    Returns
    -------
    rotation : bool or ndarray of bool, shape (...)
        Python bool for one matrix.

    Raises
    ------
    ValueError
        For non-square, non-numeric or non-finite input.

    See Also
    --------
    is_reflection : Orthogonal with ``det R = -1``.
    check_rotation : Raise with the reason instead of returning False.

    Examples
    --------
    >>> is_rotation(rotation_z(0.3))
    True
    >>> is_rotation(np.diag([1.0, 1.0, -1.0]))
    False

    """
    M = as_square_matrices(R, "R")
    result = (_orthonormality_error(M) <= atol) & (np.linalg.det(M) > 0)
    return bool(result) if result.ndim == 0 else result


def is_reflection(R, atol=1e-9):
    """Tell whether R is an orthogonal reflection: ``R^T R = I`` and ``det R = -1``.

    The first note's margin remark "consider reflections too!": a mirror-imaged set of camera
    axes gives an orthogonal matrix that is not a rotation.

    Parameters
    ----------
    R : array-like, shape (..., n, n)
        Square matrix or stack of them.
    atol : float, optional (default: 1e-9)
        Tolerance on ``max |R^T R - I|``.

    Returns
    -------
    reflection : bool or ndarray of bool, shape (...)
        Python bool for one matrix.

    See Also
    --------
    is_rotation : The proper (det = +1) case.

    Examples
    --------
    >>> is_reflection(np.diag([1.0, 1.0, -1.0]))
    True
    >>> is_reflection(rotation_x(1.0))
    False

    """
    M = as_square_matrices(R, "R")
    result = (_orthonormality_error(M) <= atol) & (np.linalg.det(M) < 0)
    return bool(result) if result.ndim == 0 else result


def check_rotation(R, atol=1e-9, name="R"):
    """Return R as a float array if it is a rotation, else raise ``ValueError`` saying why.

    Second note, eq. (2): ``R^T R = R R^T = I_3`` and ``det(R) = 1``.

    Parameters
    ----------
    R : array-like, shape (..., n, n)
        Square matrix or stack of them.
    atol : float, optional (default: 1e-9)
        Tolerance on ``max |R^T R - I|``.
    name : str, optional (default: "R")
        How the message refers to the matrix.

    Returns
    -------
    R : ndarray, shape (..., n, n)
        The input as float64.

    Raises
    ------
    ValueError
        "not orthonormal (max |R^T R - I| = ...)" or "a reflection (det R = -1)", with the
        indices of the offending matrices for a stack.

    See Also
    --------
    is_rotation, is_reflection : The non-raising tests.

    Examples
    --------
    >>> check_rotation(np.diag([1.0, -1.0, 1.0]))
    Traceback (most recent call last):
    ...
    ValueError: R is a reflection (det R = -1), not a rotation
    >>> check_rotation([[1.0, 0.1, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    Traceback (most recent call last):
    ...
    ValueError: R is not orthonormal (max |R^T R - I| = 1.0e-01), so it is not a rotation

    """
    M = as_square_matrices(R, name)
    err = _orthonormality_error(M)
    bad = err > atol
    if np.any(bad):
        raise ValueError(
            f"{name} is not orthonormal (max |R^T R - I| = {np.max(err):.1e})"
            f"{where_rows(bad, 'matrices')}, so it is not a rotation"
        )
    reflection = np.linalg.det(M) < 0
    if np.any(reflection):
        raise ValueError(
            f"{name} is a reflection (det R = -1){where_rows(reflection, 'matrices')}, "
            "not a rotation"
        )
    return M
