"""ps2_transformations: translations, rotations, linear maps and their homogeneous matrices."""

import numpy as np
import projective_camera as pc
import sympy as sp
from projective_camera import rotation_matrix_2d, translation_matrix

from .. import generators as gen
from ..compare import Allclose, Projective
from ._notebook import Notebook
from .ps1_homogeneous import M

NOTEBOOK = Notebook(__name__)
NOTEBOOK.library(translation_matrix, rotation_matrix_2d, pc.homogeneous_from_linear,
                 pc.apply_transform)


@NOTEBOOK.function
def rotate_about_point(theta, c):
    c = np.asarray(c, dtype=float)
    return pc.compose(translation_matrix(c), rotation_matrix_2d(theta), translation_matrix(-c))


@NOTEBOOK.function
def transform_lines(H, lines):
    # x on l means l^T x = 0; with x' = H x, (l^T H^-1) x' = 0: rows l' = l H^-1
    return np.asarray(lines, dtype=float) @ np.linalg.inv(np.asarray(H, dtype=float))


def _cases_translation(rng):
    return [{"args": [gen.rounded(rng.uniform(-10, 10, size=n), 2)]} for n in (2, 3, 3, 2)]


def _cases_theta(rng):
    return [{"args": [gen.angle(rng)]} for _ in range(4)]


def _cases_linear(rng):
    return [{"args": [gen.rounded(rng.uniform(-3, 3, size=(n, n)), 2)]} for n in (2, 3, 3)]


def _projective_matrix(rng, n):
    P = np.eye(n + 1)
    P[:n, :n] = rng.uniform(-2, 2, size=(n, n)) + 2 * np.eye(n)
    P[:n, n] = rng.uniform(-5, 5, size=n)
    P[n, :n] = rng.uniform(-0.05, 0.05, size=n)
    return np.round(P, 3)


def _cases_apply_transform(rng):
    return [{"args": [_projective_matrix(rng, n).tolist(),
                      gen.rounded(rng.uniform(-3, 3, size=(m, n)), 2)]}
            for n, m in ((2, 4), (3, 5), (2, 2), (3, 4))]


def _cases_rotate_about(rng):
    return [{"args": [gen.angle(rng), gen.rounded(rng.uniform(-5, 5, size=2), 2)]}
            for _ in range(4)]


def _cases_transform_lines(rng):
    return [{"args": [_projective_matrix(rng, 2).tolist(),
                      gen.rounded(rng.uniform(-3, 3, size=(m, 3)), 2)]}
            for m in (3, 4, 2, 5)]


a1, a2, d1, d2 = sp.symbols("a1 a2 d1 d2")


#: The symbols of the sympy part and where their sample points lie.
RANGES = {**{str(s): (-2.0, 2.0) for s in M}, "m31": (0.2, 1.0), "m32": (0.2, 1.0),
          "a1": (-3.0, 3.0), "a2": (-3.0, 3.0), "d1": (0.5, 2.0), "d2": (0.5, 2.0)}


def _cases_symbolic(rng):
    return gen.subs_cases(rng, RANGES)


_den = M[2, 0] * d1 + M[2, 1] * d2

NOTEBOOK.part("ps2_translation_matrix", "translation_matrix", _cases_translation, Projective())
NOTEBOOK.part("ps2_rotation_matrix_2d", "rotation_matrix_2d", _cases_theta, Projective())
NOTEBOOK.part("ps2_homogeneous_from_linear", "homogeneous_from_linear", _cases_linear,
              Projective())
NOTEBOOK.part("ps2_apply_transform", "apply_transform", _cases_apply_transform, Allclose())
NOTEBOOK.part("ps2_rotate_about_point", "rotate_about_point", _cases_rotate_about,
              Projective())
NOTEBOOK.part("ps2_transform_lines", "transform_lines", _cases_transform_lines,
              Projective(axis=-1))
NOTEBOOK.sympy_part("ps2_vanishing_limit", "limit_image",
                    sp.Matrix([(M[0, 0] * d1 + M[0, 1] * d2) / _den,
                               (M[1, 0] * d1 + M[1, 1] * d2) / _den]),
                    _cases_symbolic, symbolic=RANGES)
