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
    "uses R where R^T is meant: the inverse of [R d; 0 1] is [R^T -R^T d; 0 1]",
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


@translate_then_rotate_wrong_order.replaces("world_to_camera")
def world_to_camera_wrong_order(R, C):
    E = np.eye(4)
    E[:3, :3] = R
    E[:3, 3] = -C
    return E


@R_instead_of_R_transpose.replaces("camera_to_world")
def camera_to_world_without_transpose(R, C):
    d = -R @ C                  # the translation of world_to_camera
    G = np.eye(4)
    G[:3, :3] = R               # should be R.T ...
    G[:3, 3] = -R @ d           # ... and -R.T @ d
    return G
