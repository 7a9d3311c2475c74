"""Mistakes with homogeneous coordinates."""

import numpy as np

from . import Mistake

drop_w_without_dividing = Mistake(
    "drop_w_without_dividing",
    "drops the last homogeneous coordinate without dividing the others by it",
)


@drop_w_without_dividing.replaces("from_homogeneous")
def from_homogeneous_without_dividing(points):
    points = np.asarray(points, dtype=float)
    return points[:, :-1]


@drop_w_without_dividing.replaces("apply_transform")
def apply_transform_without_dividing(M, points):
    points = np.asarray(points, dtype=float)
    X = np.hstack([points, np.ones((points.shape[0], 1))])
    return (X @ np.asarray(M, dtype=float).T)[:, :-1]


append_zero = Mistake(
    "append_zero",
    "appends 0 instead of 1 as the last coordinate, which turns every point into a point at "
    "infinity",
)
divide_by_last = Mistake(
    "divide_by_last",
    "tests projective equality by dividing both vectors by their last coordinate, which fails "
    "for points at infinity (w = 0)",
)
exact_comparison = Mistake(
    "exact_comparison",
    "compares floating-point numbers exactly (==) instead of with a tolerance, so rounding "
    "makes equal points look different",
)
positive_scale_only = Mistake(
    "positive_scale_only",
    "accepts only a positive scale factor, but a = alpha b with alpha < 0 is the same point",
)
signed_w_test = Mistake(
    "signed_w_test",
    "tests w < tolerance instead of |w| < tolerance, so every point with a negative w is "
    "taken for a point at infinity",
)


@append_zero.replaces("to_homogeneous")
def to_homogeneous_append_zero(points):
    points = np.asarray(points, dtype=float)
    return np.hstack([points, np.zeros((points.shape[0], 1))])


@divide_by_last.replaces("are_projectively_equal")
def are_projectively_equal_divide_by_last(a, b):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return bool(np.allclose(a / a[-1], b / b[-1]))


@exact_comparison.replaces("are_projectively_equal")
def are_projectively_equal_exact(a, b):
    a = np.asarray(a, dtype=float) / np.linalg.norm(a)
    b = np.asarray(b, dtype=float) / np.linalg.norm(b)
    return bool(np.array_equal(a, b) or np.array_equal(a, -b))


@positive_scale_only.replaces("are_projectively_equal")
def are_projectively_equal_positive(a, b):
    a = np.asarray(a, dtype=float) / np.linalg.norm(a)
    b = np.asarray(b, dtype=float) / np.linalg.norm(b)
    return bool(np.allclose(a, b, rtol=0.0, atol=1e-6))


@signed_w_test.replaces("is_at_infinity")
def is_at_infinity_signed(points):
    return np.asarray(points, dtype=float)[:, -1] < 1e-9


signed_direction = Mistake(
    "signed_direction",
    "reads the direction of [a, b, 0] with its sign (arctan2 over 360 degrees): [a, b, 0] and "
    "[-a, -b, 0] are the same point, so the angle is defined only modulo 180 degrees",
)


@signed_direction.replaces("direction_angle")
def direction_angle_signed(points):
    points = np.asarray(points, dtype=float)
    return np.degrees(np.arctan2(points[:, 1], points[:, 0])) % 360.0


signed_angle = Mistake(
    "signed_angle",
    "returns arctan2's signed angle, in (-180, 180] degrees, where the part asks for one in "
    "[0, 180): [a, b, 0] and [-a, -b, 0] are the same direction, so add 180 to a negative angle",
)


@signed_angle.replaces("direction_angle")
def direction_angle_signed_range(points):
    points = np.asarray(points, dtype=float)
    return np.degrees(np.arctan2(points[:, 1], points[:, 0]))
