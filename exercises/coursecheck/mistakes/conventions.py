"""Convention mistakes in ps1, ps3 and ps6: which coordinate is w, degrees or radians, squared or
plain distances, a matrix or its inverse, the order of a product of rotations.

Issue 21 item 6 went part by part through these sets and listed the mistakes students really
make; the table says which the catalogue names and where. A mistake is named only when the
grader can tell it apart: its output differs from the answer on the hidden cases and from every
other named mistake's (a variant equal to another's is the same mistake to the grader).

========================  ==========================================  ==========================
part                      realistic mistake                           named as
========================  ==========================================  ==========================
ps1_to_homogeneous        appends 0                                   append_zero
                          puts w first, [1, x, y]                     w_first (here)
ps1_from_homogeneous      drops w without dividing                    drop_w_without_dividing
                          divides by the first coordinate (w first)   w_first (here)
ps1_projectively_equal    divides by w / exact == / only alpha > 0    divide_by_last, ...
ps1_is_at_infinity        w < tol instead of |w| < tol                signed_w_test
                          w == 0 exactly                              not named: the hidden
                                                                      cases' w is exactly 0.0
ps1_direction_angle       arctan2 over 360 / its signed range         signed_direction, ...
                          arctan(b / a), in (-90, 90)                 arctan_of_ratio (here)
                          radians instead of degrees                  degrees_radians_mixed
ps1_euclidean_distance    the squared distance                        squared_euclidean_distance
                          the norm of x - y, homogeneous rows         homogeneous_difference
ps1_scaled_transform      divides by w instead of (M h)_3             e_divided_by_w (here)
ps3_rotation_z            clockwise                                   clockwise
                          theta taken for degrees                     degrees_radians_mixed
ps3_rotation_about_axis   axis not unit / clockwise / degrees         axis_not_normalised, ...
ps3_is_rotation           only R^T R = I / only det R = 1             reflection_accepted, ...
                          exact == on floats                          exact_comparison
ps3_world_to_camera       +RC / R^T for R / R X - C                   plus_RC, ...
                          the pose [R^T | C] for the extrinsics       extrinsics_inverse_confused
ps3_camera_to_world       [R | C] / -C                                R_instead_of_R_transpose..
                          the extrinsics [R | -RC] for their inverse  extrinsics_inverse_confused
                          [R^T | -R^T C]: C taken for the translation inverse_of_wrong_translation
ps3_to_camera_coordinates (X - C) @ R for R (X - C)                   R_transpose_instead_of_R:
                                                                      the same output
ps3_opengl_view           flip on the right / flip y only             flip_on_the_right, ...
                          flip z only                                 flip_z_only (here)
ps3_inverse_symbolic      R for R^T / -t for t                        R_instead_of_R_transpose,
                                                                      wrong_sign_of_C
                          -R^T t: G's translation read as t           inverse_of_wrong_translation
ps6_relative_pose         2 to 1 / t not rotated                      relative_pose_inverted, ...
                          R1^T R2 for R2 R1^T                         relative_rotation_order
                          R2 R1, no transpose                         relative_rotation_not_...
                          t2 - t1 for t2 - R t1                       translations_subtracted
ps6_rotation_homography   M2 M1 / M1 M2^-1                            homography_K_not_inverted..
                          M1^-1 M2, the product's order               homography_product_order
ps6_ray_directions        R for R^T / K for K^-1                      R_instead_of_R_transpose..
                          not divided by its length                   direction_not_unit (here)
ps6_ray_midpoint          the closest point on ray 1                  closest_point_on_first_ray
                          d1, d2 taken for unit vectors               directions_assumed_unit
ps6_triangulate           first singular vector / no divide           first_singular_vector, ...
                          a column of V^T for a row                   svd_vectors_transposed
ps6_ray_angle             K for K^-1 / pixels as directions           K_instead_of_K_inverse, ...
                          degrees instead of radians                  degrees_radians_mixed
ps6_homography_symbolic   K1 not inverted / R^T                       homography_K_not_inverted..
                          K1^-1 K2 R, the product's order             homography_product_order
========================  ==========================================  ==========================

Each variant is a whole solution cell as a student writes it (numpy or sympy only, the
notebook's parameters; see ``tests/test_mistakes.py``), hence helpers written out in each.
"""

import numpy as np
import sympy as sp

from . import Mistake
from .homogeneous import exact_comparison

# -- ps1 ---------------------------------------------------------------------------------------

w_first = Mistake(
    "w_first",
    "puts the homogeneous coordinate w first, [w, x, y]: this course writes it last, "
    "h(x) = [x, 1] and e([x, w]) = x / w",
)
arctan_of_ratio = Mistake(
    "arctan_of_ratio",
    "takes arctan(b / a), which lies in (-90, 90) degrees and loses the quadrant: use "
    "arctan2(b, a) and bring the angle into [0, 180)",
)
degrees_radians_mixed = Mistake(
    "degrees_radians_mixed",
    "mixes up degrees and radians: numpy's trigonometric functions take and return radians "
    "(np.degrees and np.radians convert), and each part states the unit it asks for",
)
squared_euclidean_distance = Mistake(
    "squared_euclidean_distance",
    "returns the squared distance |e(x) - e(y)|^2: the distance is its square root",
)
homogeneous_difference = Mistake(
    "homogeneous_difference",
    "takes the norm of x - y, the difference of the homogeneous vectors: their scales are "
    "arbitrary, so divide each by its w first, |e(x) - e(y)|",
)
e_divided_by_w = Mistake(
    "e_divided_by_w",
    "divides M [wx, wy, w] by the scale w instead of by its own third coordinate: e divides by "
    "the last coordinate of the vector it is given",
)


@w_first.replaces("to_homogeneous")
def to_homogeneous_w_first(points):
    points = np.asarray(points, dtype=float)
    return np.hstack([np.ones((points.shape[0], 1)), points])


@w_first.replaces("from_homogeneous")
def from_homogeneous_w_first(points):
    points = np.asarray(points, dtype=float)
    return points[:, 1:] / points[:, :1]


@arctan_of_ratio.replaces("direction_angle")
def direction_angle_arctan(points):
    points = np.asarray(points, dtype=float)
    # A vertical direction (a = 0) gives b / 0 = inf and arctan(inf) = 90: right by luck; the
    # warning numpy prints for it is not part of the mistake.
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.degrees(np.arctan(points[:, 1] / points[:, 0]))


@degrees_radians_mixed.replaces("direction_angle")
def direction_angle_radians(points):
    points = np.asarray(points, dtype=float)
    return np.arctan2(points[:, 1], points[:, 0]) % np.pi  # radians, not degrees


@squared_euclidean_distance.replaces("euclidean_distance")
def euclidean_distance_squared(x, y):
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    d = x[:, :-1] / x[:, -1:] - y[:, :-1] / y[:, -1:]
    return np.sum(d**2, axis=1)  # no square root


@homogeneous_difference.replaces("euclidean_distance")
def euclidean_distance_homogeneous(x, y):
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    return np.linalg.norm(x - y, axis=1)


@e_divided_by_w.replaces("e_of_scaled")
def e_of_scaled_divided_by_w():
    M = sp.Matrix(3, 3, sp.symbols("m1:4(1:4)"))
    x, y, w = sp.symbols("x y w")
    v = M * sp.Matrix([w * x, w * y, w])
    return sp.Matrix([v[0] / w, v[1] / w])  # should be / v[2]


# -- ps3 ---------------------------------------------------------------------------------------

extrinsics_inverse_confused = Mistake(
    "extrinsics_inverse_confused",
    "confuses the extrinsic matrix with its inverse: world to camera is [R -RC; 0 1], camera "
    "to world (the camera's pose in the world) is [R^T C; 0 1]",
)
inverse_of_wrong_translation = Mistake(
    "inverse_of_wrong_translation",
    "inverts [R t; 0 1] as [R^T -R^T t; 0 1] but with the wrong t: the translation of "
    "[R -RC; 0 1] is -RC (of G, -R t), so the inverse's last column is -R^T (-R C) = C",
)
flip_z_only = Mistake(
    "flip_z_only",
    "flips only the z axis, diag(1, 1, -1, 1), which is a reflection (det -1): OpenGL's y "
    "points up where the image's points down, so flip y and z (a half turn about x)",
)


@degrees_radians_mixed.replaces("rotation_z")
def rotation_z_degrees(theta):
    a = np.radians(theta)  # theta is in radians already
    return np.array([[np.cos(a), -np.sin(a), 0.0], [np.sin(a), np.cos(a), 0.0], [0.0, 0.0, 1.0]])


@degrees_radians_mixed.replaces("rotation_about_axis")
def rotation_about_axis_degrees(axis, theta):
    k = np.asarray(axis, dtype=float)
    k = k / np.linalg.norm(k)
    a = np.radians(theta)  # theta is in radians already
    S = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + np.sin(a) * S + (1.0 - np.cos(a)) * S @ S


@exact_comparison.replaces("is_rotation")
def is_rotation_exact(R):
    R = np.asarray(R, dtype=float)
    return bool(np.array_equal(R.T @ R, np.eye(3)) and np.linalg.det(R) == 1.0)


@extrinsics_inverse_confused.replaces("world_to_camera")
def world_to_camera_pose(R, C):
    R, C = np.asarray(R, dtype=float), np.asarray(C, dtype=float)
    E = np.eye(4)
    E[:3, :3], E[:3, 3] = R.T, C  # the camera's pose instead
    return E


@extrinsics_inverse_confused.replaces("camera_to_world")
def camera_to_world_extrinsics(R, C):
    R, C = np.asarray(R, dtype=float), np.asarray(C, dtype=float)
    G = np.eye(4)
    G[:3, :3], G[:3, 3] = R, -R @ C  # world to camera, not inverted
    return G


@inverse_of_wrong_translation.replaces("camera_to_world")
def camera_to_world_wrong_translation(R, C):
    R, C = np.asarray(R, dtype=float), np.asarray(C, dtype=float)
    G = np.eye(4)
    G[:3, :3], G[:3, 3] = R.T, -R.T @ C  # t = C, but t is -R C
    return G


@inverse_of_wrong_translation.replaces("G_inverse")
def G_inverse_wrong_translation():
    theta = sp.Symbol("theta", real=True)
    t = sp.Matrix(sp.symbols("t1:4", real=True))
    Rz = sp.Matrix(
        [[sp.cos(theta), -sp.sin(theta), 0], [sp.sin(theta), sp.cos(theta), 0], [0, 0, 1]]
    )
    # [R^T, -R^T t] with G's translation read as t: G's is -R t
    return sp.Matrix(sp.BlockMatrix([[Rz.T, -Rz.T * t], [sp.zeros(1, 3), sp.ones(1, 1)]]))


@flip_z_only.replaces("opengl_view_matrix")
def opengl_view_matrix_flip_z_only(R, C):
    R, C = np.asarray(R, dtype=float), np.asarray(C, dtype=float)
    G = np.eye(4)
    G[:3, :3], G[:3, 3] = R, -R @ C
    return np.diag([1.0, 1.0, -1.0, 1.0]) @ G


# -- ps6 ---------------------------------------------------------------------------------------

relative_rotation_order = Mistake(
    "relative_rotation_order",
    "multiplies R1^T R2 instead of R2 R1^T: camera 1's coordinates go back to the world by "
    "R1^T first, then into camera 2 by R2, and the first map stands on the right",
)
relative_rotation_not_transposed = Mistake(
    "relative_rotation_not_transposed",
    "composes R2 R1 instead of R2 R1^T: from camera 1 to camera 2 first undoes camera 1's "
    "rotation, whose inverse is its transpose",
)
translations_subtracted = Mistake(
    "translations_subtracted",
    "subtracts the extrinsic translations, t2 - t1 = R1 C1 - R2 C2: composing [R2 t2] with "
    "the inverse of [R1 t1] gives t = t2 - R t1 = R2 (C1 - C2)",
)
homography_product_order = Mistake(
    "homography_product_order",
    "multiplies M1^-1 M2 instead of M2 M1^-1: the pixels of camera 1 are turned into rays by "
    "M1^-1 first, so M1^-1 stands on the right, H = M2 M1^-1 = K2 R K1^-1",
)
direction_not_unit = Mistake(
    "direction_not_unit",
    "returns R^T K^-1 h(xi) without dividing it by its length: the task asks for unit directions",
)
directions_assumed_unit = Mistake(
    "directions_assumed_unit",
    "uses the closed form for unit directions (d1.d1 = d2.d2 = 1) on directions of any "
    "length: solve the 2x2 normal equations with d1.d1 and d2.d2, or normalise first",
)
svd_vectors_transposed = Mistake(
    "svd_vectors_transposed",
    "reads a singular vector along the wrong axis: np.linalg.svd returns U, whose columns are "
    "the left singular vectors, and V^T, whose rows are the right ones; the null vector of A "
    "is the last row of V^T, Vt[-1], not the column Vt[:, -1]",
)


@relative_rotation_order.replaces("relative_pose")
def relative_pose_rotation_order(R1, C1, R2, C2):
    R1, C1, R2, C2 = (np.asarray(a, dtype=float) for a in (R1, C1, R2, C2))
    G = np.eye(4)
    G[:3, :3] = R1.T @ R2  # should be R2 @ R1.T
    G[:3, 3] = R2 @ (C1 - C2)
    return G


@relative_rotation_not_transposed.replaces("relative_pose")
def relative_pose_not_transposed(R1, C1, R2, C2):
    R1, C1, R2, C2 = (np.asarray(a, dtype=float) for a in (R1, C1, R2, C2))
    G = np.eye(4)
    G[:3, :3] = R2 @ R1  # should be R2 @ R1.T
    G[:3, 3] = R2 @ (C1 - C2)
    return G


@translations_subtracted.replaces("relative_pose")
def relative_pose_translations_subtracted(R1, C1, R2, C2):
    R1, C1, R2, C2 = (np.asarray(a, dtype=float) for a in (R1, C1, R2, C2))
    G = np.eye(4)
    G[:3, :3] = R2 @ R1.T
    G[:3, 3] = (-R2 @ C2) - (-R1 @ C1)  # t2 - t1, not t2 - R t1
    return G


@homography_product_order.replaces("rotation_homography")
def rotation_homography_product_order(P1, P2):
    P1, P2 = np.asarray(P1, dtype=float), np.asarray(P2, dtype=float)
    return np.linalg.inv(P1[:, :3]) @ P2[:, :3]  # should be M2 M1^-1


@homography_product_order.replaces("H_rotation")
def H_rotation_product_order():
    f1, g1, u1, v1, f2, g2, u2, v2 = sp.symbols("f1 g1 u1 v1 f2 g2 u2 v2", positive=True)
    k1, k2 = sp.symbols("k1 k2", real=True)
    K1 = sp.Matrix([[f1, k1, u1], [0, g1, v1], [0, 0, 1]])
    K2 = sp.Matrix([[f2, k2, u2], [0, g2, v2], [0, 0, 1]])
    R = sp.Matrix(3, 3, sp.symbols("r1:4(1:4)", real=True))
    return K1.inv() * K2 * R  # M1^-1 M2, not M2 M1^-1


@direction_not_unit.replaces("ray_directions")
def ray_directions_not_unit(K, R, pixels):
    K, R, pixels = (np.asarray(a, dtype=float) for a in (K, R, pixels))
    x = np.linalg.solve(K, np.hstack([pixels, np.ones((len(pixels), 1))]).T).T
    return x @ R  # rows R^T x, never normalised


@directions_assumed_unit.replaces("ray_midpoint")
def ray_midpoint_unit_formula(C1, d1, C2, d2):
    C1, d1, C2, d2 = (np.asarray(a, dtype=float) for a in (C1, d1, C2, d2))
    w = C1 - C2
    b = np.sum(d1 * d2, axis=1)
    d, e = d1 @ w, d2 @ w
    s = (b * e - d) / (1.0 - b**2)  # a = c = 1 assumed
    u = (e - b * d) / (1.0 - b**2)
    return (C1 + s[:, None] * d1 + C2 + u[:, None] * d2) / 2.0


@svd_vectors_transposed.replaces("triangulate")
def triangulate_svd_column(P1, P2, x1, x2):
    P1, P2, x1, x2 = (np.asarray(a, dtype=float) for a in (P1, P2, x1, x2))
    out = []
    for (u1, v1), (u2, v2) in zip(x1, x2, strict=True):
        A = np.array(
            [u1 * P1[2] - P1[0], v1 * P1[2] - P1[1], u2 * P2[2] - P2[0], v2 * P2[2] - P2[1]]
        )
        X = np.linalg.svd(A)[2][:, -1]  # a column of V^T, not a row
        out.append(X[:3] / X[3])
    return np.array(out)


@degrees_radians_mixed.replaces("ray_angle")
def ray_angle_degrees(K, x1, x2):
    K, x1, x2 = (np.asarray(a, dtype=float) for a in (K, x1, x2))
    a = np.linalg.solve(K, np.hstack([x1, np.ones((len(x1), 1))]).T).T
    b = np.linalg.solve(K, np.hstack([x2, np.ones((len(x2), 1))]).T).T
    cos = np.sum(a * b, axis=1) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))  # the task asks for radians
