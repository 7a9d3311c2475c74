"""The mistakes of reading a matrix's structure (coursecheck.mistakes.matrix_structure), each on
a value worked by hand, next to the right answer for the same input."""

import numpy as np
from coursecheck.mistakes import MISTAKES
from coursecheck.parts import notebook_of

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
