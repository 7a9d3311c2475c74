"""The two-view and calibration mistakes (mistakes/two_view.py, mistakes/calibration.py), each
on a value worked by hand, next to what the notebook's function gives."""

import numpy as np
import projective_camera as pc
import pytest
from coursecheck.mistakes import MISTAKES


def wrong(name, function):
    return MISTAKES[name].variants[function]


def test_relative_pose_mistakes():
    # camera 2 two units behind camera 1 on the same axis: camera 1's centre is at +2 in it
    args = (np.eye(3), np.zeros(3), np.eye(3), np.array([0.0, 0.0, -2.0]))
    np.testing.assert_allclose(pc.relative_pose(*args)[:3, 3], [0.0, 0.0, 2.0])
    np.testing.assert_allclose(wrong("relative_pose_inverted", "relative_pose")(*args)[:3, 3],
                               [0.0, 0.0, -2.0])
    R2 = pc.rotation_z(np.pi / 2)
    C1, C2 = np.array([1.0, 0.0, 0.0]), np.zeros(3)
    np.testing.assert_allclose(pc.relative_pose(np.eye(3), C1, R2, C2)[:3, 3], [0.0, 1.0, 0.0],
                               atol=1e-12)
    np.testing.assert_allclose(
        wrong("translation_not_rotated", "relative_pose")(np.eye(3), C1, R2, C2)[:3, 3], C1)


def test_homography_mistakes():
    # camera 2 is camera 1 (K = diag(2, 2, 1), at the origin) turned by R about z: H = K R K^-1
    K = np.diag([2.0, 2.0, 1.0])
    R = pc.rotation_z(0.3)
    P1 = pc.projection_matrix(K, np.eye(3), np.zeros(3))
    P2 = pc.projection_matrix(K, R, np.zeros(3))
    from coursecheck.parts import notebook_of

    right = notebook_of("ps6_two_cameras").namespace()["rotation_homography"](P1, P2)
    np.testing.assert_allclose(right, K @ R @ np.linalg.inv(K))
    np.testing.assert_allclose(wrong("homography_K_not_inverted", "rotation_homography")(P1, P2),
                               K @ R @ K)
    np.testing.assert_allclose(wrong("homography_backwards", "rotation_homography")(P1, P2),
                               K @ R.T @ np.linalg.inv(K), atol=1e-15)


def test_rays_behind_the_turned_camera():
    # a half turn about y (same centre): the principal point's ray is behind camera 2, and the
    # homography still maps it to camera 2's principal point
    K = np.array([[100.0, 0.0, 50.0], [0.0, 100.0, 40.0], [0.0, 0.0, 1.0]])
    P1 = pc.projection_matrix(K, np.eye(3), np.zeros(3))
    P2 = -pc.projection_matrix(K, np.diag([-1.0, 1.0, -1.0]), np.zeros(3))   # det M2 < 0
    xi = np.array([[50.0, 40.0]])
    from coursecheck.parts import notebook_of

    assert notebook_of("ps6_two_cameras").namespace()["pixels_in_rotated_view"](
        P1, P2, xi).shape == (0, 2)
    np.testing.assert_allclose(wrong("rays_behind_kept", "pixels_in_rotated_view")(P1, P2, xi),
                               xi)
    # w2 = +1 because P2 was multiplied by -1: the w > 0 rule keeps the ray
    np.testing.assert_allclose(wrong("naive_w_sign", "pixels_in_rotated_view")(P1, P2, xi), xi)


def test_dlt_row_mistakes_by_hand():
    # X = (1, 2, 3, 1) seen at (x, y, w) = (4, 5, 1): the first row is (0, -X^T, 5 X^T)
    import sympy as sp
    from coursecheck.parts import PARTS

    values = {"x": 4, "y": 5, "w": 1, "X1": 1, "X2": 2, "X3": 3, "X4": 1}

    def at(matrix):
        return np.array(matrix.subs({s: values[s.name] for s in matrix.free_symbols}), float)

    right = at(PARTS["ps7_dlt_rows_symbolic"].reference)
    np.testing.assert_array_equal(right[0], [0, 0, 0, 0, -1, -2, -3, -1, 5, 10, 15, 5])
    np.testing.assert_array_equal(at(wrong("cross_product_reversed", "A_point")()), -right)
    # by columns, entry 1 of p is P[1, 0], whose coefficient in the first row is -w X1 = -1
    by_columns = at(wrong("p_stacked_by_columns", "A_point")())
    np.testing.assert_array_equal(by_columns[0, :3], [0, -1, 5])
    assert isinstance(PARTS["ps7_dlt_rows_symbolic"].reference, sp.MatrixBase)


def test_closest_point_on_the_first_ray_is_not_the_midpoint():
    # the x axis and the line z = 2 along y: closest points (0, 0, 0) and (0, 0, 2)
    args = ([5.0, 0.0, 0.0], [[1.0, 0.0, 0.0]], [0.0, -3.0, 2.0], [[0.0, 2.0, 0.0]])
    np.testing.assert_allclose(pc.ray_midpoint(*args), [[0.0, 0.0, 1.0]], atol=1e-12)
    got = wrong("closest_point_on_first_ray", "ray_midpoint")(*args)
    np.testing.assert_allclose(got, [[0.0, 0.0, 0.0]], atol=1e-12)


def test_ray_angle_needs_canonical_coordinates():
    # focal length 100, principal point at the origin: pixel (100, 0) is 45 degrees off axis
    K = np.diag([100.0, 100.0, 1.0])
    x1, x2 = np.array([[0.0, 0.0]]), np.array([[100.0, 0.0]])
    from coursecheck.parts import notebook_of

    right = notebook_of("ps6_two_cameras").namespace()["ray_angle"](K, x1, x2)
    np.testing.assert_allclose(right, [np.pi / 4])
    ignored = wrong("ray_angle_ignores_K", "ray_angle")(K, x1, x2)
    np.testing.assert_allclose(ignored, [np.arctan(100.0)])


def test_translation_not_scaled():
    points = np.array([[0.0, 0.0], [2.0, 0.0]])  # centroid (1, 0), mean distance 1
    s = np.sqrt(2.0)
    np.testing.assert_allclose(pc.normalization_matrix(points)[:2, 2], [-s, 0.0], atol=1e-15)
    T = wrong("translation_not_scaled", "normalization_matrix")(points)
    np.testing.assert_allclose(T[:2, 2], [-1.0, 0.0], atol=1e-15)


@pytest.fixture
def exact_scene():
    K = np.array([[800.0, 0.0, 320.0], [0.0, 800.0, 240.0], [0.0, 0.0, 1.0]])
    C = np.array([0.0, 0.0, -5.0])
    P = pc.projection_matrix(K, np.eye(3), C)
    X = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], float)
    return P, C, X, pc.project(P, X)


def test_the_dlt_mistakes_on_exact_data(exact_scene):
    P, C, X, x = exact_scene
    # without noise the plain DLT is right too: only noise tells the two apart
    assert pc.projectively_equal(wrong("no_hartley_normalisation", "dlt_projection")(X, x), P,
                                 rtol=1e-6)
    # the camera of the normalised coordinates is another matrix
    tilde = wrong("not_denormalised", "dlt_projection")(X, x)
    assert not pc.projectively_equal(tilde, P, rtol=1e-3)
    U, T = pc.normalization_matrix(X), pc.normalization_matrix(x)
    assert pc.projectively_equal(np.linalg.solve(T, tilde) @ U, P, rtol=1e-6)
    # the largest singular vector is no camera of these points at all
    first = wrong("first_singular_vector", "dlt_projection")(X, x)
    assert np.max(pc.reprojection_errors(first, X, x)) > 1.0
    # C from M C = +p4 is the mirror image of the centre
    np.testing.assert_allclose(wrong("wrong_sign_of_C", "calibrated_C")(X, x), -C, atol=1e-6)


def test_the_decomposition_mistakes_by_hand():
    K0 = np.array([[800.0, 2.0, 320.0], [0.0, 780.0, 240.0], [0.0, 0.0, 1.0]])
    R0 = pc.rotation_y(0.2) @ pc.rotation_x(0.1)
    P = -0.01 * pc.projection_matrix(K0, R0, [1.0, 2.0, 3.0])  # det M < 0
    K = wrong("not_normalised", "calibration_from_camera")(P)
    np.testing.assert_allclose(K / K[2, 2], K0, rtol=1e-9)
    assert not np.isclose(K[2, 2], 1.0)
    R = wrong("det_sign_not_fixed", "rotation_from_camera")(P)
    assert np.isclose(np.linalg.det(R), -1.0) and np.allclose(R, -R0)
    x = wrong("no_perspective_divide", "reprojection_errors")(
        np.hstack([np.eye(3), np.zeros((3, 1))]), [[2.0, 4.0, 2.0]], [[1.0, 2.0]])
    np.testing.assert_allclose(x, [np.hypot(1.0, 2.0)])  # (2, 4) - (1, 2), not (1, 2) - (1, 2)
