"""Mistakes with two cameras: relative pose, the rotation homography, rays and triangulation."""

import numpy as np

from . import Mistake
from .camera import first_singular_vector, naive_w_sign, no_perspective_divide
from .extrinsics import R_instead_of_R_transpose
from .homogeneous import drop_w_without_dividing
from .intrinsics import K_instead_of_K_inverse

relative_pose_inverted = Mistake(
    "relative_pose_inverted",
    "returns the motion from camera 2 to camera 1 (R1 R2^T, R1 (C2 - C1)) instead of from "
    "camera 1 to camera 2 (R2 R1^T, R2 (C1 - C2))",
)
translation_not_rotated = Mistake(
    "translation_not_rotated",
    "uses t = C1 - C2 for the relative translation: a difference of world points must be "
    "rotated into camera 2's frame, t = R2 (C1 - C2)",
)
homography_K_not_inverted = Mistake(
    "homography_K_not_inverted",
    "writes M2 M1 (K2 R K1) instead of M2 M1^-1 (K2 R K1^-1): the pixels of camera 1 must "
    "first be turned back into ray directions by M1^-1",
)
homography_backwards = Mistake(
    "homography_backwards",
    "returns M1 M2^-1, which maps camera 2's pixels to camera 1's: P2 = H P1 gives "
    "H = M2 M1^-1",
)
rays_behind_kept = Mistake(
    "rays_behind_kept",
    "keeps every pixel: H maps a ray behind camera 2 to a pixel too (the pixel of the opposite "
    "ray), so drop the rays whose depth sign in camera 2, sign(det M) w, is negative",
)
homography_R_transposed = Mistake(
    "homography_R_transposed",
    "uses R^T (the rotation from camera 2 to camera 1) in K2 R K1^-1",
)
closest_point_on_first_ray = Mistake(
    "closest_point_on_first_ray",
    "returns the closest point on the first ray instead of the midpoint of the shortest "
    "segment between the two rays",
)
ray_angle_ignores_K = Mistake(
    "ray_angle_ignores_K",
    "measures the angle between the homogeneous pixel vectors (x, y, 1): pixels are not "
    "directions until K^-1 turns them into canonical coordinates",
)


@relative_pose_inverted.replaces("relative_pose")
def relative_pose_backwards(R1, C1, R2, C2):
    R1, C1, R2, C2 = (np.asarray(a, dtype=float) for a in (R1, C1, R2, C2))
    G = np.eye(4)
    G[:3, :3] = R1 @ R2.T
    G[:3, 3] = R1 @ (C2 - C1)
    return G


@translation_not_rotated.replaces("relative_pose")
def relative_pose_world_translation(R1, C1, R2, C2):
    R1, C1, R2, C2 = (np.asarray(a, dtype=float) for a in (R1, C1, R2, C2))
    G = np.eye(4)
    G[:3, :3] = R2 @ R1.T
    G[:3, 3] = C1 - C2
    return G


@homography_K_not_inverted.replaces("rotation_homography")
def rotation_homography_M(P1, P2):
    return np.asarray(P2, dtype=float)[:, :3] @ np.asarray(P1, dtype=float)[:, :3]


@homography_backwards.replaces("rotation_homography")
def rotation_homography_backwards(P1, P2):
    P1, P2 = np.asarray(P1, dtype=float), np.asarray(P2, dtype=float)
    return P1[:, :3] @ np.linalg.inv(P2[:, :3])


@no_perspective_divide.replaces("pixels_in_rotated_view")
def pixels_in_rotated_view_no_divide(P1, P2, pixels):
    P1, P2, pixels = (np.asarray(a, dtype=float) for a in (P1, P2, pixels))
    x = np.hstack([pixels, np.ones((len(pixels), 1))]) @ (P2[:, :3] @ np.linalg.inv(P1[:, :3])).T
    in_front = np.linalg.det(P1[:, :3]) * np.linalg.det(P2[:, :3]) * x[:, 2] > 0
    return x[in_front, :2]


@naive_w_sign.replaces("pixels_in_rotated_view")
def pixels_in_rotated_view_naive_w(P1, P2, pixels):
    P1, P2, pixels = (np.asarray(a, dtype=float) for a in (P1, P2, pixels))
    x = np.hstack([pixels, np.ones((len(pixels), 1))]) @ (P2[:, :3] @ np.linalg.inv(P1[:, :3])).T
    x = x[x[:, 2] > 0]                              # w > 0, whatever the signs of P1 and P2
    return x[:, :2] / x[:, 2:]


@rays_behind_kept.replaces("pixels_in_rotated_view")
def pixels_in_rotated_view_all(P1, P2, pixels):
    P1, P2, pixels = (np.asarray(a, dtype=float) for a in (P1, P2, pixels))
    x = np.hstack([pixels, np.ones((len(pixels), 1))]) @ (P2[:, :3] @ np.linalg.inv(P1[:, :3])).T
    return x[:, :2] / x[:, 2:]


@R_instead_of_R_transpose.replaces("ray_directions")
def ray_directions_R(K, R, pixels):
    K, R, pixels = (np.asarray(a, dtype=float) for a in (K, R, pixels))
    x = np.linalg.solve(K, np.hstack([pixels, np.ones((len(pixels), 1))]).T).T
    d = x @ R.T                                     # R x instead of R^T x
    return d / np.linalg.norm(d, axis=1, keepdims=True)


@K_instead_of_K_inverse.replaces("ray_directions")
def ray_directions_K(K, R, pixels):
    K, R, pixels = (np.asarray(a, dtype=float) for a in (K, R, pixels))
    x = np.hstack([pixels, np.ones((len(pixels), 1))]) @ K.T
    d = x @ R
    return d / np.linalg.norm(d, axis=1, keepdims=True)


@closest_point_on_first_ray.replaces("ray_midpoint")
def ray_midpoint_first_ray(C1, d1, C2, d2):
    C1, d1, C2, d2 = (np.asarray(a, dtype=float) for a in (C1, d1, C2, d2))
    out = []
    for a, b in zip(d1, d2, strict=True):
        A = np.column_stack([a, -b])
        s, _ = np.linalg.lstsq(A, C2 - C1, rcond=None)[0]
        out.append(C1 + s * a)
    return np.array(out)


@first_singular_vector.replaces("triangulate")
def triangulate_first_vector(P1, P2, x1, x2):
    P1, P2, x1, x2 = (np.asarray(a, dtype=float) for a in (P1, P2, x1, x2))
    out = []
    for (u1, v1), (u2, v2) in zip(x1, x2, strict=True):
        A = np.array([u1 * P1[2] - P1[0], v1 * P1[2] - P1[1],
                      u2 * P2[2] - P2[0], v2 * P2[2] - P2[1]])
        X = np.linalg.svd(A)[2][0]
        out.append(X[:3] / X[3])
    return np.array(out)


@drop_w_without_dividing.replaces("triangulate")
def triangulate_no_divide(P1, P2, x1, x2):
    P1, P2, x1, x2 = (np.asarray(a, dtype=float) for a in (P1, P2, x1, x2))
    out = []
    for (u1, v1), (u2, v2) in zip(x1, x2, strict=True):
        A = np.array([u1 * P1[2] - P1[0], v1 * P1[2] - P1[1],
                      u2 * P2[2] - P2[0], v2 * P2[2] - P2[1]])
        out.append(np.linalg.svd(A)[2][-1][:3])
    return np.array(out)


@K_instead_of_K_inverse.replaces("ray_angle")
def ray_angle_K(K, x1, x2):
    K, x1, x2 = (np.asarray(a, dtype=float) for a in (K, x1, x2))
    a = np.hstack([x1, np.ones((len(x1), 1))]) @ K.T
    b = np.hstack([x2, np.ones((len(x2), 1))]) @ K.T
    cos = np.sum(a * b, axis=1) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))
    return np.arccos(np.clip(cos, -1.0, 1.0))


@ray_angle_ignores_K.replaces("ray_angle")
def ray_angle_pixels(K, x1, x2):
    x1, x2 = (np.asarray(a, dtype=float) for a in (x1, x2))
    a = np.hstack([x1, np.ones((len(x1), 1))])
    b = np.hstack([x2, np.ones((len(x2), 1))])
    cos = np.sum(a * b, axis=1) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))
    return np.arccos(np.clip(cos, -1.0, 1.0))
