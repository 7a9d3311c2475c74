"""The mistakes of reading a matrix's structure (coursecheck.mistakes.matrix_structure), each on
a value worked by hand, next to the right answer for the same input."""

import numpy as np
from coursecheck.mistakes import MISTAKES
from coursecheck.parts import PARTS, notebook_of

PS2 = notebook_of("ps2_transformations").namespace()

#: The half turn about (1, 0) given as -2 times its matrix: T(c) R T(-c) has the last column
#: c - R c = (2, 0) for R = -I, and the scale k = -2 makes A = 2 I, t = (-4, 0).
HALF_TURN_TIMES_MINUS_2 = -2.0 * np.array([[-1.0, 0.0, 2.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]])


def wrong(name, function):
    return MISTAKES[name].variants[function]


def test_rotation_center_mistakes_by_hand():
    G = HALF_TURN_TIMES_MINUS_2
    np.testing.assert_allclose(PS2["rotation_center"](G), [1.0, 0.0])
    # (A - I) c = t with A = -I, t = (2, 0) after dividing by k: -2 c = t, c = (-1, 0)
    np.testing.assert_allclose(wrong("fixed_point_sign_flipped", "rotation_center")(G), [-1.0, 0.0])
    np.testing.assert_allclose(wrong("translation_is_centre", "rotation_center")(G), [2.0, 0.0])
    # as given, A = 2 I and t = (-4, 0): (I - 2 I) c = t gives c = (4, 0)
    np.testing.assert_allclose(wrong("scale_not_divided_out", "rotation_center")(G), [4.0, 0.0])


def test_similarity_from_two_points_mistakes_by_hand():
    # (1, 0) -> (0, 2) and (2, 0) -> (0, 4): a quarter turn with scale 2 about the origin,
    # t = 0; the mistakes give t = q0 - p0 = (-1, 2), s = 1/2, and the clockwise turn
    p, q = np.array([[1.0, 0.0], [2.0, 0.0]]), np.array([[0.0, 2.0], [0.0, 4.0]])
    right = PS2["similarity_from_two_points"](p, q)
    np.testing.assert_allclose(right / right[2, 2], [[0, -2, 0], [2, 0, 0], [0, 0, 1]], atol=1e-12)
    first = wrong("similarity_translation_first", "similarity_from_two_points")(p, q)
    np.testing.assert_allclose(first, [[0, -2, -1], [2, 0, 2], [0, 0, 1]], atol=1e-12)
    inverted = wrong("similarity_scale_inverted", "similarity_from_two_points")(p, q)
    np.testing.assert_allclose(inverted[:2, :2], [[0, -0.5], [0.5, 0]], atol=1e-12)
    np.testing.assert_allclose(inverted[:2, 2], [0.0, 1.5], atol=1e-12)  # q0 - A p0
    backwards = wrong("clockwise", "similarity_from_two_points")(p, q)
    np.testing.assert_allclose(backwards[:2, :2], [[0, 2], [-2, 0]], atol=1e-12)


def test_is_similarity_mistakes_by_hand():
    S = np.array([[0.0, -2.0, 1.0], [2.0, 0.0, 1.0], [0.0, 0.0, 1.0]])  # quarter turn, s = 2
    reflected = S @ np.diag([1.0, -1.0, 1.0])
    tilted = S.copy()
    tilted[2, 0] = 0.1
    assert PS2["is_similarity"](S) and PS2["is_similarity"](-0.5 * S)
    assert not PS2["is_similarity"](reflected) and not PS2["is_similarity"](tilted)
    assert not wrong("scale_not_divided_out", "is_similarity")(-0.5 * S)  # last row (0, 0, -0.5)
    assert wrong("reflection_accepted", "is_similarity")(reflected)  # A^T A = 4 I, det -4
    assert not wrong("similarity_without_scale", "is_similarity")(S)  # A^T A = 4 I, not I
    assert wrong("similarity_last_row_ignored", "is_similarity")(tilted)


PS4 = notebook_of("ps4_projection_matrix").namespace()
PS4_HORIZON = PARTS["ps4_horizon_symbolic"].reference


def test_moved_camera_mistakes_by_hand():
    # [I | 0] carried by a quarter turn about Z and the translation (1, 2, 3): the new centre is
    # (1, 2, 3); G^-1 = [R^T -R^T t; 0 1] with R^T t = (2, -1, 3)
    Pi = np.hstack([np.eye(3), np.zeros((3, 1))])
    G = np.eye(4)
    G[:3, :3] = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
    G[:3, 3] = [1.0, 2.0, 3.0]
    right = PS4["moved_camera"](Pi, G)
    np.testing.assert_allclose(right[:, 3], [-2.0, 1.0, -3.0], atol=1e-12)
    np.testing.assert_allclose(right @ [1.0, 2.0, 3.0, 1.0], 0.0, atol=1e-12)
    np.testing.assert_allclose(wrong("motion_not_inverted", "moved_camera")(Pi, G), G[:3])
    transposed = wrong("rigid_inverse_transposed", "moved_camera")(Pi, G)
    np.testing.assert_allclose(transposed[:, 3], 0.0)  # G^T's last column is (0, 0, 0, 1)
    not_rotated = wrong("inverse_translation_not_rotated", "moved_camera")(Pi, G)
    np.testing.assert_allclose(not_rotated[:, 3], [-1.0, -2.0, -3.0])


def test_principal_point_mistakes_by_hand():
    # K with principal point (320, 240), R turns about Y (cos 0.6, sin 0.8), C = 0, given as
    # -2 P. The world's Z axis vanishes at K R e3 = K (0.8, 0, 0.6) = (832, 144, 0.6); the
    # third column used as the axis: K R (832, 144, 0.6) = K (499.68, 144, -665.24)
    # = (186867.2, -44457.6, -665.24); m3 = -2 (-0.8, 0, 0.6): M m3 = 4 (320, 240, 1)
    K = np.array([[800.0, 0.0, 320.0], [0.0, 800.0, 240.0], [0.0, 0.0, 1.0]])
    R = np.array([[0.6, 0.0, 0.8], [0.0, 1.0, 0.0], [-0.8, 0.0, 0.6]])
    P = -2.0 * np.hstack([K @ R, np.zeros((3, 1))])
    np.testing.assert_allclose(PS4["principal_point"](P), [320.0, 240.0])
    np.testing.assert_allclose(
        wrong("world_z_vanishing_point", "principal_point")(P), [832.0 / 0.6, 240.0]
    )
    np.testing.assert_allclose(
        wrong("axis_from_column", "principal_point")(P),
        [186867.2 / -665.24, -44457.6 / -665.24],
    )
    np.testing.assert_allclose(
        wrong("no_perspective_divide", "principal_point")(P), [1280.0, 960.0]
    )


def test_horizon_mistakes_at_30_degrees():
    import sympy as sp

    f, theta = sp.symbols("f theta")
    at = {f: 2, theta: sp.pi / 6}  # tan 30 = 1/sqrt(3): the horizon at y = -2/sqrt(3)
    assert sp.simplify(PS4_HORIZON.subs(at) + 2 / sp.sqrt(3)) == 0
    assert sp.simplify(wrong("no_perspective_divide", "horizon_y")().subs(at) + 1) == 0
    assert sp.simplify(wrong("normal_as_direction", "horizon_y")().subs(at) - 2 * sp.sqrt(3)) == 0
    assert sp.simplify(wrong("tilt_reversed", "horizon_y")().subs(at) - 2 / sp.sqrt(3)) == 0
