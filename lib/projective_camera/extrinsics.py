"""Camera extrinsic parameters: the rigid map from world to camera coordinates.

First note, section Camera extrinsic (or external) parameters: the camera has orientation R
(rows = camera axes in world coordinates) and centre C (world coordinates), and
``X_c = R (X_w - C) = R X_w - R C``. Second note, eq. (1) and (3): the same rigid transformation
between two camera frames, ``G = [R -Rt; 0 1]`` with t the centre of the second camera, and
``s' = -R t`` the first camera's centre seen from the second.
"""

from __future__ import annotations

import numpy as np

from ._validation import as_matrix, as_vector
from .rotations import check_rotation

__all__ = [
    "world_to_camera",
    "extrinsic_factors",
    "rigid_transform",
    "center_in_second_frame",
    "invert_rigid_transform",
    "check_rigid_transform",
]


def _rigid(R: np.ndarray, translation: np.ndarray) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3] = R
    out[:3, 3] = translation
    return out


def check_rigid_transform(G, name="G", atol=1e-9):
    """Return G as a float array if it is ``[R d; 0 1]`` with R a rotation, else raise.

    Parameters
    ----------
    G : array-like, shape (4, 4)
        Candidate rigid transformation (second note, eq. (1)).
    name : str, optional (default: "G")
        How the message refers to the matrix.
    atol : float, optional (default: 1e-9)
        Tolerance for the rotation block.

    Returns
    -------
    G : ndarray, shape (4, 4)

    Raises
    ------
    ValueError
        If the shape is wrong, the bottom row is not (0, 0, 0, 1) or the block is no rotation.

    See Also
    --------
    projective_camera.rotations.check_rotation : The check of the 3x3 block.

    Examples
    --------
    >>> check_rigid_transform(np.diag([1.0, 1.0, 1.0, 2.0]))
    Traceback (most recent call last):
    ...
    ValueError: G must have bottom row (0, 0, 0, 1), got [0.0, 0.0, 0.0, 2.0]

    """
    g = as_matrix(G, name, (4, 4))
    if not np.array_equal(g[3], [0.0, 0.0, 0.0, 1.0]):
        raise ValueError(f"{name} must have bottom row (0, 0, 0, 1), got {g[3].tolist()}")
    check_rotation(g[:3, :3], atol=atol, name=f"the rotation block of {name}")
    return g


def world_to_camera(R, C):
    """Return the 4x4 matrix taking world to camera coordinates, ``[R -RC; 0 1]``.

    First note, section Camera extrinsic parameters: ``X_c = R (X_w - C)``, in homogeneous form
    ``[X_c; 1] = [R -RC; 0 1] [X_w; 1]``.

    Parameters
    ----------
    R : array-like, shape (3, 3)
        Rotation whose rows are the camera axes in world coordinates.
    C : array-like, shape (3,)
        Camera centre in world coordinates.

    Returns
    -------
    world2cam : ndarray, shape (4, 4)

    Raises
    ------
    ValueError
        If R is not a rotation (reflections included) or C is not a finite 3-vector.

    See Also
    --------
    extrinsic_factors : The factorization rotation x translation.
    invert_rigid_transform : Camera to world.
    projective_camera.camera.projection_matrix : ``P = K R [I | -C]``.

    Examples
    --------
    >>> E = world_to_camera(np.eye(3), [1.0, 2.0, 3.0])
    >>> E @ [1.0, 2.0, 3.0, 1.0]  # the centre goes to the camera origin
    array([0., 0., 0., 1.])

    """
    r = check_rotation(as_matrix(R, "R", (3, 3)))
    c = as_vector(C, "C", 3)
    return _rigid(r, -r @ c)


def extrinsic_factors(R, C):
    """Return the factors ``[R 0; 0 1]`` and ``[I -C; 0 1]`` of ``world_to_camera(R, C)``.

    First note, section Camera extrinsic parameters:
    ``[R -RC; 0 1] = [R 0; 0 1] [I -C; 0 1]`` -- translate by -C first, then rotate.

    Parameters
    ----------
    R : array-like, shape (3, 3)
        Rotation.
    C : array-like, shape (3,)
        Camera centre in world coordinates.

    Returns
    -------
    rotation : ndarray, shape (4, 4)
        ``[R 0; 0 1]``.
    translation : ndarray, shape (4, 4)
        ``[I -C; 0 1]``.

    See Also
    --------
    world_to_camera : Their product.

    Examples
    --------
    >>> from projective_camera.rotations import rotation_x
    >>> Rot, T = extrinsic_factors(rotation_x(0.3), [1.0, 2.0, 3.0])
    >>> np.allclose(Rot @ T, world_to_camera(rotation_x(0.3), [1.0, 2.0, 3.0]))
    True

    """
    r = check_rotation(as_matrix(R, "R", (3, 3)))
    c = as_vector(C, "C", 3)
    return _rigid(r, np.zeros(3)), _rigid(np.eye(3), -c)


def rigid_transform(R, t):
    """Return the second note's rigid transformation ``G = [R -Rt; 0 1]``.

    Second note, eq. (1): ``X' ~ G X`` with ``G ~ [R -Rt; 0^T 1]``, where the rows of R are the
    axes of camera D in the frame of C and t is the centre of D in the frame of C. It is the
    first note's world-to-camera matrix with ``C = t``.

    Parameters
    ----------
    R : array-like, shape (3, 3)
        Rotation, second note eq. (2).
    t : array-like, shape (3,)
        Centre of projection of the second camera in the first camera's frame.

    Returns
    -------
    G : ndarray, shape (4, 4)

    See Also
    --------
    center_in_second_frame : ``s' = -R t``, the translation column of G.
    world_to_camera : The first note's name for the same matrix.

    Examples
    --------
    >>> G = rigid_transform(np.eye(3), [0.0, 0.0, 5.0])
    >>> G @ [0.0, 0.0, 5.0, 1.0]
    array([0., 0., 0., 1.])

    """
    r = check_rotation(as_matrix(R, "R", (3, 3)))
    v = as_vector(t, "t", 3)
    return _rigid(r, -r @ v)


def center_in_second_frame(R, t):
    """Return ``s' = -R t``, the first camera's centre in the second camera's frame.

    Second note, eq. (3).

    Parameters
    ----------
    R : array-like, shape (3, 3)
        Rotation from the first to the second frame.
    t : array-like, shape (3,)
        Centre of the second camera in the first frame.

    Returns
    -------
    s : ndarray, shape (3,)

    See Also
    --------
    rigid_transform : G, whose last column is ``[s'; 1]``.

    Examples
    --------
    >>> center_in_second_frame(np.eye(3), [1.0, 2.0, 3.0])
    array([-1., -2., -3.])

    """
    r = check_rotation(as_matrix(R, "R", (3, 3)))
    v = as_vector(t, "t", 3)
    return -r @ v


def invert_rigid_transform(G):
    """Return the inverse of a rigid transformation ``[R d; 0 1]``, i.e. ``[R^T -R^T d; 0 1]``.

    Uses ``R^{-1} = R^T`` (second note, eq. (2)), so no general matrix inverse is needed. The
    inverse of ``world_to_camera(R, C)`` is ``[R^T C; 0 1]``: the camera's axes are the columns
    of R^T and its centre is C (first note, section Camera extrinsic parameters).

    Parameters
    ----------
    G : array-like, shape (4, 4)
        Rigid transformation.

    Returns
    -------
    G_inv : ndarray, shape (4, 4)

    Raises
    ------
    ValueError
        If G is not rigid (bottom row, rotation block).

    See Also
    --------
    world_to_camera, rigid_transform : Matrices this function inverts.

    Examples
    --------
    >>> E = world_to_camera(np.eye(3), [1.0, 2.0, 3.0])
    >>> invert_rigid_transform(E)[:3, 3]
    array([1., 2., 3.])

    """
    g = check_rigid_transform(G)
    r_t = g[:3, :3].T
    return _rigid(r_t, -r_t @ g[:3, 3])
