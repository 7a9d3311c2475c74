import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from projective_camera import (
    calibration_from_focal_pixels,
    calibration_matrix,
    check_calibration_matrix,
    focal_matrix,
    perspective_projection_matrix,
    pixel_scaling_matrix,
    principal_point_matrix,
    sensor_matrix,
)

positive = st.floats(0.01, 1000.0)
coordinate = st.floats(-2000.0, 2000.0)


def test_calibration_matrix_by_hand():
    K = calibration_matrix(f=4.0, m_x=250.0, m_y=200.0, p_x=320.0, p_y=240.0, s=1.5)
    np.testing.assert_array_equal(
        K, [[1000.0, 1.5, 320.0], [0.0, 800.0, 240.0], [0.0, 0.0, 1.0]]
    )


@settings(deadline=None, max_examples=50)
@given(positive, positive, positive, coordinate, coordinate)
def test_first_note_factorization(f, m_x, m_y, p_x, p_y):
    # [f m_x 0 p_x 0; 0 f m_y p_y 0; 0 0 1 0] = T_p diag(m_x, m_y, 1) [f 0 0 0; 0 f 0 0; 0 0 1 0]
    product = (
        principal_point_matrix(p_x, p_y)
        @ pixel_scaling_matrix(m_x, m_y)
        @ perspective_projection_matrix(f)
    )
    K = calibration_matrix(f, m_x, m_y, p_x, p_y)
    np.testing.assert_allclose(product, np.hstack([K, np.zeros((3, 1))]), rtol=1e-14)
    np.testing.assert_allclose(K, calibration_from_focal_pixels(f * m_x, f * m_y, p_x, p_y))


@settings(deadline=None, max_examples=50)
@given(positive, positive, positive, coordinate, coordinate)
def test_second_note_K_s_K_f_is_K(f, s_1, s_2, c_1, c_2):
    K = sensor_matrix(s_1, s_2, [c_1, c_2]) @ focal_matrix(f)
    np.testing.assert_allclose(K, calibration_matrix(f, s_1, s_2, c_1, c_2), rtol=1e-14)


def test_perspective_projection_by_hand():
    P_f = perspective_projection_matrix(2.0)
    x = P_f @ [3.0, 6.0, 4.0, 1.0]
    np.testing.assert_array_equal(x, [6.0, 12.0, 4.0])
    np.testing.assert_array_equal(x[:2] / x[2], [1.5, 3.0])  # (f X / Z, f Y / Z)
    np.testing.assert_array_equal(P_f @ [0.0, 0.0, 0.0, 1.0], 0.0)  # null space = centre
    assert np.linalg.matrix_rank(P_f) == 3


@pytest.mark.parametrize(
    "kwargs, pattern",
    [
        ({"f": -1.0}, "f must be positive, got -1.0"),
        ({"f": 0.0}, "f must be positive, got 0.0"),
        ({"m_x": 0.0}, "m_x must be positive"),
        ({"m_y": -3.0}, "m_y must be positive"),
        ({"p_x": np.nan}, "p_x must be finite"),
        ({"s": np.inf}, "s must be finite"),
        ({"f": [1.0, 2.0]}, r"f must be a scalar, got shape \(2,\)"),
        ({"f": "1"}, "f must be numeric"),
    ],
)
def test_calibration_matrix_validation(kwargs, pattern):
    args = {"f": 1.0, "m_x": 100.0, "m_y": 100.0, "p_x": 0.0, "p_y": 0.0, "s": 0.0}
    args.update(kwargs)
    with pytest.raises(ValueError, match=pattern):
        calibration_matrix(**args)


def test_focal_pixels_validation():
    with pytest.raises(ValueError, match="alpha_y must be positive, got -800.0"):
        calibration_from_focal_pixels(800, -800, 0, 0)
    with pytest.raises(ValueError, match="f must be positive"):
        focal_matrix(0)
    with pytest.raises(ValueError, match="s_2 must be positive"):
        sensor_matrix(1.0, 0.0, [0, 0])
    with pytest.raises(ValueError, match=r"c_0 must have shape \(2,\), got \(3,\)"):
        sensor_matrix(1.0, 1.0, [0, 0, 0])


def test_check_calibration_matrix():
    K = calibration_from_focal_pixels(800, 810, 320, 240, s=2)
    np.testing.assert_array_equal(check_calibration_matrix(K), K)
    bad = K.copy()
    bad[1, 0] = 2.0
    with pytest.raises(ValueError, match=r"upper triangular.*at \[\(1, 0\)\]"):
        check_calibration_matrix(bad)
    with pytest.raises(ValueError, match="non-zero diagonal"):
        check_calibration_matrix(np.diag([800.0, 800.0, 0.0]))
    with pytest.raises(ValueError, match=r"K must have shape \(3, 3\), got \(3, 4\)"):
        check_calibration_matrix(np.ones((3, 4)))
