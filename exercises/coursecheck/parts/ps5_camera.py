"""ps5_camera: the calibration matrix, the finite camera P = K R [I | -C] and its decomposition."""

import numpy as np
import projective_camera as pc
import sympy as sp
from projective_camera import decompose_projection, projection_matrix

from .. import generators as gen
from ..compare import Allclose, Projective
from ._notebook import Notebook
from .ps3_rotations_extrinsics import t

NOTEBOOK = Notebook(__name__)
NOTEBOOK.library(pc.calibration_matrix, projection_matrix, decompose_projection)


@NOTEBOOK.function
def pixels(K, R, C, X):
    return pc.project(projection_matrix(K, R, C), X)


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


def _cases_calibration(rng):
    keys = ("f", "m_x", "m_y", "p_x", "p_y", "s")
    return [{"args": [k[name] for name in keys]}
            for k in (gen.intrinsics(rng) for _ in range(4))]


def _cases_KRC(rng):
    return [{"args": [gen.calibration(rng).tolist(), gen.rotation(rng).tolist(),
                      gen.center(rng).tolist()]} for _ in range(4)]


def _cases_pixels(rng):
    cases = []
    for m in (4, 3, 5, 2):
        K, R, C, _ = gen.camera(rng, scale=False)
        X = np.round(gen.points_in_front(rng, R, C, m), 3)
        cases.append({"args": [K.tolist(), R.tolist(), C.tolist(), X.tolist()]})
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


X3 = sp.Matrix(sp.symbols("X1:4"))
#: A general rotation, written by its rows i, j, k (r11 ... r33): the formula holds for any R,
#: and with R_z alone k would be e3, which hides the denominator k^T (X - t).
R_general = sp.Matrix(3, 3, sp.symbols("r1:4(1:4)"))


def _pixel_formula():
    f, s1, s2, c1, c2 = sp.symbols("f s1 s2 c1 c2")
    i, j, k = R_general.row(0), R_general.row(1), R_general.row(2)
    d = X3 - t
    den = (k * d)[0]
    return sp.Matrix([s1 * f * (i * d)[0] / den + c1, s2 * f * (j * d)[0] / den + c2])


#: The symbols of the sympy part and where their sample points lie (f, s1, s2, c1, c2 are
#: positive; r33 is kept away from 0 so that the denominator is too).
RANGES = {"f": (0.5, 5.5), "s1": (50.0, 150.0), "s2": (50.0, 150.0), "c1": (200.0, 400.0),
          "c2": (100.0, 300.0), **{str(r): (-1.0, 1.0) for r in R_general}, "r33": (2.0, 3.0),
          "t1": (-2.0, 2.0), "t2": (-2.0, 2.0), "t3": (-2.0, 0.0), "X1": (-3.0, 3.0),
          "X2": (-3.0, 3.0), "X3": (1.0, 5.0)}


def _cases_symbolic(rng):
    return gen.subs_cases(rng, RANGES)


NOTEBOOK.part("ps5_calibration_matrix", "calibration_matrix", _cases_calibration, Projective())
NOTEBOOK.part("ps5_projection_matrix", "projection_matrix", _cases_KRC, Projective())
NOTEBOOK.part("ps5_pixels", "pixels", _cases_pixels, Allclose())
NOTEBOOK.part("ps5_canonical_coordinates", "canonical_coordinates", _cases_canonical, Allclose())
# The task asks for K normalised (K[2, 2] = 1, positive diagonal): compared entry by entry.
NOTEBOOK.part("ps5_decompose_K", "decomposed_K", _cases_decompose,
              Allclose(rtol=1e-5, atol=1e-7))
NOTEBOOK.part("ps5_decompose_R", "decomposed_R", _cases_decompose,
              Allclose(rtol=1e-5, atol=1e-7))
NOTEBOOK.part("ps5_decompose_C", "decomposed_C", _cases_decompose,
              Allclose(rtol=1e-5, atol=1e-7))
NOTEBOOK.part("ps5_behind_camera", "behind_camera", _cases_behind, Allclose())
NOTEBOOK.sympy_part("ps5_pixel_formula", "eta", _pixel_formula(), _cases_symbolic,
                    symbolic=RANGES)
