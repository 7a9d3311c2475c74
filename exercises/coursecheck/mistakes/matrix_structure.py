"""Mistakes in reading a transformation or a camera off the structure of its matrix: the fixed
point of a rotation, a similarity from two points, which family a matrix belongs to, a camera
after it moves, the principal point, the horizon (problem sets 2 and 4)."""

import numpy as np

from . import Mistake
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
