"""ps8_two_views: its catalogued mistakes worked by hand, the properties its estimation parts are
graded on, and the instructor's own notebook through nbgrader's release and autograde."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import projective_camera as pc
import pytest
import sympy as sp
from coursecheck import kernel, scoring, selfcheck
from coursecheck.mistakes import MISTAKES
from coursecheck.parts import PARTS, notebook_of
from coursecheck.parts import ps8_two_views as ps8

ASSIGNMENT = "ps8_two_views"
ROOT = Path(__file__).resolve().parents[1]
SOURCE = ROOT / "exercises" / "source" / ASSIGNMENT
NOTEBOOK = notebook_of(ASSIGNMENT)
CATALOGUED = ("F_R_t_order", "F_left_K_not_transposed", "views_swapped", "F_not_rank_2",
              "no_cheirality_test", "omega_dual_confused", "pnp_ignores_K", "blames_normalisation")


def variant(name, function):
    return MISTAKES[name].variants[function]


def reference(function):
    return NOTEBOOK.namespace()[function]


def _rz90():
    return np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])


# -- the mistakes, by hand ----------------------------------------------------------------------

def test_F_R_t_order_multiplies_the_other_way_by_hand():
    # K = I: F = E. t = (1, 0, 0), R = Rz(90): [t]x R = [[0,0,0],[0,0,-1],[0,1,0]] Rz(90)
    # = [[0,0,0],[0,0,-1],[1,0,0]], R [t]x = [[0,0,1],[0,0,0],[0,1,0]]
    K, t = np.eye(3), np.array([1.0, 0.0, 0.0])
    right = reference("fundamental_from_pose")(K, K, _rz90(), t)
    wrong = variant("F_R_t_order", "fundamental_from_pose")(K, K, _rz90(), t)
    assert np.allclose(right, [[0, 0, 0], [0, 0, -1], [1, 0, 0]])
    assert np.allclose(wrong, [[0, 0, 1], [0, 0, 0], [0, 1, 0]])


def test_F_left_K_not_transposed_by_hand():
    # R = I, t = (0, 0, 1): E = [[0,-1,0],[1,0,0],[0,0,0]]; K2 = [[2,0,4],[0,2,0],[0,0,1]] has
    # K2^-1 = [[.5,0,-2],[0,.5,0],[0,0,1]]: K2^-T E's third row is -2 (0,-1,0) + 0 = (0,2,0),
    # K2^-1 E's is E's, 0
    K2 = np.array([[2.0, 0.0, 4.0], [0.0, 2.0, 0.0], [0.0, 0.0, 1.0]])
    args = (np.eye(3), K2, np.eye(3), [0.0, 0.0, 1.0])
    right = reference("fundamental_from_pose")(*args)
    wrong = variant("F_left_K_not_transposed", "fundamental_from_pose")(*args)
    assert np.allclose(right, [[0, -0.5, 0], [0.5, 0, 0], [0, 2, 0]])
    assert np.allclose(wrong, [[0, -0.5, 0], [0.5, 0, 0], [0, 0, 0]])


def test_views_swapped_transposes_F_and_exchanges_the_epipoles():
    rng = np.random.default_rng(1)
    x1, x2 = (np.asarray(a) for a in ps8._pixel_pairs(rng, 12, 0.0))
    F = reference("eight_point")(x1, x2)
    assert pc.projectively_equal(variant("views_swapped", "eight_point")(x1, x2), F.T,
                                 rtol=1e-6)
    e1, e2 = pc.epipoles(F)
    swapped = variant("views_swapped", "epipoles")(F)
    assert pc.projectively_equal(swapped[0], e2, rtol=1e-6)
    assert pc.projectively_equal(swapped[1], e1, rtol=1e-6)


def test_F_left_K_not_transposed_in_the_rig_keeps_the_principal_point():
    # the rig's right answer is b (y2 - y1) / f; with K^-1 on the left the principal point stays
    f, b, p_x = sp.symbols("f b", positive=True) + (sp.Symbol("p_x", real=True),)
    y1, y2 = sp.symbols("y1 y2", real=True)
    assert sp.simplify(PARTS["ps8_epipolar_symbolic"].reference[0] - b * (y2 - y1) / f) == 0
    wrong = variant("F_left_K_not_transposed", "epipolar_constraint")()[0]
    assert sp.simplify(wrong - b * (y2 - y1) / f) != 0 and wrong.has(p_x)


def test_F_not_rank_2_keeps_the_smallest_singular_value():
    F = np.diag([3.0, 2.0, 1.0])
    assert np.allclose(reference("enforce_rank_2")(F), np.diag([3.0, 2.0, 0.0]))
    assert np.allclose(variant("F_not_rank_2", "enforce_rank_2")(F), F)


def test_no_cheirality_test_returns_a_pose_that_sees_the_points_behind():
    case = scoring.cases_for("ps8_pose_from_essential", 3)[0]
    args = [np.asarray(a) for a in case["args"]]
    wrong = variant("no_cheirality_test", "pose_from_essential")(*args)
    E = args[0]
    assert pc.projectively_equal(np.cross(np.eye(3), wrong[:, 3]) @ wrong[:, :3],
                                 np.linalg.svd(E)[0] @ np.diag([1, 1, 0]) @ np.linalg.svd(E)[2],
                                 rtol=1e-6)           # one of E's four poses...
    q1, q2 = (np.linalg.solve(K, ps8._h(x).T).T for K, x in ((args[1], args[3]),
                                                             (args[2], args[4])))
    d1, d2 = ps8._depths(wrong[:, :3], wrong[:, 3], q1, q2)
    assert not np.any((d1 > 0) & (d2 > 0))             # ...that sees no point in front


def test_omega_dual_confused_by_hand():
    K = np.diag([2.0, 4.0, 1.0])
    assert pc.projectively_equal(reference("absolute_conic")(K), np.diag([1 / 4, 1 / 16, 1.0]))
    assert np.allclose(variant("omega_dual_confused", "absolute_conic")(K), np.diag([4, 16, 1]))
    # K from the vanishing points of a rotation's axes: taking omega for K K^T gives the
    # Cholesky factor of omega ~ K^-T K^-1, whose diagonal is about 1 / f, not f
    f = 800.0
    K = np.diag([f, f, 1.0]) + np.array([[0, 0, 320.0], [0, 0, 240.0], [0, 0, 0]])
    R = pc.rotation_about_axis([1.0, 2.0, 3.0], 0.7)
    v = [(p[:2] / p[2]) for p in (K @ R).T]
    assert np.allclose(reference("calibration_from_vanishing")(*v), K)
    wrong = variant("omega_dual_confused", "calibration_from_vanishing")(*v)
    assert wrong[0, 0] < 1.0


def test_pnp_ignores_K_is_far_off():
    case = scoring.cases_for("ps8_pnp", 5)[0]
    K, X, x = (np.asarray(a) for a in case["args"])
    wrong = variant("pnp_ignores_K", "pnp_pose")(K, X, x)
    errors = np.abs(ps8._pose_residuals(wrong[:, :3], wrong[:, 3], K, X, x))
    assert np.median(errors) > 50.0                     # pixels


def test_blames_normalisation_is_another_cause():
    assert variant("blames_normalisation", "diagnosis")() == sp.Symbol("normalisation")
    assert PARTS["ps8_diagnosis"].reference == sp.Symbol("coplanar")


@pytest.mark.parametrize("name", CATALOGUED)
def test_each_mistake_loses_points_and_is_named_by_grader_and_self_check(name):
    data = json.loads((SOURCE / "selfcheck.json").read_text("utf-8"))
    parts = [pid for pid in data["parts"] if name in PARTS[pid].mistakes]
    assert parts, name
    named_publicly = []
    for pid in parts:
        wrong = PARTS[pid].mistakes[name]
        cases = scoring.cases_for(pid, 11)
        result = scoring.score_cases(pid, cases, kernel.evaluate(wrong, cases))
        assert result.fraction < 1.0 and name in result.mistakes, (pid, result)
        found = selfcheck.verdict(pid, wrong, data)
        if found.status != selfcheck.PASS and f"({name})" in found.message:
            named_publicly.append(pid)
    # F_not_rank_2 passes the eight-point's noiseless public scenes (exact pixels give a
    # singular least-squares F anyway): its own part, enforce_rank_2, names it
    assert named_publicly, (name, parts)


# -- the properties -----------------------------------------------------------------------------

def _eight_point_case(seed=4):
    case = scoring.cases_for("ps8_eight_point", seed)[0]
    return case, *(np.asarray(a) for a in case["args"])


def test_eight_point_accepts_any_scale_and_sign_and_rejects_a_full_rank_least_squares_F():
    compare = PARTS["ps8_eight_point"].compare
    case, x1, x2 = _eight_point_case()
    F = pc.eight_point(x1, x2)
    assert compare.accepts(-250.0 * F, None, case)
    full = variant("F_not_rank_2", "enforce_rank_2")
    full_rank = NOTEBOOK.namespace({"enforce_rank_2": full})["eight_point"](x1, x2)
    r_full = ps8.sampson_residuals(full_rank, x1, x2)
    r_rank_2 = ps8.sampson_residuals(F, x1, x2)
    assert r_full @ r_full < 2 * (r_rank_2 @ r_rank_2)  # it fits the data as well...
    assert not compare.accepts(full_rank, None, case)   # ...but is not a fundamental matrix


def test_eight_point_rejects_the_transpose_and_another_scenes_F():
    compare = PARTS["ps8_eight_point"].compare
    case, x1, x2 = _eight_point_case()
    other, y1, y2 = _eight_point_case(seed=5)
    assert not compare.accepts(pc.eight_point(x1, x2).T, None, case)
    assert not compare.accepts(pc.eight_point(y1, y2), None, case)


def test_the_true_F_passes_the_eight_point_bound():
    rng = np.random.default_rng(20)
    compare = PARTS["ps8_eight_point"].compare
    for _ in range(5):
        cams, X, R, t = ps8._scene(rng, ps8.EIGHT_POINT_PAIRS)
        x1, x2 = (ps8._noisy(pc.project(pc.projection_matrix(*cam), X), rng, ps8.NOISE)
                  for cam in cams)
        case = {"args": [x1.tolist(), x2.tolist()]}
        assert compare.accepts(pc.fundamental_matrix(cams[0][0], cams[1][0], R, t), None, case)


def test_pose_from_E_accepts_any_positive_length_of_t_and_only_the_cheiral_pose():
    compare = PARTS["ps8_pose_from_essential"].compare
    case = scoring.cases_for("ps8_pose_from_essential", 2)[0]
    args = [np.asarray(a) for a in case["args"]]
    pose = np.column_stack(pc.pose_from_essential(*args))
    assert compare.accepts(pose * [1, 1, 1, 3.5], None, case)
    poses = pc.essential_poses(args[0])
    others = [np.column_stack(p) for p in poses if not np.allclose(np.column_stack(p), pose)]
    assert len(others) == 3 and not any(compare.accepts(p, None, case) for p in others)
    assert not compare.accepts(pose * [1, 1, 1, -1], None, case)


def _linear_pnp(K, X, x):
    """The DLT on canonical coordinates and the closest rotation, without the refinement."""
    q = np.linalg.solve(K, ps8._h(x).T).T
    Xh, zero = ps8._h(X), np.zeros((len(X), 4))
    A = np.vstack([np.hstack([Xh, zero, -(q[:, :1] / q[:, 2:]) * Xh]),
                   np.hstack([zero, Xh, -(q[:, 1:2] / q[:, 2:]) * Xh])])
    M = np.linalg.svd(A)[2][-1].reshape(3, 4)
    M = M if np.mean(Xh @ M[2]) > 0 else -M
    U, s, Vt = np.linalg.svd(M[:, :3])
    return np.column_stack([U @ Vt, M[:, 3] / s.mean()])


def test_pnp_accepts_the_true_pose_and_rejects_a_matrix_that_is_not_a_rotation():
    compare = PARTS["ps8_pnp"].compare
    rng = np.random.default_rng(21)
    for _ in range(4):
        K = pc.calibration_matrix(1.0, 900.0, 880.0, 320.0, 240.0, 0.5)
        C = np.array([5.0, 1.0, 2.0])
        R = ps8.look_at(rng, C, np.zeros(3))
        X = rng.uniform(-1.0, 1.0, (ps8.PNP_POINTS, 3))
        x = pc.project(pc.projection_matrix(K, R, C), X) + rng.normal(0.0, ps8.NOISE, (12, 2))
        case = {"args": [K.tolist(), X.tolist(), x.tolist()]}
        assert compare.accepts(np.column_stack([R, -R @ C]), None, case)
        assert not compare.accepts(np.column_stack([1.01 * R, -R @ C]), None, case)


def test_pnp_without_the_refinement_loses_points_on_every_seed():
    for seed in range(5):
        cases = scoring.cases_for("ps8_pnp", seed)
        answers = kernel.evaluate(_linear_pnp, cases)
        assert scoring.score_cases("ps8_pnp", cases, answers).fraction < 1.0, seed


# -- the release and nbgrader's autograde of the instructor's notebook ---------------------------

def test_the_release_and_the_instructors_solution_scores_full_marks(tmp_path, tool_env):
    from nbgrader.api import Gradebook

    course = tmp_path / "course"
    course.mkdir()
    shutil.copy(ROOT / "exercises" / "nbgrader_config.py", course)
    shutil.copytree(SOURCE, course / "source" / ASSIGNMENT)
    nbgrader = str(Path(sys.executable).parent / "nbgrader")

    def run(*args):
        proc = subprocess.run([nbgrader, *args], cwd=course, env=dict(tool_env),
                              capture_output=True, text=True, timeout=900)
        assert proc.returncode == 0, proc.stdout + proc.stderr
        return proc.stdout + proc.stderr

    run("generate_assignment", ASSIGNMENT, "--force")
    released = course / "release" / ASSIGNMENT
    assert {"selfcheck.py", "selfcheck.json", f"{ASSIGNMENT}.ipynb"} <= {
        p.name for p in released.iterdir()}
    assert "BEGIN HIDDEN TESTS" not in (released / f"{ASSIGNMENT}.ipynb").read_text("utf-8")
    submitted = course / "submitted" / "instructor" / ASSIGNMENT
    shutil.copytree(released, submitted)
    shutil.copy(SOURCE / f"{ASSIGNMENT}.ipynb", submitted)
    run("autograde", ASSIGNMENT, "--create", "--force")
    with Gradebook(f"sqlite:///{course / 'gradebook.db'}") as gb:
        (sub,) = gb.assignment_submissions(ASSIGNMENT)
        grades = {g.name: (g.score, g.max_score) for nb in sub.notebooks for g in nb.grades
                  if g.cell_type == "code"}
    assert set(grades) == {pid for pid in PARTS if pid.startswith("ps8_")}
    assert all(score == maximum for score, maximum in grades.values()), grades
