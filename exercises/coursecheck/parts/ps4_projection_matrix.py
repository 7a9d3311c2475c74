"""ps4_projection_matrix: the depth of a point, moving a camera, its centre, vanishing points,
the principal point and the horizon."""

import numpy as np
import projective_camera as pc
import sympy as sp

from .. import generators as gen
from ..compare import Allclose, Projective
from ._notebook import Notebook

NOTEBOOK = Notebook(__name__)
NOTEBOOK.library(pc.camera_center)


@NOTEBOOK.function
def point_depth(P, X):
    # P = k K R [I | -C] gives w = k r3 . (X - C) and m3 = k r3 (K33 = 1): sign(det M) = sign(k)
    # and ||m3|| = |k| take k out (H&Z 6.2.3)
    return pc.point_depth(P, X)


@NOTEBOOK.function
def moved_camera(P, G):
    # the moved camera sees X where the old one saw G^-1 X: P' = P G^-1
    return np.asarray(P, dtype=float) @ np.linalg.inv(np.asarray(G, dtype=float))


@NOTEBOOK.function
def principal_point(P):
    # the image of the principal axis' point at infinity (m3, 0): x0 ~ M m3 (any sign of P)
    M = np.asarray(P, dtype=float)[:, :3]
    x = M @ M[2]
    return x[:2] / x[2]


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


def _scale(rng):
    """A scale of either sign, |k| in [0.3, 0.8] or [1.25, 3]: P and k P are one camera, and
    an answer that depends on k differs on every case."""
    size = rng.uniform(0.3, 0.8) if rng.random() < 0.5 else rng.uniform(1.25, 3.0)
    return float(rng.choice([-1.0, 1.0]) * size)


def _cases_point_depth(rng):
    """Four cameras K R [I | -C] times k, two of each sign of k (|k| != 1, so that neither w
    alone nor the sign of w alone is the depth), shuffled; each sees five to seven points, some
    in front (depth 2 to 10) and some mirrored through the centre behind it (depth -10 to -2),
    so that no answer passes by returning |depth| or a constant sign. The points are rounded
    to 3 decimals after the camera is drawn, which moves a depth by at most about 1e-3: the
    reference is computed from the rounded points, and its rounding error (about 1e-15
    relative) is far inside rtol 1e-6."""
    cases = []
    for sign in rng.permutation([1.0, 1.0, -1.0, -1.0]):
        _, R, C, P = gen.camera(rng, scale=False)
        m = int(rng.integers(5, 8))
        front = gen.points_in_front(rng, R, C, m)
        behind = 2 * C - front                     # mirrored through the centre: depth -z
        X = np.where((rng.permutation(m) < (m + 1) // 2)[:, None], front, behind)
        cases.append({"args": [(sign * abs(_scale(rng)) * P).tolist(), gen.rounded(X)]})
    return cases


def _motion(rng):
    """A rigid motion [R t; 0 1] of space: any rotation, a translation up to 3 in each axis."""
    G = np.eye(4)
    G[:3, :3] = gen.rotation(rng)
    G[:3, 3] = np.round(rng.uniform(-3, 3, size=3), 2)
    return G


def _cases_moved_camera(rng):
    """Four cameras (any scale and sign) and four motions; G is orthonormal in its block to
    rounding, so that P G^-1 is exact to about 1e-15 relative, far inside Projective's
    rtol 1e-6."""
    return [{"args": [(_scale(rng) * gen.camera(rng)[3]).tolist(), _motion(rng).tolist()]}
            for _ in range(4)]


def _cases_principal_point(rng):
    """Four cameras K R [I | -C] times a scale k of either sign (|k| != 1, so that M m3's
    third coordinate k^2 is not 1 and the divide shows); the principal point is (K13, K23)."""
    return [{"args": [(_scale(rng) * gen.camera(rng, scale=False)[3]).tolist()]}
            for _ in range(4)]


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
theta = sp.Symbol("theta")


#: The symbols of the sympy part and where their sample points lie: f positive, the tilt
#: theta of either sign, 6 to 69 degrees from level: at +-90 degrees the horizon goes to
#: infinity, and at 0 a mistake that divides by sin(theta) would too.
RANGES = {"f": (0.5, 5.0), "theta": (0.1, 1.2, True)}


def _cases_symbolic(rng):
    return gen.subs_cases(rng, RANGES)


NOTEBOOK.part("ps4_point_depth", "point_depth", _cases_point_depth, Allclose(),
              book="projection_matrix.html#sec-point-depth")
NOTEBOOK.part("ps4_moved_camera", "moved_camera", _cases_moved_camera, Projective(),
              book="extrinsics.html#inverting-it-camera-to-world")
NOTEBOOK.part("ps4_camera_center", "camera_center", _cases_P, Allclose(rtol=1e-5),
              book="projection_matrix.html#sec-projection-null-space")
NOTEBOOK.part("ps4_null_vector", "null_vector", _cases_null_vector,
              Projective(rtol=1e-5, atol=1e-8),
              book="projection_matrix.html#sec-projection-null-space")
NOTEBOOK.part("ps4_vanishing_point", "vanishing_point", _cases_vanishing, Projective(),
              book="points_at_infinity.html#sec-vanishing-point")
NOTEBOOK.part("ps4_principal_point", "principal_point", _cases_principal_point, Allclose(),
              book="camera_anatomy.html#where-the-camera-looks")
NOTEBOOK.part("ps4_vanishing_line", "vanishing_line", _cases_vanishing_line, Projective(),
              book="lines_vanishing.html#vanishing-lines-and-the-horizon")
NOTEBOOK.part("ps4_is_degenerate", "is_degenerate", _cases_degenerate, Allclose(),
              credit="balanced",
              book="camera_models.html#sec-degenerate")
NOTEBOOK.sympy_part("ps4_horizon_symbolic", "horizon_y", -f * sp.tan(theta), _cases_symbolic,
                    symbolic=RANGES,
                    book="lines_vanishing.html#vanishing-lines-and-the-horizon")
