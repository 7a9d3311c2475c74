"""Mistakes with rotations and the extrinsic matrix [R -RC; 0 1]."""

import numpy as np

from . import Mistake

plus_RC = Mistake(
    "plus_RC",
    "uses +RC instead of -RC in the extrinsic matrix [R -RC; 0 1]",
)
translate_then_rotate_wrong_order = Mistake(
    "translate_then_rotate_wrong_order",
    "computes R X - C (rotates, then subtracts C) instead of R (X - C)",
)
R_instead_of_R_transpose = Mistake(
    "R_instead_of_R_transpose",
    "writes [R | C] for camera to world: the inverse of a rotation is its transpose, so the "
    "block is R^T, [R^T | C]",
)
R_transpose_instead_of_R = Mistake(
    "R_transpose_instead_of_R",
    "uses R^T where R belongs: world to camera rotates by R itself (its rows are the camera's "
    "axes in world coordinates), [R -RC; 0 1]; R^T is the rotation back, from camera to world",
)
wrong_sign_of_C = Mistake(
    "wrong_sign_of_C",
    "gets the sign of the camera centre C wrong: camera to world is [R^T | +C], and C solves "
    "M C = -p4",
)
reflection_accepted = Mistake(
    "reflection_accepted",
    "checks only R^T R = I and forgets det R = +1, so reflections (det = -1) pass as rotations",
)
determinant_only = Mistake(
    "determinant_only",
    "checks only det R = 1 and forgets R^T R = I, so shears and other volume-preserving maps "
    "pass as rotations",
)
axes_as_columns = Mistake(
    "axes_as_columns",
    "puts the camera axes u, v, n in the columns of R instead of its rows (that is R^T)",
)


@axes_as_columns.replaces("rotation_from_axes")
def rotation_from_axes_as_columns(u, v, n):
    return np.column_stack([u, v, n])


@plus_RC.replaces("world_to_camera")
def world_to_camera_plus_RC(R, C):
    E = np.eye(4)
    E[:3, :3] = R
    E[:3, 3] = R @ C
    return E


@R_transpose_instead_of_R.replaces("world_to_camera")
def world_to_camera_R_transposed(R, C):
    E = np.eye(4)
    E[:3, :3] = R.T
    E[:3, 3] = -R.T @ C
    return E


@translate_then_rotate_wrong_order.replaces("world_to_camera")
def world_to_camera_wrong_order(R, C):
    E = np.eye(4)
    E[:3, :3] = R
    E[:3, 3] = -C
    return E


@R_instead_of_R_transpose.replaces("camera_to_world")
def camera_to_world_without_transpose(R, C):
    R, C = np.asarray(R, dtype=float), np.asarray(C, dtype=float)
    G = np.eye(4)
    G[:3, :3] = R               # should be R.T
    G[:3, 3] = C
    return G


@wrong_sign_of_C.replaces("camera_to_world")
def camera_to_world_minus_C(R, C):
    R, C = np.asarray(R, dtype=float), np.asarray(C, dtype=float)
    G = np.eye(4)
    G[:3, :3] = R.T
    G[:3, 3] = -C               # should be +C
    return G


@reflection_accepted.replaces("is_rotation")
def is_rotation_without_det(R):
    R = np.asarray(R, dtype=float)
    return bool(np.allclose(R.T @ R, np.eye(3), rtol=0.0, atol=1e-6))


@determinant_only.replaces("is_rotation")
def is_rotation_det_only(R):
    return bool(np.isclose(np.linalg.det(np.asarray(R, dtype=float)), 1.0))


flip_on_the_right = Mistake(
    "flip_on_the_right",
    "multiplies the flip diag(1, -1, -1, 1) on the right of the world-to-camera matrix: that "
    "flips world coordinates; OpenGL's eye frame flips camera coordinates, so the flip goes "
    "on the left",
)
flip_y_only = Mistake(
    "flip_y_only",
    "flips only the y axis, diag(1, -1, 1, 1), which is a reflection (det -1): OpenGL's camera "
    "also looks along -z, so flip y and z (a half turn about x)",
)


@flip_on_the_right.replaces("opengl_view_matrix")
def opengl_view_matrix_flip_on_the_right(R, C):
    R, C = np.asarray(R, dtype=float), np.asarray(C, dtype=float)
    G = np.eye(4)
    G[:3, :3], G[:3, 3] = R, -R @ C
    return G @ np.diag([1.0, -1.0, -1.0, 1.0])


@flip_y_only.replaces("opengl_view_matrix")
def opengl_view_matrix_flip_y_only(R, C):
    R, C = np.asarray(R, dtype=float), np.asarray(C, dtype=float)
    G = np.eye(4)
    G[:3, :3], G[:3, 3] = R, -R @ C
    return np.diag([1.0, -1.0, 1.0, 1.0]) @ G
