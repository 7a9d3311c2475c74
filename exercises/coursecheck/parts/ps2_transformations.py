"""ps2_transformations: applying and composing homogeneous matrices, reading a rotation's
centre and a similarity off their matrices, moving lines."""

import numpy as np
import projective_camera as pc
import sympy as sp

from .. import generators as gen
from ..compare import Allclose, Projective
from ._notebook import Notebook
from .ps1_homogeneous import M

NOTEBOOK = Notebook(__name__)
NOTEBOOK.library(pc.apply_transform)

#: Relative tolerance of the yes/no decision of is_similarity: the hidden similarities are
#: built in floats, so their defects (a00 - a11, a01 + a10, the last row's first two entries)
#: are rounding, at most about 1e-15 of |H| (measured 0 on 300 seeds); the matrices that are
#: not similarities miss by at least 0.0103 of |H| there (see _cases_is_similarity). Every
#: threshold from 1e-12 to 1e-3 decides alike.
SIMILARITY_RTOL = 1e-9


@NOTEBOOK.function
def rotate_about_point(theta, c):
    c = np.asarray(c, dtype=float)
    return pc.compose(pc.translation_matrix(c), pc.rotation_matrix_2d(theta),
                      pc.translation_matrix(-c))


@NOTEBOOK.function
def rotation_center(G):
    # G h(c) ~ h(c): with G = [A t; 0 k] that is A c + t = k c, so (k I - A) c = t
    G = np.asarray(G, dtype=float)
    return np.linalg.solve(G[2, 2] * np.eye(2) - G[:2, :2], G[:2, 2])


@NOTEBOOK.function
def similarity_from_two_points(p, q):
    # s R (p1 - p0) = q1 - q0 fixes the scale and the angle; then t = q0 - s R p0
    p, q = np.asarray(p, dtype=float), np.asarray(q, dtype=float)
    dp, dq = p[1] - p[0], q[1] - q[0]
    s = np.linalg.norm(dq) / np.linalg.norm(dp)
    theta = np.arctan2(dq[1], dq[0]) - np.arctan2(dp[1], dp[0])
    A = s * np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
    return pc.compose(pc.translation_matrix(q[0] - A @ p[0]), pc.homogeneous_from_linear(A))


@NOTEBOOK.function
def is_similarity(H):
    # up to scale: last row (0, 0, k), k != 0, and H[:2, :2] / k = s R = [[a, -b], [b, a]]
    H = np.asarray(H, dtype=float)
    tol = SIMILARITY_RTOL * np.linalg.norm(H)
    if np.abs(H[2, :2]).max() > tol or abs(H[2, 2]) <= tol:
        return False
    A = H[:2, :2]
    return bool(abs(A[0, 0] - A[1, 1]) + abs(A[0, 1] + A[1, 0]) <= tol)


@NOTEBOOK.function
def transform_lines(H, lines):
    # x on l means l^T x = 0; with x' = H x, (l^T H^-1) x' = 0: rows l' = l H^-1
    return np.asarray(lines, dtype=float) @ np.linalg.inv(np.asarray(H, dtype=float))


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


def _scale(rng):
    """A scale of either sign, |k| in [0.3, 0.8] or [1.25, 3]: a homogeneous matrix is any
    multiple, and one used as if k were 1 gives another answer on every case."""
    size = rng.uniform(0.3, 0.8) if rng.random() < 0.5 else rng.uniform(1.25, 3.0)
    return float(rng.choice([-1.0, 1.0]) * size)


def _cases_rotation_center(rng):
    """Four rotations about a point, as T(c) R T(-c) times a scale k (the visible tests have
    k = 1 and k = -3).

    The angle stays 20 degrees from a full turn, so that k I - A is well conditioned:
    ||(I - R)^-1|| = 1 / (2 sin(theta / 2)) <= 2.9, and the centre is exact to about 1e-14,
    far inside Allclose's rtol 1e-6.
    """
    cases = []
    for _ in range(4):
        theta = float(rng.uniform(np.radians(20), np.radians(340)))
        c = np.asarray(gen.rounded(rng.uniform(-5, 5, size=2), 2))
        cases.append({"args": [(_scale(rng) * rotate_about_point(theta, c)).tolist()]})
    return cases


def _similarity(rng, s=None):
    theta = float(rng.uniform(-np.pi, np.pi))
    s = float(rng.uniform(0.3, 3.0)) if s is None else s
    H = np.eye(3)
    H[:2, :2] = s * np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
    H[:2, 2] = rng.uniform(-5, 5, size=2)
    return H


def _cases_similarity_from_points(rng):
    """Four pairs of points (p0 and p1 at least 1 apart, q0 and q1 too), so that the scale
    |q1 - q0| / |p1 - p0| lies in [0.1, 14] and the angle is well defined."""
    cases = []
    while len(cases) < 4:
        p = np.round(rng.uniform(-5, 5, size=(2, 2)), 2)
        q = np.round(rng.uniform(-5, 5, size=(2, 2)), 2)
        if min(np.linalg.norm(p[1] - p[0]), np.linalg.norm(q[1] - q[0])) >= 1.0:
            cases.append({"args": [p.tolist(), q.tolist()]})
    return cases


def _cases_is_similarity(rng):
    """Four similarities and four near misses (balanced: guessing scores 0), shuffled.

    The similarities: an isometry (s = 1), two scaled ones with s != 1, and all given as any
    multiple k of the matrix (k < 0 too). The near misses, each what one incomplete test lets
    through: a similarity times a reflection (A^T A = s^2 I, det A < 0), an affine map with
    unequal scales, a similarity with a shear, and a similarity with a last row (a, b, 1),
    |a|, |b| in [0.05, 0.3] (a projectivity whose upper-left block is s R). Each misses by at
    least 0.01 of |H| on the entries is_similarity tests (the translation, up to 5, makes |H|
    larger than the defect's scale).
    """
    yes = [_scale(rng) * _similarity(rng, s) for s in (1.0, None, None, None)]
    reflected = _similarity(rng) @ np.diag([1.0, -1.0, 1.0])
    stretched = _similarity(rng) @ np.diag([1.0, float(rng.uniform(1.5, 2.5)), 1.0])
    sheared = _similarity(rng) @ np.array([[1.0, float(rng.uniform(0.3, 1.0)), 0.0],
                                           [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    tilted = _similarity(rng)
    tilted[2, :2] = rng.choice([-1.0, 1.0], size=2) * rng.uniform(0.05, 0.3, size=2)
    no = [_scale(rng) * H for H in (reflected, stretched, sheared, tilted)]
    mats = yes + no
    return [{"args": [mats[i].tolist()]} for i in rng.permutation(len(mats))]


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

NOTEBOOK.part("ps2_apply_transform", "apply_transform", _cases_apply_transform, Allclose(),
              book="transformations.html#sec-2d-transformations")
NOTEBOOK.part("ps2_rotate_about_point", "rotate_about_point", _cases_rotate_about,
              Projective(),
              book="transformations.html#sec-2d-transformations")
NOTEBOOK.part("ps2_rotation_center", "rotation_center", _cases_rotation_center, Allclose(),
              book="transformations.html#sec-rotation-centre")
NOTEBOOK.part("ps2_similarity_from_points", "similarity_from_two_points",
              _cases_similarity_from_points, Projective(),
              book="transformation_hierarchy.html#sec-hierarchy-classes")
NOTEBOOK.part("ps2_is_similarity", "is_similarity", _cases_is_similarity, Allclose(),
              credit="balanced",
              book="transformation_hierarchy.html#sec-hierarchy-classes")
NOTEBOOK.part("ps2_transform_lines", "transform_lines", _cases_transform_lines,
              Projective(axis=-1),
              book="lines_vanishing.html#lines-of-the-projective-plane")
NOTEBOOK.sympy_part("ps2_vanishing_limit", "limit_image",
                    sp.Matrix([(M[0, 0] * d1 + M[0, 1] * d2) / _den,
                               (M[1, 0] * d1 + M[1, 1] * d2) / _den]),
                    _cases_symbolic, symbolic=RANGES,
                    book="points_at_infinity.html#sec-vanishing-point")
