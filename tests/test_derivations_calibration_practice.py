"""The derivations of "Calibration in practice" and "Graphics conventions" hold and have teeth.

Each identity is a registered proof that holds; for the central ones, the claim with a
classic mistake in it (omega confused with its dual, a non-rotation, the third column of R
kept, depth taken as linear) is shown not to hold, and the symbolic formulas agree with the
library's numbers on a sample camera.
"""

from __future__ import annotations

import numpy as np
import projective_camera as pc
import pytest
import sympy as sp
from projective_camera import derivations as d
from projective_camera.derivations import calibration_practice as cp
from projective_camera.derivations.common import alpha_x, alpha_y, p_x, p_y, skew
from projective_camera.derivations.core import Identity, general_matrix

NAMES = [ident.name for fn in cp.CALIBRATION_PRACTICE for ident in fn()]


def test_every_chapter_identity_is_registered_once():
    assert len(NAMES) == len(set(NAMES)) == 12
    assert set(NAMES) <= d.beyond_identities().keys()


@pytest.mark.parametrize("name", NAMES)
def test_identity_is_a_proof_that_holds(name):
    ident = d.beyond_identities()[name]
    assert ident.kind == "proof" and ident.holds()


def _vanishing_points():
    K, R, P = cp._camera()
    d1, d2 = cp._direction("d"), cp._direction("e")
    return K, R, P[:, :3] * d1, P[:, :3] * d2, d1, d2


def test_orthogonality_fails_with_the_dual_conic():
    # K K^T (omega*) in place of (K K^T)^-1: the angle between directions is lost.
    # One rational sample where they differ disproves it (and costs no simplification).
    K, _, v1, v2, d1, d2 = _vanishing_points()
    wrong = (v1.T * K * K.T * v2 - d1.T * d2)[0]
    sample = {symbol: sp.Rational(index + 2, 3)
              for index, symbol in enumerate(sorted(wrong.free_symbols, key=str))}
    assert wrong.subs(sample) != 0
    right = d.beyond_identities()["b_iac_angle"]
    assert (right.lhs - right.rhs)[0].subs(sample) == 0


def test_dual_conic_depends_on_the_rotation_being_orthogonal():
    # For a general 3x3 matrix in place of R, (K R)(K R)^T is not K K^T.
    K = cp._calibration()
    M = K * general_matrix("r", 3, 3)
    assert not Identity("wrong", M * M.T, K * K.T, "").holds()


def test_zhang_constraints_need_r1_and_r2_not_r1_and_r3():
    # Columns 1 and 3 of K R are orthogonal under B too, but a homography of Z = 0 never
    # shows r3: with t in place of r2 the constraint fails.
    K, R, _ = cp._camera()
    t = sp.Matrix(sp.symbols("t_1 t_2 t_3", real=True))
    B = K.inv().T * K.inv()
    wrong = ((K * R.col(0)).T * B * (K * t)).applyfunc(sp.cancel)
    assert wrong[0] != 0


def test_zhang_constraint_vector_matches_the_library_on_numbers():
    # v_12 . b equals h1^T B h2 for a numeric H and the B of a sample camera.
    H = np.random.default_rng(3).normal(size=(3, 3))
    K = pc.calibration_from_focal_pixels(900.0, 880.0, 300.0, 200.0, s=2.0)
    B = pc.image_of_absolute_conic(K)
    ident = d.beyond_identities()["b_zhang_linear_in_B"]
    values = dict(zip(general_matrix("h", 3, 3), H.ravel(), strict=True))
    entries = (B[0, 0], B[0, 1], B[1, 1], B[0, 2], B[1, 2], B[2, 2])
    values.update(zip(sp.symbols("B_11 B_12 B_22 B_13 B_23 B_33"), entries, strict=True))
    assert np.isclose(float(ident.rhs.subs(values)[0]), H[:, 0] @ B @ H[:, 1])


def test_square_pixel_omega_is_the_library_omega_times_f_squared():
    f, px, py = 850.0, 310.0, 245.0
    K = pc.calibration_from_focal_pixels(f, f, px, py)
    ident = d.beyond_identities()["b_iac_square_pixels"]
    values = {sp.Symbol("f", positive=True): f, p_x: px, p_y: py}
    expected = np.array(ident.rhs.subs(values), dtype=float)
    assert np.allclose(f**2 * pc.image_of_absolute_conic(K), expected)


def test_distortion_offset_matches_the_library():
    K_num = pc.calibration_from_focal_pixels(700.0, 690.0, 320.0, 240.0, s=1.5)
    k = (-0.2, 0.05)
    pixels = np.array([[100.0, 50.0], [600.0, 400.0], [320.0, 10.0]])
    ident = d.beyond_identities()["b_distortion_linear"]
    canonical = pc.canonical_image_coordinates(K_num, pixels)
    for (x, y), pixel, moved in zip(canonical, pixels, pc.distort(K_num, k, pixels),
                                    strict=True):
        values = {sp.Symbol("x", real=True): x, sp.Symbol("y", real=True): y,
                  sp.Symbol("k_1", real=True): k[0], sp.Symbol("k_2", real=True): k[1],
                  alpha_x: K_num[0, 0], alpha_y: K_num[1, 1], skew: K_num[0, 1],
                  p_x: K_num[0, 2], p_y: K_num[1, 2]}
        offset = np.array(ident.rhs.subs(values), dtype=float).ravel()
        assert np.allclose(pixel + offset, moved)


def test_opengl_depth_matches_the_library_and_is_not_linear():
    near, far = 0.5, 20.0
    M = pc.opengl_projection(pc.calibration_from_focal_pixels(500.0, 500.0, 320.0, 240.0),
                             640, 480, near, far)
    ident = d.beyond_identities()["b_opengl_ndc_depth"]
    n, f, z = sp.symbols("n f z", positive=True)
    for depth in (near, 1.0, 7.0, far):
        clip = M @ [0.0, 0.0, -depth, 1.0]
        formula = float(ident.rhs.subs({n: near, f: far, z: depth}))
        assert np.isclose(clip[2] / clip[3], formula)
    linear = -1 + 2 * (z - n) / (f - n)  # the naive guess: metric depth mapped linearly
    assert not Identity("linear", ident.lhs, linear, "").holds()
