"""The convention mistakes of ps1, ps3, ps6, ps7 and ps8 (mistakes/conventions.py and
mistakes/estimation_conventions.py, issue 21 item 6): each on a value worked by hand next to
the notebook's answer, and each named where a student meets it: in the self-check before
hand-in (the shipped public data) and in the graded feedback on hidden cases.

``tests/test_mistakes.py`` checks every variant's signature and that it is a solution cell;
``tests/test_exercises_alternatives.py`` scores every mistake on 20 seeds.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import projective_camera as pc
import pytest
import sympy as sp
from coursecheck import kernel, scoring, selfcheck
from coursecheck.mistakes import MISTAKES, conventions, estimation_conventions
from coursecheck.parts import PARTS, notebook_of

SOURCE = Path(__file__).resolve().parents[1] / "exercises" / "source"
SETS = ("ps1_", "ps3_", "ps6_", "ps7_", "ps8_")

#: Every variant the two modules define, as (mistake, notebook function).
NEW_VARIANTS = sorted(
    (m.name, f)
    for module in (conventions, estimation_conventions)
    for m in vars(module).values()
    if isinstance(m, type(MISTAKES["plus_RC"]))
    for f, v in m.variants.items()
    if v.__module__ == module.__name__
)
#: (mistake, part) for every part of the five sets such a variant reaches.
NAMED_IN = sorted(
    {
        (name, pid)
        for name, function in NEW_VARIANTS
        for pid, part in PARTS.items()
        if pid.startswith(SETS) and function in part.uses and name in part.mistakes
    }
)
#: Seeds of the hidden cases here: one, since tests/test_exercises_alternatives.py scores every
#: mistake on 20 (ps7's and ps8's property checks make each seed cost seconds).
SEEDS = (0,)


def wrong(name, function):
    return MISTAKES[name].variants[function]


def right(assignment, function):
    return notebook_of(assignment).namespace()[function]


def data_of(assignment: str) -> dict:
    return json.loads((SOURCE / assignment / "selfcheck.json").read_text(encoding="utf-8"))


def test_at_least_fifteen_new_mistakes_reach_the_five_sets():
    new = {name for name, _ in NEW_VARIANTS} - set(
        # existing mistakes that gained a variant in these modules
        ("exact_comparison", "drop_w_without_dividing", "not_normalised", "views_swapped")
    )
    assert len(new) >= 15
    assert new <= {name for name, _ in NAMED_IN}


@pytest.mark.parametrize("name, pid", NAMED_IN)
def test_named_in_the_self_check_and_in_the_feedback(name, pid):
    part = PARTS[pid]
    data = data_of(part.assignment)
    assert any(name in case["mistakes"] for case in data["parts"][pid]["cases"]), (
        "the shipped selfcheck.json is stale: python exercises/build_source.py"
    )
    with pytest.raises(selfcheck.SelfCheckFailed) as info:
        selfcheck.self_check(pid, part.mistakes[name], data)
    flat = " ".join(str(info.value).split())
    assert f"({name})" in flat and MISTAKES[name].description.rstrip(".") in flat
    _named_in_the_feedback(name, pid)


def _named_in_the_feedback(name, pid):
    part = PARTS[pid]
    for seed in SEEDS:
        cases = scoring.cases_for(pid, seed)
        result = scoring.score_cases(pid, cases, kernel.evaluate(part.mistakes[name], cases))
        assert result.fraction < 1.0, (name, pid, seed)
        assert name in result.mistakes, (name, pid, seed, result.mistakes)
        feedback = " ".join(scoring.format_feedback(result).split())
        assert MISTAKES[name].description.rstrip(".") in feedback


# -- ps1 ---------------------------------------------------------------------------------------


def test_w_first():
    np.testing.assert_array_equal(
        wrong("w_first", "to_homogeneous")([[2.0, 3.0]]), [[1.0, 2.0, 3.0]]
    )
    # [2, 4, 6] is (1/3, 2/3) with w last; read with w first it is (2, 3)
    np.testing.assert_allclose(pc.from_homogeneous([[2.0, 4.0, 6.0]]), [[1 / 3, 2 / 3]])
    np.testing.assert_array_equal(
        wrong("w_first", "from_homogeneous")([[2.0, 4.0, 6.0]]), [[2.0, 3.0]]
    )


def test_direction_angle_conventions():
    points = np.array([[-1.0, 1.0, 0.0], [2.0, 2.0, 0.0]])  # 135 and 45 degrees
    np.testing.assert_allclose(right("ps1_homogeneous", "direction_angle")(points), [135, 45])
    np.testing.assert_allclose(wrong("arctan_of_ratio", "direction_angle")(points), [-45, 45])
    np.testing.assert_allclose(
        wrong("degrees_radians_mixed", "direction_angle")(points), [3 * np.pi / 4, np.pi / 4]
    )


def test_distance_mistakes():
    # the 3-4-5 triangle of the visible test, at two scales
    x, y = np.array([[0.0, 0.0, 2.0]]), np.array([[-3.0, -4.0, -1.0]])
    np.testing.assert_allclose(right("ps1_homogeneous", "euclidean_distance")(x, y), [5.0])
    np.testing.assert_allclose(
        wrong("squared_euclidean_distance", "euclidean_distance")(x, y), [25.0]
    )
    np.testing.assert_allclose(
        wrong("homogeneous_difference", "euclidean_distance")(x, y), [np.sqrt(9 + 16 + 9)]
    )


def test_e_divided_by_w():
    M = sp.Matrix(3, 3, sp.symbols("m1:4(1:4)"))
    at = dict(zip(M, [1, 0, 0, 0, 1, 0, 0, 0, 2], strict=True))  # M = diag(1, 1, 2)
    x, y = sp.symbols("x y")
    got = wrong("e_divided_by_w", "e_of_scaled")().subs(at)
    assert sp.simplify(got - sp.Matrix([x, y])) == sp.zeros(2, 1)  # the right e is (x/2, y/2)
    assert sp.simplify(
        PARTS["ps1_scaled_transform"].reference.subs(at) - sp.Matrix([x / 2, y / 2])
    ) == sp.zeros(2, 1)


# -- ps3 ---------------------------------------------------------------------------------------


def test_degrees_for_radians_in_rotations():
    quarter = pc.rotation_z(np.pi / 2)
    # the variant reads theta in degrees: 90 makes the quarter turn that pi / 2 should
    np.testing.assert_allclose(
        wrong("degrees_radians_mixed", "rotation_z")(90.0), quarter, atol=1e-15
    )
    assert not np.allclose(wrong("degrees_radians_mixed", "rotation_z")(np.pi / 2), quarter)
    np.testing.assert_allclose(
        wrong("degrees_radians_mixed", "rotation_about_axis")([0.0, 0.0, 2.0], 90.0),
        quarter,
        atol=1e-15,
    )


def test_exact_comparison_rejects_a_rotation():
    R = pc.rotation_z(0.3) @ pc.rotation_x(0.7)
    assert right("ps3_rotations_extrinsics", "is_rotation")(R)
    assert not np.array_equal(R.T @ R, np.eye(3))  # rounding: R^T R is I only to 1e-16
    assert not wrong("exact_comparison", "is_rotation")(R)
    assert wrong("exact_comparison", "is_rotation")(np.eye(3))


def test_extrinsics_and_their_inverse():
    R = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # 90 degrees about z
    C = np.array([1.0, 0.0, 0.0])
    E = right("ps3_rotations_extrinsics", "world_to_camera")(R, C)
    G = right("ps3_rotations_extrinsics", "camera_to_world")(R, C)
    np.testing.assert_allclose(E @ G, np.eye(4), atol=1e-15)
    confused = MISTAKES["extrinsics_inverse_confused"].variants
    np.testing.assert_allclose(confused["world_to_camera"](R, C), G, atol=1e-15)
    np.testing.assert_allclose(confused["camera_to_world"](R, C), E, atol=1e-15)
    # [R^T, -R^T t] with t = C: -R^T C = (0, 1, 0), where the camera's centre C belongs
    got = wrong("inverse_of_wrong_translation", "camera_to_world")(R, C)
    np.testing.assert_allclose(got[:3, :3], R.T)
    np.testing.assert_allclose(got[:3, 3], [0.0, 1.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(G[:3, 3], C, atol=1e-15)


def test_inverse_of_wrong_translation_in_symbols():
    theta = sp.Symbol("theta", real=True)
    t = sp.symbols("t1:4", real=True)
    got = wrong("inverse_of_wrong_translation", "G_inverse")().subs(theta, 0)
    assert list(got[:3, 3]) == [-t[0], -t[1], -t[2]]  # G^-1's last column is +t


def test_flip_z_only_is_a_reflection():
    got = wrong("flip_z_only", "opengl_view_matrix")(np.eye(3), np.zeros(3))
    np.testing.assert_array_equal(got, np.diag([1.0, 1.0, -1.0, 1.0]))
    assert np.linalg.det(got) < 0
    np.testing.assert_array_equal(
        right("ps3_rotations_extrinsics", "opengl_view_matrix")(np.eye(3), np.zeros(3)),
        np.diag([1.0, -1.0, -1.0, 1.0]),
    )


# -- ps6 ---------------------------------------------------------------------------------------


def test_relative_pose_mistakes_map_camera_1_to_camera_2_wrong():
    R1, C1 = pc.rotation_z(0.4) @ pc.rotation_x(0.3), np.array([1.0, 2.0, 0.5])
    R2, C2 = pc.rotation_y(-0.6), np.array([-1.0, 0.0, 2.0])
    X = np.array([0.3, -0.2, 7.0])
    x1, x2 = R1 @ (X - C1), R2 @ (X - C2)  # the point in either camera's coordinates
    G = pc.relative_pose(R1, C1, R2, C2)
    np.testing.assert_allclose(G[:3, :3] @ x1 + G[:3, 3], x2, atol=1e-12)
    for name in (
        "relative_rotation_order",
        "relative_rotation_not_transposed",
        "translations_subtracted",
    ):
        H = wrong(name, "relative_pose")(R1, C1, R2, C2)
        assert not np.allclose(H[:3, :3] @ x1 + H[:3, 3], x2, atol=1e-6), name
    np.testing.assert_allclose(
        wrong("relative_rotation_order", "relative_pose")(R1, C1, R2, C2)[:3, :3], R1.T @ R2
    )
    np.testing.assert_allclose(
        wrong("relative_rotation_not_transposed", "relative_pose")(R1, C1, R2, C2)[:3, :3], R2 @ R1
    )
    np.testing.assert_allclose(
        wrong("translations_subtracted", "relative_pose")(R1, C1, R2, C2)[:3, 3], R1 @ C1 - R2 @ C2
    )


def test_homography_product_order():
    K, R = np.diag([2.0, 2.0, 1.0]), pc.rotation_x(0.3)  # K and R do not commute
    P1 = pc.projection_matrix(K, np.eye(3), np.zeros(3))
    P2 = pc.projection_matrix(K, R, np.zeros(3))
    # M1^-1 M2 = K^-1 K R = R, where H = K R K^-1
    np.testing.assert_allclose(
        wrong("homography_product_order", "rotation_homography")(P1, P2), R, atol=1e-15
    )
    assert not np.allclose(right("ps6_two_cameras", "rotation_homography")(P1, P2), R)
    symbolic = wrong("homography_product_order", "H_rotation")()
    assert sp.simplify(symbolic - PARTS["ps6_homography_symbolic"].reference) != sp.zeros(3, 3)


def test_rays_not_unit_and_the_unit_midpoint_formula():
    K = np.diag([100.0, 100.0, 1.0])
    np.testing.assert_allclose(
        wrong("direction_not_unit", "ray_directions")(K, np.eye(3), [[100.0, 0.0]]),
        [[1.0, 0.0, 1.0]],
    )
    np.testing.assert_allclose(
        right("ps6_two_cameras", "ray_directions")(K, np.eye(3), np.array([[100.0, 0.0]])),
        [[2**-0.5, 0.0, 2**-0.5]],
    )
    # the x axis and the line z = 2 along y (direction of length 2): closest points (0, 0, 0)
    # and (0, 0, 2); the unit formula walks 6 along d2 instead of 1.5, to (0, 12, 2)
    args = ([5.0, 0.0, 0.0], [[1.0, 0.0, 0.0]], [0.0, -3.0, 2.0], [[0.0, 2.0, 0.0]])
    np.testing.assert_allclose(pc.ray_midpoint(*args), [[0.0, 0.0, 1.0]], atol=1e-12)
    np.testing.assert_allclose(
        wrong("directions_assumed_unit", "ray_midpoint")(*args), [[0.0, 4.5, 1.0]], atol=1e-12
    )


def test_a_column_of_Vt_is_no_null_vector():
    A = np.array([[1.0, 2.0, 0.0], [0.0, 1.0, 3.0]])  # null vector (6, -3, 1)
    Vt = np.linalg.svd(A)[2]
    np.testing.assert_allclose(A @ Vt[-1], 0.0, atol=1e-12)
    assert np.linalg.norm(A @ Vt[:, -1]) > 0.05
    # triangulation of an exact point: the row of V^T gives it back, the column does not
    P1 = pc.projection_matrix(np.eye(3), np.eye(3), np.zeros(3))
    P2 = pc.projection_matrix(np.eye(3), pc.rotation_y(0.2), [1.0, 0.0, 0.0])
    X = np.array([[0.3, -0.4, 5.0]])
    x1, x2 = pc.project(P1, X), pc.project(P2, X)
    np.testing.assert_allclose(pc.triangulate(P1, P2, x1, x2), X, atol=1e-9)
    assert not np.allclose(
        wrong("svd_vectors_transposed", "triangulate")(P1, P2, x1, x2), X, atol=1e-3
    )


def test_ray_angle_in_degrees():
    K = np.diag([100.0, 100.0, 1.0])
    x1, x2 = np.array([[0.0, 0.0]]), np.array([[100.0, 0.0]])
    np.testing.assert_allclose(right("ps6_two_cameras", "ray_angle")(K, x1, x2), [np.pi / 4])
    np.testing.assert_allclose(wrong("degrees_radians_mixed", "ray_angle")(K, x1, x2), [45.0])


# -- ps7 ---------------------------------------------------------------------------------------


def test_normalisation_scales():
    points = np.array([[0.0, 0.0], [2.0, 0.0]])  # centroid (1, 0), mean distance 1
    s = np.sqrt(2.0)
    np.testing.assert_allclose(pc.normalization_matrix(points)[0, 0], s)
    T = wrong("scale_inverted", "normalization_matrix")(points)
    np.testing.assert_allclose([T[0, 0], T[0, 2]], [1 / s, -1 / s])
    # 3-D: sqrt(3) for the mean distance 1; pixels (2-D) hide sqrt(2) for sqrt(n)
    world = np.array([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0]])
    np.testing.assert_allclose(pc.normalization_matrix(world)[0, 0], np.sqrt(3.0))
    sqrt2 = wrong("sqrt2_for_every_dimension", "normalization_matrix")
    np.testing.assert_allclose(sqrt2(world)[0, 0], s)
    np.testing.assert_allclose(sqrt2(points), pc.normalization_matrix(points))
    # distances 2, 1, 3 from the centroid 2: mean 2, largest 3
    spread = np.array([[0.0, 0.0], [1.0, 0.0], [5.0, 0.0]])
    np.testing.assert_allclose(pc.normalization_matrix(spread)[0, 0], s / 2)
    np.testing.assert_allclose(
        wrong("max_distance_normalisation", "normalization_matrix")(spread)[0, 0], s / 3
    )


@pytest.fixture
def exact_scene():
    K = np.array([[800.0, 0.0, 320.0], [0.0, 800.0, 240.0], [0.0, 0.0, 1.0]])
    C = np.array([0.0, 0.0, -5.0])
    P = pc.projection_matrix(K, pc.rotation_x(0.1), C)
    X = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], float)
    return P, C, X, pc.project(P, X)


def test_the_dlt_with_a_column_of_Vt(exact_scene):
    P, C, X, x = exact_scene
    got = wrong("svd_vectors_transposed", "dlt_projection")(X, x)
    assert not pc.projectively_equal(got, P, rtol=1e-3)
    np.testing.assert_allclose(
        pc.reprojection_errors(right("ps7_calibration", "dlt_projection")(X, x), X, x),
        0.0,
        atol=1e-6,
    )


def test_the_centre_mistakes(exact_scene):
    P, C, X, x = exact_scene
    np.testing.assert_allclose(right("ps7_calibration", "calibrated_C")(X, x), C, atol=1e-6)
    assert not np.allclose(wrong("transpose_for_inverse", "calibrated_C")(X, x), C, atol=1e-3)
    # the null vector (C, 1) / |(C, 1)| with its w left on: the direction of C, shrunk
    got = wrong("drop_w_without_dividing", "calibrated_C")(X, x)
    unit = C / np.sqrt(C @ C + 1.0)
    assert np.allclose(got, unit, atol=1e-6) or np.allclose(got, -unit, atol=1e-6)


def test_qr_for_rq_puts_the_factors_the_wrong_way_round():
    K0 = np.array([[800.0, 2.0, 320.0], [0.0, 780.0, 240.0], [0.0, 0.0, 1.0]])
    R0 = pc.rotation_y(0.2) @ pc.rotation_x(0.1)
    P = -0.01 * pc.projection_matrix(K0, R0, [1.0, 2.0, 3.0])  # det M < 0
    K = wrong("qr_instead_of_rq", "calibration_from_camera")(P)
    R = wrong("qr_instead_of_rq", "rotation_from_camera")(P)
    np.testing.assert_allclose(np.triu(K), K)  # upper triangular, but not K0
    assert not np.allclose(K, K0, rtol=1e-3)
    # M = R K (rotation first), where the camera's M = K0 R0
    M = K0 @ R0
    assert pc.projectively_equal(R @ K, M, rtol=1e-9)


def test_pixel_w_assumed_one():
    values = {"x": 4, "y": 5, "w": 2, "X1": 1, "X2": 2, "X3": 3, "X4": 1}

    def at(matrix):
        return np.array(matrix.subs({s: values[s.name] for s in matrix.free_symbols}), float)

    good = at(PARTS["ps7_dlt_rows_symbolic"].reference)
    bad = at(wrong("pixel_w_assumed_one", "A_point")())
    np.testing.assert_array_equal(good[0, 4:8], [-2, -4, -6, -2])  # -w X^T
    np.testing.assert_array_equal(bad[0, 4:8], [-1, -2, -3, -1])
    np.testing.assert_array_equal(good[:, 8:], bad[:, 8:])  # the y X^T, -x X^T blocks agree


# -- ps8 ---------------------------------------------------------------------------------------


def test_F_from_a_pose_mistakes():
    K1 = np.array([[500.0, 0.0, 320.0], [0.0, 500.0, 240.0], [0.0, 0.0, 1.0]])
    K2 = np.array([[600.0, 1.0, 300.0], [0.0, 610.0, 250.0], [0.0, 0.0, 1.0]])
    R, t = pc.rotation_y(0.2), np.array([1.0, 0.1, 0.2])
    F = right("ps8_two_views", "fundamental_from_pose")(K1, K2, R, t)
    E = np.cross(np.eye(3), t) @ R  # [t]x R: row i of cross(I, t) is e_i x t
    np.testing.assert_allclose(
        wrong("essential_without_K", "fundamental_from_pose")(K1, K2, R, t), E, atol=1e-15
    )
    assert pc.projectively_equal(F, np.linalg.inv(K2).T @ E @ np.linalg.inv(K1), rtol=1e-9)
    np.testing.assert_allclose(
        wrong("views_swapped", "fundamental_from_pose")(K1, K2, R, t), F.T, rtol=1e-9
    )


def test_epipole_and_two_camera_mistakes():
    K = np.array([[500.0, 0.0, 320.0], [0.0, 500.0, 240.0], [0.0, 0.0, 1.0]])
    # camera 1 off the origin: for K [I | 0] a column of V^T happens to be the centre too
    P1 = pc.projection_matrix(K, pc.rotation_x(0.2), [0.3, -0.1, 0.2])
    P2 = pc.projection_matrix(K, pc.rotation_y(0.3), [1.0, 0.2, 0.1])
    F = right("ps8_two_views", "fundamental_from_cameras")(P1, P2)
    e1, e2 = right("ps8_two_views", "epipoles")(F)
    np.testing.assert_allclose(F @ e1 / np.linalg.norm(F), 0.0, atol=1e-9)
    a, b = wrong("svd_vectors_transposed", "epipoles")(F)
    assert np.linalg.norm(F @ a) > 1e-3 * np.linalg.norm(F)
    X = np.array([[0.1, 0.2, 5.0], [-0.5, 0.3, 6.0]])
    h1, h2 = (pc.to_homogeneous(pc.project(P, X)) for P in (P1, P2))
    G = wrong("svd_vectors_transposed", "fundamental_from_cameras")(P1, P2)
    residual = np.abs(np.sum(h2 * (h1 @ G.T), axis=1)) / np.linalg.norm(G)
    assert np.max(residual) > 1e-3
    np.testing.assert_allclose(np.sum(h2 * (h1 @ F.T), axis=1) / np.linalg.norm(F), 0.0, atol=1e-9)
    assert b.shape == e2.shape


def test_the_rank_2_mistakes():
    U0, V0 = pc.rotation_z(0.5) @ pc.rotation_x(0.4), pc.rotation_y(0.7) @ pc.rotation_z(-0.2)
    F = U0 @ np.diag([3.0, 2.0, 1.0]) @ V0.T
    np.testing.assert_allclose(
        np.linalg.svd(right("ps8_two_views", "enforce_rank_2")(F), compute_uv=False),
        [3.0, 2.0, 0.0],
        atol=1e-12,
    )
    for name, singular in (
        ("largest_singular_value_zeroed", [2.0, 1.0, 0.0]),
        ("equal_singular_values_for_F", [1.0, 1.0, 0.0]),
    ):
        got = wrong(name, "enforce_rank_2")(F)
        np.testing.assert_allclose(np.linalg.svd(got, compute_uv=False), singular, atol=1e-12)
    # U diag(3, 2, 0) V, not V^T: the right singular values, the wrong matrix
    got = wrong("svd_V_transposed_again", "enforce_rank_2")(F)
    np.testing.assert_allclose(np.linalg.svd(got, compute_uv=False), [3.0, 2.0, 0.0], atol=1e-12)
    assert not np.allclose(got, right("ps8_two_views", "enforce_rank_2")(F), atol=1e-3)


def test_undoing_the_eight_point_normalisation():
    rng = np.random.default_rng(7)
    P1 = pc.projection_matrix(np.diag([500.0, 500.0, 1.0]), np.eye(3), np.zeros(3))
    P2 = pc.projection_matrix(np.diag([500.0, 500.0, 1.0]), pc.rotation_y(0.3), [1.0, 0, 0])
    X = rng.uniform(-1.0, 1.0, (12, 3)) + [0.0, 0.0, 6.0]
    x1, x2 = pc.project(P1, X), pc.project(P2, X)
    F = right("ps8_two_views", "eight_point")(x1, x2)
    T1, T2 = pc.normalization_matrix(x1), pc.normalization_matrix(x2)
    tilde = wrong("F_not_denormalised", "eight_point")(x1, x2)
    assert pc.projectively_equal(T2.T @ tilde @ T1, F, rtol=1e-6)
    assert not pc.projectively_equal(tilde, F, rtol=1e-3)
    like_P = wrong("F_denormalised_like_P", "eight_point")(x1, x2)
    assert pc.projectively_equal(T2 @ like_P @ np.linalg.inv(T1), tilde, rtol=1e-6)
    assert not pc.projectively_equal(like_P, F, rtol=1e-3)
    assert not pc.projectively_equal(
        wrong("svd_vectors_transposed", "eight_point")(x1, x2), F, rtol=1e-3
    )


def test_omega_product_order_and_K_not_normalised():
    K = np.array([[2.0, 1.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    np.testing.assert_allclose(
        wrong("omega_product_order", "absolute_conic")(K), np.linalg.inv(K.T @ K), atol=1e-15
    )
    assert pc.projectively_equal(
        right("ps8_two_views", "absolute_conic")(K), np.linalg.inv(K @ K.T), rtol=1e-9
    )
    assert not pc.projectively_equal(np.linalg.inv(K.T @ K), np.linalg.inv(K @ K.T), rtol=1e-3)
    # K from three orthogonal vanishing points of a square-pixel camera
    K0 = np.array([[800.0, 0.0, 640.0], [0.0, 800.0, 480.0], [0.0, 0.0, 1.0]])
    v = (K0 @ (pc.rotation_x(0.5) @ pc.rotation_y(0.6))).T
    v = [p[:2] / p[2] for p in v]
    np.testing.assert_allclose(
        right("ps8_two_views", "calibration_from_vanishing")(*v), K0, rtol=1e-6, atol=1e-9
    )
    got = wrong("not_normalised", "calibration_from_vanishing")(*v)
    assert not np.isclose(got[2, 2], 1.0)
    np.testing.assert_allclose(got / got[2, 2], K0, rtol=1e-6, atol=1e-9)


def test_pnp_scale_not_removed():
    K = np.array([[700.0, 0.0, 320.0], [0.0, 700.0, 240.0], [0.0, 0.0, 1.0]])
    R, C = pc.rotation_y(0.3), np.array([0.5, -0.2, -6.0])
    X = np.random.default_rng(3).uniform(-1.0, 1.0, (12, 3))
    x = pc.project(pc.projection_matrix(K, R, C), X)
    pose = right("ps8_two_views", "pnp_pose")(K, X, x)
    np.testing.assert_allclose(pose, np.column_stack([R, -R @ C]), atol=1e-6)
    got = wrong("pnp_scale_not_removed", "pnp_pose")(K, X, x)
    np.testing.assert_allclose(np.linalg.norm(got), 1.0)  # the SVD's unit null vector
    np.testing.assert_allclose(got / np.linalg.norm(got[0, :3]), pose, atol=1e-6)


def test_the_wrong_diagnoses_are_the_other_causes():
    for name, cause in (
        ("blames_noise", "noise"),
        ("blames_too_few", "too_few"),
        ("blames_distortion", "distortion"),
    ):
        assert wrong(name, "diagnosis")() == sp.Symbol(cause)
        assert PARTS["ps8_diagnosis"].reference != sp.Symbol(cause)


def test_a_pose_from_E_with_det_minus_1_factors_is_a_reflection():
    from coursecheck import public

    reference = right("ps8_two_views", "pose_from_essential")
    variant = wrong("pose_reflection_not_fixed", "pose_from_essential")
    reflections = 0
    for case in public.public_cases("ps8_pose_from_essential"):
        args = [np.asarray(a, dtype=float) for a in case["args"]]
        assert np.isclose(np.linalg.det(reference(*args)[:, :3]), 1.0)
        U, _, Vt = np.linalg.svd(args[0])
        R = variant(*args)[:, :3]
        # U W V^T has det U det V: a reflection exactly when numpy's factors disagree in sign
        assert np.isclose(np.linalg.det(R), np.linalg.det(U) * np.linalg.det(Vt))
        reflections += np.linalg.det(R) < 0
    assert reflections > 0


def test_the_swapped_epipolar_constraint_changes_sign():
    # for this rig (R = I, t along x) F^T = -F: x1^T F x2 = -x2^T F x1
    swapped = wrong("views_swapped", "epipolar_constraint")()
    assert sp.simplify(swapped + PARTS["ps8_epipolar_symbolic"].reference) == sp.zeros(1, 1)
