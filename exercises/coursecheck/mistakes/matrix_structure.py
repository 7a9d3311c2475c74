"""Mistakes in reading a transformation or a camera off the structure of its matrix: the fixed
point of a rotation, a similarity from two points, which family a matrix belongs to, a camera
after it moves, the principal point, the horizon (problem sets 2 and 4)."""

import numpy as np
import sympy as sp

from . import Mistake
from .camera import no_perspective_divide, normal_as_direction
from .extrinsics import reflection_accepted
from .transforms import clockwise

fixed_point_sign_flipped = Mistake(
    "fixed_point_sign_flipped",
    "solves (A - I) c = t: the fixed point has G h(c) = h(c), A c + t = c, so (I - A) c = t",
)
translation_is_centre = Mistake(
    "translation_is_centre",
    "takes the last column of G for the centre: for T(c) R T(-c) the last column is c - R c, "
    "which is c only when R = I",
)
scale_not_divided_out = Mistake(
    "scale_not_divided_out",
    "uses the entries of the matrix as given: a homogeneous matrix is known only up to scale "
    "(k G is the same map, k < 0 too), so divide by its bottom-right entry first",
)


@fixed_point_sign_flipped.replaces("rotation_center")
def rotation_center_sign_flipped(G):
    G = np.asarray(G, dtype=float) / G[2][2]
    return np.linalg.solve(G[:2, :2] - np.eye(2), G[:2, 2])  # should be I - A


@translation_is_centre.replaces("rotation_center")
def rotation_center_translation(G):
    G = np.asarray(G, dtype=float)
    return G[:2, 2] / G[2, 2]


@scale_not_divided_out.replaces("rotation_center")
def rotation_center_scale_not_removed(G):
    G = np.asarray(G, dtype=float)
    return np.linalg.solve(np.eye(2) - G[:2, :2], G[:2, 2])  # as if G[2, 2] were 1


similarity_translation_first = Mistake(
    "similarity_translation_first",
    "takes t = q0 - p0: the translation acts after the scaled rotation, so it must carry s R p0 "
    "to q0, t = q0 - s R p0",
)
similarity_scale_inverted = Mistake(
    "similarity_scale_inverted",
    "divides the lengths the wrong way round: the scale is |q1 - q0| / |p1 - p0|, the image "
    "segment's length over the original's",
)


@similarity_translation_first.replaces("similarity_from_two_points")
def similarity_from_two_points_similarity_translation_first(p, q):
    p, q = np.asarray(p, dtype=float), np.asarray(q, dtype=float)
    dp, dq = p[1] - p[0], q[1] - q[0]
    s = np.linalg.norm(dq) / np.linalg.norm(dp)
    theta = np.arctan2(dq[1], dq[0]) - np.arctan2(dp[1], dp[0])
    H = np.eye(3)
    H[:2, :2] = s * np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
    H[:2, 2] = q[0] - p[0]  # should be q0 - s R p0
    return H


@similarity_scale_inverted.replaces("similarity_from_two_points")
def similarity_from_two_points_scale_inverted(p, q):
    p, q = np.asarray(p, dtype=float), np.asarray(q, dtype=float)
    dp, dq = p[1] - p[0], q[1] - q[0]
    s = np.linalg.norm(dp) / np.linalg.norm(dq)  # upside down
    theta = np.arctan2(dq[1], dq[0]) - np.arctan2(dp[1], dp[0])
    A = s * np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
    H = np.eye(3)
    H[:2, :2], H[:2, 2] = A, q[0] - A @ p[0]
    return H


@clockwise.replaces("similarity_from_two_points")
def similarity_from_two_points_clockwise(p, q):
    p, q = np.asarray(p, dtype=float), np.asarray(q, dtype=float)
    dp, dq = p[1] - p[0], q[1] - q[0]
    s = np.linalg.norm(dq) / np.linalg.norm(dp)
    theta = np.arctan2(dq[1], dq[0]) - np.arctan2(dp[1], dp[0])
    A = s * np.array([[np.cos(theta), np.sin(theta)], [-np.sin(theta), np.cos(theta)]])
    H = np.eye(3)
    H[:2, :2], H[:2, 2] = A, q[0] - A @ p[0]
    return H


similarity_without_scale = Mistake(
    "similarity_without_scale",
    "tests A^T A = I, which only an isometry passes: a similarity may scale, A = s R with "
    "A^T A = s^2 I",
)
similarity_last_row_ignored = Mistake(
    "similarity_last_row_ignored",
    "looks only at the upper-left 2x2 block: a similarity's last row is (0, 0, 1) up to scale, "
    "and any other last row makes the map projective",
)


@scale_not_divided_out.replaces("is_similarity")
def is_similarity_scale_not_removed(H):
    H = np.asarray(H, dtype=float)
    A = H[:2, :2]
    if not np.allclose(H[2], [0.0, 0.0, 1.0]):  # (0, 0, k) is fine for any k
        return False
    return bool(np.allclose(A.T @ A, np.linalg.det(A) * np.eye(2)) and np.linalg.det(A) > 0)


@reflection_accepted.replaces("is_similarity")
def is_similarity_reflection_accepted(H):
    H = np.asarray(H, dtype=float)
    if not np.allclose(H[2, :2], 0.0):
        return False
    A = H[:2, :2] / H[2, 2]
    s2 = (A.T @ A)[0, 0]
    return bool(np.allclose(A.T @ A, s2 * np.eye(2)))  # det A < 0 passes too


@similarity_without_scale.replaces("is_similarity")
def is_similarity_without_scale(H):
    H = np.asarray(H, dtype=float)
    if not np.allclose(H[2, :2], 0.0):
        return False
    A = H[:2, :2] / H[2, 2]
    return bool(np.allclose(A.T @ A, np.eye(2)) and np.linalg.det(A) > 0)


@similarity_last_row_ignored.replaces("is_similarity")
def is_similarity_last_row_ignored(H):
    H = np.asarray(H, dtype=float)
    A = H[:2, :2]
    return bool(np.allclose(A[0, 0], A[1, 1]) and np.allclose(A[0, 1], -A[1, 0]))


motion_not_inverted = Mistake(
    "motion_not_inverted",
    "multiplies P by the motion G itself: a world point X is seen by the moved camera where the "
    "old camera saw G^-1 X, so P' = P G^-1 (P G moves the scene, not the camera)",
)
rigid_inverse_transposed = Mistake(
    "rigid_inverse_transposed",
    "inverts the 4x4 motion by transposing it: R^-1 = R^T holds for the rotation block only; "
    "[R t; 0 1]^-1 = [R^T -R^T t; 0 1]",
)
inverse_translation_not_rotated = Mistake(
    "inverse_translation_not_rotated",
    "inverts [R t; 0 1] as [R^T -t; 0 1]: undoing the motion rotates back after removing the "
    "translation, so the inverse's translation is -R^T t",
)


@motion_not_inverted.replaces("moved_camera")
def moved_camera_not_inverted(P, G):
    return np.asarray(P, dtype=float) @ np.asarray(G, dtype=float)  # should be P G^-1


@rigid_inverse_transposed.replaces("moved_camera")
def moved_camera_transposed(P, G):
    return np.asarray(P, dtype=float) @ np.asarray(G, dtype=float).T


@inverse_translation_not_rotated.replaces("moved_camera")
def moved_camera_translation_not_rotated(P, G):
    G = np.asarray(G, dtype=float)
    inverse = np.eye(4)
    inverse[:3, :3], inverse[:3, 3] = G[:3, :3].T, -G[:3, 3]  # should be -R^T t
    return np.asarray(P, dtype=float) @ inverse


axis_from_column = Mistake(
    "axis_from_column",
    "takes the third column of M for the principal axis: the axis is the third row m3 (the "
    "normal of the principal plane), so the principal point is M m3",
)
world_z_vanishing_point = Mistake(
    "world_z_vanishing_point",
    "returns the vanishing point of the world's Z axis (the third column of P): the principal "
    "point is the vanishing point of the camera's own axis, the direction m3",
)


@axis_from_column.replaces("principal_point")
def principal_point_from_column(P):
    M = np.asarray(P, dtype=float)[:, :3]
    x = M @ M[:, 2]  # should be the row M[2]
    return x[:2] / x[2]


@world_z_vanishing_point.replaces("principal_point")
def principal_point_world_z(P):
    x = np.asarray(P, dtype=float)[:, 2]
    return x[:2] / x[2]


@no_perspective_divide.replaces("principal_point")
def principal_point_without_divide(P):
    M = np.asarray(P, dtype=float)[:, :3]
    return (M @ M[2])[:2]


tilt_reversed = Mistake(
    "tilt_reversed",
    "turns the directions by R^T instead of the camera's R (P = P_f [R | 0] sees the direction "
    "d as P_f R d), which mirrors the tilt and puts the horizon on the wrong side",
)


@no_perspective_divide.replaces("horizon_y")
def horizon_y_without_divide():
    f, theta = sp.symbols("f theta")
    return -f * sp.sin(theta)  # the y of (f a, -f sin b, cos b) before dividing by w


@normal_as_direction.replaces("horizon_y")
def horizon_y_normal_as_direction():
    f, theta = sp.symbols("f theta")
    return f * sp.cos(theta) / sp.sin(theta)  # the vanishing point of the normal (0, 1, 0)


@tilt_reversed.replaces("horizon_y")
def horizon_y_tilt_reversed():
    f, theta = sp.symbols("f theta")
    return f * sp.tan(theta)
