"""ps1_homogeneous: the maps h and e, projective equality, points at infinity."""

import numpy as np
import projective_camera as pc
import sympy as sp
from projective_camera import from_homogeneous

from .. import generators as gen
from ..compare import Allclose, Projective
from ._notebook import Notebook

NOTEBOOK = Notebook(__name__)
NOTEBOOK.library(pc.to_homogeneous, from_homogeneous, pc.is_at_infinity)


@NOTEBOOK.function
def are_projectively_equal(a, b):
    return pc.projectively_equal(a, b, rtol=1e-6)


@NOTEBOOK.function
def direction_angle(points):
    # [a, b, 0] and [-a, -b, 0] are one point: the angle of a direction is defined mod 180
    points = np.asarray(points, dtype=float)
    return np.degrees(np.arctan2(points[:, 1], points[:, 0])) % 180.0


@NOTEBOOK.function
def euclidean_distance(x, y):
    return np.linalg.norm(from_homogeneous(x) - from_homogeneous(y), axis=-1)


def _finite_rows(rng, m, n):
    """Homogeneous rows with w of either sign, never near 0."""
    X = rng.uniform(-10, 10, size=(m, n))
    X[:, -1] = rng.choice([-1, 1], size=m) * rng.uniform(0.5, 4.0, size=m)
    return X


def _cases_to_homogeneous(rng):
    return [{"args": [gen.rounded(rng.uniform(-10, 10, size=(m, n)))]}
            for m, n in ((3, 2), (4, 3), (1, 2), (5, 3))]


def _cases_from_homogeneous(rng):
    return [{"args": [gen.rounded(_finite_rows(rng, m, n))]}
            for m, n in ((3, 3), (4, 4), (2, 3), (5, 4))]


def _cases_projectively_equal(rng):
    """Four equal and four different pairs (balanced: guessing scores 0), shuffled."""
    cases = []
    for k in range(8):
        n = 3 if k % 2 else 4
        a = np.round(rng.uniform(-5, 5, size=n), 2)
        if k in (6, 7):
            a[-1] = 0.0  # points at infinity
        alpha = float(np.round(rng.choice([-1, 1]) * rng.uniform(0.2, 5.0), 2))
        b = alpha * a
        if k in (1, 3, 7):
            i = int(rng.integers(0, n - 1))
            b[i] += float(np.round(rng.uniform(1.0, 3.0), 2))
        if k == 5:  # the same but for w: one finite, one at infinity
            b[-1] = 0.0 if a[-1] != 0 else 1.0
        cases.append({"args": [gen.rounded(a, 6), gen.rounded(b, 6)]})
    return [cases[i] for i in rng.permutation(len(cases))]


def _cases_is_at_infinity(rng):
    """Half of the rows of every case at infinity, in random places."""
    cases = []
    for m, n in ((8, 3), (10, 4), (8, 3)):  # many rows: a guessed pattern rarely fits
        X = np.round(rng.uniform(-5, 5, size=(m, n)), 2)
        X[:, -1] = np.round(rng.choice([-1, 1], m) * rng.uniform(0.5, 3, m), 2)
        X[rng.permutation(m)[: m // 2], -1] = 0.0
        cases.append({"args": [X.tolist()]})
    return cases


def _cases_direction_angle(rng):
    """Points at infinity [a, b, 0] of every quadrant, scaled by either sign, with b never near 0
    (an angle near 0 is also near 180)."""
    cases = []
    for m in (6, 8, 5):
        angles = rng.uniform(5.0, 175.0, m) * rng.choice([-1, 1], m)
        scale = rng.choice([-1, 1], m) * rng.uniform(0.2, 5.0, m)
        rad = np.radians(angles)
        X = np.column_stack([np.cos(rad) * scale, np.sin(rad) * scale, np.zeros(m)])
        cases.append({"args": [gen.rounded(X, 6)]})
    return cases


def _cases_distance(rng):
    return [{"args": [gen.rounded(_finite_rows(rng, m, 3)) for _ in range(2)]}
            for m in (3, 4, 2)]


M = sp.Matrix(3, 3, sp.symbols("m1:4(1:4)"))
x, y, w = sp.symbols("x y w")


#: The symbols of the sympy part and where their sample points lie (w of either sign).
RANGES = {**{str(s): (-2.0, 2.0) for s in M}, "m31": (0.1, 0.5), "m32": (0.1, 0.5),
          "m33": (1.0, 2.0), "x": (0.0, 2.0), "y": (0.0, 2.0), "w": (0.5, 3.0, True)}


def _cases_symbolic(rng):
    return gen.subs_cases(rng, RANGES)


def _e_symbolic(v):
    return sp.Matrix([v[i] / v[-1] for i in range(len(v) - 1)])


NOTEBOOK.part("ps1_to_homogeneous", "to_homogeneous", _cases_to_homogeneous,
              Projective(axis=-1),
              book="homogeneous_coordinates.html#sec-2d-points")
NOTEBOOK.part("ps1_from_homogeneous", "from_homogeneous", _cases_from_homogeneous, Allclose(),
              book="homogeneous_coordinates.html#sec-2d-points")
NOTEBOOK.part("ps1_projectively_equal", "are_projectively_equal", _cases_projectively_equal,
              Allclose(), credit="balanced",
              book="homogeneous_coordinates.html#sec-projective-equality")
NOTEBOOK.part("ps1_is_at_infinity", "is_at_infinity", _cases_is_at_infinity, Allclose(),
              book="points_at_infinity.html#walking-off-to-infinity")
NOTEBOOK.part("ps1_direction_angle", "direction_angle", _cases_direction_angle,
              Allclose(rtol=0.0, atol=1e-4),
              book="points_at_infinity.html#directions-but-without-sign-or-length")
NOTEBOOK.part("ps1_euclidean_distance", "euclidean_distance", _cases_distance, Allclose(),
              book="homogeneous_coordinates.html#sec-projective-equality")
NOTEBOOK.sympy_part("ps1_scaled_transform", "e_of_scaled",
                    _e_symbolic(M * sp.Matrix([x, y, 1])), _cases_symbolic, symbolic=RANGES,
                    book="transformations.html#sec-scale-invariance")
