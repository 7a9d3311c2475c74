"""derivations.hierarchy: the transformation hierarchy's invariants, lines, conics, homographies.

Each identity must hold and be registered with the book's added chapters; and each one's
classic wrong form (H instead of H^-T, the sign of t n^T / d, a translation in a "rotation"
homography, an affine map that is not a projective one) must fail, so the proofs are about
what they claim.
"""

from __future__ import annotations

import pytest
import sympy as sp
from projective_camera import derivations as d
from projective_camera.derivations import hierarchy as hy
from projective_camera.derivations.core import Identity, general_matrix, vector

NAMES = [ident.name for fn in hy.HIERARCHY for ident in fn()]


@pytest.mark.parametrize("name", NAMES)
def test_hierarchy_identities_are_registered_proofs_that_hold(name):
    ident = d.beyond_identities()[name]
    assert ident.kind == "proof"
    assert ident.note.startswith("Beyond the notes")
    assert ident.holds(), ident.latex()


def _by_name(fn):
    return {ident.name: ident for ident in fn()}


def test_lines_moved_by_H_itself_lose_their_points():
    right = _by_name(hy.lines_and_conics)["b_line_under_homography"]
    H = general_matrix("h", 3, 3)
    x = vector(*sp.symbols("x_1 x_2 x_3"))
    line = vector(*sp.symbols("l_1 l_2 l_3"))
    wrong = Identity("wrong", (H * line).T * (H * x), H.det() * line.T * x, "H l")
    assert right.holds() and not wrong.holds()


def test_conics_moved_by_H_transpose_C_H_are_not_the_image():
    right = _by_name(hy.lines_and_conics)["b_conic_under_homography"]
    H = general_matrix("h", 3, 3)
    x = vector(*sp.symbols("x_1 x_2 x_3"))
    C = sp.Matrix(3, 3, lambda i, j: sp.Symbol(f"c_{min(i, j) + 1}{max(i, j) + 1}"))
    wrong = Identity("wrong", (H * x).T * (H.T * C * H) * (H * x), H.det() ** 2 * x.T * C * x,
                     "H^T C H")
    assert right.holds() and not wrong.holds()


def test_the_plane_homography_with_the_wrong_sign_misses_the_plane():
    right = _by_name(hy.view_homographies)["b_plane_induced_homography"]
    K1, K2 = hy._calibration(""), hy._calibration("'")
    R = general_matrix("r", 3, 3)
    t = vector(*sp.symbols("t_1 t_2 t_3", real=True))
    n1, n2, X1, X2 = sp.symbols("n_1 n_2 X_1 X_2")
    n3, dist = sp.Symbol("n_3", nonzero=True), sp.Symbol("d", nonzero=True)
    point = vector(X1, X2, -(dist + n1 * X1 + n2 * X2) / n3)
    plus = K2 * (R + t * vector(n1, n2, n3).T / dist) * K1.inv()
    wrong = Identity("wrong", (plus * (K1 * point)).applyfunc(sp.cancel), right.rhs, "+ t n^T / d")
    assert right.holds() and not wrong.holds()


def test_the_rotation_homography_needs_one_centre():
    right = _by_name(hy.view_homographies)["b_rotation_homography_any_depth"]
    t = vector(*sp.symbols("t_1 t_2 t_3", real=True))
    K2 = general_matrix("k", 3, 3)
    # with a baseline the second pixel K2 (R X + t) depends on the depth mu: not ~ H xi
    shifted = Identity("wrong", right.lhs + K2 * t, right.rhs, "t != 0", relation="~")
    assert right.holds() and not shifted.holds()


def test_cross_ratio_is_not_kept_by_a_map_that_is_not_projective():
    right = _by_name(hy.invariants)["b_cross_ratio_invariant"]
    a, b, c, w = sp.symbols("a b c d", real=True)
    ratio = hy._cross_ratio
    cubed = Identity("wrong", ratio(a**3, b**3, c**3, w**3), ratio(a, b, c, w), "x -> x^3")
    assert right.holds() and not cubed.holds()
