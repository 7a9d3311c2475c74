"""Mistakes in the projection matrix and in projecting points."""

import numpy as np

from . import Mistake
from .extrinsics import wrong_sign_of_C

no_perspective_divide = Mistake(
    "no_perspective_divide",
    "returns the first two homogeneous coordinates without dividing by the third "
    "(the perspective divide)",
)


first_singular_vector = Mistake(
    "first_singular_vector",
    "takes the first right-singular vector (largest singular value) instead of the last one "
    "(smallest, 0 for the null space)",
)
direction_w_one = Mistake(
    "direction_w_one",
    "appends 1 to the direction d, which makes (d, 1) a finite point: a direction is the point "
    "at infinity (d, 0)",
)
not_normalised = Mistake(
    "not_normalised",
    "returns K without dividing it by K[2, 2]: P is known only up to scale, and K must be "
    "normalised so that K[2, 2] = 1",
)
rq_no_sign_fix = Mistake(
    "rq_no_sign_fix",
    "keeps the signs RQ happens to give: fix them with D = diag(sign(diag K)), K D and D R, "
    "so that the diagonal of K is positive",
)
rq_K_sign_only = Mistake(
    "rq_K_sign_only",
    "fixes the signs of K (K D) but not of R (D R): K R = (K D)(D R) only when both change",
)
det_sign_not_fixed = Mistake(
    "det_sign_not_fixed",
    "does not fix det R = -1, which comes from a P with det M < 0: P and -P are the same "
    "camera, so take R = -R",
)


@wrong_sign_of_C.replaces("camera_center")
def camera_center_plus(P):
    P = np.asarray(P, dtype=float)
    return np.linalg.solve(P[:, :3], P[:, 3])


@first_singular_vector.replaces("null_vector")
def null_vector_first(P):
    _, _, vt = np.linalg.svd(np.asarray(P, dtype=float))
    return vt[0]


@direction_w_one.replaces("vanishing_point")
def vanishing_point_w_one(P, d):
    return np.asarray(P, dtype=float) @ np.append(np.asarray(d, dtype=float), 1.0)


@not_normalised.replaces("decompose_projection")
def decompose_projection_not_normalised(P):
    P = np.asarray(P, dtype=float)
    M = P[:, :3]
    flip = np.flipud(np.eye(3))
    Q, U = np.linalg.qr((flip @ M).T)
    K, R = flip @ U.T @ flip, flip @ Q.T
    D = np.diag(np.sign(np.diag(K)))
    K, R = K @ D, D @ R
    if np.linalg.det(R) < 0:
        R = -R
    return K, R, np.linalg.solve(M, -P[:, 3])   # K not divided by K[2, 2]


@rq_no_sign_fix.replaces("decompose_projection")
def decompose_projection_no_sign_fix(P):
    P = np.asarray(P, dtype=float)
    M = P[:, :3]
    flip = np.flipud(np.eye(3))
    Q, U = np.linalg.qr((flip @ M).T)
    K, R = flip @ U.T @ flip, flip @ Q.T      # no D = diag(sign(diag K))
    if np.linalg.det(R) < 0:
        R = -R
    return K / K[2, 2], R, np.linalg.solve(M, -P[:, 3])


@rq_K_sign_only.replaces("decompose_projection")
def decompose_projection_K_sign_only(P):
    P = np.asarray(P, dtype=float)
    M = P[:, :3]
    flip = np.flipud(np.eye(3))
    Q, U = np.linalg.qr((flip @ M).T)
    K, R = flip @ U.T @ flip, flip @ Q.T
    K = K @ np.diag(np.sign(np.diag(K)))      # R should become D R too
    if np.linalg.det(R) < 0:
        R = -R
    return K / K[2, 2], R, np.linalg.solve(M, -P[:, 3])


@det_sign_not_fixed.replaces("decompose_projection")
def decompose_projection_det_not_fixed(P):
    P = np.asarray(P, dtype=float)
    M = P[:, :3]
    flip = np.flipud(np.eye(3))
    Q, U = np.linalg.qr((flip @ M).T)
    K, R = flip @ U.T @ flip, flip @ Q.T
    D = np.diag(np.sign(np.diag(K)))
    K, R = K @ D, D @ R                       # det R may still be -1
    return K / K[2, 2], R, np.linalg.solve(M, -P[:, 3])


@wrong_sign_of_C.replaces("decompose_projection")
def decompose_projection_plus_C(P):
    P = np.asarray(P, dtype=float)
    M = P[:, :3]
    flip = np.flipud(np.eye(3))
    Q, U = np.linalg.qr((flip @ M).T)
    K, R = flip @ U.T @ flip, flip @ Q.T
    D = np.diag(np.sign(np.diag(K)))
    K, R = K @ D, D @ R
    if np.linalg.det(R) < 0:
        R = -R
    return K / K[2, 2], R, np.linalg.solve(M, P[:, 3])   # C solves M C = -p4


normal_as_direction = Mistake(
    "normal_as_direction",
    "projects the plane's normal as a direction, M n (the vanishing point of the normal): the "
    "vanishing line is l = M^-T n, the line on which every direction inside the plane vanishes",
)
transpose_without_inverse = Mistake(
    "transpose_without_inverse",
    "uses M^T n instead of M^-T n: l^T (M d) = n^T d needs l = M^-T n (M^T = M^-1 only for a "
    "rotation)",
)
det_M_zero = Mistake(
    "det_M_zero",
    "calls a camera degenerate when det M = 0: an affine camera has det M = 0 and is a fine "
    "camera of rank 3; degenerate means rank P < 3 (a zero singular value of P)",
)
naive_w_sign = Mistake(
    "naive_w_sign",
    "calls a point behind the camera when w < 0: P and -P are the same camera, so the depth "
    "sign is sign(det M) w",
)


@normal_as_direction.replaces("vanishing_line")
def vanishing_line_normal_as_direction(P, n):
    return np.asarray(P, dtype=float)[:, :3] @ np.asarray(n, dtype=float)


@transpose_without_inverse.replaces("vanishing_line")
def vanishing_line_transpose_without_inverse(P, n):
    return np.asarray(P, dtype=float)[:, :3].T @ np.asarray(n, dtype=float)


@det_M_zero.replaces("is_degenerate")
def is_degenerate_det_M(P):
    M = np.asarray(P, dtype=float)[:, :3]
    return bool(abs(np.linalg.det(M)) <= 1e-9 * np.linalg.norm(M) ** 3)


@naive_w_sign.replaces("behind_camera")
def behind_camera_naive_w(P, X):
    X = np.asarray(X, dtype=float)
    return np.hstack([X, np.ones((len(X), 1))]) @ np.asarray(P, dtype=float)[2] < 0
