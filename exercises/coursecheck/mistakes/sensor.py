"""Mistakes in K from a sensor's description, after cropping and resizing an image, in the field
of view, and in the pixels of a zoom: units, pixel-centre conventions, half widths, inverses."""

import numpy as np
import sympy as sp

from . import Mistake
from .intrinsics import (
    K_instead_of_K_inverse,
    forgot_pixel_scaling,
    skew_wrong_entry,
    swapped_principal_point,
)

centre_W_over_2 = Mistake(
    "centre_W_over_2",
    "puts the principal point at (W/2, H/2), the centre when pixel corners are at the "
    "integers: with pixel centres at the integers, as the task states, the centre of the "
    "pixels 0, ..., W - 1 is (W - 1) / 2",
)
pitch_as_density = Mistake(
    "pitch_as_density",
    "multiplies the focal length by the pixel pitch (millimetres per pixel) where the pixel "
    "density (pixels per millimetre, 1 / pitch) belongs: alpha = f / pitch",
)
micrometres_as_millimetres = Mistake(
    "micrometres_as_millimetres",
    "divides the focal length in millimetres by the pitch in micrometres: convert the pitch to "
    "millimetres first (1 um = 0.001 mm), so alpha = 1000 f / pitch",
)
resize_without_half_pixel = Mistake(
    "resize_without_half_pixel",
    "scales the principal point as u' = a (u - x0): that keeps pixel corners in place, but with "
    "pixel centres at the integers the edges -1/2 and W - 1/2 must map to the new edges, "
    "u' = a (u - x0 + 1/2) - 1/2",
)
crop_offset_not_scaled = Mistake(
    "crop_offset_not_scaled",
    "subtracts the crop's corner after resizing, in the new image's pixels: the crop happens "
    "first, in the original pixels, so the offset is scaled too, u' = a (u - x0 + 1/2) - 1/2",
)
resize_align_corners = Mistake(
    "resize_align_corners",
    "scales by (new - 1) / (old - 1), which maps the first and last pixel centres onto each "
    "other (align_corners); resizing an image maps its edges, a factor new / old",
)
fov_full_width = Mistake(
    "fov_full_width",
    "uses the whole width where half of it belongs, 2 arctan(W / alpha_x): the edge is W/2 "
    "from the centre, 2 arctan(W / (2 alpha_x))",
)
fov_centred_principal_point = Mistake(
    "fov_centred_principal_point",
    "assumes the principal point at the image's centre, 2 arctan(W / (2 alpha_x)): the two "
    "edges are p_x + 1/2 and W - 1/2 - p_x from it, arctan of each over alpha_x, added",
)
fov_in_radians = Mistake(
    "fov_in_radians",
    "returns the angles in radians: the task asks for degrees",
)
fov_axes_swapped = Mistake(
    "fov_axes_swapped",
    "uses alpha_y for the horizontal angle and alpha_x for the vertical one: K[0, 0] scales "
    "the columns (x), K[1, 1] the rows (y)",
)
zoom_backwards = Mistake(
    "zoom_backwards",
    "maps the pixels by K1 K2^-1, which takes the zoomed image back to the first: a pixel's "
    "ray is K1^-1 h(xi), and the zoomed camera sees it at K2 K1^-1 h(xi)",
)
zoom_about_corner = Mistake(
    "zoom_about_corner",
    "scales the pixel coordinates themselves, (a2 / a1) u: a zoom magnifies about the principal "
    "point, which stays where it is, not about the pixel (0, 0)",
)


@centre_W_over_2.replaces("calibration_from_sensor")
def calibration_from_sensor_W_over_2(f_mm, pitch_x_um, pitch_y_um, width, height):
    m_x, m_y = 1000.0 / pitch_x_um, 1000.0 / pitch_y_um
    return np.array([[f_mm * m_x, 0.0, width / 2], [0.0, f_mm * m_y, height / 2], [0.0, 0.0, 1.0]])


@pitch_as_density.replaces("calibration_from_sensor")
def calibration_from_sensor_pitch_as_density(f_mm, pitch_x_um, pitch_y_um, width, height):
    m_x, m_y = pitch_x_um / 1000.0, pitch_y_um / 1000.0  # mm per pixel, not pixels per mm
    return np.array(
        [[f_mm * m_x, 0.0, (width - 1) / 2], [0.0, f_mm * m_y, (height - 1) / 2], [0.0, 0.0, 1.0]]
    )


@micrometres_as_millimetres.replaces("calibration_from_sensor")
def calibration_from_sensor_um_as_mm(f_mm, pitch_x_um, pitch_y_um, width, height):
    m_x, m_y = 1.0 / pitch_x_um, 1.0 / pitch_y_um  # the pitch is in micrometres
    return np.array(
        [[f_mm * m_x, 0.0, (width - 1) / 2], [0.0, f_mm * m_y, (height - 1) / 2], [0.0, 0.0, 1.0]]
    )


@swapped_principal_point.replaces("calibration_from_sensor")
def calibration_from_sensor_swapped(f_mm, pitch_x_um, pitch_y_um, width, height):
    m_x, m_y = 1000.0 / pitch_x_um, 1000.0 / pitch_y_um
    return np.array(
        [[f_mm * m_x, 0.0, (height - 1) / 2], [0.0, f_mm * m_y, (width - 1) / 2], [0.0, 0.0, 1.0]]
    )


@forgot_pixel_scaling.replaces("calibration_from_sensor")
def calibration_from_sensor_unscaled(f_mm, pitch_x_um, pitch_y_um, width, height):
    return np.array([[f_mm, 0.0, (width - 1) / 2], [0.0, f_mm, (height - 1) / 2], [0.0, 0.0, 1.0]])


@resize_without_half_pixel.replaces("resized_calibration")
def resized_calibration_no_half_pixel(K, x0, y0, crop_width, crop_height, new_width, new_height):
    a, b = new_width / crop_width, new_height / crop_height
    A = np.array([[a, 0.0, -a * x0], [0.0, b, -b * y0], [0.0, 0.0, 1.0]])
    return A @ np.asarray(K, dtype=float)


@crop_offset_not_scaled.replaces("resized_calibration")
def resized_calibration_offset_not_scaled(
    K, x0, y0, crop_width, crop_height, new_width, new_height
):
    a, b = new_width / crop_width, new_height / crop_height
    A = np.array([[a, 0.0, (a - 1) / 2 - x0], [0.0, b, (b - 1) / 2 - y0], [0.0, 0.0, 1.0]])
    return A @ np.asarray(K, dtype=float)


@resize_align_corners.replaces("resized_calibration")
def resized_calibration_align_corners(K, x0, y0, crop_width, crop_height, new_width, new_height):
    a, b = (new_width - 1) / (crop_width - 1), (new_height - 1) / (crop_height - 1)
    A = np.array([[a, 0.0, -a * x0], [0.0, b, -b * y0], [0.0, 0.0, 1.0]])
    return A @ np.asarray(K, dtype=float)


@fov_full_width.replaces("field_of_view")
def field_of_view_full_width(K, width, height):
    K = np.asarray(K, dtype=float)
    return np.degrees([2 * np.arctan(width / K[0, 0]), 2 * np.arctan(height / K[1, 1])])


@fov_centred_principal_point.replaces("field_of_view")
def field_of_view_centred(K, width, height):
    K = np.asarray(K, dtype=float)
    return np.degrees([2 * np.arctan(width / (2 * K[0, 0])), 2 * np.arctan(height / (2 * K[1, 1]))])


@fov_in_radians.replaces("field_of_view")
def field_of_view_radians(K, width, height):
    K = np.asarray(K, dtype=float)
    (ax, px), (ay, py) = (K[0, 0], K[0, 2]), (K[1, 1], K[1, 2])
    return np.array(
        [
            np.arctan((px + 0.5) / ax) + np.arctan((width - 0.5 - px) / ax),
            np.arctan((py + 0.5) / ay) + np.arctan((height - 0.5 - py) / ay),
        ]
    )


@fov_axes_swapped.replaces("field_of_view")
def field_of_view_axes_swapped(K, width, height):
    K = np.asarray(K, dtype=float)
    (ax, px), (ay, py) = (K[1, 1], K[0, 2]), (K[0, 0], K[1, 2])  # K[0, 0] is alpha_x
    return np.degrees(
        [
            np.arctan((px + 0.5) / ax) + np.arctan((width - 0.5 - px) / ax),
            np.arctan((py + 0.5) / ay) + np.arctan((height - 0.5 - py) / ay),
        ]
    )


# The zoom's variants build the wrong expression from the notebook's symbols (sp only).
@zoom_backwards.replaces("zoomed_pixel")
def zoomed_pixel_backwards():
    a1, b1, a2, b2, u0, v0 = sp.symbols("a1 b1 a2 b2 u0 v0", positive=True)
    s1, s2, u, v = sp.symbols("s1 s2 u v", real=True)
    K1 = sp.Matrix([[a1, s1, u0], [0, b1, v0], [0, 0, 1]])
    K2 = sp.Matrix([[a2, s2, u0], [0, b2, v0], [0, 0, 1]])
    x = K1 * K2.inv() * sp.Matrix([u, v, 1])
    return sp.Matrix([x[0] / x[2], x[1] / x[2]])


@zoom_about_corner.replaces("zoomed_pixel")
def zoomed_pixel_about_corner():
    a1, b1, a2, b2 = sp.symbols("a1 b1 a2 b2", positive=True)
    u, v = sp.symbols("u v", real=True)
    return sp.Matrix([a2 / a1 * u, b2 / b1 * v])


@K_instead_of_K_inverse.replaces("zoomed_pixel")
def zoomed_pixel_K_not_inverted():
    a1, b1, a2, b2, u0, v0 = sp.symbols("a1 b1 a2 b2 u0 v0", positive=True)
    s1, s2, u, v = sp.symbols("s1 s2 u v", real=True)
    K1 = sp.Matrix([[a1, s1, u0], [0, b1, v0], [0, 0, 1]])
    K2 = sp.Matrix([[a2, s2, u0], [0, b2, v0], [0, 0, 1]])
    x = K2 * K1 * sp.Matrix([u, v, 1])
    return sp.Matrix([x[0] / x[2], x[1] / x[2]])


@skew_wrong_entry.replaces("zoomed_pixel")
def zoomed_pixel_skew_below():
    a1, b1, a2, b2, u0, v0 = sp.symbols("a1 b1 a2 b2 u0 v0", positive=True)
    s1, s2, u, v = sp.symbols("s1 s2 u v", real=True)
    K1 = sp.Matrix([[a1, 0, u0], [s1, b1, v0], [0, 0, 1]])  # the skew belongs in K[0, 1]
    K2 = sp.Matrix([[a2, 0, u0], [s2, b2, v0], [0, 0, 1]])
    x = K2 * K1.inv() * sp.Matrix([u, v, 1])
    return sp.Matrix([x[0] / x[2], x[1] / x[2]])
