import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from projective_camera import (
    check_rotation,
    is_reflection,
    is_rotation,
    rotation_about_axis,
    rotation_from_axes,
    rotation_x,
    rotation_y,
    rotation_z,
)
from strategies import rotations

angles = st.floats(-2 * np.pi, 2 * np.pi)


@settings(deadline=None, max_examples=40)
@given(angles, st.sampled_from([rotation_x, rotation_y, rotation_z]))
def test_axis_rotations_are_rotations(theta, rot):
    R = rot(theta)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)
    assert is_rotation(R) and not is_reflection(R)


@settings(deadline=None, max_examples=40)
@given(rotations())
def test_random_rotations_orthonormal(R):
    assert is_rotation(R)
    assert not is_rotation(-R)  # det(-R) = -1
    assert is_reflection(-R)
    np.testing.assert_array_equal(check_rotation(R), R)


def test_active_right_handed_convention_by_hand():
    # x -> y under a quarter turn about z, y -> z about x, z -> x about y.
    np.testing.assert_allclose(rotation_z(np.pi / 2) @ [1, 0, 0], [0, 1, 0], atol=1e-15)
    np.testing.assert_allclose(rotation_x(np.pi / 2) @ [0, 1, 0], [0, 0, 1], atol=1e-15)
    np.testing.assert_allclose(rotation_y(np.pi / 2) @ [0, 0, 1], [1, 0, 0], atol=1e-15)
    c, s = np.cos(0.3), np.sin(0.3)
    np.testing.assert_allclose(rotation_z(0.3), [[c, -s, 0], [s, c, 0], [0, 0, 1]])


def test_batched_angles():
    R = rotation_x(np.linspace(0, 1, 7))
    assert R.shape == (7, 3, 3)
    np.testing.assert_array_equal(is_rotation(R), np.ones(7, dtype=bool))


def test_rotation_from_axes_rows_map_axes_to_unit_vectors():
    u = np.array([1.0, 1.0, 0.0]) / np.sqrt(2)
    v = np.array([0.0, 0.0, -1.0])
    n = np.cross(u, v)
    R = rotation_from_axes(u, v, n)
    np.testing.assert_array_equal(R[0], u)
    np.testing.assert_allclose(R @ u, [1, 0, 0], atol=1e-15)
    np.testing.assert_allclose(R @ v, [0, 1, 0], atol=1e-15)
    np.testing.assert_allclose(R @ n, [0, 0, 1], atol=1e-15)


def test_rotation_from_left_handed_axes_is_a_reflection():
    with pytest.raises(ValueError, match=r"reflection \(det R = -1\)"):
        rotation_from_axes([1, 0, 0], [0, 1, 0], [0, 0, -1])


def test_rotation_from_non_orthonormal_axes():
    with pytest.raises(ValueError, match=r"not orthonormal \(max \|R\^T R - I\| = 1\.0e-01\)"):
        rotation_from_axes([1, 0.1, 0], [0, 1, 0], [0, 0, 1])
    with pytest.raises(ValueError, match=r"u must have shape \(3,\), got \(2,\)"):
        rotation_from_axes([1, 0], [0, 1, 0], [0, 0, 1])


def test_check_rotation_names_the_defect():
    with pytest.raises(ValueError, match=r"R is a reflection \(det R = -1\), not a rotation"):
        check_rotation(np.diag([1.0, -1.0, 1.0]))
    not_orthonormal = r"R is not orthonormal \(max \|R\^T R - I\| = 3\.0e\+00\)"
    with pytest.raises(ValueError, match=not_orthonormal):
        check_rotation(2 * np.eye(3))
    stack = np.stack([np.eye(3), np.diag([-1.0, 1.0, 1.0]), rotation_z(1.0)])
    with pytest.raises(ValueError, match=r"reflection \(det R = -1\) in matrices \[1\]"):
        check_rotation(stack)


def test_is_rotation_tolerance():
    R = rotation_z(0.2)
    R_noisy = R + 1e-7
    assert not is_rotation(R_noisy)
    assert is_rotation(R_noisy, atol=1e-5)


def test_bad_inputs():
    with pytest.raises(ValueError, match=r"R must have shape \(n, n\).*got \(3, 4\)"):
        is_rotation(np.ones((3, 4)))
    with pytest.raises(ValueError, match="R must be finite"):
        check_rotation(np.full((3, 3), np.nan))
    with pytest.raises(ValueError, match="real numeric dtype"):
        is_reflection(np.eye(3, dtype=bool))
    with pytest.raises(ValueError, match="theta must be finite"):
        rotation_x(np.inf)


@settings(deadline=None, max_examples=40)
@given(st.integers(0, 2**32 - 1), angles, st.floats(1e-3, 1e3))
def test_rotation_about_axis_fixes_the_axis_and_ignores_its_length(seed, theta, length):
    rng = np.random.default_rng(seed)
    k = rng.normal(size=3)
    k /= np.linalg.norm(k)
    R = rotation_about_axis(length * k, theta)
    assert is_rotation(R)
    np.testing.assert_allclose(R @ k, k, atol=1e-12)
    np.testing.assert_allclose(R, rotation_about_axis(k, theta), atol=1e-12)
    # a vector perpendicular to the axis turns by theta, towards k x v (counter-clockwise)
    v = np.cross(k, rng.normal(size=3))
    v /= np.linalg.norm(v)
    np.testing.assert_allclose(R @ v, np.cos(theta) * v + np.sin(theta) * np.cross(k, v),
                               atol=1e-12)
    # turning by a then by b about the same axis is turning by a + b
    np.testing.assert_allclose(rotation_about_axis(k, 0.3) @ R,
                               rotation_about_axis(k, theta + 0.3), atol=1e-12)


def test_rotation_about_axis_on_the_coordinate_axes_batches_and_bad_axes():
    theta = np.array([0.0, 0.4, -2.0])
    for axis, rot in (([2.0, 0, 0], rotation_x), ([0, 3.0, 0], rotation_y),
                      ([0, 0, 0.5], rotation_z)):
        np.testing.assert_allclose(rotation_about_axis(axis, theta), rot(theta), atol=1e-15)
    assert rotation_about_axis([1.0, 2.0, 3.0], theta).shape == (3, 3, 3)
    with pytest.raises(ValueError, match="non-zero"):
        rotation_about_axis([0.0, 0.0, 0.0], 1.0)
    with pytest.raises(ValueError, match=r"shape \(3,\)"):
        rotation_about_axis([1.0, 0.0], 1.0)
    with pytest.raises(ValueError, match="axis"):
        rotation_about_axis([np.nan, 0.0, 1.0], 1.0)
