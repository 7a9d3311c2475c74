"""projective_camera.two_view: relative pose, rotation homography, rays and triangulation.

Round trips on seeded and Hypothesis cameras, the edge cases each docstring promises, and
cross-checks against OpenCV (cv2.triangulatePoints, cv2.findHomography) and pytransform3d
(concatenating and inverting transforms), which none of us wrote.
"""

import cv2
import numpy as np
import projective_camera as pc
import pytest
import pytransform3d.transformations as pt
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import cameras, rotations, seeded_camera, seeded_points_in_front, vectors3

SETTINGS = settings(deadline=None, max_examples=30)


def _in_front_of_both(rng, cams, n):
    """World points in front of two cameras: near camera 1's axis, kept if camera 2 agrees."""
    (_, R1, C1), (_, R2, C2) = cams
    X = seeded_points_in_front(rng, R1, C1, 20 * n)
    keep = ((X - C2) @ R2.T)[:, 2] > 0.5
    return X[keep][:n]


def _pair_facing(rng):
    """Two seeded cameras a few units apart, both looking at the origin."""
    out = []
    for C in (np.array([0.0, 0.0, -8.0]), np.array([3.0, 0.5, -7.0])):
        z = -C / np.linalg.norm(C)
        x = np.cross(rng.normal(size=3), z)
        x /= np.linalg.norm(x)
        out.append((seeded_camera(rng)[0], np.vstack([x, np.cross(z, x), z]), C))
    return out


@SETTINGS
@given(rotations(), vectors3(), rotations(), vectors3(), st.integers(0, 2**32 - 1))
def test_relative_pose_maps_camera_1_coordinates_to_camera_2(R1, C1, R2, C2, seed):
    X = np.random.default_rng(seed).normal(size=(10, 3)) * 5
    G = pc.relative_pose(R1, C1, R2, C2)
    in_1, in_2 = (X - C1) @ R1.T, (X - C2) @ R2.T
    np.testing.assert_allclose(pc.apply_transform(G, in_1), in_2, atol=1e-9)
    assert pc.is_rotation(G[:3, :3])


@SETTINGS
@given(rotations(), vectors3(), rotations(), vectors3())
def test_relative_pose_agrees_with_pytransform3d(R1, C1, R2, C2):
    # pytransform3d: cam2world of camera 1, then world2cam of camera 2
    cam1_to_world = pt.invert_transform(pt.transform_from(R1, -R1 @ C1))
    world_to_cam2 = pt.transform_from(R2, -R2 @ C2)
    theirs = pt.concat(cam1_to_world, world_to_cam2)
    np.testing.assert_allclose(pc.relative_pose(R1, C1, R2, C2), theirs, atol=1e-9)


def test_relative_pose_of_a_camera_with_itself_is_the_identity_and_inverts():
    R, C = pc.rotation_y(0.4) @ pc.rotation_x(1.0), np.array([1.0, -2.0, 3.0])
    np.testing.assert_allclose(pc.relative_pose(R, C, R, C), np.eye(4), atol=1e-12)
    R2, C2 = pc.rotation_z(-0.3), np.array([0.0, 4.0, 1.0])
    forth, back = pc.relative_pose(R, C, R2, C2), pc.relative_pose(R2, C2, R, C)
    np.testing.assert_allclose(forth @ back, np.eye(4), atol=1e-12)


def test_relative_pose_refuses_a_reflection():
    with pytest.raises(ValueError, match="R1"):
        pc.relative_pose(np.diag([1.0, 1.0, -1.0]), np.zeros(3), np.eye(3), np.zeros(3))


@SETTINGS
@given(cameras(), rotations(), st.integers(0, 2**32 - 1))
def test_rotation_homography_maps_pixels_of_any_depth(cam, R, seed):
    K1, R1, C = cam
    K2 = seeded_camera(np.random.default_rng(seed))[0]
    R2 = R @ R1  # camera 2: camera 1 turned about its own centre
    rng = np.random.default_rng(seed)
    X = seeded_points_in_front(rng, R1, C, 30)
    X = X[((X - C) @ R2.T)[:, 2] > 0.1]  # the ones camera 2 sees too
    if len(X) == 0:
        return
    x1 = pc.project(pc.projection_matrix(K1, R1, C), X)
    x2 = pc.project(pc.projection_matrix(K2, R2, C), X)
    H = pc.rotation_homography(K1, K2, R)
    mapped = pc.transfer_pixels(H, x1)
    scale = max(1.0, float(np.abs(x2).max()))
    np.testing.assert_allclose(mapped, x2, atol=1e-7 * scale)


def test_rotation_homography_agrees_with_cv2_findHomography():
    rng = np.random.default_rng(3)
    for _ in range(10):
        K1, K2 = seeded_camera(rng)[0], seeded_camera(rng)[0]
        R = pc.rotation_y(rng.uniform(-0.3, 0.3)) @ pc.rotation_x(rng.uniform(-0.3, 0.3))
        directions = np.column_stack([rng.uniform(-0.4, 0.4, (20, 2)), np.ones(20)])
        x1 = pc.from_homogeneous(directions @ K1.T)
        x2 = pc.from_homogeneous(directions @ R.T @ K2.T)
        H_cv, _ = cv2.findHomography(x1, x2, 0)  # all points, least squares
        # OpenCV's refinement stops at ~1e-5 px on its own points: ~1e-6 relative in H
        assert pc.projectively_equal(pc.rotation_homography(K1, K2, R), H_cv, rtol=1e-5,
                                     atol=1e-8)


def test_transfer_pixels_refuses_what_it_cannot_map():
    with pytest.raises(ValueError, match="invertible"):
        pc.transfer_pixels(np.zeros((3, 3)), [[1.0, 2.0]])
    H = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
    H[2, 2] = 1e-3
    with pytest.raises(ValueError, match="infinity"):
        pc.transfer_pixels(H, [[-1e-3, 0.0]])


@SETTINGS
@given(cameras(), st.integers(0, 2**32 - 1))
def test_back_projected_rays_contain_the_points(cam, seed):
    K, R, C = cam
    X = seeded_points_in_front(np.random.default_rng(seed), R, C, 15)
    pixels = pc.project(pc.projection_matrix(K, R, C), X)
    centre, d = pc.back_project(K, R, C, pixels)
    np.testing.assert_array_equal(centre, C)
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0)
    to_point = (X - C) / np.linalg.norm(X - C, axis=1, keepdims=True)
    np.testing.assert_allclose(d, to_point, atol=1e-7)  # same direction, same sense


def test_back_project_points_forward_even_with_a_negative_K():
    K, R, C = seeded_camera(np.random.default_rng(8))
    pixels = [[100.0, 200.0], [900.0, 50.0]]
    d = pc.back_project(K, R, C, pixels)[1]
    np.testing.assert_allclose(pc.back_project(-K, R, C, pixels)[1], d)
    assert np.all((d @ R.T)[:, 2] > 0)


def test_ray_midpoint_of_rays_that_meet_and_of_skew_rays():
    rng = np.random.default_rng(11)
    X = rng.normal(size=(8, 3))
    C1, C2 = np.array([0.0, 0.0, -6.0]), np.array([4.0, 1.0, -5.0])
    d1, d2 = (X - C1) * rng.uniform(0.5, 3, (8, 1)), (X - C2) * rng.uniform(0.5, 3, (8, 1))
    np.testing.assert_allclose(pc.ray_midpoint(C1, d1, C2, d2), X, atol=1e-9)
    # two skew lines: x axis, and the line z = 2 along y shifted by x = 0: closest points
    # (0, 0, 0) and (0, 0, 2), midpoint (0, 0, 1)
    got = pc.ray_midpoint([5.0, 0.0, 0.0], [[1.0, 0.0, 0.0]], [0.0, -3.0, 2.0], [[0.0, 2.0, 0.0]])
    np.testing.assert_allclose(got, [[0.0, 0.0, 1.0]], atol=1e-12)


def test_ray_midpoint_refuses_parallel_rays():
    with pytest.raises(ValueError, match="parallel"):
        pc.ray_midpoint(np.zeros(3), [[0.0, 0.0, 1.0]], [1.0, 0.0, 0.0], [[0.0, 0.0, -2.0]])


def test_triangulate_round_trip_and_cv2_triangulatePoints():
    rng = np.random.default_rng(12)
    for _ in range(10):
        cams = _pair_facing(rng)
        Ps = [pc.projection_matrix(*cam) for cam in cams]
        X = _in_front_of_both(rng, cams, 25)
        x1, x2 = (pc.project(P, X) for P in Ps)
        np.testing.assert_allclose(pc.triangulate(*Ps, x1, x2), X, rtol=1e-7, atol=1e-7)
        X_cv = cv2.triangulatePoints(Ps[0], Ps[1], x1.T.copy(), x2.T.copy())
        np.testing.assert_allclose(pc.from_homogeneous(X_cv.T), X, rtol=1e-6, atol=1e-6)
        # and on exact data the rays of the two pixels meet at the same points
        rays = [pc.back_project(*cam, x) for cam, x in zip(cams, (x1, x2), strict=True)]
        mid = pc.ray_midpoint(rays[0][0], rays[0][1], rays[1][0], rays[1][1])
        np.testing.assert_allclose(mid, X, rtol=1e-6, atol=1e-6)


def test_triangulate_validates_shapes():
    P = np.hstack([np.eye(3), np.zeros((3, 1))])
    with pytest.raises(ValueError, match=r"\(N, 2\)"):
        pc.triangulate(P, P, [[1.0, 2.0]], [[1.0, 2.0], [3.0, 4.0]])
