"""Cross-checks against OpenCV (opencv-python-headless).

OpenCV's conventions: ``projectPoints(X, rvec, tvec, K, dist)`` maps world points with
``X_c = R X + tvec``, so ``tvec = -R C``; ``rvec`` is the Rodrigues (axis * angle) vector of R.
``projectPoints`` uses only ``fx, fy, cx, cy`` of K: it ignores the skew ``K[0, 1]``.
``decomposeProjectionMatrix`` returns the centre as a homogeneous 4-vector of arbitrary scale and
sign, and a K whose signs follow the sign of P.
"""

import cv2
import numpy as np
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
