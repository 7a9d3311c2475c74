"""Unit tests of coursecheck: strict evaluation, seeding, scoring up to scale, mistake naming,
stock and emit modes of check."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import coursecheck
import numpy as np
import pytest
import sympy as sp
from coursecheck import kernel, parts, scoring, seeding
from coursecheck.grading import CHECKER
from coursecheck.mistakes import MISTAKES
from coursecheck.parts import PARTS

ROOT = Path(__file__).resolve().parents[1]
COURSECHECK = ROOT / "exercises" / "coursecheck"

# --------------------------------------------------------------------------------------------
# kernel.evaluate: strict conversion
# --------------------------------------------------------------------------------------------


class LyingArray:
    """Claims to be an array of the right numbers, but is not one."""

    def __init__(self, value):
        self.value = value
        self.calls = 0

    def __array__(self, dtype=None, copy=None):
        self.calls += 1
        return np.asarray(self.value, dtype=dtype)

    def __len__(self):
        return len(self.value)


class FloatSubclass(float):
    def __float__(self):
        return 42.0


def _one(answer, case=None):
    (res,) = kernel.evaluate(answer, [case or {"args": [[1.0, 2.0]]}])
    return res


@pytest.mark.parametrize("value, expected", [
    (np.array([1, 2]), [1.0, 2.0]),
    ([1, 2.5], [1.0, 2.5]),
    ((np.float32(1.5), 2), [1.5, 2.0]),
    (np.array([True, False]), [1.0, 0.0]),
    (3, 3.0),
    (np.int64(7), 7.0),
    (np.matrix([[1.0, 2.0]]), [[1.0, 2.0]]),
])
def test_evaluate_accepts_numbers(value, expected):
    assert _one(lambda x: value) == {"value": expected}


@pytest.mark.parametrize("value, words", [
    (LyingArray([1.0, 2.0]), "type"),
    (np.array([1.0, "a"], dtype=object), "dtype object"),
    (np.array([sp.Symbol("x"), 1], dtype=object), "dtype object"),
    (np.array([1 + 2j]), "complex"),
    ("1, 2", "string"),
    (b"12", "string"),
    (None, "None"),
    (np.array([1.0, np.nan]), "nan"),
    (np.array([np.inf]), "nan or inf"),
    ([[1.0, 2.0], [3.0]], "ragged"),
    (sp.Matrix([1, 2]), "sympy"),
    (np.array(["1.0"]), "dtype <U3"),
    ({"a": 1}, "dict"),
    (np.ma.masked_array([1.0, 2.0], mask=[0, 1]), "masked"),
    (np.zeros(kernel.MAX_ENTRIES + 1), "more than"),
])
def test_evaluate_rejects_non_numbers(value, words):
    res = _one(lambda x: value)
    assert "error" in res and "value" not in res
    assert words in res["error"]


def test_lying_array_is_never_asked():
    lie = LyingArray([1.0, 2.0])
    _one(lambda x: lie)
    assert lie.calls == 0


def test_float_subclass_is_not_trusted():
    assert "error" in _one(lambda x: FloatSubclass(1.0))


def test_exceptions_in_the_students_function_become_errors():
    def boom(x):
        raise ValueError("I give up")

    def exits(x):
        raise SystemExit(3)

    def recurse(x):
        return recurse(x)

    error = _one(boom)["error"]
    assert error.startswith("ValueError: I give up (in boom, line ")
    assert 'raise ValueError("I give up")' in error  # the line of the student's code
    assert _one(exits)["error"].startswith("SystemExit")
    assert "RecursionError" in _one(recurse)["error"]
    assert "expected a function" in _one(np.eye(3))["error"]


def test_arguments_are_float_arrays_and_fresh_per_case():
    seen = []

    def spy(x):
        seen.append(x)
        x[0] = 99.0  # mutating the input must not leak into the next case
        return x

    cases = [{"args": [[1, 2]]}, {"args": [[1, 2]]}]
    out = kernel.evaluate(spy, cases)
    assert all(isinstance(a, np.ndarray) and a.dtype == float for a in seen)
    assert cases == [{"args": [[1, 2]]}, {"args": [[1, 2]]}]
    assert out[1]["value"] == [99.0, 2.0]


def test_no_stderr_and_no_warnings_escape(capfd):
    def noisy(x):
        import warnings
        print("to stderr", file=sys.stderr)
        warnings.warn("careful", stacklevel=1)
        return np.array([1.0]) / 0.0

    res = _one(noisy)
    out, err = capfd.readouterr()
    assert err == ""
    assert "nan or inf" in res["error"]


def test_sympy_expressions_are_substituted_by_name():
    x_pos = sp.Symbol("x", positive=True)  # other assumptions than the grader's symbol
    y = sp.Symbol("y")
    assert _one(x_pos**2 + y, {"subs": {"x": 3.0, "y": 1.0}}) == {"value": 10.0}
    assert _one(sp.Matrix([x_pos, 2 * y]), {"subs": {"x": 1.0, "y": 2.0}}) == {
        "value": [1.0, 4.0]}
    assert _one(sp.Matrix([[x_pos, 1], [0, y]]), {"subs": {"x": 1.0, "y": 2.0}}) == {
        "value": [[1.0, 1.0], [0.0, 2.0]]}
    assert _one(sp.Integer(3), {"subs": {}}) == {"value": 3.0}


def test_sympy_errors():
    x, z = sp.symbols("x z")
    assert "still contains the symbol(s) z" in _one(x + z, {"subs": {"x": 1.0}})["error"]
    assert "complex" in _one(sp.sqrt(x), {"subs": {"x": -1.0}})["error"]
    assert "not finite" in _one(1 / x, {"subs": {"x": 0.0}})["error"]
    assert "got a function" in _one(lambda: 1, {"subs": {}})["error"]
    assert "malformed" in _one(x, {"nothing": 1})["error"]


def test_results_are_plain_json():
    res = kernel.evaluate(lambda x: np.float32(2) * x, [{"args": [[[1, 2], [3, 4]]]}])
    assert json.loads(json.dumps(res, allow_nan=False)) == res


# --------------------------------------------------------------------------------------------
# seeding
# --------------------------------------------------------------------------------------------


def test_seed_is_an_hmac_keyed_by_the_course_secret_and_stable(tmp_path, monkeypatch):
    import hashlib
    import hmac

    secret = seeding.course_secret()
    text = b"alice\x1fps1_homogeneous\x1fps1_to_homogeneous\x1f0"
    digest = hmac.new(secret, text, hashlib.sha256).digest()
    assert seeding.seed_for("alice", "ps1_homogeneous", "ps1_to_homogeneous") == int.from_bytes(
        digest[:8], "big")
    assert seeding.secret_path().stat().st_mode & 0o777 == 0o600
    # another secret (a test's own, created on first use) draws other seeds
    monkeypatch.setenv("COURSECHECK_SECRET_FILE", str(tmp_path / "secret"))
    other = seeding.seed_for("alice", "ps1_homogeneous", "ps1_to_homogeneous")
    assert (tmp_path / "secret").stat().st_mode & 0o777 == 0o600
    assert other != int.from_bytes(digest[:8], "big")
    assert seeding.seed_for("alice", "ps1_homogeneous", "ps1_to_homogeneous") == other
    monkeypatch.delenv("COURSECHECK_SECRET_FILE")
    # the same in another process (no hash randomization)
    code = ("from coursecheck.seeding import seed_for; "
            "print(seed_for('alice', 'ps1_homogeneous', 'ps1_to_homogeneous'))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, env={**os.environ, "PYTHONHASHSEED": "random"})
    assert int(out.stdout) == seeding.seed_for("alice", "ps1_homogeneous", "ps1_to_homogeneous")


def test_different_students_get_different_cases():
    for pid, part in PARTS.items():
        a = scoring.cases_for(pid, seeding.seed_for("alice", part.assignment, pid))
        b = scoring.cases_for(pid, seeding.seed_for("bob", part.assignment, pid))
        again = scoring.cases_for(pid, seeding.seed_for("alice", part.assignment, pid))
        assert a == again, pid
        assert a != b, pid


# --------------------------------------------------------------------------------------------
# scoring
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("pid", sorted(PARTS))
def test_reference_scores_full_marks(pid):
    seed = seeding.seed_for("instructor", PARTS[pid].assignment, pid)
    cases = scoring.cases_for(pid, seed)
    # a part graded by symbolic equivalence has one case: the expression itself
    assert 3 <= len(cases) <= 10 or [list(c) for c in cases] == [["expr"]]
    result = scoring.score(pid, seed, scoring.expected_for(pid, cases))
    assert (result.fraction, result.passed, result.total) == (1.0, len(cases), len(cases))
    assert result.mistakes == []


@pytest.mark.parametrize("pid", sorted(p for p in PARTS if PARTS[p].mistakes))
def test_every_mistake_loses_points_is_named_and_expected_values_stay_hidden(pid):
    part = PARTS[pid]
    seed = seeding.seed_for("someone", part.assignment, pid)
    cases = scoring.cases_for(pid, seed)
    expected = scoring.expected_for(pid, cases)
    for name, wrong in part.mistakes.items():
        assert name in MISTAKES, name
        results = kernel.evaluate(wrong, cases)
        key = "expr" if "expr" in cases[0] else "value"
        if all(part.compare(r[key], e[key]) for r, e in zip(results, expected, strict=True)):
            continue  # this mistake of a shared function makes no difference to this part
        result = scoring.score(pid, seed, results)
        if result.fraction == 1.0 and type(part.compare).__module__.endswith(".properties"):
            # graded by a property of the estimate (ps7's K, R, C on scenes that determine
            # them): there the plain DLT's estimate is as good as the normalised one; that
            # every such mistake loses points on some part of its set, on 20 seeds, is
            # test_exercises_alternatives.py's test_every_mistake_loses_points_...
            continue
        assert result.fraction < 1, (pid, name)
        assert name in result.mistakes, (pid, name, result.mistakes)
        text = scoring.format_feedback(result, 2)
        assert MISTAKES[name].description.rstrip(".") in text
        assert "The first failing hidden case:" in text
        assert "returned" in text or "your expression" in text
        assert "expected" not in text.replace("the expected shape", "")
        assert "Read: http" in text and "#" in text.split("Read: ", 1)[1]


def test_catalogue_coverage():
    used = {name for part in PARTS.values() for name in part.mistakes}
    required = {"no_perspective_divide", "plus_RC", "R_instead_of_R_transpose", "row_vs_column",
                "swapped_principal_point", "skew_wrong_entry", "direction_w_one",
                "reflection_accepted", "rotate_about_wrong_order", "clockwise",
                "wrong_sign_of_C", "first_singular_vector", "not_normalised", "rq_no_sign_fix",
                "rq_K_sign_only", "det_sign_not_fixed", "divide_by_last", "exact_comparison"}
    assert required <= used
    assert len(used) >= 25
    assert all(parts.mistake_description(name) == MISTAKES[name].description for name in used)
    # R where R^T belongs, in the form students write: [R | C] for camera to world
    G = MISTAKES["R_instead_of_R_transpose"].variants["camera_to_world"](
        np.array([[0.0, -1, 0], [1, 0, 0], [0, 0, 1]]), np.array([1.0, 2, 3]))
    assert np.allclose(G[:3, 3], [1, 2, 3]) and np.allclose(G[:3, :3], [[0, -1, 0], [1, 0, 0],
                                                                      [0, 0, 1]])


def test_every_function_part_names_at_least_one_mistake():
    for pid, part in PARTS.items():
        if part.kind == "function":
            assert part.mistakes, pid


def test_decompose_K_enforces_the_normalisation():
    pid = "ps5_decompose_K"
    cases = scoring.cases_for(pid, 9)
    scaled = [{"value": (3.0 * np.array(e["value"])).tolist()}
              for e in scoring.expected_for(pid, cases)]
    assert scoring.score(pid, 9, scaled).fraction == 0.0


def test_blank_answer_says_not_answered_yet():
    def blank(X):
        raise NotImplementedError()

    pid = "ps1_to_homogeneous"
    result = scoring.score(pid, 4, kernel.evaluate(blank, scoring.cases_for(pid, 4)))
    text = scoring.format_feedback(result, 1)
    assert text.startswith(f"{pid}: not answered yet (NotImplementedError).")
    assert "expected" not in text


def test_booleans_show_as_true_false():
    pid = "ps3_is_rotation"
    wrong = MISTAKES["reflection_accepted"].variants["is_rotation"]
    result = scoring.score(pid, 8, kernel.evaluate(wrong, scoring.cases_for(pid, 8)))
    text = scoring.format_feedback(result)
    assert "returned True" in text and "returned 1;" not in text


def test_projective_comparison_accepts_any_nonzero_scale():
    pid = "ps3_world_to_camera"
    seed = 7
    cases = scoring.cases_for(pid, seed)
    expected = scoring.expected_for(pid, cases)
    scaled = [{"value": (-2.5 * np.array(e["value"])).tolist()} for e in expected]
    assert scoring.score(pid, seed, scaled).fraction == 1.0
    zero = [{"value": np.zeros((4, 4)).tolist()} for _ in expected]
    assert scoring.score(pid, seed, zero).fraction == 0.0
    # row points: each row has its own scale factor
    pid = "ps1_to_homogeneous"
    cases = scoring.cases_for(pid, seed)
    rows = []
    for e in scoring.expected_for(pid, cases):
        v = np.array(e["value"])
        rows.append({"value": (v * np.arange(1, len(v) + 1)[:, None]).tolist()})
    assert scoring.score(pid, seed, rows).fraction == 1.0


def test_euclidean_parts_are_not_up_to_scale():
    pid = "ps4_camera_center"
    cases = scoring.cases_for(pid, 3)
    doubled = [{"value": (2 * np.array(e["value"])).tolist()}
               for e in scoring.expected_for(pid, cases)]
    assert scoring.score(pid, 3, doubled).fraction == 0.0


def test_partial_and_malformed_results():
    pid = "ps4_point_depth"
    cases = scoring.cases_for(pid, 11)
    good = scoring.expected_for(pid, cases)
    mixed = [good[0], {"error": "ValueError: nope"}, {"value": "junk"}, {"unexpected": 1}]
    result = scoring.score(pid, 11, mixed[: len(cases)])
    assert result.passed == 1 and result.total == len(cases)
    assert result.fraction == pytest.approx(1 / len(cases))
    text = scoring.format_feedback(result, 2)
    assert "point_depth(P=" in text and ": ValueError: nope." in text
    assert text.count("The first failing hidden case:") == 1
    assert scoring.score(pid, 11, []).passed == 0
    assert scoring.score(pid, 11, "not a list").passed == 0
    with pytest.raises(KeyError, match="unknown part"):
        scoring.score("ps9_nothing", 1, [])


def test_feedback_says_what_was_called_and_expected():
    pid = "ps5_sensor_calibration"
    seed = 5
    cases = scoring.cases_for(pid, seed)
    res = kernel.evaluate(
        MISTAKES["swapped_principal_point"].variants["calibration_from_sensor"], cases)
    text = scoring.format_feedback(scoring.score(pid, seed, res), 2)
    assert text.startswith(f"{pid}: 0 of {len(cases)} hidden test cases passed.")
    assert "calibration_from_sensor(f_mm=" in text and "width=" in text
    assert "returned [[" in text and "expected [[" not in text and "entry by entry" in text
    assert "swapped_principal_point" in text
    assert "Points: 0 of 2." in text


# --------------------------------------------------------------------------------------------
# check(): stock mode
# --------------------------------------------------------------------------------------------


def _to_h(X):
    return np.hstack([X, np.ones((len(X), 1))])


def test_check_stock_mode_full_partial_none(monkeypatch, capsys):
    monkeypatch.delenv("COURSECHECK_MODE", raising=False)
    monkeypatch.setenv("COURSECHECK_STUDENT", "carol")
    monkeypatch.setenv("COURSECHECK_ASSIGNMENT", "ps1_homogeneous")
    assert coursecheck.check("ps1_to_homogeneous", _to_h, points=1) is None
    out = capsys.readouterr()
    assert "4 of 4" in out.out and out.err == ""

    calls = []

    def sometimes(X):  # right on the first case only
        calls.append(1)
        return _to_h(X) if len(calls) == 1 else X

    partial = coursecheck.check("ps1_to_homogeneous", sometimes, points=2)
    assert type(partial) is float and partial == pytest.approx(2 * 1 / 4)
    assert "1 of 4" in capsys.readouterr().out

    with pytest.raises(AssertionError, match="0 of 4"):
        coursecheck.check("ps1_to_homogeneous", lambda X: X, points=1)
    assert capsys.readouterr().err == ""


def test_identify_from_environment_and_directory(monkeypatch, tmp_path):
    monkeypatch.delenv("COURSECHECK_STUDENT", raising=False)
    monkeypatch.delenv("COURSECHECK_ASSIGNMENT", raising=False)
    graded = tmp_path / "autograded" / "dave" / "ps2_transformations"
    assert coursecheck.identify("ps2_apply_transform", graded) == ("dave", "ps2_transformations")
    source = tmp_path / "source" / "ps2_transformations"
    assert coursecheck.identify("ps2_apply_transform", source) == (
        "instructor", "ps2_transformations")
    elsewhere = tmp_path / "Downloads"
    assert coursecheck.identify("ps2_apply_transform", elsewhere) == (
        "instructor", "ps2_transformations")
    monkeypatch.setenv("COURSECHECK_STUDENT", "erin")
    monkeypatch.setenv("COURSECHECK_ASSIGNMENT", "ps9")
    assert coursecheck.identify("ps2_apply_transform", graded) == ("erin", "ps9")


# --------------------------------------------------------------------------------------------
# check(): emit mode, with the full package and with the sandbox's two files only
# --------------------------------------------------------------------------------------------


def _write_cases(path, student="frank"):
    table = {pid: scoring.cases_for(pid, seeding.seed_for(student, "ps1_homogeneous", pid))
             for pid in ("ps1_to_homogeneous", "ps1_from_homogeneous")}
    path.write_text(json.dumps(table), encoding="utf-8")
    return table


def test_kernel_files_alone(tmp_path, tool_env):
    """The jail's layout: the checker's kernel files (KERNEL_INIT as coursecheck/__init__.py and
    kernel.py) and the grader's autograder/protocol.py, nothing else; projective_camera must
    not be importable and is not needed. ``check`` only says the answer was taken, and
    ``evaluate`` gives the results the trusted side scores."""
    sandbox = tmp_path / "sandbox"
    for name, text in CHECKER.kernel_files().items():
        (sandbox / name).parent.mkdir(parents=True, exist_ok=True)
        (sandbox / name).write_text(text, encoding="utf-8")
    (sandbox / "autograder").mkdir()
    shutil.copy(ROOT / "autograder" / "protocol.py", sandbox / "autograder" / "protocol.py")
    cases_file = tmp_path / "cases.json"
    table = _write_cases(cases_file, student="gina")
    script = """
import json, sys, builtins
real_import = builtins.__import__
def guarded(name, *args, **kwargs):
    if name.startswith("projective_camera"):
        raise ImportError("the sandbox has no reference library")
    return real_import(name, *args, **kwargs)
builtins.__import__ = guarded
import numpy as np
import coursecheck
assert coursecheck.__file__.startswith(sys.argv[1]), coursecheck.__file__
from coursecheck import check, evaluate
check("ps1_from_homogeneous", lambda X: X[:, :-1], points=2)
cases = json.load(open(sys.argv[2]))
print(json.dumps(evaluate(lambda X: X[:, :-1], cases["ps1_from_homogeneous"])))
print(sorted(m for m in sys.modules if m.startswith("coursecheck")))
"""
    env = dict(tool_env, PYTHONPATH=str(sandbox))
    proc = subprocess.run([sys.executable, "-c", script, str(sandbox), str(cases_file)],
                          capture_output=True, text=True, env=env, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    said, results, modules = proc.stdout.splitlines()
    assert said == "ps1_from_homogeneous: answer recorded for grading."
    assert modules == "['coursecheck', 'coursecheck.kernel']"
    results = json.loads(results)
    assert len(results) == len(table["ps1_from_homogeneous"])
    seed = seeding.seed_for("gina", "ps1_homogeneous", "ps1_from_homogeneous")
    result = scoring.score("ps1_from_homogeneous", seed, results)
    assert result.passed == 0 and result.mistakes == ["drop_w_without_dividing"]


def test_kernel_imports_only_numpy_sympy_and_stdlib():
    import ast

    tree = ast.parse((COURSECHECK / "kernel.py").read_text())
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            names.add((node.module or "").split(".")[0] if node.level == 0 else ".")
    assert names - set(sys.stdlib_module_names) <= {"numpy", "sympy", "__future__", "autograder"}
    modules = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    assert {m for m in modules if m and m.startswith("autograder")} == {"autograder.protocol"}
    protocol = ast.parse((ROOT / "autograder" / "protocol.py").read_text())
    imported = {a.name.split(".")[0] for n in ast.walk(protocol) if isinstance(n, ast.Import)
                for a in n.names}
    assert imported <= set(sys.stdlib_module_names)
    init = ast.parse(CHECKER.kernel_files()["coursecheck/__init__.py"])
    modules = {(n.module, n.level) for n in ast.walk(init) if isinstance(n, ast.ImportFrom)}
    assert modules == {("kernel", 1)}


def test_docstring_examples():
    import doctest

    from coursecheck import compare, generators, mistakes

    for module in (kernel, parts, scoring, seeding, compare, generators, mistakes):
        result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
        assert result.failed == 0, module.__name__


@pytest.mark.parametrize("seed", range(6))
def test_scene_fit_jacobian_matches_finite_differences(seed):
    """The exact Jacobian the camera searches use (NearScene, Reprojects) is the derivative
    of their residuals: central differences agree to 1e-5 (their own error, largest for a
    point near the camera's plane), at a rotation vector of zero (where the fit starts) and
    away from it."""
    from coursecheck import properties
    from scipy.optimize._numdiff import approx_derivative

    rng = np.random.default_rng(seed)
    w = rng.normal(size=3) * (0.0 if seed == 0 else rng.uniform(0.1, 2.5))
    theta = np.array([rng.uniform(300, 1500), rng.normal(), rng.uniform(200, 400),
                      rng.uniform(300, 1500), rng.uniform(150, 300), *w,
                      *rng.normal(size=2), rng.uniform(-12, -4)])
    R0 = properties._rotation(rng.normal(size=3))
    Xh = np.hstack([rng.normal(size=(25, 3)) @ R0, np.ones((25, 1))])
    pixels = rng.uniform(0, 640, size=(25, 2))

    def residuals(t):
        return properties._residuals(properties._camera(t, R0), Xh, pixels)

    numeric = approx_derivative(residuals, theta, method="3-point")
    P, dP = properties._camera_and_derivatives(theta, R0)
    np.testing.assert_allclose(P, properties._camera(theta, R0), rtol=1e-12)
    exact = properties._residual_jacobian(P, dP, Xh)
    assert exact.shape == (50, 11)
    np.testing.assert_allclose(exact, numeric, rtol=1e-5, atol=1e-6 * np.abs(exact).max())
    # and the rotation's derivative alone, against a difference of rotations
    step = 1e-6
    for i in range(3):
        e = np.eye(3)[i] * step
        difference = (properties._rotation(w + e) - properties._rotation(w - e)) / (2 * step)
        np.testing.assert_allclose(properties._rotation_derivatives(w)[i], difference,
                                   atol=1e-7)


def test_a_part_names_the_section_that_teaches_it():
    """Every part is registered with its book section (the links of its messages), and a part
    registered without one, or with something that is not ``<page>.html#<anchor>``, is
    refused with a message that says what was expected."""
    import types

    from coursecheck.parts._notebook import Notebook
    from coursecheck.public import CHAPTERS, book_section

    for pid, part in PARTS.items():
        page, _, anchor = part.book.partition("#")
        assert page.endswith(".html") and anchor, pid
        assert book_section(pid) == CHAPTERS + part.book
    module = types.ModuleType("ps9_sections")
    sys.modules[module.__name__] = module
    try:
        notebook = Notebook(module.__name__)

        @notebook.function
        def double(x):
            return 2 * np.asarray(x)

        module.double = double
        with pytest.raises(TypeError, match="book"):
            notebook.part("ps9_double", "double", lambda rng: [])
        with pytest.raises(ValueError, match=r"'<page>.html#<anchor>'.*got 'intro'"):
            notebook.part("ps9_double", "double", lambda rng: [], book="intro")
        notebook.part("ps9_double", "double", lambda rng: [], book="intro.html#chapters")
        assert notebook.parts["ps9_double"].book == "intro.html#chapters"
    finally:
        del sys.modules[module.__name__]
    with pytest.raises(KeyError, match="no part 'ps0_nothing'"):
        book_section("ps0_nothing")
