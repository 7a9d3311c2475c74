import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from projective_camera import (
    apply_transform,
    compose,
    homogeneous_from_linear,
    rotation_matrix_2d,
    rotation_z,
    scaling_matrix,
    shear_matrix_2d,
    shear_matrix_3d,
    translation_matrix,
)
from strategies import finite, rotations, vectors3


def test_translation_matrix_worked_example_first_note():
    T = translation_matrix([1.0, 2.0, 3.0])
    expected = np.array([[1, 0, 0, 1], [0, 1, 0, 2], [0, 0, 1, 3], [0, 0, 0, 1]], dtype=float)
    np.testing.assert_array_equal(T, expected)
    np.testing.assert_array_equal(apply_transform(T, [[4.0, 5.0, 6.0]]), [[5.0, 7.0, 9.0]])
    assert translation_matrix([1.0, 2.0]).shape == (3, 3)


def test_translation_leaves_points_at_infinity_alone():
    T = translation_matrix([10.0, -3.0, 7.0])
    d = np.array([[1.0, 2.0, 3.0, 0.0], [0.0, 0.0, 1.0, 0.0]])
    np.testing.assert_array_equal(apply_transform(T, d), d)


def test_scaling_and_rotation_act_on_points_at_infinity_as_on_finite_points():
    S = compose(scaling_matrix([2.0, 3.0, 4.0]), homogeneous_from_linear(rotation_z(0.4)))
    x = np.array([1.0, -2.0, 0.5])
    finite_image = apply_transform(S, x)
    infinite_image = apply_transform(S, np.append(x, 0.0))
    np.testing.assert_allclose(infinite_image[:3], finite_image, rtol=1e-12)
    assert infinite_image[3] == 0.0


def test_2d_rotation_scaling_shear_by_hand():
    np.testing.assert_allclose(
        apply_transform(rotation_matrix_2d(np.pi / 2), [[1.0, 0.0], [0.0, 2.0]]),
        [[0.0, 1.0], [-2.0, 0.0]],
        atol=1e-15,
    )
    np.testing.assert_array_equal(apply_transform(scaling_matrix([2, 3]), [1.0, 1.0]), [2, 3])
    np.testing.assert_array_equal(apply_transform(shear_matrix_2d(0.5), [2.0, 4.0]), [4, 4])
    np.testing.assert_array_equal(
        shear_matrix_2d(0.5), [[1.0, 0.5, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    )


def test_shear_3d_keywords():
    H = shear_matrix_3d(xy=1.0, zx=2.0)
    np.testing.assert_array_equal(apply_transform(H, [1.0, 1.0, 1.0]), [2.0, 1.0, 3.0])


def test_compose_applies_last_matrix_first():
    T = translation_matrix([1.0, 0.0])
    S = scaling_matrix([2.0, 2.0])
    np.testing.assert_array_equal(apply_transform(compose(S, T), [0.0, 0.0]), [2.0, 0.0])
    np.testing.assert_array_equal(apply_transform(compose(T, S), [0.0, 0.0]), [1.0, 0.0])


@settings(deadline=None, max_examples=40)
@given(rotations(), vectors3(), vectors3())
def test_apply_transform_rows_matches_column_form(R, t, x):
    M = compose(translation_matrix(t), homogeneous_from_linear(R))
    np.testing.assert_allclose(apply_transform(M, x[None]), [R @ x + t], rtol=1e-12, atol=1e-12)
    h = np.append(x, 1.0) * -3.0
    np.testing.assert_allclose(apply_transform(M, h), M @ h, rtol=1e-12, atol=1e-12)


@settings(deadline=None, max_examples=40)
@given(st.floats(-10, 10), st.floats(-10, 10))
def test_2d_rotations_compose_by_adding_angles(a, b):
    np.testing.assert_allclose(
        compose(rotation_matrix_2d(a), rotation_matrix_2d(b)), rotation_matrix_2d(a + b),
        atol=1e-12,
    )


def test_batched_translations_and_angles():
    t = np.arange(12.0).reshape(4, 3)
    T = translation_matrix(t)
    assert T.shape == (4, 4, 4)
    np.testing.assert_array_equal(T[:, :3, 3], t)
    assert rotation_matrix_2d(np.zeros(5)).shape == (5, 3, 3)


def test_projective_matrix_divides_euclidean_output():
    M = np.eye(3)
    M[2] = [1.0, 0.0, 1.0]  # w = x + 1
    np.testing.assert_array_equal(apply_transform(M, [[1.0, 4.0]]), [[0.5, 2.0]])
    with pytest.raises(ValueError, match=r"sends points to infinity \(w = 0\) in rows \[1\]"):
        apply_transform(M, [[1.0, 4.0], [-1.0, 0.0]])


def test_singular_matrix_mapping_to_the_zero_vector_is_refused():
    M = np.diag([1.0, 1.0, 0.0])  # projects onto the line at infinity, kills (0, 0, 1)
    np.testing.assert_array_equal(apply_transform(M, [[1.0, 2.0, 5.0]]), [[1.0, 2.0, 0.0]])
    with pytest.raises(ValueError, match=r"maps points to the all-zero vector in rows \[1\]"):
        apply_transform(M, [[1.0, 2.0, 5.0], [0.0, 0.0, 3.0]])


def test_wrong_shapes():
    with pytest.raises(ValueError, match=r"t must have shape \(2,\) or \(3,\), got \(4,\)"):
        translation_matrix([1, 2, 3, 4])
    expected = r"points must have shape \(N, 3\) or \(N, 4\), got \(5, 2\)"
    with pytest.raises(ValueError, match=expected):
        apply_transform(np.eye(4), np.ones((5, 2)))
    expected = r"M must have shape \(n, n\) or \(\.\.\., n, n\), got \(3, 4\)"
    with pytest.raises(ValueError, match=expected):
        apply_transform(np.ones((3, 4)), np.ones(3))
    with pytest.raises(ValueError, match="same size"):
        compose(np.eye(3), np.eye(4))
    with pytest.raises(ValueError, match="at least one matrix"):
        compose()


def test_bad_values():
    with pytest.raises(ValueError, match="factors must be non-zero"):
        scaling_matrix([1.0, 0.0, 2.0])
    with pytest.raises(ValueError, match=r"must be finite, got NaN or inf in rows \[0\]"):
        apply_transform(np.eye(4), [[np.nan, 1.0, 2.0]])
    with pytest.raises(ValueError, match="M must be finite"):
        apply_transform(np.full((4, 4), np.inf), [[1.0, 1.0, 2.0]])
    with pytest.raises(ValueError, match="all-zero vector"):
        apply_transform(np.eye(4), [[0.0, 0.0, 0.0, 0.0]])
    with pytest.raises(ValueError, match="real numeric dtype"):
        apply_transform(np.eye(3), [["1", "2"]])
    with pytest.raises(ValueError, match="theta must be finite"):
        rotation_matrix_2d(np.nan)


@settings(deadline=None, max_examples=20)
@given(finite)
def test_translation_inverse(s):
    t = np.array([s, -2 * s, 0.5])
    np.testing.assert_allclose(
        compose(translation_matrix(t), translation_matrix(-t)), np.eye(4), atol=1e-12
    )
