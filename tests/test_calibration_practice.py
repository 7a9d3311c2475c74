"""Calibration in practice: absolute_conic, zhang, perspective_n_point, distortion, opengl.

Seeded round trips (a known camera's data gives the camera back), what refinement gains under
noise, and the errors each docstring promises. Cross-checks against OpenCV are in
test_crosscheck_opencv.py.
"""

import numpy as np
import projective_camera as pc
import pytest
from projective_camera.zhang import _closed_form
from strategies import seeded_camera

SEEDS = range(10)

GRID = np.array([[x, y] for x in range(8) for y in range(6)], dtype=float) * 0.05


def zero_skew_camera(rng):
    K = seeded_camera(rng, skew=False)[0]
    return K


def planar_views(rng, K, n_views=4, noise=0.0):
    """Seeded views of GRID (Z = 0): poses (R, t) tilted by up to ~35 degrees, and pixels."""
    X = np.hstack([GRID, np.zeros((len(GRID), 1))])
    centre = X.mean(axis=0)
    poses, views = [], []
    for _ in range(n_views):
        axis = np.append(rng.normal(size=2), 0.0)
        R = pc.rotation_about_axis(axis, rng.uniform(0.2, 0.6)) @ pc.rotation_z(rng.uniform(-1, 1))
        # The target's centre lands near the optical axis, 1.5 to 2.5 units away.
        t = np.array([rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1), rng.uniform(1.5, 2.5)])
        t = t - R @ centre
        pixels = pc.from_homogeneous((X @ R.T + t) @ K.T)
        poses.append((R, t))
        views.append(pixels + rng.normal(0, noise, pixels.shape))
    return poses, views


@pytest.mark.parametrize("seed", SEEDS)
def test_image_of_absolute_conic_and_its_dual(seed):
    K = seeded_camera(np.random.default_rng(seed))[0]
    omega = pc.image_of_absolute_conic(K)
    assert np.allclose(np.linalg.inv(omega), K @ K.T, rtol=1e-9)
    assert np.all(np.linalg.eigvalsh(omega) > 0)  # no real points


@pytest.mark.parametrize("seed", SEEDS)
def test_calibration_from_vanishing_points_recovers_a_square_pixel_camera(seed):
    rng = np.random.default_rng(seed)
    f, px, py = rng.uniform(300, 1500), rng.uniform(200, 800), rng.uniform(200, 600)
    K = pc.calibration_from_focal_pixels(f, f, px, py)
    R = pc.rotation_about_axis(rng.normal(size=3), rng.uniform(0.3, 1.0)) @ pc.rotation_y(
        np.pi / 4) @ pc.rotation_x(np.pi / 5)
    v = pc.from_homogeneous((K @ R).T)  # rows: images of the world axes
    assert np.allclose(pc.calibration_from_vanishing_points(*v), K, rtol=1e-7)


def test_calibration_from_vanishing_points_refuses_degenerate_points():
    with pytest.raises(ValueError, match="collinear or coincide"):
        pc.calibration_from_vanishing_points([0.0, 0.0], [1.0, 1.0], [2.0, 2.0])
    with pytest.raises(ValueError, match="acute triangle"):
        pc.calibration_from_vanishing_points([0.0, 0.0], [100.0, 0.0], [50.0, 1.0])
    with pytest.raises(ValueError, match=r"v2 must have shape \(2,\), got \(3,\)"):
        pc.calibration_from_vanishing_points([0.0, 0.0], [1.0, 0.0, 1.0], [0.0, 1.0])


@pytest.mark.parametrize("seed", SEEDS)
def test_calibrate_planar_recovers_K_and_every_pose(seed):
    rng = np.random.default_rng(seed)
    K = seeded_camera(rng)[0]  # with skew: the closed form estimates it too
    poses, views = planar_views(rng, K)
    K_found, poses_found = pc.calibrate_planar(GRID, views)
    assert np.allclose(K_found, K / K[2, 2], rtol=1e-6, atol=1e-6)
    for (R, t), (R_found, t_found) in zip(poses, poses_found, strict=True):
        assert np.allclose(R_found, R, atol=1e-7) and np.allclose(t_found, t, atol=1e-7)


def test_calibrate_planar_refinement_lowers_the_reprojection_error():
    rng = np.random.default_rng(4)
    K = zero_skew_camera(rng)
    _, views = planar_views(rng, K, n_views=5, noise=0.5)
    K_found, poses = pc.calibrate_planar(GRID, views)
    X = np.hstack([GRID, np.zeros((len(GRID), 1))])

    def rms(k, pose_list):
        return np.sqrt(np.mean([np.sum((pc.from_homogeneous((X @ R.T + t) @ k.T) - v) ** 2, 1)
                                for (R, t), v in zip(pose_list, views, strict=True)]))

    K0, poses0 = _closed_form([pc.homography_dlt(GRID, v) for v in views])
    assert rms(K_found, poses) < rms(K0, poses0)
    assert rms(K_found, poses) < 0.5 * np.sqrt(2)  # at most the noise: 0.5 px per coordinate
    assert np.allclose(np.diag(K_found)[:2], np.diag(K)[:2], rtol=0.03)  # focal lengths
    # The principal point is the least constrained: within 2 % of the focal length.
    assert np.all(np.abs(K_found[:2, 2] - K[:2, 2]) < 0.02 * K[0, 0])


def test_calibrate_planar_bad_input():
    rng = np.random.default_rng(0)
    _, views = planar_views(rng, zero_skew_camera(rng))
    with pytest.raises(ValueError, match="at least 3 views, got 2"):
        pc.calibrate_planar(GRID, views[:2])
    with pytest.raises(ValueError, match=r"image_points\[1\] must have the shape"):
        pc.calibrate_planar(GRID, [views[0], views[1][:-1], views[2]])
    with pytest.raises(ValueError, match="sequence of"):
        pc.calibrate_planar(GRID, views[0])
    with pytest.raises(ValueError, match="rank [0-4] < 5"):
        pc.calibrate_planar(GRID, [views[0]] * 3)


@pytest.mark.parametrize("seed", SEEDS)
def test_pnp_recovers_the_pose(seed):
    rng = np.random.default_rng(seed)
    K, R, C = seeded_camera(rng)
    X = pc.two_view.back_project(K, R, C, rng.uniform(0, 800, (10, 2)))[1] * rng.uniform(
        2, 10, (10, 1)) + C
    pixels = pc.project(pc.projection_matrix(K, R, C), X)
    R_found, t_found = pc.pnp(K, X, pixels)
    assert np.allclose(R_found, R, atol=1e-8) and np.allclose(t_found, -R @ C, atol=1e-7)


def test_pnp_bad_input():
    X = np.random.default_rng(0).uniform(-1, 1, (5, 3)) + [0, 0, 5]
    with pytest.raises(ValueError, match="at least 6 correspondences, got 5"):
        pc.pnp(np.eye(3), X, X[:, :2])
    with pytest.raises(ValueError, match="same N"):
        pc.pnp(np.eye(3), X, X[:4, :2])
    plane = np.column_stack([np.random.default_rng(1).uniform(-1, 1, (8, 2)), np.full(8, 5.0)])
    with pytest.raises(ValueError, match="coplanar"):
        pc.pnp(np.eye(3), plane, plane[:, :2] / 5)


@pytest.mark.parametrize("seed", SEEDS)
def test_undistort_inverts_distort(seed):
    rng = np.random.default_rng(seed)
    K = seeded_camera(rng)[0]
    k = rng.uniform(-0.2, 0.2, 2)
    pixels = pc.pixels_from_canonical(K, rng.uniform(-0.6, 0.6, (30, 2)))
    assert np.allclose(pc.undistort(K, k, pc.distort(K, k, pixels)), pixels, atol=1e-8)


def test_barrel_distortion_pulls_points_in_and_bows_lines():
    K = pc.calibration_from_focal_pixels(500, 500, 320, 240)
    line = np.column_stack([np.linspace(0, 640, 9), np.full(9, 40.0)])
    bent = pc.distort(K, [-0.2, 0.0], line)
    centre = np.array([320.0, 240.0])
    assert np.all(np.linalg.norm(bent - centre, axis=1) < np.linalg.norm(line - centre, axis=1))
    assert np.ptp(bent[:, 1]) > 5.0  # a horizontal line is no longer straight


def test_undistort_refuses_points_beyond_the_fold():
    K = np.eye(3)
    with pytest.raises(ValueError, match="folds back"):
        pc.undistort(K, [-0.5, 0.0], [[2.0, 0.0]])
    with pytest.raises(ValueError, match=r"k must have shape \(2,\), got \(3,\)"):
        pc.distort(K, [0.1, 0.0, 0.0], [[0.0, 0.0]])


@pytest.mark.parametrize("seed", SEEDS)
def test_opengl_projection_reproduces_pixels_and_depth(seed):
    rng = np.random.default_rng(seed)
    K = seeded_camera(rng)[0]
    width, height, near, far = 1000.0, 800.0, 0.5, 60.0
    M = pc.opengl_projection(K, width, height, near, far)
    Xc = np.column_stack([rng.uniform(-1, 1, (20, 2)), np.ones(20)]) * rng.uniform(
        near, far, (20, 1))
    pixels = pc.from_homogeneous(Xc @ K.T)
    ndc = pc.from_homogeneous(pc.to_homogeneous(Xc * [1.0, -1.0, -1.0]) @ M.T)
    assert np.allclose((ndc[:, 0] + 1) * width / 2, pixels[:, 0], atol=1e-8)
    assert np.allclose((1 - ndc[:, 1]) * height / 2, pixels[:, 1], atol=1e-8)
    # Depth: near -> -1, far -> +1, increasing in between.
    ends = pc.from_homogeneous(np.array([[0, 0, -near, 1.0], [0, 0, -far, 1.0]]) @ M.T)[:, 2]
    assert np.allclose(ends, [-1.0, 1.0])
    order = np.argsort(Xc[:, 2])
    assert np.all(np.diff(ndc[order, 2]) > 0)
    # The image corners are the NDC corners.
    corners = np.array([[0.0, 0.0], [width, height]])
    rays = pc.canonical_image_coordinates(K, corners)
    corner_ndc = pc.from_homogeneous(pc.to_homogeneous(
        np.column_stack([rays, np.ones(2)]) * [1.0, -1.0, -1.0]) @ M.T)
    assert np.allclose(corner_ndc[:, :2], [[-1.0, 1.0], [1.0, -1.0]])


def test_opengl_projection_bad_input():
    K = pc.calibration_from_focal_pixels(500, 500, 320, 240)
    with pytest.raises(ValueError, match="far must be greater than near"):
        pc.opengl_projection(K, 640, 480, 10.0, 1.0)
    with pytest.raises(ValueError, match="near must be positive"):
        pc.opengl_projection(K, 640, 480, 0.0, 1.0)
    with pytest.raises(ValueError, match="width must be positive"):
        pc.opengl_projection(K, -640, 480, 0.1, 1.0)
