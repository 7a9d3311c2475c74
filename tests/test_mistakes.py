"""The catalogue of classic mistakes (coursecheck.mistakes): every variant is a real, visible
mistake of the notebook function it replaces, and can stand in a student's solution cell."""

import builtins
import inspect
import zlib

import numpy as np
import projective_camera as pc
import pytest
from coursecheck.mistakes import MISTAKES, Mistake, variant_source
from coursecheck.parts import ASSIGNMENTS, PARTS, notebook_of
from coursecheck.parts._notebook import _names
from strategies import seeded_camera, seeded_points_in_front

REQUIRED = {
    "no_perspective_divide",
    "plus_RC",
    "R_instead_of_R_transpose",
    "row_vs_column",
    "swapped_principal_point",
    "skew_wrong_entry",
}

VARIANTS = sorted((m.name, f) for m in MISTAKES.values() for f in m.variants)

#: The sympy answers (notebook variables): their variants take no parameters.
SYMPY = {part.call: pid for pid, part in PARTS.items() if part.kind == "sympy"}
FUNCTION_VARIANTS = [(n, f) for n, f in VARIANTS if f not in SYMPY]
SYMPY_VARIANTS = [(n, f) for n, f in VARIANTS if f in SYMPY]


def reference_of(function):
    """The notebook model's reference function of that name (each name in one notebook)."""
    found = [notebook_of(a).namespace()[function] for a in ASSIGNMENTS
             if function in notebook_of(a).functions]
    assert len(found) == 1, f"{function} is defined in {len(found)} notebooks"
    return found[0]


def generic_arguments(function, rng):
    """Arguments in general position for each notebook function a mistake replaces."""
    K, R, C = seeded_camera(rng)
    X = seeded_points_in_front(rng, R, C, 10)
    if function == "point_depth":  # k = -1.7 and points on both sides: every depth mistake shows
        return (-1.7 * pc.projection_matrix(K, R, C), np.vstack([X[:5], 2 * C - X[5:]]))
    if function in ("world_to_camera", "camera_to_world"):
        return (R, C)
    if function == "to_camera_coordinates":
        return (R, C, rng.normal(size=(10, 3)))
    if function == "rotation_from_axes":
        return tuple(R)
    if function == "apply_transform":
        # projective, not affine: with w = 1 everywhere, forgetting to divide shows nothing
        M = pc.compose(pc.translation_matrix(C), pc.homogeneous_from_linear(R))
        M[3, :3] = rng.uniform(-0.05, 0.05, 3)
        return (M, rng.normal(size=(10, 3)))
    if function == "canonical_coordinates":
        return (K, rng.uniform(0, 1000, (10, 2)))
    if function == "normalization_matrix":  # world points: for pixels sqrt(n) is sqrt(2) anyway
        return (rng.uniform(-500.0, 500.0, (10, 3)),)
    if function == "from_homogeneous":
        return (rng.normal(size=(10, 4)),)
    if function == "decompose_projection":  # a negative multiple: det M < 0
        return (-0.01 * pc.projection_matrix(K, R, C),)
    if function == "pixels_in_rotated_view":  # det M1 det M2 < 0, where the w > 0 rule errs
        P1, P2, pixels = hidden_case_arguments(function, rng)
        return P1, -np.sign(np.linalg.det(P1[:, :3]) * np.linalg.det(P2[:, :3])) * P2, pixels
    if function == "pose_from_essential":  # det U det V = -1, where U W V^T is a reflection
        while True:
            args = hidden_case_arguments(function, rng)
            U, _, Vt = np.linalg.svd(args[0])
            if np.linalg.det(U) * np.linalg.det(Vt) < 0:
                return args
    return hidden_case_arguments(function, rng)


def hidden_case_arguments(function, rng):
    """For a function not listed above: the arguments of a hidden case of its own part."""
    from coursecheck.scoring import cases_for

    (pid,) = [pid for pid, part in PARTS.items() if part.call == function]
    case = rng.choice(cases_for(pid, int(rng.integers(2**32))))
    return tuple(np.asarray(a, dtype=float) for a in case["args"])


def flat(value):
    """One array of a value (a tuple of arrays, as decompose_projection returns, joined)."""
    if isinstance(value, tuple):
        return np.concatenate([np.ravel(v) for v in value])
    return np.asarray(value)


def test_required_mistakes_are_catalogued():
    assert REQUIRED <= set(MISTAKES)
    assert len(MISTAKES) >= len(REQUIRED) + 3


@pytest.mark.parametrize("name", sorted(MISTAKES))
def test_mistake_record(name):
    m = MISTAKES[name]
    assert isinstance(m, Mistake)
    assert m.name == name
    assert m.variants, f"{name} corrupts no function"
    assert len(m.description.split()) >= 5
    # every mistake reaches a part, so that it can be named in feedback
    assert any(name in part.mistakes for part in PARTS.values())


@pytest.mark.parametrize("name, function", FUNCTION_VARIANTS)
def test_variant_has_the_notebook_signature(name, function):
    wrong = MISTAKES[name].variants[function]
    assert callable(wrong)
    mine = list(inspect.signature(wrong).parameters)
    theirs = inspect.signature(reference_of(function)).parameters
    # the notebook's parameters: the library's may add optional ones (atol=...) after them
    assert mine == list(theirs)[: len(mine)]
    assert all(p.default is not p.empty for p in list(theirs.values())[len(mine):])


@pytest.mark.parametrize("name, function", FUNCTION_VARIANTS)
def test_variant_is_a_solution_cell(name, function):
    """What a student would write: needs nothing but np, and defines the notebook's name."""
    wrong = MISTAKES[name].variants[function]
    used = set(_names(wrong.__code__)) - set(dir(builtins))
    assert used <= {"np"}, used
    namespace = {"np": np}
    exec(compile(variant_source(name, function), f"<{name}>", "exec"), namespace)
    args = generic_arguments(function, np.random.default_rng(0))
    np.testing.assert_array_equal(flat(namespace[function](*args)), flat(wrong(*args)))


@pytest.mark.parametrize("name, variable", SYMPY_VARIANTS)
def test_sympy_variant_is_a_solution_cell_that_differs(name, variable):
    """A sympy variant is a cell that assigns the notebook's variable, needs nothing but sp,
    and gives another value than the part's reference on its hidden cases."""
    import sympy as sp
    from coursecheck.kernel import evaluate
    from coursecheck.scoring import cases_for

    wrong = MISTAKES[name].variants[variable]
    assert not inspect.signature(wrong).parameters
    assert set(_names(wrong.__code__)) - set(dir(builtins)) <= {"sp"}
    namespace = {"sp": sp}
    exec(compile(variant_source(name, variable), f"<{name}>", "exec"), namespace)
    assert namespace[variable] == wrong()
    pid = SYMPY[variable]
    cases = cases_for(pid, 3)
    got = evaluate(namespace[variable], cases)
    expected = evaluate(PARTS[pid].reference, cases)
    key = "expr" if "expr" in cases[0] else "value"  # graded by symbolic equivalence, or values
    assert all(not PARTS[pid].compare(g[key], e[key])
               for g, e in zip(got, expected, strict=True)), name


@pytest.mark.parametrize("name, function", FUNCTION_VARIANTS)
def test_mistake_differs_from_reference_on_generic_input(name, function):
    wrong = MISTAKES[name].variants[function]
    reference = reference_of(function)
    rng = np.random.default_rng(zlib.crc32(f"{name}/{function}".encode()))
    if flat(reference(*generic_arguments(function, rng))).dtype == bool:
        # a yes/no answer: the mistake must give the wrong answer on some hidden case
        (pid,) = [pid for pid, part in PARTS.items() if part.call == function]
        from coursecheck.scoring import cases_for

        cases = cases_for(pid, 5)
        answers = [(np.asarray(reference(*map(np.asarray, c["args"]))),
                    np.asarray(wrong(*map(np.asarray, c["args"])))) for c in cases]
        assert any(not np.array_equal(a, b) for a, b in answers), name
        return
    if function == "decompose_projection":
        # RQ's signs depend on the input: each sign error must show on some hidden case
        from coursecheck.scoring import cases_for

        cases = [c for seed in range(3) for c in cases_for("ps5_decompose_K", seed)]
        assert any(not np.allclose(flat(reference(np.asarray(c["args"][0]))),
                                   flat(wrong(np.asarray(c["args"][0])))) for c in cases), name
        return
    for _ in range(5):
        args = generic_arguments(function, rng)
        expected = flat(reference(*args))
        got = flat(wrong(*args))
        differs = got.shape != expected.shape or not np.allclose(got, expected, rtol=1e-6)
        assert differs, f"{name} agrees with {function} on generic input"


def test_signed_angle_keeps_arctan2s_negative_angles_by_hand():
    wrong = MISTAKES["signed_angle"].variants["direction_angle"]
    np.testing.assert_allclose(wrong(np.array([[1.0, -1.0, 0.0], [0.0, 2.0, 0.0]])),
                               [-45.0, 90.0])  # the part wants [135, 90]
    np.testing.assert_allclose(MISTAKES["signed_direction"].variants["direction_angle"](
        np.array([[1.0, -1.0, 0.0]])), [315.0])  # the other way to get the range wrong


def test_squared_distances_by_hand():
    P = np.hstack([np.eye(3), np.zeros((3, 1))])  # x = X / Z
    X = np.array([[6.0, 8.0, 2.0]])  # projects to (3, 4)
    wrong = MISTAKES["squared_distances"].variants["reprojection_errors"]
    np.testing.assert_allclose(wrong(P, X, np.array([[0.0, 0.0]])), [25.0])  # not 5


def test_R_transpose_instead_of_R_rotates_the_wrong_way_by_hand():
    R = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # 90 degrees about z
    C = np.array([1.0, 0.0, 0.0])
    wrong = MISTAKES["R_transpose_instead_of_R"].variants
    E = wrong["world_to_camera"](R, C)
    np.testing.assert_allclose(E[:3, :3], [[0, 1, 0], [-1, 0, 0], [0, 0, 1]])
    np.testing.assert_allclose(E[:3, 3], [0.0, 1.0, 0.0])  # the right -RC is [0, -1, 0]


def test_specific_wrong_values_by_hand():
    R = pc.rotation_z(0.5)
    C = np.array([1.0, 2.0, 3.0])
    np.testing.assert_allclose(MISTAKES["plus_RC"].variants["world_to_camera"](R, C)[:3, 3],
                               R @ C)
    np.testing.assert_allclose(
        MISTAKES["translate_then_rotate_wrong_order"].variants["world_to_camera"](R, C)[:3, 3],
        -C)
    K = MISTAKES["swapped_principal_point"].variants["calibration_from_sensor"](
        1.0, 10.0, 10.0, 41, 21)
    assert (K[0, 2], K[1, 2]) == (10.0, 20.0)  # the centre of 41 x 21 pixels is (20, 10)
    np.testing.assert_array_equal(MISTAKES["axes_as_columns"].variants["rotation_from_axes"](*R),
                                  R.T)
    np.testing.assert_array_equal(
        MISTAKES["drop_w_without_dividing"].variants["from_homogeneous"]([[2.0, 4.0, 2.0]]),
        [[2.0, 4.0]])


def test_no_perspective_divide_returns_undivided_coordinates():
    # [I | 0] turned into [2 I | 0]: the pixel (1, 2) goes to (2, 4, 2) ~ (1, 2, 1)
    P1 = pc.projection_matrix(np.eye(3), np.eye(3), [0.0, 0.0, 0.0])
    P2 = pc.projection_matrix(2.0 * np.eye(3), np.eye(3), [0.0, 0.0, 0.0])
    pixels = np.array([[1.0, 2.0]])
    wrong = MISTAKES["no_perspective_divide"].variants["pixels_in_rotated_view"]
    np.testing.assert_array_equal(wrong(P1, P2, pixels), [[2.0, 4.0]])
    np.testing.assert_allclose(reference_of("pixels_in_rotated_view")(P1, P2, pixels),
                               [[1.0, 2.0]])


def test_row_vs_column_uses_the_transpose():
    M = pc.translation_matrix([1.0, 2.0, 3.0])
    X = np.array([[1.0, 1.0, 1.0]])
    expected = pc.from_homogeneous(pc.to_homogeneous(X) @ M)
    np.testing.assert_array_equal(MISTAKES["row_vs_column"].variants["apply_transform"](M, X),
                                  expected)
    np.testing.assert_array_equal(pc.apply_transform(M, X), [[2.0, 3.0, 4.0]])


def test_skew_mistake_is_invisible_without_skew():
    # Documented: it only shows when s != 0, so ps5's zoom samples skews of either sign.
    wrong = MISTAKES["skew_wrong_entry"].variants["zoomed_pixel"]()
    right = PARTS["ps5_zoomed_pixel"].reference
    no_skew = {s: 0 for s in wrong.free_symbols if s.name in ("s1", "s2")}
    no_skew_right = {s: 0 for s in right.free_symbols if s.name in ("s1", "s2")}
    names = {s.name: s for s in right.free_symbols}
    same = {s: names[s.name] for s in wrong.free_symbols}
    difference = wrong.subs(no_skew).xreplace(same) - right.subs(no_skew_right)
    assert difference.applyfunc(lambda e: e.simplify()) == difference.zeros(2, 1)


def test_a_mistake_reaches_every_part_that_uses_its_function():
    """The one definition feeds every part: each part that uses a corrupted function names
    the mistake, with the variant substituted in the part's reference."""
    for name in MISTAKES:
        for pid, part in PARTS.items():
            assert (name in part.mistakes) == any(
                f in part.uses for f in MISTAKES[name].variants), (name, pid)
