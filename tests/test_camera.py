import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from projective_camera import (
    calibration_from_focal_pixels,
    camera_center,
    camera_center_homogeneous,
    canonical_image_coordinates,
    canonical_projection,
    decompose_projection,
    focal_matrix,
    pixels_from_canonical,
    point_depth,
    project,
    project_homogeneous,
    projection_from_calibration,
    projection_matrix,
    projectively_equal,
    rigid_transform,
    rotation_x,
    rotation_y,
    sensor_matrix,
    to_homogeneous,
    world_to_camera,
)
from strategies import (
    assert_pixels_close,
    cameras,
    nonzero_scales,
    points_in_front,
    seeded_camera,
    seeded_points_in_front,
)

SETTINGS = settings(deadline=None, max_examples=40)


def _camera_frame(R, C, X):
    return (np.asarray(X) - C) @ R.T  # rows R (X - C)


# --- construction --------------------------------------------------------------------------


@SETTINGS
@given(cameras())
def test_projection_matrix_is_K_R_I_minus_C(cam):
    K, R, C = cam
    P = projection_matrix(K, R, C)
    np.testing.assert_allclose(
        P, K @ R @ np.hstack([np.eye(3), -C[:, None]]), rtol=1e-12, atol=1e-12 * np.abs(P).max()
    )
    np.testing.assert_allclose(
        P, np.hstack([K, np.zeros((3, 1))]) @ world_to_camera(R, C), rtol=1e-12, atol=1e-9
    )
    assert np.linalg.matrix_rank(P) == 3


@SETTINGS
@given(cameras(skew=False), st.floats(0.5, 50.0))
def test_second_note_P_equals_first_note_P(cam, f):
    K, R, t = cam
    s_1, s_2 = K[0, 0] / f, K[1, 1] / f
    K_s = sensor_matrix(s_1, s_2, K[:2, 2])
    K_f = focal_matrix(f)
    P2 = projection_from_calibration(K_s, K_f, rigid_transform(R, t))
    np.testing.assert_allclose(P2, projection_matrix(K, R, t), rtol=1e-10, atol=1e-8)
    P_world = projection_from_calibration(K_s, K_f)
    np.testing.assert_allclose(P_world, np.hstack([K_s @ K_f, np.zeros((3, 1))]), rtol=1e-12)


def test_canonical_projection_drops_X4_and_keeps_X3_as_scale():
    Pi = canonical_projection()
    np.testing.assert_array_equal(Pi, np.hstack([np.eye(3), np.zeros((3, 1))]))
    X = np.array([[2.0, 4.0, 8.0, 1.0], [2.0, 4.0, 8.0, 5.0], [2.0, 4.0, 8.0, 0.0]])
    # All points on the line through the origin and (2, 4, 8) -- finite or not -- project alike.
    np.testing.assert_array_equal(project(Pi, X), [[0.25, 0.5]] * 3)


def test_projection_matrix_rejects_bad_K_and_R():
    K = calibration_from_focal_pixels(800, 800, 320, 240)
    with pytest.raises(ValueError, match=r"R is a reflection \(det R = -1\)"):
        projection_matrix(K, np.diag([1.0, 1.0, -1.0]), [0, 0, 0])
    with pytest.raises(ValueError, match="R is not orthonormal"):
        projection_matrix(K, 2 * np.eye(3), [0, 0, 0])
    lower = K.T
    with pytest.raises(ValueError, match="K must be upper triangular"):
        projection_matrix(lower, np.eye(3), [0, 0, 0])
    with pytest.raises(ValueError, match="K must have a non-zero diagonal"):
        projection_matrix(np.diag([800.0, 800.0, 0.0]), np.eye(3), [0, 0, 0])
    with pytest.raises(ValueError, match="K_f must be upper triangular"):
        projection_from_calibration(np.eye(3), np.ones((3, 3)))
    with pytest.raises(ValueError, match=r"G must have bottom row"):
        projection_from_calibration(np.eye(3), np.eye(3), 2 * np.eye(4))


# --- projection ----------------------------------------------------------------------------


def test_project_worked_example_by_hand():
    K = np.array([[100.0, 2.0, 50.0], [0.0, 120.0, 40.0], [0.0, 0.0, 1.0]])
    P = projection_matrix(K, np.eye(3), [0.0, 0.0, -10.0])
    # Camera coordinates of (1, 2, 0) are (1, 2, 10): x = (100 * 1 + 2 * 2) / 10 + 50 = 60.4,
    # y = 120 * 2 / 10 + 40 = 64.
    np.testing.assert_allclose(project(P, [[1.0, 2.0, 0.0]]), [[60.4, 64.0]], rtol=1e-15)
    np.testing.assert_allclose(project_homogeneous(P, [1.0, 2.0, 0.0]), [604.0, 640.0, 10.0])


@SETTINGS
@given(cameras(), st.data())
def test_project_matches_the_notes_formula(cam, data):
    K, R, C = cam
    X = data.draw(points_in_front(R, C))
    Xc = _camera_frame(R, C, X)
    a_x, s, p_x, a_y, p_y = K[0, 0], K[0, 1], K[0, 2], K[1, 1], K[1, 2]
    expected = np.column_stack(
        [(a_x * Xc[:, 0] + s * Xc[:, 1]) / Xc[:, 2] + p_x, a_y * Xc[:, 1] / Xc[:, 2] + p_y]
    )
    assert_pixels_close(project(projection_matrix(K, R, C), X), expected)


@SETTINGS
@given(cameras(), st.data(), nonzero_scales, nonzero_scales)
def test_scale_invariance(cam, data, alpha, beta):
    P = projection_matrix(*cam)
    X = data.draw(points_in_front(cam[1], cam[2]))
    Xh = to_homogeneous(X)
    reference = project(P, X)
    assert_pixels_close(project(P, Xh), reference)
    assert_pixels_close(project(3.7 * P, -2 * Xh), reference)
    assert_pixels_close(project(alpha * P, beta * Xh), reference)
    assert projectively_equal(
        project_homogeneous(alpha * P, beta * Xh), project_homogeneous(P, X), axis=-1
    ).all()


def test_seeded_random_cameras_euclidean_and_homogeneous_agree():
    rng = np.random.default_rng(2024)
    for _ in range(25):
        K, R, C = seeded_camera(rng)
        P = projection_matrix(K, R, C)
        X = seeded_points_in_front(rng, R, C, 200)
        w = rng.uniform(0.1, 10, 200) * rng.choice([-1, 1], 200)
        np.testing.assert_allclose(
            project(P, to_homogeneous(X) * w[:, None]), project(P, X), rtol=1e-9
        )


def test_points_at_infinity_give_vanishing_points():
    K, R, C = seeded_camera(np.random.default_rng(3))
    P = projection_matrix(K, R, C)
    d = np.array([0.3, -0.2, 1.0]) @ R  # a direction in front of the camera: R d has z > 0
    vanishing = project(P, np.append(d, 0.0))
    np.testing.assert_allclose(vanishing, (K @ R @ d)[:2] / (K @ R @ d)[2], rtol=1e-12)
    # Parallel lines X0 + lambda d converge to it.
    starts = np.array([[0.0, 0.0, 0.0], [5.0, -3.0, 2.0], [-4.0, 1.0, 7.0]])
    far = project(P, starts + 1e7 * d)
    np.testing.assert_allclose(far, np.tile(vanishing, (3, 1)), rtol=1e-5)


def test_points_behind_the_camera_project_by_the_same_algebra():
    K, R, C = seeded_camera(np.random.default_rng(11))
    P = projection_matrix(K, R, C)
    X = seeded_points_in_front(np.random.default_rng(12), R, C, 50)
    mirrored = 2 * C - X  # reflected through the centre: P(2C - X) = -P X, the same pixel
    assert_pixels_close(project(P, mirrored), project(P, X))
    assert np.all(point_depth(P, X) > 0)
    assert np.all(point_depth(P, mirrored) < 0)


def _principal_plane_points(R, C):
    return C + np.array([[1.0, 2.0], [-3.0, 0.5]]) @ R[:2]  # C + a u + b v


def test_principal_plane_raises_by_default_naming_rows():
    K, R, C = seeded_camera(np.random.default_rng(5))
    P = projection_matrix(K, R, C)
    X = seeded_points_in_front(np.random.default_rng(6), R, C, 5)
    X[[1, 3]] = _principal_plane_points(R, C)
    with pytest.raises(ValueError, match=r"principal plane \(depth 0\) in rows \[1, 3\]"):
        project(P, X)
    with pytest.raises(ValueError, match=r"is a point on the principal plane"):
        project(P, X[1])


def test_principal_plane_nan_mode():
    K, R, C = seeded_camera(np.random.default_rng(5))
    P = projection_matrix(K, R, C)
    X = seeded_points_in_front(np.random.default_rng(6), R, C, 5)
    reference = project(P, X)
    X[[1, 3]] = _principal_plane_points(R, C)
    out = project(P, X, on_principal_plane="nan")
    assert np.isnan(out[[1, 3]]).all()
    np.testing.assert_allclose(out[[0, 2, 4]], reference[[0, 2, 4]], rtol=1e-12)
    # project_homogeneous keeps them: image points at infinity, third coordinate ~ 0.
    img = project_homogeneous(P, X)
    assert np.all(np.abs(img[[1, 3], 2]) < 1e-9 * np.abs(img[[1, 3], :2]).max())


def test_principal_plane_point_at_infinity():
    # A direction parallel to the image plane vanishes at infinity in the image.
    P = projection_matrix(np.eye(3), np.eye(3), [0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="principal plane"):
        project(P, [[1.0, 1.0, 0.0, 0.0]])


@pytest.mark.parametrize("mode", ["raise", "nan"])
def test_camera_centre_always_raises(mode):
    K, R, C = seeded_camera(np.random.default_rng(8))
    P = projection_matrix(K, R, C)
    X = seeded_points_in_front(np.random.default_rng(9), R, C, 4)
    X[2] = C
    with pytest.raises(ValueError, match=r"contains the camera centre in rows \[2\]"):
        project(P, X, on_principal_plane=mode)
    with pytest.raises(ValueError, match="is the camera centre"):
        project(P, -3.0 * np.append(C, 1.0), on_principal_plane=mode)
    with pytest.raises(ValueError, match="camera centre"):
        project_homogeneous(P, C)


def test_batch_shapes():
    K, R, C = seeded_camera(np.random.default_rng(1))
    P = projection_matrix(K, R, C)
    X = seeded_points_in_front(np.random.default_rng(2), R, C, 12)
    out = project(P, X.reshape(3, 4, 3))
    assert out.shape == (3, 4, 2)
    np.testing.assert_array_equal(out.reshape(12, 2), project(P, X))
    assert project(P, X[0]).shape == (2,)
    assert project_homogeneous(P, X.reshape(2, 6, 3)).shape == (2, 6, 3)
    assert project(P, np.empty((0, 3))).shape == (0, 2)


def test_project_input_errors():
    P = projection_matrix(np.eye(3), np.eye(3), [0.0, 0.0, -1.0])
    with pytest.raises(ValueError, match=r"X must have shape \(N, 3\) or \(N, 4\), got \(5, 2\)"):
        project(P, np.ones((5, 2)))
    with pytest.raises(ValueError, match=r"P must have shape \(3, 4\), got \(3, 3\)"):
        project(np.eye(3), np.ones((5, 3)))
    X = np.ones((6, 3))
    X[[0, 4], 2] = [np.nan, np.inf]
    with pytest.raises(ValueError, match=r"X must be finite, got NaN or inf in rows \[0, 4\]"):
        project(P, X)
    with pytest.raises(ValueError, match="P must be finite"):
        project(np.full((3, 4), np.nan), np.ones((2, 3)))
    with pytest.raises(ValueError, match=r"all-zero vector in rows \[1\]"):
        project(P, [[1.0, 1.0, 1.0, 1.0], [0.0, 0.0, 0.0, 0.0]])
    with pytest.raises(ValueError, match="X must have a real numeric dtype, got <U"):
        project(P, [["1", "2", "3"]])
    with pytest.raises(ValueError, match="on_principal_plane must be 'raise' or 'nan', got 'skip'"):
        project(P, np.ones((2, 3)), on_principal_plane="skip")
    rank_2 = np.array([[1.0, 0, 0, 0], [0, 1.0, 0, 0], [1.0, 1.0, 0, 0]])
    with pytest.raises(ValueError, match="P must have rank 3 for projection, got rank 2"):
        project(rank_2, np.ones((2, 3)))
    with pytest.raises(ValueError, match="zero matrix"):
        project(np.zeros((3, 4)), np.ones((2, 3)))


def test_overflowing_image_coordinates_raise_instead_of_returning_nan():
    P = projection_matrix(np.diag([800.0, 800.0, 1.0]), np.eye(3), [0.0, 0.0, 0.0])
    X = np.array([[1.0, 2.0, 10.0], [1e306, 1e306, 1e306]])
    with pytest.raises(ValueError, match=r"overflow float64 in rows \[1\]"):
        project(P, X)
    # Huge but representable coordinates are fine.
    np.testing.assert_allclose(project(P, [[1e200, 2e200, 1e200]]), [[800.0, 1600.0]])


def test_blocks_boundaries_do_not_matter():
    # More rows than one block of the kernel, with degenerate rows in several blocks.
    K, R, C = seeded_camera(np.random.default_rng(13))
    P = projection_matrix(K, R, C)
    X = seeded_points_in_front(np.random.default_rng(14), R, C, 70_000)
    expected = (X - C) @ (K @ R).T
    expected = expected[:, :2] / expected[:, 2:]
    bad = [5, 16_384, 40_000, 69_999]
    X[bad] = C + np.array([1.0, -2.0]) @ R[:2]
    out = project(P, X, on_principal_plane="nan")
    assert np.isnan(out[bad]).all()
    keep = np.setdiff1d(np.arange(len(X)), bad)
    assert_pixels_close(out[keep], expected[keep])
    with pytest.raises(ValueError, match=r"rows \[5, 16384, 40000, 69999\]"):
        project(P, X)
    X[bad[2]] = np.nan
    with pytest.raises(ValueError, match=r"X must be finite, got NaN or inf in rows \[40000\]"):
        project(P, X)


# --- depth, centre, decomposition ----------------------------------------------------------


@SETTINGS
@given(cameras(), st.data(), nonzero_scales, nonzero_scales)
def test_point_depth_is_camera_z_and_scale_invariant(cam, data, alpha, beta):
    K, R, C = cam
    P = projection_matrix(K, R, C)
    X = data.draw(points_in_front(R, C))
    z = _camera_frame(R, C, X)[:, 2]
    np.testing.assert_allclose(point_depth(P, X), z, rtol=1e-9)
    np.testing.assert_allclose(point_depth(alpha * P, beta * to_homogeneous(X)), z, rtol=1e-9)


def test_point_depth_errors():
    P = projection_matrix(np.eye(3), np.eye(3), [0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"has points at infinity \(T = 0\) in rows \[1\]"):
        point_depth(P, [[0.0, 0.0, 1.0, 1.0], [0.0, 0.0, 1.0, 0.0]])
    affine = np.array([[1.0, 0, 0, 0], [0, 1.0, 0, 0], [0, 0, 0, 1.0]])
    with pytest.raises(ValueError, match=r"affine camera \(det M = 0"):
        point_depth(affine, [[0.0, 0.0, 1.0]])


@SETTINGS
@given(cameras(), nonzero_scales)
def test_centre_is_the_null_space(cam, alpha):
    K, R, C = cam
    P = alpha * projection_matrix(K, R, C)
    Ch = camera_center_homogeneous(P)
    assert Ch[3] == 1.0
    np.testing.assert_allclose(P @ Ch, 0.0, atol=1e-9 * np.abs(P).max() * np.abs(Ch).max())
    np.testing.assert_allclose(camera_center(P), C, rtol=1e-9, atol=1e-9)


@SETTINGS
@given(cameras())
def test_decompose_round_trip_any_scale_and_sign(cam):
    K, R, C = cam
    P = projection_matrix(K, R, C)
    for scale in (1.0, -1.0, 5.0, -0.003):
        K2, R2, C2 = decompose_projection(scale * P)
        np.testing.assert_allclose(K2, K, rtol=1e-9, atol=1e-9 * np.abs(K).max())
        np.testing.assert_allclose(R2, R, atol=1e-9)
        np.testing.assert_allclose(C2, C, rtol=1e-9, atol=1e-9)
        assert K2[2, 2] == 1.0 and K2[0, 0] > 0 and K2[1, 1] > 0
        assert np.linalg.det(R2) == pytest.approx(1.0, abs=1e-12)
        np.testing.assert_array_equal(np.tril(K2, -1), 0.0)
        assert projectively_equal(projection_matrix(K2, R2, C2), P, rtol=1e-9)


def test_decompose_by_hand():
    # P = [[2, 0, 0, 0], [0, 3, 0, 0], [0, 0, 1, 1]]: K = diag(2, 3, 1), R = I, C = (0, 0, -1).
    P = -4 * np.array([[2.0, 0, 0, 0], [0, 3.0, 0, 0], [0, 0, 1.0, 1.0]])
    K, R, C = decompose_projection(P)
    np.testing.assert_allclose(K, np.diag([2.0, 3.0, 1.0]), atol=1e-15)
    np.testing.assert_allclose(R, np.eye(3), atol=1e-15)
    np.testing.assert_allclose(C, [0.0, 0.0, -1.0], atol=1e-15)


def test_decompose_recovers_non_trivial_rotation_with_negative_skew():
    K0 = np.array([[900.0, -3.0, 400.0], [0.0, 870.0, 300.0], [0.0, 0.0, 1.0]])
    R0 = rotation_x(2.5) @ rotation_y(-1.2)
    P = projection_matrix(K0, R0, [3.0, -1.0, 2.0])
    K, R, C = decompose_projection(-P)
    np.testing.assert_allclose(K, K0, rtol=1e-12)
    np.testing.assert_allclose(R, R0, atol=1e-12)


RANK_2 = np.array([[1.0, 2.0, 3.0, 4.0], [2.0, 4.0, 6.0, 8.0], [0.0, 1.0, 0.0, 1.0]])
AFFINE = np.array([[1.0, 0.0, 0.0, 5.0], [0.0, 2.0, 0.0, 1.0], [0.0, 0.0, 0.0, 1.0]])


@pytest.mark.parametrize(
    "func", [camera_center, camera_center_homogeneous, decompose_projection],
    ids=lambda f: f.__name__,
)
def test_rank_deficient_P(func):
    with pytest.raises(ValueError, match=r"P must have rank 3.*got rank 2 \(singular values"):
        func(RANK_2)


def test_affine_camera_centre_at_infinity():
    Ch = camera_center_homogeneous(AFFINE)
    np.testing.assert_array_equal(Ch, [0.0, 0.0, 1.0, 0.0])
    with pytest.raises(ValueError, match="affine camera: its centre is at infinity"):
        camera_center(AFFINE)
    with pytest.raises(ValueError, match=r"affine camera \(det M = 0, centre at infinity\)"):
        decompose_projection(AFFINE)


def test_centre_and_decomposition_input_errors():
    with pytest.raises(ValueError, match=r"P must have shape \(3, 4\), got \(4, 4\)"):
        camera_center(np.eye(4))
    with pytest.raises(ValueError, match="P must be finite"):
        decompose_projection(np.full((3, 4), np.inf))
    with pytest.raises(ValueError, match="P must have a real numeric dtype"):
        decompose_projection(np.ones((3, 4), dtype=complex))


# --- canonical image coordinates -----------------------------------------------------------


@SETTINGS
@given(cameras(), st.data())
def test_canonical_coordinates_are_the_canonical_projection_of_camera_points(cam, data):
    K, R, C = cam
    X = data.draw(points_in_front(R, C))
    pixels = project(projection_matrix(K, R, C), X)
    x = canonical_image_coordinates(K, pixels)
    # Second note: x ~ Pi X' with X' the camera-frame point, i.e. (X_1 / X_3, X_2 / X_3).
    np.testing.assert_allclose(x, project(canonical_projection(), _camera_frame(R, C, X)),
                               rtol=1e-9, atol=1e-12)
    assert_pixels_close(pixels_from_canonical(K, x), pixels)


def test_canonical_coordinates_by_hand():
    K = np.array([[100.0, 5.0, 50.0], [0.0, 200.0, 40.0], [0.0, 0.0, 1.0]])
    # x_2 = (60 - 40) / 200 = 0.1, x_1 = (70 - 50 - 5 * 0.1) / 100 = 0.195.
    np.testing.assert_allclose(canonical_image_coordinates(K, [70.0, 60.0]), [0.195, 0.1])
    # Homogeneous input comes back homogeneous and not rescaled: K^-1 (140, 120, 2).
    np.testing.assert_allclose(
        canonical_image_coordinates(K, [140.0, 120.0, 2.0]), [0.39, 0.2, 2.0], rtol=1e-15
    )
    np.testing.assert_allclose(pixels_from_canonical(K, [[0.195, 0.1, 1.0]]), [[70, 60, 1]])


def test_canonical_coordinates_errors():
    K = np.diag([100.0, 100.0, 1.0])
    expected = r"pixels must have shape \(N, 2\) or \(N, 3\), got \(4, 4\)"
    with pytest.raises(ValueError, match=expected):
        canonical_image_coordinates(K, np.ones((4, 4)))
    with pytest.raises(ValueError, match="all-zero vector"):
        canonical_image_coordinates(K, [0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="K must be upper triangular"):
        pixels_from_canonical(np.ones((3, 3)), [0.0, 0.0])
    with pytest.raises(ValueError, match=r"x must be finite, got NaN or inf in rows \[1\]"):
        pixels_from_canonical(K, [[0.0, 0.0], [np.nan, 0.0]])
