"""Convention mistakes in ps7 and ps8: Hartley's normalisation, RQ and its inverse, the SVD's
factors, the order of the products in F and omega, the similarities undone, the diagnosis.

Issue 21 item 6 went part by part through these sets and listed the mistakes students really
make; the table says which the catalogue names and where (``svd_vectors_transposed`` is
defined with ps6's triangulation, in :mod:`coursecheck.mistakes.conventions`). A mistake is
named only when the grader can tell it apart from the answer and from every other named
mistake.

==========================  ======================================  ============================
part                        realistic mistake                       named as
==========================  ======================================  ============================
ps7_normalization_matrix    -c for -s c / RMS for mean distance     translation_not_scaled, ...
                            s = mean / sqrt(n), inverted            scale_inverted (here)
                            sqrt(2) for 3-D points too              sqrt2_for_every_dimension
                            the largest distance for the mean       max_distance_normalisation
ps7_dlt_projection          plain DLT / first vector / P~ / T P~ U^-1 no_hartley_normalisation..
                            a column of V^T for a row               svd_vectors_transposed
                            A's rows with the wrong sign            not named: -A has the same
                                                                    null vector, the same P
ps7_camera_K, _R            RQ's signs / K[2, 2] / det M < 0        rq_no_sign_fix, ...
                            QR of M for RQ                          qr_instead_of_rq (here)
ps7_reprojection_errors     no divide / squared                     no_perspective_divide, ...
ps7_calibrate_C             +p4                                     wrong_sign_of_C
                            M^T for M^-1                            transpose_for_inverse
                            the null vector of P not divided by w   drop_w_without_dividing
ps7_rms_error               the mean                                mean_instead_of_rms
                            the mean square / root of the sum       not named: 0 like the RMS on
                                                                    the public noiseless scenes,
                                                                    as mean_instead_of_rms
ps7_dlt_rows_symbolic       P h(X) x h(xi) / vec P by columns       cross_product_reversed, ...
                            w = 1 assumed                           pixel_w_assumed_one (here)
ps8_fundamental_from_pose   R [t]x / K2^-1 for K2^-T                F_R_t_order, ...
                            E itself, the K's left out              essential_without_K (here)
                            F^T, x1^T F x2 = 0                      views_swapped
ps8_epipolar_symbolic       K^-1 for K^-T                           F_left_K_not_transposed
                            x1^T F x2 for x2^T F x1                 views_swapped (for this rig
                                                                    F^T = -F: t = (+b, 0, 0)
                                                                    gives the same expression)
ps8_fundamental_from_cameras views swapped                          views_swapped
                            a column of V^T for C1                  svd_vectors_transposed
ps8_epipoles                views swapped                           views_swapped
                            a column of V^T, a row of U             svd_vectors_transposed
ps8_enforce_rank_2          skipped                                 F_not_rank_2
                            the largest singular value zeroed       largest_singular_value_zeroed
                            U S Vt.T: V^T transposed again          svd_V_transposed_again
                            diag(1, 1, 0), E's constraint, for F    equal_singular_values_for_F
ps8_eight_point             the rank-2 mistakes above; swapped      (through enforce_rank_2)
                            F~ not denormalised                     F_not_denormalised (here)
                            T2^-1 F~ T1, undone like a camera       F_denormalised_like_P
                            a column of V^T for a row               svd_vectors_transposed
                            no normalisation                        not named: exact on the
                                                                    public scenes, and on some
                                                                    hidden ones within the margin
ps8_pose_from_essential     no cheirality test                      no_cheirality_test
                            det U, det V not fixed: R a reflection  pose_reflection_not_fixed
ps8_absolute_conic          omega* = K K^T                          omega_dual_confused
                            (K^T K)^-1, the product's order         omega_product_order (here)
ps8_calibration_from_van..  omega* for omega                        omega_dual_confused
                            K not divided by K[2, 2]                not_normalised
ps8_pnp                     raw pixels                              pnp_ignores_K
                            the null vector's scale kept            pnp_scale_not_removed
ps8_diagnosis               normalisation                           blames_normalisation
                            noise / too few points / distortion     blames_noise, ...
==========================  ======================================  ============================

Each variant is a whole solution cell as a student writes it (numpy or sympy only, the
notebook's parameters; see ``tests/test_mistakes.py``), hence the normalisation written out.
"""

import numpy as np
import sympy as sp

from . import Mistake
from .camera import not_normalised
from .conventions import svd_vectors_transposed
from .homogeneous import drop_w_without_dividing
from .two_view_estimation import views_swapped

# -- ps7 ---------------------------------------------------------------------------------------

scale_inverted = Mistake(
    "scale_inverted",
    "inverts Hartley's scale, s = mean distance / sqrt(n): s must bring the mean distance "
    "from the centroid to sqrt(n), so s = sqrt(n) / mean distance",
)
sqrt2_for_every_dimension = Mistake(
    "sqrt2_for_every_dimension",
    "scales to a mean distance of sqrt(2) whatever the dimension: sqrt(n) for points of n "
    "coordinates, sqrt(3) for world points",
)
max_distance_normalisation = Mistake(
    "max_distance_normalisation",
    "scales by the largest distance from the centroid: the task's convention (Hartley's) is "
    "the mean distance, sqrt(n) / mean |x_i - c|",
)
qr_instead_of_rq = Mistake(
    "qr_instead_of_rq",
    "factors M = Q U by QR: M = K R needs the upper triangular factor on the left, an RQ "
    "decomposition (QR of (J M)^T with the flip J, as the notebook shows)",
)
transpose_for_inverse = Mistake(
    "transpose_for_inverse",
    "solves M C = -p4 with M^T for M^-1: M = K R is no rotation, so M^T is not its inverse; "
    "C = -M^-1 p4 (np.linalg.solve)",
)
pixel_w_assumed_one = Mistake(
    "pixel_w_assumed_one",
    "sets the pixel's w to 1: the task's h(xi) = (x, y, w) has a general w, and the rows are "
    "(0, -w X^T, y X^T; w X^T, 0, -x X^T)",
)


@scale_inverted.replaces("normalization_matrix")
def normalization_matrix_scale_inverted(points):
    points = np.asarray(points, dtype=float)
    n = points.shape[1]
    c = points.mean(axis=0)
    s = np.mean(np.linalg.norm(points - c, axis=1)) / np.sqrt(n)  # upside down
    T = np.eye(n + 1)
    T[:n, :n] *= s
    T[:n, n] = -s * c
    return T


@sqrt2_for_every_dimension.replaces("normalization_matrix")
def normalization_matrix_sqrt2(points):
    points = np.asarray(points, dtype=float)
    n = points.shape[1]
    c = points.mean(axis=0)
    s = np.sqrt(2.0) / np.mean(np.linalg.norm(points - c, axis=1))  # sqrt(n) for n = 3 too
    T = np.eye(n + 1)
    T[:n, :n] *= s
    T[:n, n] = -s * c
    return T


@max_distance_normalisation.replaces("normalization_matrix")
def normalization_matrix_max_distance(points):
    points = np.asarray(points, dtype=float)
    n = points.shape[1]
    c = points.mean(axis=0)
    s = np.sqrt(n) / np.max(np.linalg.norm(points - c, axis=1))  # the largest distance
    T = np.eye(n + 1)
    T[:n, :n] *= s
    T[:n, n] = -s * c
    return T


@svd_vectors_transposed.replaces("dlt_projection")
def dlt_projection_svd_column(X, pixels):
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
    A = np.vstack([np.hstack([Xh, zero, -xh[:, :1] * Xh]), np.hstack([zero, Xh, -xh[:, 1:2] * Xh])])
    p = np.linalg.svd(A)[2][:, -1]  # a column of V^T, not its last row
    return np.linalg.solve(T, p.reshape(3, 4)) @ U


@qr_instead_of_rq.replaces("calibration_from_camera")
def calibration_from_camera_qr(P):
    P = np.asarray(P, dtype=float)
    M = P[:, :3] if np.linalg.det(P[:, :3]) > 0 else -P[:, :3]
    Q, K = np.linalg.qr(M)  # M = Q K: K on the wrong side
    D = np.diag(np.sign(np.diag(K)))
    K = D @ K
    return K / K[2, 2]


@qr_instead_of_rq.replaces("rotation_from_camera")
def rotation_from_camera_qr(P):
    P = np.asarray(P, dtype=float)
    M = P[:, :3] if np.linalg.det(P[:, :3]) > 0 else -P[:, :3]
    Q, K = np.linalg.qr(M)  # M = Q K: K on the wrong side
    return Q @ np.diag(np.sign(np.diag(K)))


@transpose_for_inverse.replaces("calibrated_C")
def calibrated_C_transpose(X, pixels):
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
    A = np.vstack([np.hstack([Xh, zero, -xh[:, :1] * Xh]), np.hstack([zero, Xh, -xh[:, 1:2] * Xh])])
    P = np.linalg.solve(T, np.linalg.svd(A)[2][-1].reshape(3, 4)) @ U
    return -P[:, :3].T @ P[:, 3]  # M^T for M^-1


@drop_w_without_dividing.replaces("calibrated_C")
def calibrated_C_null_vector_not_divided(X, pixels):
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
    A = np.vstack([np.hstack([Xh, zero, -xh[:, :1] * Xh]), np.hstack([zero, Xh, -xh[:, 1:2] * Xh])])
    P = np.linalg.solve(T, np.linalg.svd(A)[2][-1].reshape(3, 4)) @ U
    return np.linalg.svd(P)[2][-1][:3]  # the centre P C = 0, w never divided


@pixel_w_assumed_one.replaces("A_point")
def A_point_w_one():
    x, y = sp.symbols("x y", real=True)
    Xh = sp.Matrix([sp.symbols("X1:5", real=True)])
    zero = sp.zeros(1, 4)
    return sp.Matrix([[zero, -Xh, y * Xh], [Xh, zero, -x * Xh]])  # w = 1


# -- ps8 ---------------------------------------------------------------------------------------

essential_without_K = Mistake(
    "essential_without_K",
    "returns the essential matrix [t]x R: it relates canonical coordinates; pixels need the "
    "calibrations, F = K2^-T [t]x R K1^-1",
)
largest_singular_value_zeroed = Mistake(
    "largest_singular_value_zeroed",
    "sets the largest singular value to zero: np.linalg.svd sorts them in decreasing order, "
    "so the smallest is s[2], the one to zero",
)
svd_V_transposed_again = Mistake(
    "svd_V_transposed_again",
    "rebuilds U diag(s) Vt.T: np.linalg.svd already returns V^T, so the product is "
    "U diag(s1, s2, 0) Vt",
)
equal_singular_values_for_F = Mistake(
    "equal_singular_values_for_F",
    "sets the singular values to (1, 1, 0), an essential matrix's: a fundamental matrix keeps "
    "its two largest, U diag(s1, s2, 0) V^T",
)
F_not_denormalised = Mistake(
    "F_not_denormalised",
    "returns the F of the normalised coordinates: undo the similarities, F = T2^T F~ T1",
)
F_denormalised_like_P = Mistake(
    "F_denormalised_like_P",
    "undoes the normalisation as for a camera, T2^-1 F~ T1: F stands between two points, "
    "(T2 x2)^T F~ (T1 x1) = x2^T (T2^T F~ T1) x1, so F = T2^T F~ T1",
)
omega_product_order = Mistake(
    "omega_product_order",
    "multiplies K^-1 K^-T, which is (K^T K)^-1: the image of the absolute conic is "
    "omega = K^-T K^-1 = (K K^T)^-1",
)
pnp_scale_not_removed = Mistake(
    "pnp_scale_not_removed",
    "returns the null vector as [R | t]: it is known only up to scale, so divide by the scale "
    "of its left 3x3 block (and make that block a rotation)",
)
blames_noise = Mistake(
    "blames_noise",
    "blames the pixel noise: 0.3 px moves a DLT estimate by a little, it cannot make K absurd; "
    "look at the smallest singular values: several are zero, a family of exact solutions",
)
blames_too_few = Mistake(
    "blames_too_few",
    "blames too few points: 30 points give 60 equations for 11 unknowns; the trouble is that "
    "they lie on one plane, which leaves several singular values at zero",
)
blames_distortion = Mistake(
    "blames_distortion",
    "blames lens distortion: distortion adds a systematic error of a few pixels, it does not "
    "zero several singular values; points on one plane do",
)


@essential_without_K.replaces("fundamental_from_pose")
def fundamental_from_pose_essential(K1, K2, R, t):
    R, t = np.asarray(R, dtype=float), np.asarray(t, dtype=float)
    t_cross = np.array([[0.0, -t[2], t[1]], [t[2], 0.0, -t[0]], [-t[1], t[0], 0.0]])
    return t_cross @ R  # K2^-T ... K1^-1 left out


@views_swapped.replaces("fundamental_from_pose")
def fundamental_from_pose_transposed(K1, K2, R, t):
    K1, K2, R, t = (np.asarray(a, dtype=float) for a in (K1, K2, R, t))
    t_cross = np.array([[0.0, -t[2], t[1]], [t[2], 0.0, -t[0]], [-t[1], t[0], 0.0]])
    F = np.linalg.inv(K2).T @ t_cross @ R @ np.linalg.inv(K1)
    return F.T  # for x1^T F x2 = 0


@svd_vectors_transposed.replaces("fundamental_from_cameras")
def fundamental_from_cameras_svd_column(P1, P2):
    P1, P2 = np.asarray(P1, dtype=float), np.asarray(P2, dtype=float)
    C1 = np.linalg.svd(P1)[2][:, -1]  # a column of V^T, not the null vector
    e2 = P2 @ C1
    e2_cross = np.array([[0.0, -e2[2], e2[1]], [e2[2], 0.0, -e2[0]], [-e2[1], e2[0], 0.0]])
    return e2_cross @ P2 @ np.linalg.pinv(P1)


@svd_vectors_transposed.replaces("epipoles")
def epipoles_svd_axes(F):
    U, _, Vt = np.linalg.svd(np.asarray(F, dtype=float))
    return np.array([Vt[:, -1], U[-1]])  # should be Vt[-1] and U[:, -1]


@largest_singular_value_zeroed.replaces("enforce_rank_2")
def enforce_rank_2_largest(F):
    U, s, Vt = np.linalg.svd(np.asarray(F, dtype=float))
    return U @ np.diag([0.0, s[1], s[2]]) @ Vt  # s is sorted largest first


@svd_V_transposed_again.replaces("enforce_rank_2")
def enforce_rank_2_V_transposed(F):
    U, s, Vt = np.linalg.svd(np.asarray(F, dtype=float))
    return U @ np.diag([s[0], s[1], 0.0]) @ Vt.T  # Vt is V^T already


@equal_singular_values_for_F.replaces("enforce_rank_2")
def enforce_rank_2_equal(F):
    U, s, Vt = np.linalg.svd(np.asarray(F, dtype=float))
    return U @ np.diag([1.0, 1.0, 0.0]) @ Vt  # E's singular values, not F's


@F_not_denormalised.replaces("eight_point")
def eight_point_not_denormalised(x1, x2):
    x1, x2 = np.asarray(x1, dtype=float), np.asarray(x2, dtype=float)
    Ts = []
    for pts in (x1, x2):
        c = pts.mean(axis=0)
        s = np.sqrt(2.0) / np.mean(np.linalg.norm(pts - c, axis=1))
        Ts.append(np.array([[s, 0.0, -s * c[0]], [0.0, s, -s * c[1]], [0.0, 0.0, 1.0]]))
    a = np.hstack([x1, np.ones((len(x1), 1))]) @ Ts[0].T
    b = np.hstack([x2, np.ones((len(x2), 1))]) @ Ts[1].T
    A = (b[:, :, None] * a[:, None, :]).reshape(len(a), 9)
    U, s, Vt = np.linalg.svd(np.linalg.svd(A)[2][-1].reshape(3, 3))
    return U @ np.diag([s[0], s[1], 0.0]) @ Vt  # T2^T F~ T1 never applied


@F_denormalised_like_P.replaces("eight_point")
def eight_point_denormalised_like_P(x1, x2):
    x1, x2 = np.asarray(x1, dtype=float), np.asarray(x2, dtype=float)
    Ts = []
    for pts in (x1, x2):
        c = pts.mean(axis=0)
        s = np.sqrt(2.0) / np.mean(np.linalg.norm(pts - c, axis=1))
        Ts.append(np.array([[s, 0.0, -s * c[0]], [0.0, s, -s * c[1]], [0.0, 0.0, 1.0]]))
    a = np.hstack([x1, np.ones((len(x1), 1))]) @ Ts[0].T
    b = np.hstack([x2, np.ones((len(x2), 1))]) @ Ts[1].T
    A = (b[:, :, None] * a[:, None, :]).reshape(len(a), 9)
    U, s, Vt = np.linalg.svd(np.linalg.svd(A)[2][-1].reshape(3, 3))
    F = U @ np.diag([s[0], s[1], 0.0]) @ Vt
    return np.linalg.inv(Ts[1]) @ F @ Ts[0]  # as P = T^-1 P~ U; F is T2^T F~ T1


@svd_vectors_transposed.replaces("eight_point")
def eight_point_svd_column(x1, x2):
    x1, x2 = np.asarray(x1, dtype=float), np.asarray(x2, dtype=float)
    Ts = []
    for pts in (x1, x2):
        c = pts.mean(axis=0)
        s = np.sqrt(2.0) / np.mean(np.linalg.norm(pts - c, axis=1))
        Ts.append(np.array([[s, 0.0, -s * c[0]], [0.0, s, -s * c[1]], [0.0, 0.0, 1.0]]))
    a = np.hstack([x1, np.ones((len(x1), 1))]) @ Ts[0].T
    b = np.hstack([x2, np.ones((len(x2), 1))]) @ Ts[1].T
    A = (b[:, :, None] * a[:, None, :]).reshape(len(a), 9)
    f = np.linalg.svd(A)[2][:, -1]  # a column of V^T, not its last row
    U, s, Vt = np.linalg.svd(f.reshape(3, 3))
    return Ts[1].T @ U @ np.diag([s[0], s[1], 0.0]) @ Vt @ Ts[0]


@omega_product_order.replaces("absolute_conic")
def absolute_conic_product_order(K):
    Kinv = np.linalg.inv(np.asarray(K, dtype=float))
    return Kinv @ Kinv.T  # (K^T K)^-1, not K^-T K^-1


@not_normalised.replaces("calibration_from_vanishing")
def calibration_from_vanishing_not_normalised(v1, v2, v3):
    v = [np.append(np.asarray(p, dtype=float), 1.0) for p in (v1, v2, v3)]
    rows = [
        [
            a[0] * b[0] + a[1] * b[1],
            a[0] * b[2] + a[2] * b[0],
            a[1] * b[2] + a[2] * b[1],
            a[2] * b[2],
        ]
        for a, b in ((v[0], v[1]), (v[0], v[2]), (v[1], v[2]))
    ]
    w1, w2, w3, w4 = np.linalg.svd(np.array(rows))[2][-1]
    omega = np.array([[w1, 0.0, w2], [0.0, w1, w3], [w2, w3, w4]]) * np.sign(w1)
    L = np.linalg.cholesky(omega)  # omega = K^-T K^-1 = L L^T
    return np.linalg.inv(L).T  # K up to scale, K[2, 2] != 1


@pnp_scale_not_removed.replaces("pnp_pose")
def pnp_pose_scale_kept(K, X, pixels):
    K, X = np.asarray(K, dtype=float), np.asarray(X, dtype=float)
    x = np.linalg.solve(K, np.hstack([pixels, np.ones((len(pixels), 1))]).T).T
    Xh = np.hstack([X, np.ones((len(X), 1))])
    zero = np.zeros_like(Xh)
    A = np.vstack(
        [
            np.hstack([Xh, zero, -(x[:, :1] / x[:, 2:]) * Xh]),
            np.hstack([zero, Xh, -(x[:, 1:2] / x[:, 2:]) * Xh]),
        ]
    )
    M = np.linalg.svd(A)[2][-1].reshape(3, 4)
    return M if np.mean(Xh @ M[2]) > 0 else -M  # unit norm, not [R | t]


@blames_noise.replaces("diagnosis")
def diagnosis_noise():
    return sp.Symbol("noise")


@blames_too_few.replaces("diagnosis")
def diagnosis_too_few():
    return sp.Symbol("too_few")


@blames_distortion.replaces("diagnosis")
def diagnosis_distortion():
    return sp.Symbol("distortion")


pose_reflection_not_fixed = Mistake(
    "pose_reflection_not_fixed",
    "takes R = U W V^T without making det R = +1: the U and V numpy's SVD gives may have "
    "det -1, and then U W V^T is a reflection; multiply U and V by their determinants first",
)


@pose_reflection_not_fixed.replaces("pose_from_essential")
def pose_from_essential_det_not_fixed(E, K1, K2, x1, x2):
    K1, K2, x1, x2 = (np.asarray(a, dtype=float) for a in (K1, K2, x1, x2))
    U, _, Vt = np.linalg.svd(np.asarray(E, dtype=float))  # det U, det V never checked
    W = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    q1 = np.linalg.solve(K1, np.hstack([x1, np.ones((len(x1), 1))]).T).T
    q2 = np.linalg.solve(K2, np.hstack([x2, np.ones((len(x2), 1))]).T).T
    P1 = np.hstack([np.eye(3), np.zeros((3, 1))])
    best, pose = -1, None
    for R in (U @ W @ Vt, U @ W.T @ Vt):
        for t in (U[:, 2], -U[:, 2]):
            P2 = np.column_stack([R, t])
            in_front = 0
            for a, b in zip(q1, q2, strict=True):
                A = np.array(
                    [
                        a[0] * P1[2] - a[2] * P1[0],
                        a[1] * P1[2] - a[2] * P1[1],
                        b[0] * P2[2] - b[2] * P2[0],
                        b[1] * P2[2] - b[2] * P2[1],
                    ]
                )
                X = np.linalg.svd(A)[2][-1]
                X = X / X[3]
                in_front += int(X[2] > 0 and (P2 @ X)[2] > 0)
            if in_front > best:
                best, pose = in_front, P2
    return pose


@views_swapped.replaces("epipolar_constraint")
def epipolar_constraint_swapped():
    f, b = sp.symbols("f b", positive=True)
    x1, y1, x2, y2, p_x, p_y = sp.symbols("x1 y1 x2 y2 p_x p_y", real=True)
    K = sp.Matrix([[f, 0, p_x], [0, f, p_y], [0, 0, 1]])
    t_cross = sp.Matrix([[0, 0, 0], [0, 0, b], [0, -b, 0]])
    F = K.inv().T * t_cross * K.inv()
    return sp.Matrix([[x1, y1, 1]]) * F * sp.Matrix([x2, y2, 1])  # image 1 on the left
