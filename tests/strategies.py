"""Hypothesis strategies and seeded generators for random cameras and points.

Cameras are drawn with focal lengths of a few hundred to two thousand pixels, principal points
inside a typical sensor and centres within ten units of the origin, the range where the library
promises 1e-9 relative agreement with OpenCV. Rotations come from random unit quaternions, which
cover SO(3) without the gimbal-lock corners of Euler angles. The seeded generators are the
ones the graded parts draw their hidden cases with (``coursecheck.generators``).
"""

from __future__ import annotations

import numpy as np
import projective_camera as pc
from coursecheck import generators
from coursecheck.generators import rotation_from_quaternion
from hypothesis import assume
from hypothesis import strategies as st

finite = st.floats(min_value=-10.0, max_value=10.0, allow_nan=False, allow_infinity=False)


@st.composite
def rotations(draw):
    q = draw(st.lists(st.floats(-1.0, 1.0), min_size=4, max_size=4))
    assume(np.linalg.norm(q) > 0.1)
    return rotation_from_quaternion(q)


@st.composite
def calibrations(draw, skew=True):
    alpha_x = draw(st.floats(200.0, 2000.0))
    alpha_y = draw(st.floats(200.0, 2000.0))
    p_x = draw(st.floats(0.0, 1000.0))
    p_y = draw(st.floats(0.0, 1000.0))
    s = draw(st.floats(-5.0, 5.0)) if skew else 0.0
    return pc.calibration_from_focal_pixels(alpha_x, alpha_y, p_x, p_y, s)


@st.composite
def vectors3(draw, elements=finite):
    return np.array(draw(st.lists(elements, min_size=3, max_size=3)))


@st.composite
def cameras(draw, skew=True):
    """Return (K, R, C) of a finite camera."""
    return draw(calibrations(skew=skew)), draw(rotations()), draw(vectors3())


@st.composite
def points_in_front(draw, R, C, n_min=1, n_max=20):
    """World points with camera depth in [0.5, 50] and inside a wide field of view."""
    n = draw(st.integers(n_min, n_max))
    seed = draw(st.integers(0, 2**32 - 1))
    return seeded_points_in_front(np.random.default_rng(seed), R, C, n)


def seeded_points_in_front(rng, R, C, n):
    """World points with camera depth in [0.5, 50], inside a 90 degree field of view."""
    return generators.points_in_front(rng, R, C, n, depth=(0.5, 50.0), field=1.0)


def seeded_camera(rng, skew=True):
    K = pc.calibration_from_focal_pixels(
        rng.uniform(200, 2000),
        rng.uniform(200, 2000),
        rng.uniform(0, 1000),
        rng.uniform(0, 1000),
        rng.uniform(-5, 5) if skew else 0.0,
    )
    return K, generators.rotation(rng), rng.uniform(-10, 10, 3)


nonzero_scales = st.one_of(st.floats(0.1, 10.0), st.floats(-10.0, -0.1))


def assert_pixels_close(actual, desired, rtol=1e-9):
    """Compare pixel arrays to ``rtol`` relative to the size of the pixel coordinates.

    A pixel coordinate can be near 0 by chance; an entrywise relative test would then demand
    more than float64 gives, so the tolerance is relative to the largest coordinate (>= 1 px).
    """
    desired = np.asarray(desired)
    scale = max(1.0, float(np.nanmax(np.abs(desired)))) if desired.size else 1.0
    np.testing.assert_allclose(actual, desired, rtol=rtol, atol=rtol * scale)
