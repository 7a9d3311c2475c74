"""Correct work written another way earns full marks; the catalogued mistakes still do not.

For every autograded part of every set, :data:`ALTERNATIVES` holds a correct solution written
differently from the instructor's: other algebra, another equation choice, a library routine
(``scipy.linalg.rq``, ``np.linalg.eigh`` instead of the SVD, ``scipy.spatial.transform``), or
an answer scaled or signed differently where the quantity is defined only up to scale and the
notebook's visible tests do not fix the scale. Each is scored through the course's own scoring
(``scoring.cases_for`` / ``score_cases``) on :data:`SEEDS` seeded case sets and must earn full
marks on all, pass the notebook's public self-check and the visible tests of its test cell.
The catalogued mistakes, scored the same way on the same seeds, must lose points and be named
on every seed: no flake in either direction. How each part is graded, and why, is the table
"How each part is graded" in ARCHITECTURE.md.
"""

from __future__ import annotations

import contextlib
import functools
import io
import json
import re
import sys
import warnings
from pathlib import Path

import nbformat
import numpy as np
import pytest
import scipy.linalg
import sympy as sp
from coursecheck import kernel, public, scoring, selfcheck
from coursecheck.mistakes import MISTAKES
from coursecheck.parts import ASSIGNMENTS, PARTS, notebook_of, parts_of
from coursecheck.parts import ps1_homogeneous as ps1
from coursecheck.parts import ps2_transformations as ps2
from coursecheck.parts import ps4_projection_matrix as ps4
from coursecheck.properties import NearScene
from scipy.spatial.transform import Rotation

#: Seeds of the hidden case sets every alternative and every mistake is scored on.
SEEDS = range(20)

SOURCE = Path(__file__).resolve().parents[1] / "exercises" / "source"
_HIDDEN = re.compile(r"### BEGIN HIDDEN TESTS.*?### END HIDDEN TESTS", re.S)


def _a(x):
    return np.asarray(x, dtype=float)


def _h(x):
    """Rows to homogeneous rows (w = 1), written with np.pad."""
    return np.pad(_a(x), ((0, 0), (0, 1)), constant_values=1.0)


def _skew(w):
    return np.cross(np.eye(3), _a(w))  # row i is e_i x w = -(w x e_i): [w]x, skew-symmetric


# ps1 ---------------------------------------------------------------------------------------

def to_homogeneous(points):
    return np.column_stack([_a(points), np.ones(len(points))])


def from_homogeneous(points):
    X = _a(points)
    return (X.T[:-1] / X.T[-1]).T


def are_projectively_equal(a, b):
    a, b = _a(a), _a(b)                             # every 2x2 minor of [a; b] vanishes
    minors = np.outer(a, b) - np.outer(b, a)
    return bool(np.abs(minors).max() <= 1e-6 * np.linalg.norm(a) * np.linalg.norm(b))


def is_at_infinity(points):
    X = _a(points)
    return np.abs(X[..., -1]) <= 1e-300 * np.linalg.norm(X, axis=-1)


def direction_angle(points):
    a, b = _a(points)[:, 0], _a(points)[:, 1]
    flip = (b < 0) | ((b == 0) & (a < 0))          # the representative in the upper half plane
    a, b = np.where(flip, -a, a), np.where(flip, -b, b)
    return np.degrees(np.arccos(a / np.hypot(a, b)))


def euclidean_distance(x, y):
    x, y = _a(x), _a(y)
    return np.hypot.reduce(x[:, :-1] / x[:, -1:] - y[:, :-1] / y[:, -1:], axis=1)


def _e_of_scaled():
    x, y, w = ps1.x, ps1.y, ps1.w
    row = [sum(ps1.M[i, j] * v for j, v in enumerate((x, y, 1))) for i in range(3)]
    return sp.Matrix([row[0] * w / (row[2] * w), row[1] * w / (row[2] * w)])


# ps2 ---------------------------------------------------------------------------------------

def apply_transform(M, points):
    M, X = _a(M), _a(points)
    image = X @ M[:, :-1].T + M[:, -1]
    return image[:, :-1] / image[:, -1:]


def rotate_about_point(theta, c):
    c = _a(c)
    R = np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
    return np.block([[R, (c - R @ c)[:, None]], [np.zeros((1, 2)), 1.0]])


def rotation_center(G):
    G = _a(G)                                      # the eigenvector of eigenvalue G[2, 2]
    values, vectors = np.linalg.eig(G)
    v = vectors[:, np.argmin(np.abs(values - G[2, 2]))].real
    return v[:2] / v[2]


def similarity_from_two_points(p, q):
    p, q = _a(p) @ [1.0, 1j], _a(q) @ [1.0, 1j]    # z -> a z + b in complex numbers
    a = (q[1] - q[0]) / (p[1] - p[0])
    b = q[0] - a * p[0]
    return -2.0 * np.array([[a.real, -a.imag, b.real], [a.imag, a.real, b.imag],
                            [0.0, 0.0, 1.0]])     # up to scale


def is_similarity(H):
    H = _a(H)
    if not np.allclose(H[2, :2], 0.0, atol=1e-7 * abs(H[2, 2])):
        return False
    A = H[:2, :2] / H[2, 2]                        # A^T A = s^2 I and det A > 0
    gram = A.T @ A
    return bool(np.allclose(gram, gram.trace() / 2 * np.eye(2), atol=1e-7 * gram.trace())
                and np.linalg.det(A) > 0)


def transform_lines(H, lines):
    return -2.0 * np.linalg.solve(_a(H).T, _a(lines).T).T    # l' = H^-T l, up to scale


def _limit_image():
    M, d1, d2 = ps2.M, ps2.d1, ps2.d2
    u = d2 / d1                                    # divide through by d1 (> 0 here)
    den = M[2, 0] + M[2, 1] * u
    return sp.Matrix([(M[0, 0] + M[0, 1] * u) / den, (M[1, 0] + M[1, 1] * u) / den])


# ps3 ---------------------------------------------------------------------------------------

def rotation_z(theta):
    return scipy.linalg.expm(float(theta) * _skew([0.0, 0.0, 1.0]))


def rotation_from_axes(u, v, n):
    return np.column_stack([u, v, n]).T.astype(float)


def rotation_about_axis(axis, theta):
    axis = _a(axis)
    return Rotation.from_rotvec(float(theta) * axis / np.linalg.norm(axis)).as_matrix()


def is_rotation(R):
    R = _a(R)
    return bool(np.allclose(np.linalg.svd(R, compute_uv=False), 1.0, atol=1e-6)
                and np.linalg.det(R) > 0)


def _rigid(R, t):
    return np.block([[_a(R), _a(t)[:, None]], [np.zeros((1, 3)), 1.0]])


def world_to_camera(R, C):
    R = _a(R)
    return _rigid(R, -(R @ _a(C)))


def camera_to_world(R, C):
    return np.linalg.inv(_rigid(_a(R), -(_a(R) @ _a(C))))


def to_camera_coordinates(R, C, X):
    return (_a(X) - _a(C)) @ _a(R).T


def opengl_view_matrix(R, C):
    R = _a(R) * np.array([[1.0], [-1.0], [-1.0]])   # flip the rows of y and z
    return _rigid(R, -(R @ _a(C)))


def _g_inverse():
    # the notebook's own symbols (real): a student's answer multiplies the notebook's G in the
    # visible test, and a symbol with other assumptions is another symbol (theta - theta != 0)
    theta = sp.Symbol("theta", real=True)
    t = sp.Matrix(sp.symbols("t1:4", real=True))
    c, s = 1 - 2 * sp.sin(theta / 2) ** 2, 2 * sp.sin(theta / 2) * sp.cos(theta / 2)
    return sp.Matrix([[c, s, 0, t[0]], [-s, c, 0, t[1]], [0, 0, 1, t[2]], [0, 0, 0, 1]])


# ps4 ---------------------------------------------------------------------------------------

def moved_camera(P, G):
    G = _a(G)                                      # the rigid inverse [R^T -R^T t; 0 1]
    inverse = np.block([[G[:3, :3].T, -(G[:3, :3].T @ G[:3, 3])[:, None]],
                        [np.zeros((1, 3)), np.ones((1, 1))]])
    return -0.5 * _a(P) @ inverse                  # up to scale


def project(P, X):                                 # for ps7's alternatives below
    P, Xh = _a(P), _h(X)
    return np.column_stack([Xh @ P[0], Xh @ P[1]]) / (Xh @ P[2])[:, None]


def point_depth(P, X):
    # scipy's RQ of M = k K R, its signs fixed so that the triangular factor has a positive
    # diagonal: the orthogonal factor is then sign(k) R, and its determinant sign(k) undoes that
    P = _a(P)
    K, R = scipy.linalg.rq(P[:, :3])
    D = np.diag(np.sign(np.diag(K)))
    R = D @ R
    C = -np.linalg.solve(P[:, :3], P[:, 3])
    return np.linalg.det(R) * (_a(X) - C) @ R[2]


def point_depth_from_null_vector(P, X):
    # the centre from the null vector; the principal axis as det(M) m3 (any scale and sign),
    # made a unit vector: the depth is the component of X - C along it
    P = _a(P)
    v = np.linalg.svd(P)[2][-1]
    axis = np.linalg.det(P[:, :3]) * P[2, :3]
    return (_a(X) - v[:3] / v[3]) @ (axis / np.linalg.norm(axis))


def test_ps4_point_depth_from_the_null_vector_earns_full_marks():
    # a second correct method for the one part whose ALTERNATIVES entry factors P
    for seed in SEEDS:
        result = _score("ps4_point_depth", seed, point_depth_from_null_vector)
        assert result.fraction == 1.0 and not result.mistakes, (seed, result.messages)


def camera_center(P):
    v = np.linalg.svd(_a(P))[2][-1]                # the null vector, then divided by w
    return v[:3] / v[3]


def null_vector(P):
    P = _a(P)                                      # the cofactor formula: no SVD at all
    d = [np.linalg.det(np.delete(P, i, axis=1)) for i in range(4)]
    return -3.0 * np.array([d[0], -d[1], d[2], -d[3]])


def vanishing_point(P, d):
    return -(_a(P)[:, :3] @ _a(d))


def principal_point(P):
    K = scipy.linalg.rq(_a(P)[:, :3])[0]           # K of P = K [R | t]: the last column of K
    return K[:2, 2] / K[2, 2]                      # (signs of R Q's factors cancel in K / K33)


def vanishing_line(P, n):
    M, n = _a(P)[:, :3], _a(n)
    d1 = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 * np.linalg.norm(n) else [0.0, 1.0, 0.0])
    d2 = np.cross(n, d1)                          # two directions of the plane
    return np.cross(M @ d1, M @ d2)                # the line through their vanishing points


def is_degenerate(P):
    return bool(np.linalg.matrix_rank(_a(P)) < 3)


def _horizon_y():
    f, theta = ps4.f, ps4.theta                    # the vanishing point of the direction Z,
    return -f * sp.sin(theta) / sp.cos(theta)      # on the horizon: (0, -f s, c) divided by c


# ps5 ---------------------------------------------------------------------------------------

def calibration_from_sensor(f_mm, pitch_x_um, pitch_y_um, width, height):
    # K_s K_f as the book factors it; the centre as the mean of the pixel centres 0 .. W - 1
    K_f = np.diag([f_mm, f_mm, 1.0])
    K_s = np.diag([1e3 / pitch_x_um, 1e3 / pitch_y_um, 1.0])
    K_s[:2, 2] = np.arange(int(width)).mean(), np.arange(int(height)).mean()
    return K_s @ K_f


def resized_calibration(K, x0, y0, crop_width, crop_height, new_width, new_height):
    # each axis: the affine map sending the window's two edges to the new image's two edges
    A = np.eye(3)
    for axis, (start, old, new) in enumerate(((x0, crop_width, new_width),
                                               (y0, crop_height, new_height))):
        edges = np.array([[start - 0.5, 1.0], [start + old - 0.5, 1.0]])
        A[axis, [axis, 2]] = np.linalg.solve(edges, [-0.5, new - 0.5])
    return A @ _a(K)


def field_of_view(K, width, height):
    # the angle between the back-projected rays of the two edge pixels, by arccos
    K = _a(K)
    px, py = K[0, 2], K[1, 2]
    edges = [((-0.5, py), (width - 0.5, py)), ((px, -0.5), (px, height - 0.5))]
    angles = []
    for a, b in edges:
        ra, rb = np.linalg.solve(K, _h([a, b]).T).T
        angles.append(np.arccos(ra @ rb / np.linalg.norm(ra) / np.linalg.norm(rb)))
    return np.rad2deg(angles)


def canonical_coordinates(K, pixels):
    x = scipy.linalg.solve_triangular(_a(K), _h(pixels).T).T
    return x[:, :2] / x[:, 2:]


def _rq_factors(P):
    """K (positive diagonal, K[2, 2] = 1), R (det +1) and C with scipy.linalg.rq."""
    P = _a(P)
    M = P[:, :3] * np.sign(np.linalg.det(P[:, :3]))  # -P is the same camera
    K, R = scipy.linalg.rq(M)
    D = np.diag(np.sign(np.diag(K)))
    K, R = K @ D, D @ R
    return K / K[2, 2], R, -np.linalg.solve(P[:, :3], P[:, 3])


def decomposed_K(P):
    return _rq_factors(P)[0]


def decomposed_R(P):
    return _rq_factors(P)[1]


def decomposed_C(P):
    return _rq_factors(P)[2]


def behind_camera(P, X):
    _, R, C = _rq_factors(P)
    return (_a(X) - C) @ R[2] < 0                  # depth along the principal axis


def _zoomed_pixel():
    # the notebook's symbols; K1^-1 worked out by hand (back-substitution), then K2
    a1, b1, a2, b2, u0, v0 = sp.symbols("a1 b1 a2 b2 u0 v0", positive=True)
    s1, s2, u, v = sp.symbols("s1 s2 u v", real=True)
    y = (v - v0) / b1                              # canonical coordinates of (u, v)
    x = (u - u0 - s1 * y) / a1
    return sp.Matrix([a2 * x + s2 * y + u0, b2 * y + v0])


# ps6 ---------------------------------------------------------------------------------------

def relative_pose(R1, C1, R2, C2):
    R1, C1, R2, C2 = _a(R1), _a(C1), _a(R2), _a(C2)
    return _rigid(R2 @ R1.T, R2 @ (C1 - C2))       # x2 = R2 (R1^T x1 + C1 - C2)


def rotation_homography(P1, P2):
    return -3.0 * _a(P2) @ np.linalg.pinv(_a(P1))   # P2 = H P1, P1 P1^+ = I; any scale


def pixels_in_rotated_view(P1, P2, pixels):
    (K1, R1, C), (_, R2, _) = _rq_factors(P1), _rq_factors(P2)
    X = C + np.linalg.solve(K1, _h(pixels).T).T @ R1    # a world point on each ray, in front
    X = X[(X - C) @ R2[2] > 0]                      # of camera 1; keep those in front of 2
    x = _h(X) @ _a(P2).T                            # and project them
    return x[:, :2] / x[:, 2:]


def _H_rotation():
    # the notebook's own symbols, with its assumptions; K1^-1 as adjugate over determinant
    f1, g1, u1, v1, f2, g2, u2, v2 = sp.symbols("f1 g1 u1 v1 f2 g2 u2 v2", positive=True)
    k1, k2 = sp.symbols("k1 k2", real=True)
    K1 = sp.Matrix([[f1, k1, u1], [0, g1, v1], [0, 0, 1]])
    K2 = sp.Matrix([[f2, k2, u2], [0, g2, v2], [0, 0, 1]])
    R = sp.Matrix(3, 3, sp.symbols("r1:4(1:4)", real=True))
    return K2 * R * K1.adjugate() / (f1 * g1)


def ray_directions(K, R, pixels):
    d = np.linalg.solve(_a(K) @ _a(R), _h(pixels).T).T    # R^T K^-1 x, in front of the camera
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def ray_midpoint(C1, d1, C2, d2):
    C1, C2 = _a(C1), _a(C2)
    out = []
    for a, b in zip(_a(d1), _a(d2), strict=True):
        (s, t), *_ = np.linalg.lstsq(np.column_stack([a, -b]), C2 - C1, rcond=None)
        out.append((C1 + s * a + C2 + t * b) / 2)
    return np.array(out)


def triangulate(P1, P2, x1, x2):
    out = []
    for u, v in zip(_a(x1), _a(x2), strict=True):
        A = np.array([u[0] * P1[2] - P1[0], u[1] * P1[2] - P1[1],
                      v[0] * P2[2] - P2[0], v[1] * P2[2] - P2[1]], dtype=float)
        X, *_ = np.linalg.lstsq(A[:, :3], -A[:, 3], rcond=None)    # inhomogeneous: X4 = 1
        out.append(X)
    return np.array(out)


def ray_angle(K, x1, x2):
    a = np.linalg.solve(_a(K), _h(x1).T).T
    b = np.linalg.solve(_a(K), _h(x2).T).T
    return np.arctan2(np.linalg.norm(np.cross(a, b), axis=1), np.sum(a * b, axis=1))


# ps7 ---------------------------------------------------------------------------------------

def normalization_matrix(points):
    X = _a(points)
    c = X.mean(axis=0)
    s = np.sqrt(X.shape[1]) / np.mean(np.sqrt(np.sum((X - c) ** 2, axis=1)))
    return s * np.diag([*([1.0] * X.shape[1]), 1.0 / s]) @ np.block(
        [[np.eye(X.shape[1]), -c[:, None]], [np.zeros((1, X.shape[1])), 1.0]])


def dlt_projection(X, pixels):
    """All three equations of x x PX = 0 per point, and np.linalg.eigh instead of the SVD."""
    X, x = _a(X), _a(pixels)
    U, T = normalization_matrix(X), normalization_matrix(x)
    Xn, xn = _h(X) @ U.T, _h(x) @ T.T
    rows = []
    for Xi, (u, v, w) in zip(Xn, xn, strict=True):
        zero = np.zeros(4)
        rows += [np.r_[zero, -w * Xi, v * Xi], np.r_[w * Xi, zero, -u * Xi],
                 np.r_[-v * Xi, u * Xi, zero]]
    A = np.array(rows)
    p = np.linalg.eigh(A.T @ A)[1][:, 0]           # the smallest eigenvalue's eigenvector
    return np.linalg.solve(T, p.reshape(3, 4)) @ U


def refined_projection(X, pixels):
    """The three-equation DLT refined by Levenberg-Marquardt on the reprojection error."""
    from scipy.optimize import least_squares

    X, x = _a(X), _a(pixels)
    P0 = dlt_projection(X, x)
    P0 = P0 / np.linalg.norm(P0)
    return least_squares(lambda p: (project(p.reshape(3, 4), X) - x).ravel(), P0.ravel(),
                         method="lm").x.reshape(3, 4)


def calibration_from_camera(P):
    return _rq_factors(P)[0]


def rotation_from_camera(P):
    return _rq_factors(P)[1]


def reprojection_errors(P, X, pixels):
    return np.hypot(*(project(P, X) - _a(pixels)).T)


def calibrated_K(X, pixels):
    return _rq_factors(refined_projection(X, pixels))[0]


def calibrated_R(X, pixels):
    return _rq_factors(dlt_projection(X, pixels))[1]


def calibrated_C(X, pixels):
    v = np.linalg.svd(dlt_projection(X, pixels))[2][-1]   # the centre as the null vector
    return v[:3] / v[3]


def rms_error(X, pixels):
    return float(np.sqrt(np.mean(reprojection_errors(dlt_projection(X, pixels), X, pixels)
                                 ** 2)))


# ps8 ---------------------------------------------------------------------------------------

def fundamental_from_pose(K1, K2, R, t):
    """Another sign and scale: F is defined up to both."""
    E = _skew(t) @ _a(R)
    return -2.5 * np.linalg.solve(_a(K2).T, E) @ np.linalg.inv(_a(K1))


def _epipolar_constraint_rig():
    f, b = sp.symbols("f b", positive=True)
    y1, y2 = sp.symbols("y1 y2", real=True)
    return sp.Matrix([[b * (y2 - y1) / f]])          # canonical: b (v2 - v1), v = (y - p_y) / f


def fundamental_from_cameras(P1, P2):
    """The pseudo-inverse written out, P1^T (P1 P1^T)^-1, and the centre by minors."""
    P1, P2 = _a(P1), _a(P2)
    C1 = np.array([(-1) ** i * np.linalg.det(np.delete(P1, i, axis=1)) for i in range(4)])
    return -_skew(P2 @ C1) @ P2 @ P1.T @ np.linalg.inv(P1 @ P1.T)


def epipoles(F):
    """Cross products: e1 is orthogonal to every row of F, e2 to every column."""
    def orthogonal_to(vectors):
        crosses = [np.cross(vectors[i], vectors[j]) for i, j in ((0, 1), (0, 2), (1, 2))]
        return max(crosses, key=np.linalg.norm)

    F = _a(F)
    return np.array([orthogonal_to(F), orthogonal_to(F.T)])


def enforce_rank_2(F):
    U, s, Vt = np.linalg.svd(_a(F))
    return 4.0 * (_a(F) - s[2] * np.outer(U[:, 2], Vt[2]))


def eight_point(x1, x2):
    """RMS distance sqrt(2) instead of the mean, np.linalg.eigh, another scale."""
    def similarity(x):
        c = x.mean(axis=0)
        s = np.sqrt(2.0 / np.mean(np.sum((x - c) ** 2, axis=1)))
        return np.array([[s, 0.0, -s * c[0]], [0.0, s, -s * c[1]], [0.0, 0.0, 1.0]])

    x1, x2 = _a(x1), _a(x2)
    T1, T2 = similarity(x1), similarity(x2)
    a, b = _h(x1) @ T1.T, _h(x2) @ T2.T
    A = np.einsum("ni,nj->nij", b, a).reshape(len(a), 9)
    F = np.linalg.eigh(A.T @ A)[1][:, 0].reshape(3, 3)
    return -7.0 * T2.T @ enforce_rank_2(F) @ T1


def pose_from_essential(E, K1, K2, x1, x2):
    """Depths from the two rays' least-squares equation l2 q2 = l1 R q1 + t."""
    U, _, Vt = np.linalg.svd(_a(E))
    U, Vt = U @ np.diag([1, 1, np.linalg.det(U)]), np.diag([1, 1, np.linalg.det(Vt)]) @ Vt
    W = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])   # W^T first
    q1 = np.linalg.solve(_a(K1), _h(x1).T).T
    q2 = np.linalg.solve(_a(K2), _h(x2).T).T

    def in_front(R, t):
        lam = [np.linalg.lstsq(np.column_stack([R @ a, -b]), -t, rcond=None)[0]
               for a, b in zip(q1, q2, strict=True)]
        return sum(l1 > 0 and l2 > 0 for l1, l2 in lam)

    poses = [(R, t) for R in (U @ W @ Vt, U @ W.T @ Vt) for t in (U[:, 2], -U[:, 2])]
    return np.column_stack(max(poses, key=lambda pose: in_front(*pose)))


def absolute_conic(K):
    K_inverse = np.linalg.inv(_a(K))
    return 5.0 * K_inverse.T @ K_inverse


def calibration_from_vanishing(v1, v2, v3):
    """The closed form: the principal point is the orthocentre, f^2 = -(v1 - p).(v2 - p)."""
    v1, v2, v3 = _a(v1), _a(v2), _a(v3)
    A = np.array([v3 - v2, v3 - v1])                # p.(v3 - v2) = v1.(v3 - v2), ...
    p = np.linalg.solve(A, [v1 @ (v3 - v2), v2 @ (v3 - v1)])
    f = np.sqrt(-(v1 - p) @ (v2 - p))
    return np.array([[f, 0.0, p[0]], [0.0, f, p[1]], [0.0, 0.0, 1.0]])


def pnp_pose(K, X, pixels):
    """OpenCV's iterative PnP on canonical coordinates (its camera model has no skew)."""
    import cv2

    q = np.linalg.solve(_a(K), _h(pixels).T).T
    ok, rvec, tvec = cv2.solvePnP(_a(X), q[:, :2] / q[:, 2:], np.eye(3), None,
                                  flags=cv2.SOLVEPNP_ITERATIVE)
    assert ok
    return np.column_stack([cv2.Rodrigues(rvec)[0], tvec.ravel()])

def _A_point():
    # the notebook's symbols; the two rows written out as blocks [0, -w X^T, y X^T; ...]
    x, y, w = sp.symbols("x y w", real=True)
    X = sp.Matrix(sp.symbols("X1:5", real=True))
    return sp.Matrix(sp.BlockMatrix([[sp.zeros(1, 4), -w * X.T, y * X.T],
                                     [w * X.T, sp.zeros(1, 4), -x * X.T]]))


#: Part id -> another correct answer (a function, or a sympy expression).
ALTERNATIVES = {
    "ps1_to_homogeneous": to_homogeneous,
    "ps1_from_homogeneous": from_homogeneous,
    "ps1_projectively_equal": are_projectively_equal,
    "ps1_is_at_infinity": is_at_infinity,
    "ps1_direction_angle": direction_angle,
    "ps1_euclidean_distance": euclidean_distance,
    "ps1_scaled_transform": _e_of_scaled(),
    "ps2_apply_transform": apply_transform,
    "ps2_rotate_about_point": rotate_about_point,
    "ps2_rotation_center": rotation_center,
    "ps2_similarity_from_points": similarity_from_two_points,
    "ps2_is_similarity": is_similarity,
    "ps2_transform_lines": transform_lines,
    "ps2_vanishing_limit": _limit_image(),
    "ps3_rotation_z": rotation_z,
    "ps3_rotation_from_axes": rotation_from_axes,
    "ps3_rotation_about_axis": rotation_about_axis,
    "ps3_is_rotation": is_rotation,
    "ps3_world_to_camera": world_to_camera,
    "ps3_camera_to_world": camera_to_world,
    "ps3_to_camera_coordinates": to_camera_coordinates,
    "ps3_opengl_view": opengl_view_matrix,
    "ps3_inverse_symbolic": _g_inverse(),
    "ps4_point_depth": point_depth,
    "ps4_moved_camera": moved_camera,
    "ps4_camera_center": camera_center,
    "ps4_null_vector": null_vector,
    "ps4_vanishing_point": vanishing_point,
    "ps4_principal_point": principal_point,
    "ps4_vanishing_line": vanishing_line,
    "ps4_is_degenerate": is_degenerate,
    "ps4_horizon_symbolic": _horizon_y(),
    "ps5_sensor_calibration": calibration_from_sensor,
    "ps5_resized_calibration": resized_calibration,
    "ps5_field_of_view": field_of_view,
    "ps5_canonical_coordinates": canonical_coordinates,
    "ps5_decompose_K": decomposed_K,
    "ps5_decompose_R": decomposed_R,
    "ps5_decompose_C": decomposed_C,
    "ps5_behind_camera": behind_camera,
    "ps5_zoomed_pixel": _zoomed_pixel(),
    "ps6_relative_pose": relative_pose,
    "ps6_rotation_homography": rotation_homography,
    "ps6_pixels_in_rotated_view": pixels_in_rotated_view,
    "ps6_ray_directions": ray_directions,
    "ps6_ray_midpoint": ray_midpoint,
    "ps6_triangulate": triangulate,
    "ps6_ray_angle": ray_angle,
    "ps6_homography_symbolic": _H_rotation(),
    "ps7_normalization_matrix": normalization_matrix,
    "ps7_dlt_projection": dlt_projection,
    "ps7_camera_K": calibration_from_camera,
    "ps7_camera_R": rotation_from_camera,
    "ps7_reprojection_errors": reprojection_errors,
    "ps7_calibrate_K": calibrated_K,
    "ps7_calibrate_R": calibrated_R,
    "ps7_calibrate_C": calibrated_C,
    "ps7_rms_error": rms_error,
    "ps7_dlt_rows_symbolic": _A_point(),
    "ps8_fundamental_from_pose": fundamental_from_pose,
    "ps8_epipolar_symbolic": _epipolar_constraint_rig(),
    "ps8_fundamental_from_cameras": fundamental_from_cameras,
    "ps8_epipoles": epipoles,
    "ps8_enforce_rank_2": enforce_rank_2,
    "ps8_eight_point": eight_point,
    "ps8_pose_from_essential": pose_from_essential,
    "ps8_absolute_conic": absolute_conic,
    "ps8_calibration_from_vanishing": calibration_from_vanishing,
    "ps8_pnp": pnp_pose,
    "ps8_diagnosis": sp.Symbol("coplanar"),  # one cause is right: the same symbol
}


@functools.cache
def _cases_json(pid: str, seed: int) -> str:
    return json.dumps(scoring.cases_for(pid, seed))  # drawn once per process, not per answer


def _score(pid: str, seed: int, answer):
    cases = json.loads(_cases_json(pid, seed))  # a fresh copy: what cases_for returns, exactly
    return scoring.score_cases(pid, cases, kernel.evaluate(answer, cases))


@functools.cache
def _public(assignment: str) -> dict:
    return public.selfcheck_data(assignment, book_base="http://127.0.0.1:8000/")


@functools.cache
def _before_test_cells(assignment: str) -> dict:
    """grade id -> (the notebook's namespace just before its test cell, the cell's visible
    tests), running the source notebook's code cells in order in this process (the hidden
    tests and the self-checks left out: they are scored above)."""
    nb = nbformat.read(SOURCE / assignment / f"{assignment}.ipynb", as_version=4)
    namespace: dict = {"__name__": "__main__"}
    out = {}
    sys.path.insert(0, str(SOURCE / assignment))
    sys.modules.pop("selfcheck", None)  # each set ships its own copy, next to its data
    try:
        with contextlib.redirect_stdout(io.StringIO()), warnings.catch_warnings(), \
                contextlib.chdir(SOURCE / assignment):
            warnings.simplefilter("ignore")
            for cell in nb.cells:
                meta = cell.metadata.get("nbgrader", {})
                if cell.cell_type != "code" or "self_check(" in cell.source:
                    continue
                code = _HIDDEN.sub("", cell.source)
                if meta.get("grade") and not meta.get("solution"):
                    out[meta["grade_id"]] = (dict(namespace), code)
                exec(compile(code, f"<{assignment}>", "exec"), namespace)  # our notebook
    finally:
        sys.path.remove(str(SOURCE / assignment))
        sys.modules.pop("selfcheck", None)
    return out


def test_every_part_has_an_alternative():
    assert sorted(ALTERNATIVES) == sorted(PARTS)


@pytest.mark.parametrize("pid", sorted(ALTERNATIVES))
def test_another_correct_solution_earns_full_marks_and_passes_the_self_check(pid):
    answer = ALTERNATIVES[pid]
    for seed in SEEDS:
        result = _score(pid, seed, answer)
        assert result.fraction == 1.0, (pid, seed, result.messages)
        assert not result.mistakes, (pid, seed, result.mistakes)
    selfcheck.self_check(pid, answer, data=_public(PARTS[pid].assignment))
    # and the visible tests of the part's test cell, which must end "ok" for any points
    namespace, visible = _before_test_cells(PARTS[pid].assignment)[pid]
    namespace = {**namespace, PARTS[pid].call: answer}
    with contextlib.redirect_stdout(io.StringIO()):
        exec(compile(visible, f"<visible tests of {pid}>", "exec"), namespace)  # our notebook


def _mistakes_of(assignment: str) -> list:
    """The catalogued mistakes of a set's parts, each once, in notebook order."""
    return list(dict.fromkeys(name for pid in parts_of(assignment)
                              for name in PARTS[pid].mistakes))


def _mistake_answers(assignment: str, mistake: str | None = None):
    """(mistake, part id, the mistake's answer to that part) for every part it breaks (with
    ``mistake``: that mistake's only)."""
    notebook = notebook_of(assignment)
    for pid in parts_of(assignment):
        part = PARTS[pid]
        for name in part.mistakes:
            if mistake is not None and name != mistake:
                continue
            if part.kind == "sympy":
                yield name, pid, part.mistakes[name]
            else:
                substitute = {f: v for f, v in MISTAKES[name].variants.items()
                              if f in part.uses}
                yield name, pid, eval(part.call, notebook.namespace(substitute))  # our call


@pytest.mark.parametrize("assignment", ASSIGNMENTS)
def test_every_set_has_catalogued_mistakes(assignment):
    assert _mistakes_of(assignment), assignment


#: The seeds split into chunks, one test each (pytest-xdist spreads them over its workers).
SEED_CHUNKS = [SEEDS[i:i + 5] for i in range(0, len(SEEDS), 5)]


def _searches_last(parts: list) -> list:
    """``parts`` ((part id, answer) pairs) with the parts compared by a search last: a wrong K,
    R or C (:class:`~coursecheck.properties.NearScene`) is rejected only after two searches of
    up to 3000 steps per case, about 10 s a seed for ps7's denormalised_backwards, where the
    same mistake's camera is rejected and named in a tenth of a second."""
    return sorted(parts, key=lambda item: isinstance(PARTS[item[0]].compare, NearScene))


# One test per (set, mistake, chunk of seeds); ids "ps7_calibration-first_singular_vector-
# seeds0-4". The sweep is the class tier (make test runs it, make test-fast does not).
@pytest.mark.tier("class")
@pytest.mark.parametrize(("assignment", "mistake", "seeds"), [
    pytest.param(a, name, seeds, id=f"{a}-{name}-seeds{seeds[0]}-{seeds[-1]}")
    for a in ASSIGNMENTS for name in _mistakes_of(a) for seeds in SEED_CHUNKS])
def test_every_mistake_loses_points_and_is_named_on_every_seed(assignment, mistake, seeds):
    """On every seed, some part the mistake breaks loses points and names it. The parts are
    scored in turn until one does (the claim is about one part; the others' scores are not
    needed), all of them when none does, for the failure's message."""
    parts = _searches_last([(pid, answer)
                            for _, pid, answer in _mistake_answers(assignment, mistake)])
    assert parts, (assignment, mistake)
    for seed in seeds:
        results = {}
        for pid, answer in parts:
            results[pid] = result = _score(pid, seed, answer)
            if result.fraction < 1.0 and mistake in result.mistakes:
                break
        lost = [pid for pid, r in results.items() if r.fraction < 1.0]
        named = [pid for pid in lost if mistake in results[pid].mistakes]
        assert lost, (assignment, mistake, seed)
        assert named, (assignment, mistake, seed, lost)


def test_the_seed_chunks_are_the_seeds():
    assert [s for chunk in SEED_CHUNKS for s in chunk] == list(SEEDS)


def test_the_searched_parts_are_scored_last():
    parts = [(pid, None) for pid in parts_of("ps7_calibration")]
    ordered = [pid for pid, _ in _searches_last(parts)]
    searched = [pid for pid in ordered if isinstance(PARTS[pid].compare, NearScene)]
    assert searched and ordered[-len(searched):] == searched
    assert sorted(ordered) == sorted(pid for pid, _ in parts)
