"""The deeper parts of ps1-ps5: their mistakes on values worked by hand, the traps their hidden
cases hold, and the claims of the written answers' model solutions, checked in code."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import projective_camera as pc
import pytest
from coursecheck import kernel, scoring
from coursecheck.mistakes import MISTAKES
from coursecheck.parts import PARTS, notebook_of

ROOT = Path(__file__).resolve().parents[1]
NEW_PARTS = ("ps1_direction_angle", "ps2_transform_lines", "ps3_rotation_about_axis",
             "ps3_opengl_view", "ps4_vanishing_line", "ps4_is_degenerate", "ps5_behind_camera")


def _reference(assignment: str, function: str):
    return notebook_of(assignment).namespace()[function]


def _variant(mistake: str, function: str):
    return MISTAKES[mistake].variants[function]


def test_every_new_part_has_named_mistakes_and_public_cases():
    from coursecheck.public import EDGE_CASES, public_cases

    for pid in NEW_PARTS:
        assert PARTS[pid].mistakes, pid
        assert EDGE_CASES[pid] and len(public_cases(pid)) > len(EDGE_CASES[pid]), pid


def test_direction_has_no_sign():
    angle = _reference("ps1_homogeneous", "direction_angle")
    signed = _variant("signed_direction", "direction_angle")
    rows = np.array([[1.0, 1.0, 0.0], [-1.0, -1.0, 0.0], [-1.0, 0.0, 0.0]])
    np.testing.assert_allclose(angle(rows), [45.0, 45.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(signed(rows), [45.0, 225.0, 180.0], atol=1e-12)


def test_a_line_moves_by_the_inverse_transpose():
    move = _reference("ps2_transformations", "transform_lines")
    H = pc.translation_matrix([2.0, 0.0])                 # x -> x + 2
    line = np.array([[1.0, 0.0, -1.0]])                  # x = 1
    assert pc.projectively_equal(move(H, line)[0], [1.0, 0.0, -3.0])      # x = 3
    assert pc.projectively_equal(_variant("line_like_point", "transform_lines")(H, line)[0],
                                 [1.0, 0.0, 1.0])        # x = -1: moved the wrong way
    assert pc.projectively_equal(    # 3x - 1 = 0: x = 1/3
        _variant("line_inverse_not_transposed", "transform_lines")(H, line)[0], [3.0, 0.0, -1.0])


def test_rodrigues_needs_a_unit_axis():
    rotate = _reference("ps3_rotations_extrinsics", "rotation_about_axis")
    np.testing.assert_allclose(rotate([0.0, 0.0, 2.0], np.pi / 2), pc.rotation_z(np.pi / 2),
                               atol=1e-12)
    long_axis = _variant("axis_not_normalised", "rotation_about_axis")([0.0, 0.0, 2.0], np.pi / 2)
    # I + 2 K + 4 K^2 with K = [e3]x: not a rotation at all
    np.testing.assert_allclose(long_axis, [[-3.0, -2.0, 0.0], [2.0, -3.0, 0.0], [0.0, 0.0, 1.0]],
                               atol=1e-12)
    np.testing.assert_allclose(
        _variant("clockwise", "rotation_about_axis")([1.0, 0.0, 0.0], 0.3), pc.rotation_x(-0.3),
        atol=1e-12)


def test_opengl_flip_goes_on_the_left():
    view = _reference("ps3_rotations_extrinsics", "opengl_view_matrix")
    R, C = pc.rotation_z(np.pi / 2), np.array([1.0, 2.0, 3.0])
    X = np.array([1.0, 2.0, 5.0, 1.0])                   # 2 in front of the camera
    np.testing.assert_allclose(view(R, C) @ X, [0.0, 0.0, -2.0, 1.0], atol=1e-12)
    right = _variant("flip_on_the_right", "opengl_view_matrix")(R, C) @ X
    assert not np.allclose(right, [0.0, 0.0, -2.0, 1.0])
    y_only = _variant("flip_y_only", "opengl_view_matrix")(R, C)
    assert np.isclose(np.linalg.det(y_only[:3, :3]), -1.0)


def test_vanishing_line_contains_the_vanishing_points_of_the_plane():
    line = _reference("ps4_projection_matrix", "vanishing_line")
    rng = np.random.default_rng(3)
    K = pc.calibration_from_focal_pixels(700.0, 720.0, 320.0, 240.0)
    P = -0.02 * pc.projection_matrix(K, pc.rotation_x(0.3), [1.0, -1.5, 2.0])
    n = np.array([0.0, 1.0, 0.2])
    for d in np.cross(n, rng.normal(size=(5, 3))):       # directions inside the plane
        assert abs(line(P, n) @ (P @ np.append(d, 0.0))) < 1e-9 * np.linalg.norm(line(P, n)) \
            * np.linalg.norm(P @ np.append(d, 0.0))
    # the normal's own vanishing point lies off that line
    wrong = _variant("normal_as_direction", "vanishing_line")(P, n)
    assert not pc.projectively_equal(wrong, line(P, n))


def test_an_affine_camera_is_not_degenerate():
    degenerate = _reference("ps4_projection_matrix", "is_degenerate")
    affine = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
    rank_2 = np.array([[1.0, 0.0, 0.0, 2.0], [0.0, 1.0, 0.0, 1.0], [1.0, 1.0, 0.0, 3.0]])
    assert not degenerate(affine) and degenerate(rank_2)
    det_rule = _variant("det_M_zero", "is_degenerate")
    assert det_rule(affine) and det_rule(rank_2)


def test_the_sign_of_w_alone_flips_with_P():
    behind = _reference("ps5_camera", "behind_camera")
    naive = _variant("naive_w_sign", "behind_camera")
    P = -np.hstack([np.eye(3), np.zeros((3, 1))])       # [I | 0] times -1: looks along +Z
    X = np.array([[0.0, 0.0, 5.0], [0.0, 0.0, -5.0]])
    np.testing.assert_array_equal(behind(P, X), [False, True])
    np.testing.assert_array_equal(naive(P, X), [True, False])


@pytest.mark.parametrize("seed", range(3))
def test_behind_camera_cases_separate_the_naive_rule(seed):
    """Half the cameras come with a negative scale, where the naive rule is wrong on every
    point; every case has points on both sides."""
    pid = "ps5_behind_camera"
    cases = scoring.cases_for(pid, seed)
    signs = [np.sign(np.linalg.det(np.array(c["args"][0])[:, :3])) for c in cases]
    assert sorted(signs) == [-1.0, -1.0, 1.0, 1.0]
    for c in cases:
        flags = PARTS[pid].reference(*map(np.asarray, c["args"]))
        assert 0 < flags.sum() < len(flags)
    naive = scoring.score_cases(pid, cases, kernel.evaluate(
        _variant("naive_w_sign", "behind_camera"), cases))
    assert naive.fraction == 0.5 and naive.mistakes == ["naive_w_sign"]


def test_degenerate_cases_hold_affine_cameras():
    cases = scoring.cases_for("ps4_is_degenerate", 4)
    mats = [np.array(c["args"][0]) for c in cases]
    affine = [M for M in mats if abs(np.linalg.det(M[:, :3])) < 1e-9
              and np.linalg.matrix_rank(M) == 3]
    assert len(affine) == 2


# --------------------------------------------------------------------------------------------
# the written answers' model solutions
# --------------------------------------------------------------------------------------------


def test_ps2_model_answer_line_at_infinity():
    H = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 1.0, 1.0]])
    image = _reference("ps2_transformations", "transform_lines")(H, [[0.0, 0.0, 1.0]])[0]
    assert pc.projectively_equal(image, [0.0, -1.0, 1.0])            # the line y = 1
    assert np.isclose((H @ [3.0, -1.0, 1.0])[2], 0.0)                # y = -1 goes to infinity
    affine = pc.compose(pc.translation_matrix([2.0, -1.0]), pc.rotation_matrix_2d(0.4))
    assert pc.projectively_equal(
        _reference("ps2_transformations", "transform_lines")(affine, [[0.0, 0.0, 1.0]])[0],
        [0.0, 0.0, 1.0])


def test_ps3_model_answer_mirror():
    P = np.diag([1.0, 1.0, -1.0]) @ np.hstack([np.eye(3), np.zeros((3, 1))])
    K, R, C = pc.decompose_projection(P)
    np.testing.assert_allclose(K, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(R, np.diag([-1.0, -1.0, 1.0]), atol=1e-12)
    np.testing.assert_allclose(C, 0.0, atol=1e-12)
    X = np.array([[0.0, 0.0, -5.0]])
    assert np.isclose(pc.point_depth(P, X)[0], -5.0)
    assert np.isclose((np.diag([1.0, 1.0, -1.0]) @ X[0])[2], 5.0)    # in front of the mirror
    # the recovered camera gives every point the same pixel
    Y = np.array([[1.0, 2.0, -4.0], [0.5, -1.0, 3.0]])
    np.testing.assert_allclose(pc.project(P, Y), pc.project(pc.projection_matrix(K, R, C), Y))


def test_ps4_model_answer_affine_camera():
    P = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
    assert pc.projectively_equal(pc.camera_center_homogeneous(P), [0.0, 0.0, 1.0, 0.0])
    lam = np.linspace(-3.0, 3.0, 7)[:, None]
    first = pc.project(P, np.zeros(3) + lam * [0.0, 1.0, 1.0])
    second = pc.project(P, np.array([1.0, 0.0, 0.0]) + lam * [0.0, 1.0, 1.0])
    np.testing.assert_allclose(first[:, 0], 0.0)
    np.testing.assert_allclose(second[:, 0], 1.0)
    np.testing.assert_allclose(P @ [0.0, 1.0, 1.0, 0.0], [0.0, 1.0, 0.0])


def test_ps5_model_answer_depth_sign():
    P = -np.hstack([np.eye(3), np.zeros((3, 1))])
    X = np.array([[0.0, 0.0, 5.0]])
    assert (P @ [0.0, 0.0, 5.0, 1.0])[2] == -5.0 and pc.point_depth(P, X)[0] > 0
    affine = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
    assert np.linalg.det(affine[:, :3]) == 0.0


def test_written_answers_have_mark_schemes_and_the_ps1_erratum_holds():
    for path in sorted((ROOT / "exercises" / "authoring").glob("ps[1-5]_*.md")):
        text = path.read_text(encoding="utf-8")
        cells = re.split(r"^\+\+\+", text, flags=re.M)
        answers = [c for c in cells if '"solution": true' in c.split("\n", 1)[0]]
        assert answers, path.name
        for cell in answers:
            assert "=== BEGIN MARK SCHEME ===" in cell and "=== END MARK SCHEME ===" in cell
        assert "**What you practise, and how long it takes**" in text, path.name
    ps1 = (ROOT / "exercises" / "authoring" / "ps1_homogeneous.md").read_text()
    assert "point at infinity in the\ndirection $[a, b]^T$" not in ps1
    ps3 = (ROOT / "exercises" / "authoring" / "ps3_rotations_extrinsics.md").read_text()
    assert "could not return a proper rotation" not in ps3
