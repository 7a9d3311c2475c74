import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from projective_camera import (
    from_homogeneous,
    is_at_infinity,
    normalize_homogeneous,
    projectively_equal,
    to_homogeneous,
)
from strategies import finite, nonzero_scales

euclidean_batches = st.integers(2, 3).flatmap(
    lambda n: arrays(np.float64, st.tuples(st.integers(1, 6), st.just(n)), elements=finite)
)


@settings(deadline=None, max_examples=50)
@given(euclidean_batches)
def test_round_trip_euclidean(x):
    np.testing.assert_array_equal(from_homogeneous(to_homogeneous(x)), x)


@settings(deadline=None, max_examples=50)
@given(euclidean_batches, nonzero_scales)
def test_any_nonzero_multiple_represents_the_same_point(x, w):
    h = w * to_homogeneous(x)
    np.testing.assert_allclose(from_homogeneous(h), x, rtol=1e-12, atol=1e-12)
    assert projectively_equal(h, to_homogeneous(x), axis=-1).all()


def test_seeded_round_trip_large_batch():
    rng = np.random.default_rng(12345)
    x = rng.normal(size=(1000, 3)) * 100
    w = rng.choice([-1, 1], 1000) * rng.uniform(0.01, 100, 1000)
    h = to_homogeneous(x) * w[:, None]
    np.testing.assert_allclose(from_homogeneous(h), x, rtol=1e-12)
    np.testing.assert_array_equal(from_homogeneous(to_homogeneous(x)), x)


def test_worked_examples_2d_and_3d():
    np.testing.assert_array_equal(to_homogeneous([3.0, 4.0]), [3.0, 4.0, 1.0])
    np.testing.assert_array_equal(from_homogeneous([6.0, 8.0, 2.0]), [3.0, 4.0])
    np.testing.assert_array_equal(from_homogeneous([2.0, 4.0, 6.0, -2.0]), [-1.0, -2.0, -3.0])


def test_batch_shapes_are_kept():
    x = np.arange(24.0).reshape(2, 4, 3)
    assert to_homogeneous(x).shape == (2, 4, 4)
    np.testing.assert_array_equal(from_homogeneous(to_homogeneous(x)), x)


def test_from_homogeneous_point_at_infinity_names_rows():
    with pytest.raises(ValueError, match=r"points at infinity \(w = 0\) in rows \[1, 3\]"):
        from_homogeneous([[1, 2, 1], [1, 0, 0], [2, 2, 2], [0, 1, 0]])


def test_from_homogeneous_single_point_at_infinity():
    with pytest.raises(ValueError, match=r"is a point at infinity \(w = 0\)"):
        from_homogeneous([1.0, 2.0, 3.0, 0.0])


@pytest.mark.parametrize(
    "func", [from_homogeneous, is_at_infinity, normalize_homogeneous], ids=lambda f: f.__name__
)
def test_all_zero_vector_is_refused(func):
    with pytest.raises(ValueError, match=r"all-zero vector in rows \[1\].*not a valid"):
        func([[1.0, 2.0, 1.0], [0.0, 0.0, 0.0]])
    with pytest.raises(ValueError, match="is the all-zero vector"):
        func([0.0, 0.0, 0.0, 0.0])


def test_projectively_equal_refuses_zero_vector():
    with pytest.raises(ValueError, match="all-zero vector"):
        projectively_equal([0, 0, 0], [0, 0, 0])
    with pytest.raises(ValueError, match="b is the all-zero vector"):
        projectively_equal([1, 0, 0], [0, 0, 0])


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_input_names_rows(bad):
    x = np.ones((4, 3))
    x[2, 1] = bad
    with pytest.raises(ValueError, match=r"must be finite, got NaN or inf in rows \[2\]"):
        from_homogeneous(x)
    with pytest.raises(ValueError, match=r"must be finite.*rows \[2\]"):
        to_homogeneous(x)


@pytest.mark.parametrize(
    "bad, pattern",
    [
        (["a", "b", "c"], "must have a real numeric dtype, got <U1"),
        ([True, False, True], "must have a real numeric dtype, got bool"),
        ([1 + 2j, 1, 1], "must have a real numeric dtype, got complex128"),
        ("1 2 3", "must be numeric, got a string"),
        ([[1, 2, 3], [1, 2]], "rows of equal length"),
        (np.array([1, "x", 2], dtype=object), "must be numeric"),
    ],
)
def test_non_numeric_input(bad, pattern):
    with pytest.raises(ValueError, match=pattern):
        from_homogeneous(bad)


def test_wrong_shape_message_says_expected_and_got():
    with pytest.raises(ValueError, match=r"must have shape \(N, n\) with n >= 2, got \(4, 1\)"):
        from_homogeneous(np.ones((4, 1)))
    with pytest.raises(ValueError, match=r"got \(\)"):
        to_homogeneous(3.0)


def test_overflow_when_w_is_tiny_is_reported():
    with pytest.raises(ValueError, match="overflows"):
        from_homogeneous([1e300, 1.0, 1e-300])
    with pytest.raises(ValueError, match=r"rows \[0\]: dividing by w overflows"):
        normalize_homogeneous([[1e300, 1.0, 1e-300]])


def test_huge_finite_values_are_not_mistaken_for_inf():
    # Their sum overflows, which must not count as a non-finite input.
    x = np.array([[1e308, 1e308], [-1e308, 1e308]])
    np.testing.assert_array_equal(from_homogeneous(to_homogeneous(x)), x)


def test_subnormal_entries_still_compare_by_direction():
    tiny = 5e-324 * np.array([1.0, 2.0, 1.0])
    assert projectively_equal(tiny, [1.0, 2.0, 1.0]) is True
    np.testing.assert_allclose(normalize_homogeneous([tiny[0], 0.0, 0.0]), [1.0, 0.0, 0.0])


def test_is_at_infinity():
    assert is_at_infinity([1.0, 2.0, 0.0]) is True
    assert is_at_infinity([1.0, 2.0, 1e-20]) is False
    assert is_at_infinity([1.0, 2.0, 1e-20], atol=1e-15) is True
    np.testing.assert_array_equal(
        is_at_infinity([[1, 0, 0, 0], [1, 0, 0, 1], [0, 0, 0, -2]]), [True, False, False]
    )


def test_projectively_equal_vectors_sign_and_scale():
    x = np.array([1.0, -2.0, 3.0])
    assert projectively_equal(x, -x) is True
    assert projectively_equal(x, 1e-8 * x) is True
    assert projectively_equal(x, x + [0, 0, 1e-3]) is False
    assert projectively_equal(x, [1.0, 2.0, 3.0]) is False


def test_projectively_equal_matrices_one_scale_for_the_whole_matrix():
    P = np.arange(1.0, 13.0).reshape(3, 4)
    assert projectively_equal(P, 3.7 * P) is True
    assert projectively_equal(P, -0.2 * P) is True
    rows_scaled_differently = P * np.array([[1.0], [2.0], [1.0]])
    assert projectively_equal(P, rows_scaled_differently) is False
    # The same arrays read as a batch of row vectors: each row has its own scale.
    np.testing.assert_array_equal(
        projectively_equal(P, rows_scaled_differently, axis=-1), [True, True, True]
    )


def test_projectively_equal_batch_returns_bool_array():
    a = np.array([[1.0, 2.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 1.0]])
    b = np.array([[-2.0, -4.0, -2.0], [5.0, 0.0, 0.0], [0.0, 1.0, 2.0]])
    result = projectively_equal(a, b, axis=-1)
    assert result.dtype == bool
    np.testing.assert_array_equal(result, [True, True, False])


def test_projectively_equal_shape_mismatch():
    with pytest.raises(ValueError, match=r"same shape, got \(3,\) and \(4,\)"):
        projectively_equal([1, 2, 3], [1, 2, 3, 4])


def test_projectively_equal_nan():
    with pytest.raises(ValueError, match="must be finite"):
        projectively_equal([1, np.nan, 3], [1, 2, 3])


@settings(deadline=None, max_examples=50)
@given(
    # Magnitudes of 1e-3 or more (or exact zeros): a tiny w would legitimately overflow.
    arrays(
        np.float64,
        (5, 4),
        elements=st.one_of(st.just(0.0), st.floats(1e-3, 10.0), st.floats(-10.0, -1e-3)),
    ),
    nonzero_scales,
)
def test_normalize_homogeneous_is_projectively_equal_and_canonical(x, alpha):
    x = x.copy()
    x[np.all(x == 0, axis=1), 0] = 1.0  # avoid the invalid all-zero vector
    n = normalize_homogeneous(x)
    assert projectively_equal(n, x, axis=-1).all()
    np.testing.assert_allclose(normalize_homogeneous(alpha * x), n, rtol=1e-9, atol=1e-12)
    finite_rows = x[:, -1] != 0
    np.testing.assert_array_equal(n[finite_rows, -1], 1.0)
    np.testing.assert_allclose(np.linalg.norm(n[~finite_rows], axis=1), 1.0)
