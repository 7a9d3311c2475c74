"""Mistakes in applying a matrix to points written as rows."""

import numpy as np

from . import Mistake

row_vs_column = Mistake(
    "row_vs_column",
    "applies the matrix to row points as X @ M instead of X @ M.T",
)


@row_vs_column.replaces("apply_transform")
def apply_transform_row_vs_column(M, points):
    X = np.hstack([np.asarray(points, dtype=float), np.ones((len(points), 1))])
    Y = X @ np.asarray(M, dtype=float)  # rows times M: should be M.T
    return Y[:, :-1] / Y[:, -1:]


@row_vs_column.replaces("to_camera_coordinates")
def to_camera_coordinates_row_vs_column(R, C, X):
    R, C, X = (np.asarray(a, dtype=float) for a in (R, C, X))
    E = np.eye(4)
    E[:3, :3] = R
    E[:3, 3] = -R @ C
    return (np.hstack([X, np.ones((X.shape[0], 1))]) @ E)[:, :3]


clockwise = Mistake(
    "clockwise",
    "rotates clockwise (sin with the wrong sign): a positive angle turns counter-clockwise, "
    "[[cos, -sin], [sin, cos]]",
)
rotate_about_wrong_order = Mistake(
    "rotate_about_wrong_order",
    "composes T(-c) R T(c) instead of T(c) R T(-c): the rightmost matrix acts first, so "
    "first move c to the origin, then rotate, then move back",
)


@clockwise.replaces("rotation_z")
def rotation_z_clockwise(theta):
    c, s = np.cos(float(theta)), np.sin(float(theta))
    return np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])


@rotate_about_wrong_order.replaces("rotate_about_point")
def rotate_about_point_wrong_order(theta, c):
    c = np.asarray(c, dtype=float)
    co, si = np.cos(float(theta)), np.sin(float(theta))
    T_minus_c, T_c = np.eye(3), np.eye(3)
    T_minus_c[:2, 2], T_c[:2, 2] = -c, c
    R = np.array([[co, -si, 0.0], [si, co, 0.0], [0.0, 0.0, 1.0]])
    return T_minus_c @ R @ T_c                 # should be T(c) R T(-c)


line_like_point = Mistake(
    "line_like_point",
    "maps a line like a point, l' = H l: a line maps by the inverse transpose, l' = H^-T l, so "
    "that l'^T (H x) = l^T x stays 0 for the points x on it",
)
line_inverse_not_transposed = Mistake(
    "line_inverse_not_transposed",
    "maps a line by H^-1 instead of H^-T: with lines as rows, l' = l H^-1, not l H^-T",
)
axis_not_normalised = Mistake(
    "axis_not_normalised",
    "uses the axis as given in Rodrigues' formula: the formula needs a unit axis k, so divide "
    "the axis by its length first",
)


@line_like_point.replaces("transform_lines")
def transform_lines_like_points(H, lines):
    return np.asarray(lines, dtype=float) @ np.asarray(H, dtype=float).T


@line_inverse_not_transposed.replaces("transform_lines")
def transform_lines_inverse_not_transposed(H, lines):
    return np.asarray(lines, dtype=float) @ np.linalg.inv(np.asarray(H, dtype=float)).T


@axis_not_normalised.replaces("rotation_about_axis")
def rotation_about_axis_not_normalised(axis, theta):
    k = np.asarray(axis, dtype=float)
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + np.sin(theta) * K + (1.0 - np.cos(theta)) * K @ K


@clockwise.replaces("rotation_about_axis")
def rotation_about_axis_clockwise(axis, theta):
    k = np.asarray(axis, dtype=float)
    k = k / np.linalg.norm(k)
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) - np.sin(theta) * K + (1.0 - np.cos(theta)) * K @ K
