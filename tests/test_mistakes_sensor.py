"""The sensor, resize, field-of-view and zoom mistakes of ps5 (mistakes/sensor.py), each on a
value worked by hand, next to what the notebook's reference gives."""

import numpy as np
import pytest
from coursecheck.mistakes import MISTAKES
from coursecheck.parts import PARTS, notebook_of


def wrong(name, function):
    return MISTAKES[name].variants[function]


REFERENCE = notebook_of("ps5_camera").namespace()

#: A 4 mm lens on 2 x 2.5 um pixels, 640 x 480: alpha = 4 / 0.002 = 2000 and 4 / 0.0025 =
#: 1600 pixels, the centre of the pixels 0 .. 639 and 0 .. 479 at (319.5, 239.5).
SENSOR = (4.0, 2.0, 2.5, 640, 480)


@pytest.mark.parametrize(
    "name, alphas, centre",
    [
        (None, (2000.0, 1600.0), (319.5, 239.5)),
        ("centre_W_over_2", (2000.0, 1600.0), (320.0, 240.0)),
        ("pitch_as_density", (0.008, 0.01), (319.5, 239.5)),  # 4 mm x 0.002 mm
        ("micrometres_as_millimetres", (2.0, 1.6), (319.5, 239.5)),  # 4 / 2 and 4 / 2.5
        ("swapped_principal_point", (2000.0, 1600.0), (239.5, 319.5)),
        ("forgot_pixel_scaling", (4.0, 4.0), (319.5, 239.5)),
    ],
)
def test_sensor_calibration_by_hand(name, alphas, centre):
    function = (
        REFERENCE["calibration_from_sensor"]
        if name is None
        else wrong(name, "calibration_from_sensor")
    )
    K = np.asarray(function(*SENSOR))
    np.testing.assert_allclose(
        K, [[alphas[0], 0.0, centre[0]], [0.0, alphas[1], centre[1]], [0.0, 0.0, 1.0]]
    )


K0 = np.array([[800.0, 0.0, 319.5], [0.0, 800.0, 239.5], [0.0, 0.0, 1.0]])


def test_resize_mistakes_by_hand():
    right = REFERENCE["resized_calibration"]
    # halving the whole image: the centre 319.5 goes to 0.5 (319.5 + 0.5) - 0.5 = 159.5; kept
    # corners give 0.5 x 319.5 = 159.75
    half = (0, 0, 640, 480, 320, 240)
    np.testing.assert_allclose(right(K0, *half)[:2, 2], [159.5, 119.5])
    np.testing.assert_allclose(
        wrong("resize_without_half_pixel", "resized_calibration")(K0, *half)[:2, 2],
        [159.75, 119.75],
    )
    # the window at (100, 50) of 200 x 100, doubled: u' = 2 (319.5 - 100 + 0.5) - 0.5 = 439.5,
    # v' = 2 (239.5 - 50 + 0.5) - 0.5 = 379.5; the offset taken after the resize,
    # 2 (319.5 + 0.5) - 0.5 - 100 = 539.5 and 2 (240) - 0.5 - 50 = 429.5
    crop = (100, 50, 200, 100, 400, 200)
    np.testing.assert_allclose(right(K0, *crop)[:2, 2], [439.5, 379.5])
    np.testing.assert_allclose(np.diag(right(K0, *crop)), [1600.0, 1600.0, 1.0])
    np.testing.assert_allclose(
        wrong("crop_offset_not_scaled", "resized_calibration")(K0, *crop)[:2, 2], [539.5, 429.5]
    )
    # align corners: the factor (400 - 1) / (200 - 1), about the first pixel centre
    np.testing.assert_allclose(
        wrong("resize_align_corners", "resized_calibration")(K0, *crop)[0],
        [800.0 * 399 / 199, 0.0, 219.5 * 399 / 199],
    )


def test_field_of_view_mistakes_by_hand():
    right = REFERENCE["field_of_view"]
    # centred: 2 arctan(320 / 800) = 43.6028 and 2 arctan(240 / 800) = 33.3985 degrees
    np.testing.assert_allclose(right(K0, 640, 480), [43.6028, 33.3985], atol=1e-4)
    np.testing.assert_allclose(
        wrong("fov_full_width", "field_of_view")(K0, 640, 480), [77.3196, 61.9275], atol=1e-4
    )  # 2 arctan(640 / 800)
    np.testing.assert_allclose(
        wrong("fov_in_radians", "field_of_view")(K0, 640, 480), [0.761013, 0.582914], atol=1e-6
    )
    # the principal point 80 px right of the centre: edges 400 and 240 px from it,
    # arctan(0.5) + arctan(0.3) = 26.5651 + 16.6992 degrees, less than the centred 43.6028
    K = K0.copy()
    K[0, 2] = 399.5
    np.testing.assert_allclose(right(K, 640, 480)[0], 43.2643, atol=1e-4)
    np.testing.assert_allclose(
        wrong("fov_centred_principal_point", "field_of_view")(K, 640, 480)[0], 43.6028, atol=1e-4
    )
    # non-square pixels: alpha_y = 1000 belongs to the vertical angle, 2 arctan(0.24) = 26.99
    K = np.array([[800.0, 0.0, 319.5], [0.0, 1000.0, 239.5], [0.0, 0.0, 1.0]])
    np.testing.assert_allclose(right(K, 640, 480), [43.6028, 26.9915], atol=1e-4)
    np.testing.assert_allclose(
        wrong("fov_axes_swapped", "field_of_view")(K, 640, 480), [35.4893, 33.3985], atol=1e-4
    )  # 2 arctan(320 / 1000)


def _at(expr, **values):
    symbols = {s.name: s for s in expr.free_symbols}
    return [float(e) for e in expr.subs({symbols[k]: v for k, v in values.items() if k in symbols})]


ZOOM_2X = {
    "a1": 500,
    "b1": 500,
    "a2": 1000,
    "b2": 1000,
    "u0": 300,
    "v0": 300,
    "s1": 0,
    "s2": 0,
    "u": 400,
    "v": 300,
}


def test_zoom_mistakes_by_hand():
    # twice the focal length about the principal point (300, 300): 100 px right becomes 200
    right = PARTS["ps5_zoomed_pixel"].reference
    assert _at(right, **ZOOM_2X) == pytest.approx([500.0, 300.0])
    assert _at(wrong("zoom_backwards", "zoomed_pixel")(), **ZOOM_2X) == pytest.approx(
        [350.0, 300.0]
    )
    assert _at(wrong("zoom_about_corner", "zoomed_pixel")(), **ZOOM_2X) == pytest.approx(
        [800.0, 600.0]
    )
    # K2 K1 h(xi): K1 h(400, 300) = (200300, 150300, 1), then K2: 1000 x + 300
    assert _at(wrong("K_instead_of_K_inverse", "zoomed_pixel")(), **ZOOM_2X) == pytest.approx(
        [200300300.0, 150300300.0]
    )


def test_skew_below_the_diagonal_by_hand():
    # no zoom, the skew 0 -> 5: pixel (0, 500) has canonical (0, 1) and goes to (5, 500); with
    # the skew in K[1, 0] it multiplies x = 0 and nothing moves
    values = {
        "a1": 500,
        "b1": 500,
        "a2": 500,
        "b2": 500,
        "u0": 0,
        "v0": 0,
        "s1": 0,
        "s2": 5,
        "u": 0,
        "v": 500,
    }
    assert _at(PARTS["ps5_zoomed_pixel"].reference, **values) == pytest.approx([5.0, 500.0])
    assert _at(wrong("skew_wrong_entry", "zoomed_pixel")(), **values) == pytest.approx([0.0, 500.0])
