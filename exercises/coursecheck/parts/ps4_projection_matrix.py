"""ps4_projection_matrix: the perspective projection, the camera centre, vanishing points."""

import numpy as np
import projective_camera as pc
import sympy as sp

from .. import generators as gen
from ..compare import Allclose, Projective
from ._notebook import Notebook

NOTEBOOK = Notebook(__name__)
NOTEBOOK.library(pc.perspective_projection_matrix, pc.project_homogeneous, pc.camera_center)


@NOTEBOOK.function
def project(P, X):
    return pc.project(P, X)


@NOTEBOOK.function
def null_vector(P):
    return pc.camera_center_homogeneous(P)


@NOTEBOOK.function
def vanishing_point(P, d):
    return pc.project_homogeneous(P, np.append(d, 0.0))


@NOTEBOOK.function
def vanishing_line(P, n):
    # l^T (M d) = n^T d = 0 for every d in the plane when l = M^-T n
    return np.linalg.solve(np.asarray(P, dtype=float)[:, :3].T, np.asarray(n, dtype=float))


@NOTEBOOK.function
def is_degenerate(P):
    s = np.linalg.svd(np.asarray(P, dtype=float), compute_uv=False)
    return bool(s[-1] <= 1e-9 * s[0])


def _cases_focal(rng):
    return [{"args": [float(np.round(rng.uniform(0.5, 50.0), 2))]} for _ in range(3)]


def _points(rng, R, C, m):
    return np.round(gen.points_in_front(rng, R, C, m), 3)


def _cases_project_homogeneous(rng):
    cases = []
    for m in (4, 5, 2):
        _, R, C, P = gen.camera(rng)
        X = pc.to_homogeneous(_points(rng, R, C, m))
        X = X * np.round(rng.uniform(0.5, 3.0, size=(m, 1)), 2)
        cases.append({"args": [P.tolist(), X.tolist()]})
    return cases


def _cases_project(rng):
    cases = []
    for m in (4, 5, 2, 6):
        _, R, C, P = gen.camera(rng)
        cases.append({"args": [P.tolist(), _points(rng, R, C, m).tolist()]})
    return cases


def _cases_P(rng):
    return [{"args": [gen.camera(rng)[3].tolist()]} for _ in range(4)]


def _cases_null_vector(rng):
    cases = _cases_P(rng)[:3]
    for _ in range(2):  # affine cameras: the centre is a point at infinity
        A = np.zeros((3, 4))
        A[:2] = np.round(rng.uniform(-3, 3, size=(2, 4)), 2)
        A[2, 3] = 1.0
        cases.append({"args": [A.tolist()]})
    return cases


def _cases_vanishing(rng):
    return [{"args": [gen.camera(rng)[3].tolist(), gen.rounded(rng.uniform(-1, 1, 3))]}
            for _ in range(4)]


def _cases_vanishing_line(rng):
    return [{"args": [gen.camera(rng)[3].tolist(), gen.rounded(rng.normal(size=3))]}
            for _ in range(4)]


def _cases_degenerate(rng):
    """Four cameras of rank 3 (two finite, two affine: det M = 0 but rank 3) and four of
    rank 2 (balanced: guessing scores 0), shuffled.

    The rank-2 matrices have small integer entries, so they are exactly of rank 2 in binary and
    in the decimal cases that are sent: every rank test passes on them, np.linalg.matrix_rank's
    default tolerance (about 1e-15 of the largest singular value) as well as a looser one.
    Real-valued ones (an SVD truncated, rows mixed with random weights) are of rank 2 only to
    the digits that are sent, about 1e-12: then the answer would depend on the tolerance.
    """
    mats = [gen.camera(rng)[3] for _ in range(2)]
    for _ in range(2):
        A = np.zeros((3, 4))
        A[:2] = rng.uniform(-3, 3, size=(2, 4))
        A[2, 3] = 1.0
        mats.append(A * rng.uniform(0.5, 2.0))
    while len(mats) < 8:
        if len(mats) % 2:  # two rows dependent: a camera whose image is a line
            P = rng.integers(-9, 10, size=(3, 4))
            P[2] = rng.choice([-2, -1, 1, 2]) * P[0] + rng.choice([-3, -1, 1, 3]) * P[1]
        else:              # rank 2 with no row a multiple of another
            P = rng.integers(-5, 6, size=(3, 2)) @ rng.integers(-5, 6, size=(2, 4))
        # exact in integers; two independent rows, so that it is of rank 2 and not 1
        if np.linalg.matrix_rank(P) == 2 and np.linalg.matrix_rank(P[:2]) == 2:
            mats.append(P.astype(float))
    return [{"args": [mats[i].tolist()]} for i in rng.permutation(len(mats))]


f = sp.Symbol("f")
X = sp.Matrix(sp.symbols("X1:5"))


#: The symbols of the sympy part and where their sample points lie (f is positive).
RANGES = {"f": (0.5, 5.0), "X1": (-3.0, 3.0), "X2": (-3.0, 3.0), "X3": (1.0, 5.0),
          "X4": (0.5, 2.0, True)}


def _cases_symbolic(rng):
    return gen.subs_cases(rng, RANGES)


NOTEBOOK.part("ps4_perspective_matrix", "perspective_projection_matrix", _cases_focal,
              Projective())
NOTEBOOK.part("ps4_project_homogeneous", "project_homogeneous", _cases_project_homogeneous,
              Projective(axis=-1))
NOTEBOOK.part("ps4_project", "project", _cases_project, Allclose())
NOTEBOOK.part("ps4_camera_center", "camera_center", _cases_P, Allclose(rtol=1e-5))
NOTEBOOK.part("ps4_null_vector", "null_vector", _cases_null_vector,
              Projective(rtol=1e-5, atol=1e-8))
NOTEBOOK.part("ps4_vanishing_point", "vanishing_point", _cases_vanishing, Projective())
NOTEBOOK.part("ps4_vanishing_line", "vanishing_line", _cases_vanishing_line, Projective())
NOTEBOOK.part("ps4_is_degenerate", "is_degenerate", _cases_degenerate, Allclose(),
              credit="balanced")
NOTEBOOK.sympy_part("ps4_canonical_symbolic", "image_point",
                    sp.Matrix([f * X[0] / X[2], f * X[1] / X[2]]), _cases_symbolic,
                    symbolic=RANGES)
