"""Mistakes with two views and calibration in practice (ps8): F from a pose or from two cameras,
epipoles, the eight-point algorithm, the pose from E, the absolute conic, PnP, the diagnosis."""

import numpy as np
import sympy as sp

from . import Mistake

F_R_t_order = Mistake(
    "F_R_t_order",
    "multiplies R [t]x instead of [t]x R: E = [t]x R, since x_c2 = R x_c1 + t rotates first and "
    "the cross product with t comes last",
)
F_left_K_not_transposed = Mistake(
    "F_left_K_not_transposed",
    "uses K2^-1 instead of K2^-T on the left of F: x2 = K2^-1 h(xi2) enters x2^T E x1 "
    "transposed, so F = K2^-T E K1^-1",
)
views_swapped = Mistake(
    "views_swapped",
    "swaps the two views: with x1 and x2 (or P1 and P2) exchanged F becomes F^T and the "
    "epipoles trade places; the constraint is h(xi2)^T F h(xi1) = 0, image 2 on the left",
)
F_not_rank_2 = Mistake(
    "F_not_rank_2",
    "does not enforce rank 2: a fundamental matrix is singular (its epipoles are its null "
    "vectors), so set the smallest singular value to zero",
)
no_cheirality_test = Mistake(
    "no_cheirality_test",
    "takes one of the four poses of E without the cheirality test: only one of them puts the "
    "triangulated points in front of both cameras",
)
omega_dual_confused = Mistake(
    "omega_dual_confused",
    "confuses the image of the absolute conic omega = (K K^T)^-1 with its dual omega* = K K^T",
)
pnp_ignores_K = Mistake(
    "pnp_ignores_K",
    "solves PnP on the raw pixels: with K known, turn the pixels into canonical coordinates "
    "K^-1 h(xi) first, then the 3x4 null vector is [R | t] up to scale",
)
blames_normalisation = Mistake(
    "blames_normalisation",
    "blames the missing normalisation: Hartley's normalisation changes a noisy estimate a "
    "little but cannot repair a degenerate configuration; coplanar points leave the DLT a "
    "whole family of exact solutions",
)


@F_R_t_order.replaces("fundamental_from_pose")
def fundamental_from_pose_R_first(K1, K2, R, t):
    K1, K2, R, t = (np.asarray(a, dtype=float) for a in (K1, K2, R, t))
    t_cross = np.array([[0.0, -t[2], t[1]], [t[2], 0.0, -t[0]], [-t[1], t[0], 0.0]])
    return np.linalg.inv(K2).T @ R @ t_cross @ np.linalg.inv(K1)   # should be t_cross @ R


@F_left_K_not_transposed.replaces("fundamental_from_pose")
def fundamental_from_pose_K2_inverse(K1, K2, R, t):
    K1, K2, R, t = (np.asarray(a, dtype=float) for a in (K1, K2, R, t))
    t_cross = np.array([[0.0, -t[2], t[1]], [t[2], 0.0, -t[0]], [-t[1], t[0], 0.0]])
    return np.linalg.inv(K2) @ t_cross @ R @ np.linalg.inv(K1)      # should be inv(K2).T


@views_swapped.replaces("fundamental_from_cameras")
def fundamental_from_cameras_swapped(P1, P2):
    P1, P2 = np.asarray(P1, dtype=float), np.asarray(P2, dtype=float)
    C2 = np.linalg.svd(P2)[2][-1]                   # the roles of the cameras exchanged
    e1 = P1 @ C2
    e1_cross = np.array([[0.0, -e1[2], e1[1]], [e1[2], 0.0, -e1[0]], [-e1[1], e1[0], 0.0]])
    return e1_cross @ P1 @ np.linalg.pinv(P2)


@views_swapped.replaces("epipoles")
def epipoles_swapped(F):
    F = np.asarray(F, dtype=float)
    U, _, Vt = np.linalg.svd(F)
    return np.array([U[:, -1], Vt[-1]])             # e2 first: the null vector of F^T


@views_swapped.replaces("eight_point")
def eight_point_swapped(x1, x2):
    x1, x2 = np.asarray(x2, dtype=float), np.asarray(x1, dtype=float)   # the views exchanged

    def similarity(points):
        c = points.mean(axis=0)
        s = np.sqrt(2.0) / np.mean(np.linalg.norm(points - c, axis=1))
        return np.array([[s, 0.0, -s * c[0]], [0.0, s, -s * c[1]], [0.0, 0.0, 1.0]])

    T1, T2 = similarity(x1), similarity(x2)
    a = np.hstack([x1, np.ones((len(x1), 1))]) @ T1.T
    b = np.hstack([x2, np.ones((len(x2), 1))]) @ T2.T
    A = (b[:, :, None] * a[:, None, :]).reshape(len(a), 9)
    U, s, Vt = np.linalg.svd(np.linalg.svd(A)[2][-1].reshape(3, 3))
    return T2.T @ U @ np.diag([s[0], s[1], 0.0]) @ Vt @ T1


@F_left_K_not_transposed.replaces("epipolar_constraint")
def epipolar_constraint_K_inverse():
    f, b = sp.symbols("f b", positive=True)
    x1, y1, x2, y2, p_x, p_y = sp.symbols("x1 y1 x2 y2 p_x p_y", real=True)
    K = sp.Matrix([[f, 0, p_x], [0, f, p_y], [0, 0, 1]])
    t_cross = sp.Matrix([[0, 0, 0], [0, 0, b], [0, -b, 0]])
    F = K.inv() * t_cross * K.inv()                 # should be K.inv().T on the left
    return sp.Matrix([[x2, y2, 1]]) * F * sp.Matrix([x1, y1, 1])


@F_not_rank_2.replaces("enforce_rank_2")
def enforce_rank_2_skipped(F):
    return np.asarray(F, dtype=float)               # the linear estimate as it came


@no_cheirality_test.replaces("pose_from_essential")
def pose_from_essential_first(E, K1, K2, x1, x2):
    U, _, Vt = np.linalg.svd(np.asarray(E, dtype=float))
    U, Vt = U * np.sign(np.linalg.det(U)), Vt * np.sign(np.linalg.det(Vt))
    W = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    return np.column_stack([U @ W @ Vt, U[:, 2]])   # the first of four, never tested


@omega_dual_confused.replaces("absolute_conic")
def absolute_conic_dual(K):
    K = np.asarray(K, dtype=float)
    return K @ K.T


@omega_dual_confused.replaces("calibration_from_vanishing")
def calibration_from_vanishing_dual(v1, v2, v3):
    v = [np.append(np.asarray(p, dtype=float), 1.0) for p in (v1, v2, v3)]
    rows = [[a[0] * b[0] + a[1] * b[1], a[0] * b[2] + a[2] * b[0], a[1] * b[2] + a[2] * b[1],
             a[2] * b[2]] for a, b in ((v[0], v[1]), (v[0], v[2]), (v[1], v[2]))]
    w1, w2, w3, w4 = np.linalg.svd(np.array(rows))[2][-1]
    omega = np.array([[w1, 0.0, w2], [0.0, w1, w3], [w2, w3, w4]]) * np.sign(w1)
    J = np.flipud(np.eye(3))
    K = J @ np.linalg.cholesky(J @ omega @ J) @ J   # K K^T = omega: should be omega^-1
    return K / K[2, 2]


@pnp_ignores_K.replaces("pnp_pose")
def pnp_pose_pixels(K, X, pixels):
    X, x = np.asarray(X, dtype=float), np.asarray(pixels, dtype=float)
    Xh = np.hstack([X, np.ones((len(X), 1))])
    zero = np.zeros_like(Xh)
    A = np.vstack([np.hstack([Xh, zero, -x[:, :1] * Xh]),   # pixels, not K^-1 h(xi)
                   np.hstack([zero, Xh, -x[:, 1:] * Xh])])
    M = np.linalg.svd(A)[2][-1].reshape(3, 4)
    M = M if np.mean(Xh @ M[2]) > 0 else -M
    U, s, Vt = np.linalg.svd(M[:, :3])
    R = U @ np.diag([1.0, 1.0, np.linalg.det(U @ Vt)]) @ Vt
    return np.column_stack([R, M[:, 3] / s.mean()])


@blames_normalisation.replaces("diagnosis")
def diagnosis_normalisation():
    return sp.Symbol("normalisation")
