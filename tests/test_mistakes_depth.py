"""The mistakes of the depth of a point (coursecheck.mistakes.depth), each on a value worked by
hand, next to the right answer for the same input."""

import numpy as np
from coursecheck.mistakes import MISTAKES
from coursecheck.parts import notebook_of

PS4 = notebook_of("ps4_projection_matrix").namespace()

#: -2 [I | -C] with C = (0, 0, -1): the camera [I | (0, 0, 1)] at the scale k = -2, so that
#: w = -2 (Z + 1), m3 = (0, 0, -2), det M = -8 and the third row of P is (0, 0, -2, -2).
P = -2.0 * np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 1.0]])
#: 3 in front of the centre (Z = 2) and 3 behind it (Z = -4), both at depth Z + 1.
X = np.array([[3.0, 4.0, 2.0], [0.0, 0.0, -4.0]])


def wrong(name):
    return MISTAKES[name].variants["point_depth"](P, X)


def test_the_depth_by_hand():
    np.testing.assert_allclose(PS4["point_depth"](P, X), [3.0, -3.0])


def test_depth_mistakes_by_hand():
    np.testing.assert_allclose(wrong("depth_unnormalised"), [-6.0, 6.0])        # w = -2 (Z + 1)
    np.testing.assert_allclose(wrong("depth_sign_ignored"), [-3.0, 3.0])        # w / ||m3||
    # sign(det M) w / ||(0, 0, -2, -2)|| = 6 / (2 sqrt 2) for the first point
    np.testing.assert_allclose(wrong("depth_row_norm"), [3 / np.sqrt(2), -3 / np.sqrt(2)])
    # ||X - C|| = ||(3, 4, 3)|| = sqrt 34 along the ray, with the depth's sign
    np.testing.assert_allclose(wrong("depth_as_distance"), [np.sqrt(34.0), -3.0])


def test_depth_mistakes_are_right_only_at_the_scales_the_cases_avoid():
    # for P = K R [I | -C] itself (k = 1) w is the depth, and w / ||m3|| is right for k > 0:
    # which is why ps4's cases take |k| != 1 and both signs
    P1 = P / -2.0
    right = PS4["point_depth"](P1, X)
    np.testing.assert_allclose(MISTAKES["depth_unnormalised"].variants["point_depth"](P1, X), right)
    np.testing.assert_allclose(
        MISTAKES["depth_sign_ignored"].variants["point_depth"](3.0 * P1, X), right)
