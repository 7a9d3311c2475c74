"""projective_camera.calibration: Hartley's normalisation, the DLT, RQ and reprojection errors.

Seeded and Hypothesis round trips (exact correspondences give the camera back), the
properties the docstrings promise (invariance of the normalised DLT to the world's units and
origin, signs of the RQ factors), and cross-checks against OpenCV, which none of us wrote:
cv2.RQDecomp3x3, cv2.decomposeProjectionMatrix on the DLT's camera, and cv2.solvePnP given K.
"""

import cv2
import numpy as np
import projective_camera as pc
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import cameras, nonzero_scales, seeded_camera, seeded_points_in_front

SETTINGS = settings(deadline=None, max_examples=30)


def _scene(rng, n=30, noise=0.0, skew=True):
    K, R, C = seeded_camera(rng, skew=skew)
    X = seeded_points_in_front(rng, R, C, n)
    x = pc.project(pc.projection_matrix(K, R, C), X) + rng.normal(0.0, noise, (n, 2))
    return K, R, C, X, x


@SETTINGS
@given(st.integers(0, 2**32 - 1), st.sampled_from([2, 3]), st.floats(1e-3, 1e4))
def test_normalised_points_have_centroid_zero_and_mean_distance_sqrt_n(seed, n, scale):
    rng = np.random.default_rng(seed)
    points = rng.normal(size=n) * scale + rng.uniform(0.1, 1.0, (12, n)) * scale
    y, T = pc.normalize_points(points)
    np.testing.assert_allclose(y.mean(axis=0), 0.0, atol=1e-9)
    assert np.mean(np.linalg.norm(y, axis=1)) == pytest.approx(np.sqrt(n), rel=1e-9)
    np.testing.assert_allclose(pc.apply_transform(T, points), y, atol=1e-9)
    np.testing.assert_array_equal(T, pc.normalization_matrix(points))


def test_normalization_refuses_coincident_points_and_bad_shapes():
    with pytest.raises(ValueError, match="coincide"):
        pc.normalization_matrix([[1.0, 2.0], [1.0, 2.0]])
    with pytest.raises(ValueError, match=r"\(N, 2\) or \(N, 3\)"):
        pc.normalization_matrix([[1.0, 2.0, 3.0, 4.0]])


@SETTINGS
@given(cameras(), nonzero_scales, st.integers(0, 2**32 - 1))
def test_dlt_returns_the_camera_from_exact_correspondences(cam, scale, seed):
    K, R, C = cam
    X = seeded_points_in_front(np.random.default_rng(seed), R, C, 12)
    P = scale * pc.projection_matrix(K, R, C)
    estimate = pc.dlt_projection(X, pc.project(P, X))
    assert pc.projectively_equal(estimate, P, rtol=1e-6, atol=1e-9)
    assert np.linalg.norm(estimate) == pytest.approx(1.0)
    # the sign that puts the points in front: positive third coordinate
    assert np.all(pc.to_homogeneous(X) @ estimate[2] > 0)


def test_normalised_dlt_does_not_depend_on_units_or_origin_but_the_plain_one_does():
    rng = np.random.default_rng(5)
    K, R, C, X, x = _scene(rng, noise=0.5)
    P = pc.dlt_projection(X, x)
    S = np.diag([1000.0, 1000.0, 1000.0, 1.0])  # X in kilo-units: P' = P S
    moved = pc.translation_matrix([50.0, -20.0, 10.0])  # X' = X + t: P' = P [I -t; 0 1]
    for change, X2 in ((S, X / 1000.0), (np.linalg.inv(moved), X + [50.0, -20.0, 10.0])):
        assert pc.projectively_equal(pc.dlt_projection(X2, x), P @ change, rtol=1e-8)
    plain = pc.dlt_projection(X, x, normalize=False)
    plain_km = pc.dlt_projection(X / 1000.0, x, normalize=False)
    assert not pc.projectively_equal(plain_km, plain @ S, rtol=1e-6)


def test_dlt_refuses_too_few_or_coplanar_points():
    rng = np.random.default_rng(6)
    K, R, C, X, x = _scene(rng)
    with pytest.raises(ValueError, match="at least 6"):
        pc.dlt_projection(X[:5], x[:5])
    flat = X.copy()
    flat[:, 2] = 7.0
    P = pc.projection_matrix(K, R, C)
    with pytest.raises(ValueError, match="coplanar"):
        pc.dlt_projection(flat, pc.project(P, flat))
    with pytest.raises(ValueError, match="same N"):
        pc.dlt_projection(X, x[:-1])


@SETTINGS
@given(cameras(), nonzero_scales)
def test_rq_signs_and_agreement_with_cv2_RQDecomp3x3(cam, scale):
    M = scale * cam[0] @ cam[1]
    K, Q = pc.rq_decomposition(M)
    np.testing.assert_allclose(K @ Q, M, atol=1e-9 * np.abs(M).max())
    assert np.all(np.diag(K) > 0) and np.allclose(np.tril(K, -1), 0.0)
    np.testing.assert_allclose(Q @ Q.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(Q) == pytest.approx(np.sign(np.linalg.det(M)))
    K_cv, Q_cv = cv2.RQDecomp3x3(M)[1:3]  # the first value is the Euler angles
    d = np.sign(np.diag(K_cv))  # OpenCV's own signs: fixed the same way, the factors agree
    np.testing.assert_allclose(K, K_cv * d, rtol=1e-9, atol=1e-9 * np.abs(M).max())
    np.testing.assert_allclose(Q, d[:, None] * Q_cv, atol=1e-9)


def test_rq_refuses_a_singular_matrix():
    with pytest.raises(ValueError, match="invertible"):
        pc.rq_decomposition(np.ones((3, 3)))


def test_calibrate_camera_round_trip_and_cv2_decomposeProjectionMatrix():
    rng = np.random.default_rng(7)
    for _ in range(20):
        K0, R0, C0, X, x = _scene(rng)
        K, R, C = pc.calibrate_camera(X, x)
        np.testing.assert_allclose(K, K0, rtol=1e-6, atol=1e-6)
        np.testing.assert_allclose(R, R0, atol=1e-8)
        np.testing.assert_allclose(C, C0, atol=1e-6)
        K_cv, R_cv, C_h = cv2.decomposeProjectionMatrix(pc.dlt_projection(X, x))[:3]
        d = np.sign(np.diag(K_cv))
        R_cv = d[:, None] * R_cv
        R_cv = R_cv if np.linalg.det(R_cv) > 0 else -R_cv
        np.testing.assert_allclose((K_cv * d) / (K_cv * d)[2, 2], K, rtol=1e-8, atol=1e-8)
        np.testing.assert_allclose(R_cv, R, atol=1e-9)
        np.testing.assert_allclose(C_h[:3, 0] / C_h[3, 0], C, atol=1e-8)


def test_calibration_from_noisy_pixels_agrees_with_cv2_solvePnP_given_K():
    """With noise, the DLT's pose and OpenCV's iterative PnP (which knows the true K and
    minimises the reprojection error over the pose) agree to the noise's order, and both
    explain the pixels to about the noise (0.3 px per axis)."""
    rng = np.random.default_rng(8)
    for _ in range(10):
        # no skew: OpenCV's camera model ignores K[0, 1]
        K0, R0, C0, X, x = _scene(rng, n=40, noise=0.3, skew=False)
        K, R, C = pc.calibrate_camera(X, x)
        ok, rvec, tvec = cv2.solvePnP(X, x, K0, np.zeros(5), flags=cv2.SOLVEPNP_ITERATIVE)
        assert ok
        R_cv = cv2.Rodrigues(rvec)[0]
        C_cv = -R_cv.T @ tvec[:, 0]
        angle = np.degrees(np.arccos(np.clip((np.trace(R @ R_cv.T) - 1) / 2, -1, 1)))
        assert angle < 2.0
        assert np.linalg.norm(C - C_cv) < 0.1 * np.linalg.norm(C0 - X.mean(axis=0))
        P_cv = pc.projection_matrix(K0, R_cv, C_cv)
        for P in (P_cv, pc.dlt_projection(X, x)):
            assert 0.1 < pc.rms_reprojection_error(P, X, x) < 1.0


def test_reprojection_errors_by_hand_and_validation():
    P = np.hstack([np.eye(3), np.zeros((3, 1))])
    e = pc.reprojection_errors(P, [[2.0, 4.0, 2.0], [0.0, 0.0, 1.0]], [[4.0, 6.0], [0.0, 0.0]])
    np.testing.assert_allclose(e, [5.0, 0.0])
    assert pc.rms_reprojection_error(P, [[2.0, 4.0, 2.0], [0.0, 0.0, 1.0]],
                                     [[4.0, 6.0], [0.0, 0.0]]) == pytest.approx(np.sqrt(12.5))
    with pytest.raises(ValueError, match="same N"):
        pc.reprojection_errors(P, [[1.0, 1.0, 1.0]], [[1.0, 1.0], [2.0, 2.0]])


def test_dlt_system_rows_are_the_derived_cross_product_and_have_rank_11():
    """A p = 0 for the true camera; its two rows per point are coordinates 2 and -1 of the
    sympy-derived h(xi) x P h(X); six generic points give rank 11 (a 1-D null space)."""
    import sympy as sp
    from projective_camera.derivations import beyond_identities

    K, R, C, X, x = _scene(np.random.default_rng(11), n=6)
    P = pc.projection_matrix(K, R, C)
    A = pc.dlt_system(X, x)
    assert A.shape == (12, 12)
    np.testing.assert_allclose(A @ P.ravel(), 0.0, atol=1e-9 * np.abs(A).max())
    assert np.linalg.matrix_rank(A / np.abs(A).max(), tol=1e-10) == 11
    cross = beyond_identities()["b_dlt_cross_is_linear"].lhs
    symbols = sorted(cross.free_symbols, key=str)
    names = [str(s) for s in symbols]
    M = np.random.default_rng(12).normal(size=(3, 4))
    values = {f"p_{i + 1}{j + 1}": M[i, j] for i in range(3) for j in range(4)}
    for k in range(6):
        values |= dict(zip("XYZ", X[k], strict=True)) | {"x": x[k, 0], "y": x[k, 1]}
        c = np.array(sp.lambdify(symbols, cross)(*[values[n] for n in names]), float).ravel()
        np.testing.assert_allclose([A[k] @ M.ravel(), A[6 + k] @ M.ravel()], [c[1], -c[0]],
                                   rtol=1e-9, atol=1e-6)
    with pytest.raises(ValueError, match=r"\(N, 3\) and \(N, 2\)"):
        pc.dlt_system(X, x[:5])
