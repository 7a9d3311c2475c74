"""Cross-checks against OpenCV (opencv-python-headless).

OpenCV's conventions: ``projectPoints(X, rvec, tvec, K, dist)`` maps world points with
``X_c = R X + tvec``, so ``tvec = -R C``; ``rvec`` is the Rodrigues (axis * angle) vector of R.
``projectPoints`` uses only ``fx, fy, cx, cy`` of K: it ignores the skew ``K[0, 1]``.
``decomposeProjectionMatrix`` returns the centre as a homogeneous 4-vector of arbitrary scale and
sign, and a K whose signs follow the sign of P.
"""

import cv2
import numpy as np
import projective_camera as pc
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from projective_camera import (
    calibration_from_focal_pixels,
    decompose_projection,
    project,
    projection_matrix,
    rotation_about_axis,
    rotation_x,
    rotation_y,
    rotation_z,
)
from strategies import (
    assert_pixels_close,
    cameras,
    points_in_front,
    seeded_camera,
    seeded_points_in_front,
)
from test_calibration_practice import GRID, planar_views
from test_epipolar import scene

SETTINGS = settings(deadline=None, max_examples=30)


def opencv_project(K, R, C, X):
    """Project with cv2.projectPoints; return the pixels and the rotation OpenCV used.

    R -> rvec (cv2.Rodrigues) is ill conditioned for angles within ~1e-7 of pi and can move the
    rotation by ~1e-7 there, so the comparisons use the rotation OpenCV actually applies,
    cv2.Rodrigues(rvec), for both libraries.
    """
    rvec, _ = cv2.Rodrigues(R)
    R_cv, _ = cv2.Rodrigues(rvec)
    tvec = -R_cv @ C
    out, _ = cv2.projectPoints(np.ascontiguousarray(X), rvec, tvec, K, np.zeros(5))
    return out.reshape(-1, 2), R_cv


def opencv_decompose(P):
    K, R, C_h = cv2.decomposeProjectionMatrix(P)[:3]
    C = C_h[:3, 0] / C_h[3, 0]
    # OpenCV leaves the signs of K (and R) to follow those of P: normalise as the notes do.
    d = np.sign(np.diag(K))
    K, R = K * d, d[:, None] * R
    if np.linalg.det(R) < 0:
        R = -R
    return K / K[2, 2], R, C


@SETTINGS
@given(cameras(skew=False), st.data())
def test_project_agrees_with_cv2_projectPoints(cam, data):
    K, R, C = cam
    X = data.draw(points_in_front(R, C))
    theirs, R_cv = opencv_project(K, R, C, X)
    assert_pixels_close(project(projection_matrix(K, R_cv, C), X), theirs)


def test_project_agrees_with_cv2_on_many_seeded_cameras():
    rng = np.random.default_rng(99)
    for _ in range(50):
        K, R, C = seeded_camera(rng, skew=False)
        X = seeded_points_in_front(rng, R, C, 500)
        theirs, R_cv = opencv_project(K, R, C, X)
        assert_pixels_close(project(projection_matrix(K, R_cv, C), X), theirs)


def test_cv2_projectPoints_ignores_skew_but_the_notes_do_not():
    K = calibration_from_focal_pixels(800.0, 780.0, 320.0, 240.0, s=25.0)
    R = rotation_y(0.1) @ rotation_x(-0.2)
    C = np.array([0.5, -0.3, -6.0])
    X = seeded_points_in_front(np.random.default_rng(4), R, C, 20)
    Xc = (X - C) @ R.T
    # The first note's K: x = (alpha_x X + s Y) / Z + p_x, y = alpha_y Y / Z + p_y.
    by_hand = np.column_stack(
        [
            (800.0 * Xc[:, 0] + 25.0 * Xc[:, 1]) / Xc[:, 2] + 320.0,
            780.0 * Xc[:, 1] / Xc[:, 2] + 240.0,
        ]
    )
    ours = project(projection_matrix(K, R, C), X)
    cv, R_cv = opencv_project(K, R, C, X)
    np.testing.assert_allclose(R_cv, R, atol=1e-12)
    np.testing.assert_allclose(ours, by_hand, rtol=1e-12)
    # OpenCV drops the skew term s Y / Z from x and leaves y alone.
    assert_pixels_close(cv[:, 0], by_hand[:, 0] - 25.0 * Xc[:, 1] / Xc[:, 2])
    assert_pixels_close(cv[:, 1], by_hand[:, 1])
    assert np.min(np.abs(cv[:, 0] - ours[:, 0])) > 1e-3


def test_behind_the_camera_both_project_by_the_same_algebra():
    K, R, C = seeded_camera(np.random.default_rng(21), skew=False)
    X = 2 * C - seeded_points_in_front(np.random.default_rng(22), R, C, 10)
    theirs, R_cv = opencv_project(K, R, C, X)
    assert_pixels_close(project(projection_matrix(K, R_cv, C), X), theirs)


@SETTINGS
@given(cameras(), st.sampled_from([1.0, -1.0, 5.0, -0.25]))
def test_decompose_agrees_with_cv2_decomposeProjectionMatrix(cam, scale):
    P = scale * projection_matrix(*cam)
    K, R, C = decompose_projection(P)
    K_cv, R_cv, C_cv = opencv_decompose(P)
    np.testing.assert_allclose(K, K_cv, rtol=1e-9, atol=1e-9 * np.abs(K).max())
    np.testing.assert_allclose(R, R_cv, atol=1e-9)
    np.testing.assert_allclose(C, C_cv, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize(
    "rotation, axis", [(rotation_x, 0), (rotation_y, 1), (rotation_z, 2)],
    ids=["x", "y", "z"],
)
def test_axis_rotations_agree_with_cv2_Rodrigues(rotation, axis):
    for theta in np.random.default_rng(axis).uniform(-np.pi, np.pi, 20):
        rvec = np.zeros(3)
        rvec[axis] = theta
        R_cv, _ = cv2.Rodrigues(rvec)
        np.testing.assert_allclose(rotation(theta), R_cv, atol=1e-12)


def test_composed_rotations_agree_with_cv2_Rodrigues_round_trip():
    rng = np.random.default_rng(5)
    for a, b, c in rng.uniform(-np.pi, np.pi, (20, 3)):
        R = rotation_z(a) @ rotation_y(b) @ rotation_x(c)
        rvec, _ = cv2.Rodrigues(R)
        angle = np.linalg.norm(rvec)
        axis = rvec[:, 0] / angle
        # Rodrigues' formula by hand: R = I + sin(t) [k]x + (1 - cos(t)) [k]x^2.
        k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        by_hand = np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k
        np.testing.assert_allclose(R, by_hand, atol=1e-9)


@SETTINGS
@given(st.integers(0, 2**32 - 1), st.floats(-np.pi, np.pi), st.floats(1e-2, 1e2))
def test_rotation_about_any_axis_agrees_with_cv2_Rodrigues(seed, theta, length):
    axis = np.random.default_rng(seed).normal(size=3) * length
    R_cv, _ = cv2.Rodrigues(theta * axis / np.linalg.norm(axis))
    np.testing.assert_allclose(rotation_about_axis(axis, theta), R_cv, atol=1e-12)


# --- Two views and calibration in practice (issue 20) --------------------------------------
# OpenCV's (R, t) in recoverPose, solvePnP and calibrateCamera is the library's: x_cam = R X + t.

def _distance_up_to_scale(A, B):
    """Frobenius distance of A and B, each scaled to unit norm with the sign that fits best.

    Entrywise relative tests fail on F's tiny entries (~1e-8 of the largest), which OpenCV
    computes (from the eigenvectors of A^T A) to ~1e-9 of the largest only.
    """
    a, b = A / np.linalg.norm(A), B / np.linalg.norm(B)
    return min(np.linalg.norm(a - b), np.linalg.norm(a + b))


def _two_view_scene(seed, n=30, noise=0.0):
    (K1, _, _), (K2, _, _), R, t, X, x1, x2 = scene(seed, n)
    rng = np.random.default_rng(seed + 1000)
    return (K1, K2, R, t, X, x1 + rng.normal(0, noise, x1.shape),
            x2 + rng.normal(0, noise, x2.shape))


@pytest.mark.parametrize("seed", range(8))
@pytest.mark.parametrize("noise", [0.0, 0.5])
def test_eight_point_agrees_with_cv2_findFundamentalMat_8point(seed, noise):
    *_, x1, x2 = _two_view_scene(seed, noise=noise)
    F_cv, _ = cv2.findFundamentalMat(x1, x2, cv2.FM_8POINT)
    assert _distance_up_to_scale(pc.eight_point(x1, x2), F_cv) < 1e-7


@pytest.mark.parametrize("seed", range(8))
@pytest.mark.parametrize("noise", [0.0, 0.3])
def test_pose_from_essential_agrees_with_cv2_recoverPose(seed, noise):
    # recoverPose takes one camera matrix: both views get the first camera's K.
    (K, R1, C1), (_, R2, C2), R, t, X, *_ = scene(seed, 30)
    rng = np.random.default_rng(seed)
    x1 = pc.project(pc.projection_matrix(K, R1, C1), X) + rng.normal(0, noise, (30, 2))
    x2 = pc.project(pc.projection_matrix(K, R2, C2), X) + rng.normal(0, noise, (30, 2))
    E = K.T @ pc.eight_point(x1, x2) @ K
    _, R_cv, t_cv, _ = cv2.recoverPose(E, x1, x2, K)
    R_ours, t_ours = pc.pose_from_essential(E, K, K, x1, x2)
    np.testing.assert_allclose(R_ours, R_cv, atol=1e-9)
    np.testing.assert_allclose(t_ours, t_cv.ravel(), atol=1e-9)
    if noise == 0:
        np.testing.assert_allclose(R_ours, R, atol=1e-9)


@pytest.mark.parametrize("seed", range(8))
def test_homography_dlt_agrees_with_cv2_findHomography(seed):
    rng = np.random.default_rng(seed)
    H = np.eye(3) + rng.normal(0, 0.1, (3, 3)) * [[1, 1, 100], [1, 1, 100], [1e-3, 1e-3, 0]]
    x1 = rng.uniform(0, 640, (20, 2))
    x2 = pc.transfer_pixels(H, x1)
    H_cv, _ = cv2.findHomography(x1, x2, 0)
    assert _distance_up_to_scale(pc.homography_dlt(x1, x2), H) < 1e-12
    # OpenCV's H is off by up to ~3e-6 on exact data (measured on these seeds).
    assert _distance_up_to_scale(pc.homography_dlt(x1, x2), H_cv) < 1e-5
    # Under noise OpenCV refines its DLT by Levenberg-Marquardt on the transfer error, so the
    # two agree only to the noise level: compare the mapped pixels.
    x2_noisy = x2 + rng.normal(0, 0.5, x2.shape)
    H_cv, _ = cv2.findHomography(x1, x2_noisy, 0)
    ours = pc.transfer_pixels(pc.homography_dlt(x1, x2_noisy), x1)
    assert np.abs(ours - pc.transfer_pixels(H_cv, x1)).max() < 0.5


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("noise", [0.0, 0.3])
def test_calibrate_planar_agrees_with_cv2_calibrateCamera(seed, noise):
    rng = np.random.default_rng(seed)
    K = seeded_camera(rng, skew=False)[0]  # OpenCV estimates no skew
    _, views = planar_views(rng, K, n_views=5, noise=noise)
    K_ours, poses = pc.calibrate_planar(GRID, views)
    model = np.hstack([GRID, np.zeros((len(GRID), 1))]).astype(np.float32)
    flags = (cv2.CALIB_ZERO_TANGENT_DIST | cv2.CALIB_FIX_K1 | cv2.CALIB_FIX_K2
             | cv2.CALIB_FIX_K3)
    criteria = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 200, 1e-15)
    # OpenCV starts from a principal point at the image centre: give it an image around K's.
    size = (int(2 * K[0, 2]) + 1, int(2 * K[1, 2]) + 1)
    rms_cv, K_cv, dist, rvecs, tvecs = cv2.calibrateCamera(
        [model] * len(views), [v.astype(np.float32) for v in views], size, None, None,
        flags=flags, criteria=criteria)
    assert not np.any(dist)
    if noise == 0:
        # OpenCV works in float32 pixels: agreement to ~1e-4 relative.
        np.testing.assert_allclose(np.diag(K_ours)[:2], np.diag(K_cv)[:2], rtol=1e-4)
        np.testing.assert_allclose(K_ours[:2, 2], K_cv[:2, 2], atol=1e-4 * K[0, 0])
        assert abs(K_ours[0, 1]) < 1e-3
        for (R, t), rvec, tvec in zip(poses, rvecs, tvecs, strict=True):
            np.testing.assert_allclose(R, cv2.Rodrigues(rvec)[0], atol=1e-4)
            np.testing.assert_allclose(t, tvec.ravel(), rtol=1e-4, atol=1e-4)
    else:
        # Under noise the two minimise different models (ours fits the skew, OpenCV fixes it at
        # 0), so their K differ by a few per cent; ours, one parameter freer, must reach an RMS
        # error at most OpenCV's and barely below it.
        X = model.astype(float)
        errors = np.concatenate([pc.from_homogeneous((X @ R.T + t) @ K_ours.T) - v
                                 for (R, t), v in zip(poses, views, strict=True)])
        rms_ours = np.sqrt(np.mean(np.sum(errors**2, axis=1)))
        assert rms_cv * 0.97 <= rms_ours <= rms_cv * (1 + 1e-6)
        np.testing.assert_allclose(np.diag(K_ours)[:2], np.diag(K_cv)[:2], rtol=0.05)


@pytest.mark.parametrize("seed", range(8))
@pytest.mark.parametrize("noise", [0.0, 0.5])
def test_pnp_agrees_with_cv2_solvePnP(seed, noise):
    rng = np.random.default_rng(seed)
    K, R, C = seeded_camera(rng, skew=False)
    X = seeded_points_in_front(rng, R, C, 20)
    pixels = pc.project(pc.projection_matrix(K, R, C), X) + rng.normal(0, noise, (20, 2))
    R_ours, t_ours = pc.pnp(K, X, pixels)
    ok, rvec, tvec = cv2.solvePnP(X, pixels, K, np.zeros(4), flags=cv2.SOLVEPNP_ITERATIVE)
    assert ok
    # Both minimise the same reprojection error: the same minimum up to the solvers' stops.
    np.testing.assert_allclose(R_ours, cv2.Rodrigues(rvec)[0], atol=1e-6)
    np.testing.assert_allclose(t_ours, tvec.ravel(), atol=1e-6 * np.linalg.norm(C - X.mean(0)))


@pytest.mark.parametrize("seed", range(8))
def test_distort_and_undistort_agree_with_cv2(seed):
    rng = np.random.default_rng(seed)
    K = seeded_camera(rng, skew=False)[0]  # projectPoints ignores skew
    k = rng.uniform(-0.2, 0.2, 2)
    canonical = rng.uniform(-0.6, 0.6, (30, 2))
    pixels = pc.pixels_from_canonical(K, canonical)
    dist = np.array([k[0], k[1], 0.0, 0.0])
    X = np.column_stack([canonical, np.ones(30)])
    projected, _ = cv2.projectPoints(X, np.zeros(3), np.zeros(3), K, dist)
    distorted = pc.distort(K, k, pixels)
    assert_pixels_close(distorted, projected.reshape(-1, 2))
    criteria = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 100, 1e-14)
    back = cv2.undistortPointsIter(distorted.reshape(-1, 1, 2), K, dist, None, K, criteria)
    np.testing.assert_allclose(pc.undistort(K, k, distorted), back.reshape(-1, 2), atol=1e-6)
