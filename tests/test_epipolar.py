"""projective_camera.epipolar and .homography: E, F, epipoles, eight-point, poses, homographies.

Seeded round trips on two cameras looking at one scene (the constraint holds, the estimate
recovers F and H up to scale, the chosen pose is the true one), and the errors each docstring
promises. The cross-checks against OpenCV are in test_crosscheck_opencv.py.
"""

import numpy as np
import projective_camera as pc
import pytest
from strategies import seeded_camera

SEEDS = range(12)


def look_at(rng, C):
    """A seeded camera (K, R, C) at C looking at the origin."""
    z = -C / np.linalg.norm(C)
    x = np.cross(rng.normal(size=3), z)
    x /= np.linalg.norm(x)
    return seeded_camera(rng)[0], np.vstack([x, np.cross(z, x), z]), C


def scene(seed, n=20):
    """Two seeded cameras facing a cloud of n points around the origin, and their pixels."""
    rng = np.random.default_rng(seed)
    cam1 = look_at(rng, np.array([0.0, 0.0, -8.0]) + rng.uniform(-1, 1, 3))
    cam2 = look_at(rng, np.array([3.0, 0.5, -7.0]) + rng.uniform(-1, 1, 3))
    X = rng.uniform(-2, 2, (n, 3))
    x1 = pc.project(pc.projection_matrix(*cam1), X)
    x2 = pc.project(pc.projection_matrix(*cam2), X)
    G = pc.relative_pose(cam1[1], cam1[2], cam2[1], cam2[2])
    return cam1, cam2, G[:3, :3], G[:3, 3], X, x1, x2


def residuals(F, x1, x2):
    """|h(x2)^T F h(x1)| per pair, with F at unit norm."""
    h1, h2 = pc.to_homogeneous(x1), pc.to_homogeneous(x2)
    return np.abs(np.einsum("ni,ij,nj->n", h2, F / np.linalg.norm(F), h1))


@pytest.mark.parametrize("seed", SEEDS)
def test_fundamental_matrix_annihilates_every_correspondence(seed):
    (K1, _, _), (K2, _, _), R, t, _, x1, x2 = scene(seed)
    F = pc.fundamental_matrix(K1, K2, R, t)
    scale = np.linalg.norm(pc.to_homogeneous(x1), axis=1) * np.linalg.norm(
        pc.to_homogeneous(x2), axis=1)
    assert np.all(residuals(F, x1, x2) <= 1e-10 * scale)
    assert np.linalg.matrix_rank(F, tol=1e-9 * np.linalg.norm(F)) == 2


@pytest.mark.parametrize("seed", SEEDS)
def test_essential_matrix_holds_for_canonical_coordinates_and_has_equal_singular_values(seed):
    (K1, _, _), (K2, _, _), R, t, _, x1, x2 = scene(seed)
    E = pc.essential_matrix(R, t)
    c1 = pc.canonical_image_coordinates(K1, pc.to_homogeneous(x1))
    c2 = pc.canonical_image_coordinates(K2, pc.to_homogeneous(x2))
    assert np.allclose(np.einsum("ni,ij,nj->n", c2, E, c1), 0.0, atol=1e-10)
    s = np.linalg.svd(E, compute_uv=False)
    assert np.allclose(s, [np.linalg.norm(t), np.linalg.norm(t), 0.0], atol=1e-12)


@pytest.mark.parametrize("seed", SEEDS)
def test_fundamental_from_projections_equals_the_one_from_the_pose(seed):
    cam1, cam2, R, t, *_ = scene(seed)
    F = pc.fundamental_from_projections(pc.projection_matrix(*cam1), pc.projection_matrix(*cam2))
    assert pc.projectively_equal(F, pc.fundamental_matrix(cam1[0], cam2[0], R, t), rtol=1e-8)


@pytest.mark.parametrize("seed", SEEDS)
def test_epipoles_are_the_images_of_the_other_centre_and_lie_on_every_epipolar_line(seed):
    cam1, cam2, R, t, _, x1, x2 = scene(seed)
    P1, P2 = pc.projection_matrix(*cam1), pc.projection_matrix(*cam2)
    F = pc.fundamental_matrix(cam1[0], cam2[0], R, t)
    e1, e2 = pc.epipoles(F)
    assert pc.projectively_equal(e1, P1 @ np.append(cam2[2], 1.0), rtol=1e-8)
    assert pc.projectively_equal(e2, P2 @ np.append(cam1[2], 1.0), rtol=1e-8)
    lines = pc.epipolar_lines(F, x1)
    assert np.allclose(np.linalg.norm(lines[:, :2], axis=1), 1.0)
    # Unit normals: l . h(x2) is the distance in pixels of x2 from its line, and the epipole
    # is on every line.
    assert np.allclose((lines * pc.to_homogeneous(x2)).sum(1), 0.0, atol=1e-6)
    assert np.allclose(lines @ (e2 / np.linalg.norm(e2)), 0.0, atol=1e-9)


@pytest.mark.parametrize("seed", SEEDS)
def test_eight_point_recovers_F_up_to_scale_and_has_rank_2(seed):
    (K1, _, _), (K2, _, _), R, t, _, x1, x2 = scene(seed)
    F = pc.eight_point(x1, x2)
    assert pc.projectively_equal(F, pc.fundamental_matrix(K1, K2, R, t), rtol=1e-6)
    assert np.linalg.svd(F, compute_uv=False)[2] <= 1e-12


def test_eight_point_under_noise_is_rank_2_and_near_the_points():
    (K1, _, _), (K2, _, _), R, t, _, x1, x2 = scene(3, n=100)
    rng = np.random.default_rng(0)
    F = pc.eight_point(x1 + rng.normal(0, 0.5, x1.shape), x2 + rng.normal(0, 0.5, x2.shape))
    s = np.linalg.svd(F, compute_uv=False)
    assert s[2] <= 1e-12 * s[0]
    # Distances of the exact pixels from the estimated lines: a few pixels at most.
    distances = np.abs((pc.epipolar_lines(F, x1) * pc.to_homogeneous(x2)).sum(1))
    assert np.median(distances) < 2.0


@pytest.mark.parametrize("seed", SEEDS)
def test_essential_poses_hold_the_true_pose_and_pose_from_essential_chooses_it(seed):
    (K1, _, _), (K2, _, _), R, t, _, x1, x2 = scene(seed)
    E = pc.essential_matrix(R, t)
    poses = pc.essential_poses(-3.0 * E)  # any scale and sign
    unit = t / np.linalg.norm(t)
    assert sum(np.allclose(Ri, R) and np.allclose(ti, unit) for Ri, ti in poses) == 1
    for Ri, ti in poses:
        assert pc.is_rotation(Ri) and pc.projectively_equal(pc.essential_matrix(Ri, ti), E)
    R_found, t_found = pc.pose_from_essential(E, K1, K2, x1, x2)
    assert np.allclose(R_found, R, atol=1e-9) and np.allclose(t_found, unit, atol=1e-9)


def test_pose_from_an_estimated_essential_matrix():
    (K1, _, _), (K2, _, _), R, t, _, x1, x2 = scene(5, n=50)
    E = K2.T @ pc.eight_point(x1, x2) @ K1
    R_found, t_found = pc.pose_from_essential(E, K1, K2, x1, x2)
    assert np.allclose(R_found, R, atol=1e-6)
    assert np.allclose(t_found, t / np.linalg.norm(t), atol=1e-6)


def test_pose_from_essential_refuses_points_that_do_not_decide():
    # One pair seen with the true pose (R, t), one with (R, -t), which has the same E up to
    # sign: each pose puts one point in front, a tie the points cannot break.
    (K1, _, _), (K2, _, _), R, t, *_ = scene(1)
    X = np.array([[0.1, -0.2, 6.0], [-0.3, 0.1, 5.0]])  # camera 1's frame
    pixels1 = pc.from_homogeneous(X @ K1.T)
    pixels2 = pc.from_homogeneous(np.vstack([K2 @ (R @ X[0] + t), K2 @ (R @ X[1] - t)]))
    assert (R @ X[1] - t)[2] > 0 and (R @ X[0] + t)[2] > 0
    E = pc.essential_matrix(R, t)
    with pytest.raises(ValueError, match="equally many points in front"):
        pc.pose_from_essential(E, K1, K2, pixels1, pixels2)
    with pytest.raises(ValueError, match="at least 1 correspondences, got 0"):
        pc.pose_from_essential(E, K1, K2, np.zeros((0, 2)), np.zeros((0, 2)))


@pytest.mark.parametrize("seed", SEEDS)
def test_plane_homography_maps_the_pixels_of_points_on_the_plane(seed):
    rng = np.random.default_rng(seed)
    (K1, R1, C1), (K2, R2, C2), R, t, *_ = scene(seed)
    n = rng.normal(size=3)
    d = -rng.uniform(3, 6) * np.linalg.norm(n)  # n^T X_c1 + d = 0 in front of camera 1
    uv = rng.uniform(-1, 1, (10, 3))
    Xc1 = uv - np.outer(uv @ n + d, n) / (n @ n)  # project onto the plane
    X = Xc1 @ R1 + C1
    x1 = pc.project(pc.projection_matrix(K1, R1, C1), X)
    x2 = pc.project(pc.projection_matrix(K2, R2, C2), X)
    H = pc.plane_homography(K1, K2, R, t, n, d)
    assert np.allclose(pc.transfer_pixels(H, x1), x2, rtol=1e-9, atol=1e-6)
    assert pc.projectively_equal(pc.homography_dlt(x1, x2), H, rtol=1e-6)


def test_homography_dlt_under_noise_stays_close():
    rng = np.random.default_rng(7)
    H = np.array([[1.1, 0.1, 20.0], [-0.05, 0.9, 10.0], [1e-4, 2e-4, 1.0]])
    x1 = rng.uniform(0, 640, (50, 2))
    x2 = pc.transfer_pixels(H, x1) + rng.normal(0, 0.3, (50, 2))
    errors = np.linalg.norm(pc.transfer_pixels(pc.homography_dlt(x1, x2), x1)
                            - pc.transfer_pixels(H, x1), axis=1)
    assert errors.max() < 1.0
    assert np.isclose(np.linalg.norm(pc.homography_dlt(x1, x2)), 1.0)


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda x1, x2, F: pc.eight_point(x1[:7], x2[:7]), "at least 8 correspondences, got 7"),
        (lambda x1, x2, F: pc.eight_point(x1, x2[:-1]), r"same N, got \(20, 2\) and \(19, 2\)"),
        (lambda x1, x2, F: pc.eight_point(x1[:, :1], x2), r"shape \(N, 2\), got \(20, 1\)"),
        (lambda x1, x2, F: pc.homography_dlt(x1[:3], x2[:3]), "at least 4 correspondences"),
        (lambda x1, x2, F: pc.epipoles(np.eye(3)), "rank 2"),
        (lambda x1, x2, F: pc.epipoles(np.zeros((3, 3))), "rank 2"),
        (lambda x1, x2, F: pc.epipoles(F[:2]), r"shape \(3, 3\), got \(2, 3\)"),
        (lambda x1, x2, F: pc.essential_poses(np.diag([1.0, 0.0, 0.0])), "rank 2"),
        (lambda x1, x2, F: pc.essential_matrix(np.diag([1.0, 1.0, -1.0]), [1.0, 0, 0]),
         "rotation|det"),
        (lambda x1, x2, F: pc.plane_homography(np.eye(3), np.eye(3), np.eye(3), [1.0, 0, 0],
                                               [0, 0, 1.0], 0.0), "d must be non-zero"),
        (lambda x1, x2, F: pc.plane_homography(np.eye(3), np.eye(3), np.eye(3), [1.0, 0, 0],
                                               [0, 0, 0], 1.0), "non-zero normal"),
    ],
)
def test_bad_input_says_what_was_expected(call, message):
    (K1, _, _), (K2, _, _), R, t, _, x1, x2 = scene(0)
    with pytest.raises(ValueError, match=message):
        call(x1, x2, pc.fundamental_matrix(K1, K2, R, t))


def test_eight_point_refuses_collinear_pixels_and_a_planar_scene():
    (K1, R1, C1), (K2, R2, C2), *_ = scene(2)
    line = np.column_stack([np.linspace(0, 500, 10), np.linspace(10, 300, 10)])
    with pytest.raises(ValueError, match="x1 all lie on one line"):
        pc.eight_point(line, np.random.default_rng(0).uniform(0, 500, (10, 2)))
    X = np.column_stack([np.random.default_rng(1).uniform(-2, 2, (15, 2)), np.zeros(15)])
    x1 = pc.project(pc.projection_matrix(K1, R1, C1), X)
    x2 = pc.project(pc.projection_matrix(K2, R2, C2), X)
    with pytest.raises(ValueError, match="rank [0-7] < 8.*plane"):
        pc.eight_point(x1, x2)


def test_homography_dlt_refuses_collinear_and_three_on_a_line():
    with pytest.raises(ValueError, match="x2 all lie on one line"):
        pc.homography_dlt([[0, 0], [1, 0], [0, 1], [1, 1]], [[0, 0], [1, 1], [2, 2], [3, 3]])
    with pytest.raises(ValueError, match="rank 7 < 8"):
        pc.homography_dlt([[0, 0], [1, 0], [2, 0], [0, 1]], [[0, 0], [1, 0], [2, 0], [0, 1]])


def test_fundamental_from_projections_refuses_one_centre():
    P = pc.projection_matrix(np.eye(3), np.eye(3), [1.0, 2.0, 3.0])
    P2 = pc.projection_matrix(2 * np.eye(3), pc.rotation_y(0.3), [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="same centre"):
        pc.fundamental_from_projections(P, P2)


def test_epipolar_lines_refuse_the_epipole():
    (K1, _, _), (K2, _, _), R, t, *_ = scene(0)
    F = pc.fundamental_matrix(K1, K2, R, t)
    e1, _ = pc.epipoles(F)
    with pytest.raises(ValueError, match="epipole"):
        pc.epipolar_lines(F, [e1[:2] / e1[2]])
