"""Mistakes in calibrating a camera: the normalised DLT, its RQ step and the reprojection error."""

import numpy as np

from . import Mistake
from .camera import (
    det_sign_not_fixed,
    first_singular_vector,
    no_perspective_divide,
    not_normalised,
    rq_K_sign_only,
    rq_no_sign_fix,
)
from .extrinsics import wrong_sign_of_C

translation_not_scaled = Mistake(
    "translation_not_scaled",
    "puts -c instead of -s c in the normalising similarity: T = S T_c scales the translation "
    "too, T = [s I, -s c; 0, 1]",
)
no_hartley_normalisation = Mistake(
    "no_hartley_normalisation",
    "solves the DLT on the raw coordinates, without Hartley's normalisation of the pixels and "
    "world points (centroid at 0, mean distance sqrt(2) and sqrt(3))",
)
squared_distances = Mistake(
    "squared_distances",
    "returns the squared distances |e(P h(X_i)) - xi_i|^2: the reprojection error of a "
    "correspondence is the distance itself, in pixels (square it only to sum for the RMS)",
)
cross_product_reversed = Mistake(
    "cross_product_reversed",
    "writes the rows of P h(X) x h(xi) instead of h(xi) x P h(X): the cross product changes "
    "sign when its factors swap",
)
p_stacked_by_columns = Mistake(
    "p_stacked_by_columns",
    "stacks the columns of P into p (vec P) instead of its rows p1, p2, p3: the coefficient "
    "of row j of P is a multiple of h(X)^T, in entries 4(j-1)+1 to 4j of p",
)
not_denormalised = Mistake(
    "not_denormalised",
    "returns the camera of the normalised coordinates: undo the normalisation, "
    "P = T^-1 P~ U",
)
denormalised_backwards = Mistake(
    "denormalised_backwards",
    "undoes the normalisation with the similarities the wrong way round, P = T P~ U^-1: P~ maps "
    "normalised world points U h(X) to normalised pixels T h(xi), so P = T^-1 P~ U",
)
rms_distance_normalisation = Mistake(
    "rms_distance_normalisation",
    "scales the points to an RMS distance of sqrt(n) from their centroid: the task's convention "
    "(Hartley's, as in the book) is a mean distance of sqrt(n)",
)
mean_instead_of_rms = Mistake(
    "mean_instead_of_rms",
    "returns the mean of the reprojection errors: the RMS error is the square root of the mean "
    "of their squares, sqrt(sum e_i^2 / N), never smaller than the mean",
)


@translation_not_scaled.replaces("normalization_matrix")
def normalization_matrix_translation_not_scaled(points):
    points = np.asarray(points, dtype=float)
    n = points.shape[1]
    c = points.mean(axis=0)
    s = np.sqrt(n) / np.mean(np.linalg.norm(points - c, axis=1))
    T = np.eye(n + 1)
    T[:n, :n] *= s
    T[:n, n] = -c                                   # should be -s c
    return T


@no_hartley_normalisation.replaces("dlt_projection")
def dlt_projection_raw(X, pixels):
    X, pixels = np.asarray(X, dtype=float), np.asarray(pixels, dtype=float)
    Xh = np.hstack([X, np.ones((len(X), 1))])
    zero = np.zeros_like(Xh)
    A = np.vstack([np.hstack([Xh, zero, -pixels[:, :1] * Xh]),
                   np.hstack([zero, Xh, -pixels[:, 1:] * Xh])])
    return np.linalg.svd(A)[2][-1].reshape(3, 4)


@first_singular_vector.replaces("dlt_projection")
def dlt_projection_first_vector(X, pixels):
    X, pixels = np.asarray(X, dtype=float), np.asarray(pixels, dtype=float)
    n3, n2 = X.shape[1], pixels.shape[1]
    U, T = np.eye(n3 + 1), np.eye(n2 + 1)
    for M, pts in ((U, X), (T, pixels)):
        c = pts.mean(axis=0)
        s = np.sqrt(pts.shape[1]) / np.mean(np.linalg.norm(pts - c, axis=1))
        M[:-1, :-1] *= s
        M[:-1, -1] = -s * c
    Xh = np.hstack([X, np.ones((len(X), 1))]) @ U.T
    xh = np.hstack([pixels, np.ones((len(pixels), 1))]) @ T.T
    zero = np.zeros_like(Xh)
    A = np.vstack([np.hstack([Xh, zero, -xh[:, :1] * Xh]),
                   np.hstack([zero, Xh, -xh[:, 1:2] * Xh])])
    P = np.linalg.svd(A)[2][0].reshape(3, 4)        # the largest singular value's vector
    return np.linalg.solve(T, P) @ U


@not_denormalised.replaces("dlt_projection")
def dlt_projection_normalised_coordinates(X, pixels):
    X, pixels = np.asarray(X, dtype=float), np.asarray(pixels, dtype=float)
    n3, n2 = X.shape[1], pixels.shape[1]
    U, T = np.eye(n3 + 1), np.eye(n2 + 1)
    for M, pts in ((U, X), (T, pixels)):
        c = pts.mean(axis=0)
        s = np.sqrt(pts.shape[1]) / np.mean(np.linalg.norm(pts - c, axis=1))
        M[:-1, :-1] *= s
        M[:-1, -1] = -s * c
    Xh = np.hstack([X, np.ones((len(X), 1))]) @ U.T
    xh = np.hstack([pixels, np.ones((len(pixels), 1))]) @ T.T
    zero = np.zeros_like(Xh)
    A = np.vstack([np.hstack([Xh, zero, -xh[:, :1] * Xh]),
                   np.hstack([zero, Xh, -xh[:, 1:2] * Xh])])
    return np.linalg.svd(A)[2][-1].reshape(3, 4)    # T^-1 P~ U never applied


@rq_no_sign_fix.replaces("calibration_from_camera")
def calibration_from_camera_no_signs(P):
    P = np.asarray(P, dtype=float)
    M = P[:, :3] if np.linalg.det(P[:, :3]) > 0 else -P[:, :3]
    J = np.flipud(np.eye(3))
    Q, U = np.linalg.qr((J @ M).T)
    K = J @ U.T @ J                                 # diag(K) may be negative
    return K / K[2, 2]


@rq_K_sign_only.replaces("rotation_from_camera")
def rotation_from_camera_K_signs_only(P):
    P = np.asarray(P, dtype=float)
    M = P[:, :3] if np.linalg.det(P[:, :3]) > 0 else -P[:, :3]
    J = np.flipud(np.eye(3))
    Q, U = np.linalg.qr((J @ M).T)
    return J @ Q.T                   # K became K D, but R is not turned into D R


@not_normalised.replaces("calibration_from_camera")
def calibration_from_camera_not_normalised(P):
    P = np.asarray(P, dtype=float)
    M = P[:, :3] if np.linalg.det(P[:, :3]) > 0 else -P[:, :3]
    J = np.flipud(np.eye(3))
    Q, U = np.linalg.qr((J @ M).T)
    K = J @ U.T @ J
    return K @ np.diag(np.sign(np.diag(K)))         # K not divided by K[2, 2]


@det_sign_not_fixed.replaces("rotation_from_camera")
def rotation_from_camera_det_not_fixed(P):
    M = np.asarray(P, dtype=float)[:, :3]           # det M < 0 is never turned round
    J = np.flipud(np.eye(3))
    Q, U = np.linalg.qr((J @ M).T)
    K, R = J @ U.T @ J, J @ Q.T
    return np.diag(np.sign(np.diag(K))) @ R


@no_perspective_divide.replaces("reprojection_errors")
def reprojection_errors_no_divide(P, X, pixels):
    P, X, pixels = (np.asarray(a, dtype=float) for a in (P, X, pixels))
    x = np.hstack([X, np.ones((len(X), 1))]) @ P.T
    return np.linalg.norm(x[:, :2] - pixels, axis=1)


@squared_distances.replaces("reprojection_errors")
def reprojection_errors_squared(P, X, pixels):
    P, X, pixels = (np.asarray(a, dtype=float) for a in (P, X, pixels))
    x = np.hstack([X, np.ones((len(X), 1))]) @ P.T
    return np.sum((x[:, :2] / x[:, 2:] - pixels) ** 2, axis=1)


@wrong_sign_of_C.replaces("calibrated_C")
def calibrated_C_plus(X, pixels):
    X, pixels = np.asarray(X, dtype=float), np.asarray(pixels, dtype=float)
    U, T = np.eye(4), np.eye(3)
    for M, pts in ((U, X), (T, pixels)):
        c = pts.mean(axis=0)
        s = np.sqrt(pts.shape[1]) / np.mean(np.linalg.norm(pts - c, axis=1))
        M[:-1, :-1] *= s
        M[:-1, -1] = -s * c
    Xh = np.hstack([X, np.ones((len(X), 1))]) @ U.T
    xh = np.hstack([pixels, np.ones((len(pixels), 1))]) @ T.T
    zero = np.zeros_like(Xh)
    A = np.vstack([np.hstack([Xh, zero, -xh[:, :1] * Xh]),
                   np.hstack([zero, Xh, -xh[:, 1:2] * Xh])])
    P = np.linalg.solve(T, np.linalg.svd(A)[2][-1].reshape(3, 4)) @ U
    return np.linalg.solve(P[:, :3], P[:, 3])        # C solves M C = -p4



# Each variant is a whole solution cell, as a student writes it (numpy only; see
# tests/test_mistakes.py), hence the normalisation written out in each.
@rms_distance_normalisation.replaces("normalization_matrix")
def normalization_matrix_rms_distance(points):
    points = np.asarray(points, dtype=float)
    n = points.shape[1]
    c = points.mean(axis=0)
    s = np.sqrt(n) / np.sqrt(np.mean(np.sum((points - c) ** 2, axis=1)))   # the RMS distance
    T = np.eye(n + 1)
    T[:n, :n] *= s
    T[:n, n] = -s * c
    return T


@denormalised_backwards.replaces("dlt_projection")
def dlt_projection_denormalised_backwards(X, pixels):
    X, pixels = np.asarray(X, dtype=float), np.asarray(pixels, dtype=float)
    U, T = np.eye(X.shape[1] + 1), np.eye(pixels.shape[1] + 1)
    for M, pts in ((U, X), (T, pixels)):
        c = pts.mean(axis=0)
        s = np.sqrt(pts.shape[1]) / np.mean(np.linalg.norm(pts - c, axis=1))
        M[:-1, :-1] *= s
        M[:-1, -1] = -s * c
    Xh = np.hstack([X, np.ones((len(X), 1))]) @ U.T
    xh = np.hstack([pixels, np.ones((len(pixels), 1))]) @ T.T
    zero = np.zeros_like(Xh)
    A = np.vstack([np.hstack([Xh, zero, -xh[:, :1] * Xh]),
                   np.hstack([zero, Xh, -xh[:, 1:2] * Xh])])
    return T @ np.linalg.svd(A)[2][-1].reshape(3, 4) @ np.linalg.inv(U)   # not T^-1 P~ U


@mean_instead_of_rms.replaces("rms_error")
def rms_error_mean(X, pixels):
    X, pixels = np.asarray(X, dtype=float), np.asarray(pixels, dtype=float)
    U, T = np.eye(4), np.eye(3)
    for M, pts in ((U, X), (T, pixels)):
        c = pts.mean(axis=0)
        s = np.sqrt(pts.shape[1]) / np.mean(np.linalg.norm(pts - c, axis=1))
        M[:-1, :-1] *= s
        M[:-1, -1] = -s * c
    Xh = np.hstack([X, np.ones((len(X), 1))])
    xh = np.hstack([pixels, np.ones((len(pixels), 1))]) @ T.T
    zero = np.zeros_like(Xh)
    A = np.vstack([np.hstack([Xh @ U.T, zero, -xh[:, :1] * (Xh @ U.T)]),
                   np.hstack([zero, Xh @ U.T, -xh[:, 1:2] * (Xh @ U.T)])])
    P = np.linalg.solve(T, np.linalg.svd(A)[2][-1].reshape(3, 4)) @ U
    x = Xh @ P.T
    errors = np.linalg.norm(x[:, :2] / x[:, 2:] - pixels, axis=1)
    return float(np.mean(errors))                    # not sqrt(mean(errors ** 2))
