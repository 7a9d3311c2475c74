"""ps5_camera: the calibration matrix from a sensor, after cropping and resizing, the field of
view, canonical coordinates, the decomposition of P, the depth sign, and a zoom in symbols."""

import numpy as np
import projective_camera as pc
import sympy as sp
from projective_camera import decompose_projection

from .. import generators as gen
from ..compare import Allclose
from ._notebook import Notebook

NOTEBOOK = Notebook(__name__)
NOTEBOOK.library(decompose_projection)


@NOTEBOOK.function
def calibration_from_sensor(f_mm, pitch_x_um, pitch_y_um, width, height):
    # pixels per millimetre are 1000 / pitch (pitch in micrometres); with pixel centres at the
    # integers the grid's centre, taken as the principal point, is ((W - 1) / 2, (H - 1) / 2)
    return pc.calibration_matrix(
        f_mm, 1000.0 / pitch_x_um, 1000.0 / pitch_y_um, (width - 1) / 2, (height - 1) / 2, 0.0
    )


@NOTEBOOK.function
def resized_calibration(K, x0, y0, crop_width, crop_height, new_width, new_height):
    # the window's pixel edges [x0 - 1/2, x0 + crop_width - 1/2] become [-1/2, new_width - 1/2]:
    # u' = a (u - x0 + 1/2) - 1/2, and pixels map by A, so K' = A K
    a, b = new_width / crop_width, new_height / crop_height
    A = np.array([[a, 0.0, a * (0.5 - x0) - 0.5], [0.0, b, b * (0.5 - y0) - 0.5], [0.0, 0.0, 1.0]])
    return A @ np.asarray(K, dtype=float)


@NOTEBOOK.function
def field_of_view(K, width, height):
    # column u is seen at arctan((u - p_x) / alpha_x) from the axis (zero skew); the image's
    # edges are u = -1/2 and u = W - 1/2 with pixel centres at the integers
    K = np.asarray(K, dtype=float)
    (ax, px), (ay, py) = (K[0, 0], K[0, 2]), (K[1, 1], K[1, 2])
    fov_x = np.arctan((px + 0.5) / ax) + np.arctan((width - 0.5 - px) / ax)
    fov_y = np.arctan((py + 0.5) / ay) + np.arctan((height - 0.5 - py) / ay)
    return np.degrees([fov_x, fov_y])


@NOTEBOOK.function
def canonical_coordinates(K, pixels):
    return pc.canonical_image_coordinates(K, pixels)


@NOTEBOOK.function
def behind_camera(P, X):
    # depth = sign(det M) w / ||m3||: only its sign matters here, and -P is the same camera
    P = np.asarray(P, dtype=float)
    w = np.hstack([np.asarray(X, dtype=float), np.ones((len(X), 1))]) @ P[2]
    return np.sign(np.linalg.det(P[:, :3])) * w < 0


# The hardened grader calls a part's answer by its name in the notebook, so each of the three
# results of decompose_projection is graded through a locked one-line function.
@NOTEBOOK.function
def decomposed_K(P):
    return decompose_projection(P)[0]


@NOTEBOOK.function
def decomposed_R(P):
    return decompose_projection(P)[1]


@NOTEBOOK.function
def decomposed_C(P):
    return decompose_projection(P)[2]


#: Image sizes of real sensors (width, height): 4:3, 3:2 and 16:9, so that W != H always and
#: a swapped principal point shows.
SENSOR_SIZES = (
    (640, 480),
    (1280, 960),
    (2048, 1536),
    (4000, 3000),
    (6000, 4000),
    (1920, 1080),
    (3840, 2160),
    (4608, 3456),
)


def _cases_sensor(rng):
    """Lenses of 2-85 mm on sensors with pitches of 1-8 um; the second and fourth cases have
    non-square pixels (pitches differing by 2-6 %), which show a swapped pair of pitches."""
    cases = []
    for square in (True, False, True, False):
        W, H = SENSOR_SIZES[rng.integers(len(SENSOR_SIZES))]
        pitch_x = float(np.round(rng.uniform(1.0, 8.0), 2))
        pitch_y = (
            pitch_x
            if square
            else float(np.round(pitch_x * (1 + rng.choice([-1, 1]) * rng.uniform(0.02, 0.06)), 3))
        )
        f_mm = float(np.round(rng.uniform(2.0, 85.0), 2))
        cases.append({"args": [f_mm, pitch_x, pitch_y, float(W), float(H)]})
    return cases


def _camera_of_image(rng, W, H):
    """K of a W x H image: focal lengths 0.6-2 W, non-square by up to 3 %, skew of either sign,
    the principal point within 5 % of the image's centre."""
    ax = rng.uniform(0.6, 2.0) * W
    return np.array(
        [
            [
                ax,
                rng.choice([-1, 1]) * rng.uniform(0.5, 3.0),
                (W - 1) / 2 + rng.uniform(-0.05, 0.05) * W,
            ],
            [0.0, ax * rng.uniform(0.97, 1.03), (H - 1) / 2 + rng.uniform(-0.05, 0.05) * H],
            [0.0, 0.0, 1.0],
        ]
    ).round(3)


def _cases_resize(rng):
    """Crops of 40-90 % of the image at an integer corner, resized to between 0.25 and 2.5
    times their size (the two axes by different factors in every other case): a factor of 1
    would hide the half-pixel shift, so every factor is at least 10 % away from it."""
    cases = []
    for uniform in (True, False, True, False):
        W, H = SENSOR_SIZES[rng.integers(len(SENSOR_SIZES))]
        K = _camera_of_image(rng, W, H)
        cw, ch = int(rng.uniform(0.4, 0.9) * W), int(rng.uniform(0.4, 0.9) * H)
        x0, y0 = int(rng.integers(0, W - cw + 1)), int(rng.integers(0, H - ch + 1))
        a = rng.choice([rng.uniform(0.25, 0.9), rng.uniform(1.1, 2.5)])
        b = a if uniform else rng.choice([rng.uniform(0.25, 0.9), rng.uniform(1.1, 2.5)])
        nw, nh = max(int(round(a * cw)), 2), max(int(round(b * ch)), 2)
        # sizes and corners as floats: the kernel hands every number over as a float
        cases.append({"args": [K.tolist(), *(float(n) for n in (x0, y0, cw, ch, nw, nh))]})
    return cases


def _cases_fov(rng):
    """Zero-skew cameras with non-square pixels (1-5 %, so that swapping alpha_x and alpha_y
    shows) and the principal point 8-20 % of the image off its centre on both axes (so that
    assuming it at the centre shows)."""
    cases = []
    for _ in range(4):
        W, H = SENSOR_SIZES[rng.integers(len(SENSOR_SIZES))]
        ax = rng.uniform(0.5, 2.0) * W
        ay = ax * (1 + rng.choice([-1, 1]) * rng.uniform(0.01, 0.05))
        px = (W - 1) / 2 + rng.choice([-1, 1]) * rng.uniform(0.08, 0.2) * W
        py = (H - 1) / 2 + rng.choice([-1, 1]) * rng.uniform(0.08, 0.2) * H
        K = np.array([[ax, 0.0, px], [0.0, ay, py], [0.0, 0.0, 1.0]]).round(3)
        cases.append({"args": [K.tolist(), float(W), float(H)]})
    return cases


def _cases_canonical(rng):
    cases = []
    for m in (3, 4, 2, 5):
        pix = np.column_stack([rng.uniform(0, 640, m), rng.uniform(0, 480, m)])
        cases.append({"args": [gen.calibration(rng).tolist(), gen.rounded(pix, 1)]})
    return cases


def _cases_behind(rng):
    """Cameras scaled by a positive and by a negative number (where the sign of w alone is
    wrong), each with half of its points behind it, shuffled."""
    cases = []
    # 12-16 points per camera: an answer pasted from another attempt matches a case by
    # chance with probability 1 / C(m, m / 2), at most about 1e-3.
    for sign, m in ((1.0, 12), (-1.0, 16), (-1.0, 12), (1.0, 16)):
        _, R, C, P = gen.camera(rng, scale=False)
        front = gen.points_in_front(rng, R, C, m)
        behind = 2 * C - front  # mirrored through the centre: depth -z
        X = np.where((rng.permutation(m) < m // 2)[:, None], behind, front)
        scale = sign * float(rng.uniform(0.001, 0.01))
        cases.append({"args": [(scale * P).tolist(), gen.rounded(X)]})
    return cases


def _cases_decompose(rng):
    cases = []
    for sign in (1.0, -1.0, 1.0, -1.0):
        P = gen.camera(rng, scale=False)[3]
        cases.append({"args": [(sign * float(rng.uniform(0.001, 0.01)) * P).tolist()]})
    return cases


def _zoomed_pixel():
    """Where pixel (u, v) goes when the camera zooms from K1 to K2 and nothing else moves:
    e(K2 K1^-1 h(u, v)), the ray K1^-1 h(xi) seen again through K2."""
    a1, b1, a2, b2, u0, v0, s1, s2, u, v = sp.symbols("a1 b1 a2 b2 u0 v0 s1 s2 u v")
    K1 = sp.Matrix([[a1, s1, u0], [0, b1, v0], [0, 0, 1]])
    K2 = sp.Matrix([[a2, s2, u0], [0, b2, v0], [0, 0, 1]])
    x = K2 * K1.inv() * sp.Matrix([u, v, 1])
    return sp.Matrix([x[0] / x[2], x[1] / x[2]])


#: Where the symbolic part's sample points lie: focal lengths (pixels) and the principal point
#: positive, as the notebook declares them, the zoom by a factor 0.4-2.5 either way; skews of
#: either sign, so that a skew put in K[1, 0] or with the wrong sign changes the values.
RANGES = {
    "a1": (400.0, 1200.0),
    "b1": (400.0, 1200.0),
    "a2": (500.0, 2500.0),
    "b2": (500.0, 2500.0),
    "u0": (200.0, 500.0),
    "v0": (150.0, 400.0),
    "s1": (0.5, 3.0, True),
    "s2": (0.5, 3.0, True),
    "u": (0.0, 640.0),
    "v": (0.0, 480.0),
}


def _cases_symbolic(rng):
    return gen.subs_cases(rng, RANGES)


# K is unique (K[2, 2] = 1): rtol 1e-6 allows at most 0.08 px on the focal lengths (up to
# 8.5e4 px) and 3e-3 px on the principal point (< 3000 px); the smallest mistake, W/2 for
# (W - 1) / 2, moves it by 0.5 px. Measured on 4000 cases: no mistake accepted on any.
NOTEBOOK.part("ps5_sensor_calibration", "calibration_from_sensor", _cases_sensor, Allclose(),
              book="intrinsics.html#the-sensor-grid")
# K' is unique once K[2, 2] = 1 is kept. The principal point's entries are at most 1.5e4 px
# (2.5 x 6000), so rtol 1e-6 allows 0.015 px there, 0.03 px on the focal lengths (3e4 px); the
# smallest mistake, the half pixel, moves the principal point by |a - 1| / 2 >= 0.05 px (every
# factor is 10 % away from 1). Measured on 4000 cases: no mistake accepted on any.
NOTEBOOK.part("ps5_resized_calibration", "resized_calibration", _cases_resize, Allclose(),
              book="intrinsics.html#sec-crop-resize")
# Degrees: rtol 1e-6 of at most 90 deg allows 9e-5 deg; the smallest mistake, the principal
# point taken at the centre, is off by at least 0.043 deg on these cases (the off-centre shift
# of 8-20 % enters to second order). Measured on 4000 cases: no mistake accepted on any.
NOTEBOOK.part("ps5_field_of_view", "field_of_view", _cases_fov, Allclose(),
              book="camera_anatomy.html#sec-field-of-view")
NOTEBOOK.part("ps5_canonical_coordinates", "canonical_coordinates", _cases_canonical, Allclose(),
              book="intrinsics.html#sec-k")
# The task asks for K normalised (K[2, 2] = 1, positive diagonal): compared entry by entry.
NOTEBOOK.part("ps5_decompose_K", "decomposed_K", _cases_decompose, Allclose(rtol=1e-5, atol=1e-7),
              book="camera_models.html#sec-rq")
NOTEBOOK.part("ps5_decompose_R", "decomposed_R", _cases_decompose, Allclose(rtol=1e-5, atol=1e-7),
              book="camera_models.html#sec-rq")
NOTEBOOK.part("ps5_decompose_C", "decomposed_C", _cases_decompose, Allclose(rtol=1e-5, atol=1e-7),
              book="camera_models.html#sec-rq")
NOTEBOOK.part("ps5_behind_camera", "behind_camera", _cases_behind, Allclose(),
              book="camera_anatomy.html#where-the-camera-looks")
NOTEBOOK.sympy_part(
    "ps5_zoomed_pixel", "zoomed_pixel", _zoomed_pixel(), _cases_symbolic, symbolic=RANGES
,
                    book="intrinsics.html#sec-crop-resize")
