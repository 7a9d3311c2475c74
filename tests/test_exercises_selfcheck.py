"""Self-checks before hand-in (coursecheck.selfcheck, coursecheck.public): the public cases, the
data that ships with a release, and what a student sees when an answer is wrong; attempts."""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from coursecheck import kernel, properties, public, scoring, seeding, selfcheck
from coursecheck.mistakes import MISTAKES
from coursecheck.parts import ASSIGNMENTS, PARTS
from projective_camera import reprojection_errors

ROOT = Path(__file__).resolve().parents[1]
SOURCE = ROOT / "exercises" / "source"


def data_of(assignment: str) -> dict:
    return json.loads((SOURCE / assignment / "selfcheck.json").read_text(encoding="utf-8"))


def failure(pid: str, answer) -> str:
    data = data_of(PARTS[pid].assignment)
    with pytest.raises(selfcheck.SelfCheckFailed) as info:
        selfcheck.self_check(pid, answer, data)
    return str(info.value)


def differs_publicly(pid: str, name: str) -> bool:
    data = data_of(PARTS[pid].assignment)
    return any(name in case["mistakes"] for case in data["parts"][pid]["cases"])


def test_every_part_has_public_cases_that_are_not_hidden_ones():
    for pid in PARTS:
        cases = public.public_cases(pid)
        assert cases == public.public_cases(pid), pid  # fixed, the same for everybody
        assert len(cases) >= 3, pid
        for student in ("alice", "bob"):
            hidden = scoring.cases_for(pid, seeding.seed_for(student, PARTS[pid].assignment, pid))
            assert not any(c in hidden for c in cases), (pid, student)


#: Tolerances for a noisy public scene's data: its bound is rounded to 9 digits after a search
#: (one step of the 9th digit), and the values of mistakes such as the plain DLT on it move by
#: up to 1e-9 relative when the input moves by one ulp (measured), so by more on another CPU.
BOUND_TOL, NOISY_MISTAKE_TOL = 2e-9, 1e-6


def assert_same_data(shipped, fresh, where: str = "", rel_tol: float = 1e-11) -> None:
    """Assert that two JSON values are equal, floats within one unit of their 12th significant
    digit (another CPU's BLAS and libm may move a value across a rounding boundary of
    ``generators.portable``); keys, lengths, strings, booleans and None exactly. The bound and
    the mistakes of a noisy scene are compared within their own tolerances (see above)."""
    if isinstance(shipped, bool) or isinstance(fresh, bool) or not (
            isinstance(shipped, (int, float)) and isinstance(fresh, (int, float))):
        assert type(shipped) is type(fresh), f"{where}: {shipped!r} != {fresh!r}"
    if isinstance(shipped, dict):
        assert sorted(shipped) == sorted(fresh), f"{where}: keys {sorted(shipped)} != " \
                                                 f"{sorted(fresh)}"
        noisy = "bound" in shipped
        for key in shipped:
            tol = {"bound": BOUND_TOL, "mistakes": NOISY_MISTAKE_TOL}.get(key, rel_tol) \
                if noisy else rel_tol
            assert_same_data(shipped[key], fresh[key], f"{where}/{key}", tol)
    elif isinstance(shipped, list):
        assert len(shipped) == len(fresh), f"{where}: {len(shipped)} items != {len(fresh)}"
        for i, (a, b) in enumerate(zip(shipped, fresh, strict=True)):
            assert_same_data(a, b, f"{where}[{i}]", rel_tol)
    elif isinstance(shipped, float) or isinstance(fresh, float):
        assert math.isclose(shipped, fresh, rel_tol=rel_tol, abs_tol=1e-14), \
            f"{where}: {shipped!r} != {fresh!r}"
    else:
        assert shipped == fresh, f"{where}: {shipped!r} != {fresh!r}"


def test_the_shipped_data_is_up_to_date_and_holds_only_public_cases():
    for assignment in ASSIGNMENTS:
        data = data_of(assignment)
        assert_same_data(data, json.loads(json.dumps(public.selfcheck_data(
            assignment, book_base=data["book_base"]))), assignment)
        for pid, part in data["parts"].items():
            plain = [{k: v for k, v in c.items() if k not in ("expected", "mistakes", "bound")}
                     for c in part["cases"]]
            assert_same_data(plain, public.public_cases(pid), pid)
        module = (SOURCE / assignment / "selfcheck.py").read_text(encoding="utf-8")
        assert module == (ROOT / "exercises" / "coursecheck" / "selfcheck.py").read_text(
            encoding="utf-8")


def _floats(value):
    if isinstance(value, float):
        yield value
    elif isinstance(value, dict):
        for item in value.values():
            yield from _floats(item)
    elif isinstance(value, list):
        for item in value:
            yield from _floats(item)


def _last_ulp_moved(value):
    """The value as another CPU might compute it: every float one ulp away."""
    if isinstance(value, float):
        return float(np.nextafter(value, np.inf))
    if isinstance(value, dict):
        return {k: _last_ulp_moved(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_last_ulp_moved(v) for v in value]
    return value


def test_the_shipped_data_comparison_ignores_the_last_ulp_but_not_a_stale_case():
    data = data_of("ps3_rotations_extrinsics")
    assert_same_data(data, _last_ulp_moved(data))  # another CPU's last bits
    pid = "ps3_world_to_camera"
    changed = json.loads(json.dumps(data))
    changed["parts"][pid]["cases"][-1]["args"][1][0] *= 1 + 1e-9
    with pytest.raises(AssertionError, match=r"ps3_world_to_camera/cases\[\d+\]/args"):
        assert_same_data(changed, data, "ps3")
    missing = json.loads(json.dumps(data))
    del missing["parts"][pid]
    with pytest.raises(AssertionError, match="keys"):
        assert_same_data(missing, data)
    renamed = json.loads(json.dumps(data))
    renamed["mistakes"][next(iter(renamed["mistakes"]))] += " (old wording)"
    with pytest.raises(AssertionError, match="old wording"):
        assert_same_data(renamed, data)


def test_cases_and_shipped_results_hold_no_bits_beyond_12_significant_digits():
    """What a generator computes through BLAS or libm is rounded (generators.portable), so the
    hidden cases of a seed and the shipped data are the same on every CPU."""
    for assignment in ASSIGNMENTS:
        shipped = list(_floats(data_of(assignment)["parts"]))
        assert shipped and all(float(f"{x:.12g}") == x for x in shipped), assignment
    for pid in PARTS:
        drawn = list(_floats(scoring.cases_for(pid, 12345))) + list(
            _floats(public.public_cases(pid)))
        assert all(float(f"{x:.12g}") == x for x in drawn), pid


def test_chapters_edge_cases_are_public():
    cases = {json.dumps(c["args"]) for c in public.public_cases("ps1_projectively_equal")}
    assert json.dumps([[1.0, 2.0, 0.0], [-3.0, -6.0, 0.0]]) in cases  # at infinity, alpha < 0
    rot = [c["args"][0] for c in public.public_cases("ps3_is_rotation")]
    assert any(np.linalg.det(np.array(r)) < 0 and np.allclose(np.array(r).T @ r, np.eye(3))
               for r in rot)  # a reflection
    P = np.array(public.public_cases("ps5_decompose_K")[0]["args"][0])
    assert np.linalg.det(P[:, :3]) < 0


@pytest.mark.parametrize("pid", sorted(PARTS))
def test_the_solution_passes_and_every_mistake_fails_its_self_check_named(pid, capsys):
    part = PARTS[pid]
    data = data_of(part.assignment)
    selfcheck.self_check(pid, part.reference, data)
    assert "public cases pass" in capsys.readouterr().out
    for name, wrong in part.mistakes.items():
        if not differs_publicly(pid, name):
            continue  # a mistake of a shared function that this part does not show
        text = failure(pid, wrong)
        flat = " ".join(text.split())  # the message is wrapped at 100 characters
        assert f"({name})" in text and MISTAKES[name].description.rstrip(".") in flat
        assert "Read: http" in text and data["parts"][pid]["book"] in text


def test_every_mistake_fails_some_self_check():
    for name in MISTAKES:
        assert any(differs_publicly(pid, name) for pid, p in PARTS.items()
                   if name in p.mistakes), name


def _noisy_case(pid: str) -> dict:
    (case,) = [c for c in data_of(PARTS[pid].assignment)["parts"][pid]["cases"] if "bound" in c]
    return case


@pytest.mark.parametrize("pid", ["ps7_dlt_projection", "ps7_rms_error"])
def test_a_noisy_public_scene_is_judged_by_the_hidden_tests_bound(pid):
    """The self-check's numpy-only judgement of the noisy scene is the hidden tests' own, for
    the reference, for cameras around it and for every mistake."""
    part, case = PARTS[pid], _noisy_case(pid)
    X, pixels = (np.array(a, dtype=float) for a in case["args"])
    reference = np.asarray(part.reference(X, pixels), dtype=float)
    answers = {"reference": reference, **{n: np.asarray(v(X, pixels), dtype=float)
                                          for n, v in part.mistakes.items()}}
    rng = np.random.default_rng(7)
    if pid == "ps7_dlt_projection":
        for k, scale in enumerate((1e-6, 1e-5, 1e-4, 1e-3)):  # from well inside to outside
            answers[f"moved {k}"] = reference * (1 + scale * rng.normal(size=reference.shape))
    else:
        bound = case["bound"]
        for value in (bound["min"] * 0.999, bound["min"] * 1.001, bound["max"] * 0.999,
                      bound["max"] * 1.001):
            answers[f"rms {value:.6g}"] = np.array(value)
    verdicts = {}
    for name, got in answers.items():
        hidden = properties.accepts(part.compare, got, reference, case)
        assert selfcheck.within_bound(got, case) == hidden, name
        verdicts[name] = hidden
        if pid == "ps7_dlt_projection" and got.shape == (3, 4):
            # the one computation both use, against the library's reprojection errors
            errors = reprojection_errors(got, X, pixels)
            assert math.isclose(selfcheck.sum_of_squares(got, X, pixels),
                                float(np.sum(errors ** 2)), rel_tol=1e-12)
    assert verdicts["reference"]
    assert not verdicts["no_hartley_normalisation"]  # the plain DLT, 4 px noise, 5-7 m away
    assert len(set(verdicts.values())) == 2  # both verdicts occur among the moved answers
    if pid == "ps7_rms_error":
        assert not verdicts["mean_instead_of_rms"]


def test_a_noisy_scene_failure_says_what_the_camera_reaches_and_what_is_allowed():
    pid = "ps7_dlt_projection"
    case = _noisy_case(pid)
    text = failure(pid, PARTS[pid].mistakes["no_hartley_normalisation"])
    ssr = selfcheck.sum_of_squares(PARTS[pid].mistakes["no_hartley_normalisation"](
        *(np.array(a) for a in case["args"])), *case["args"])
    assert f"sum of squared reprojection errors: {ssr:.6g} px^2" in text
    assert f"at most allowed: {case['bound']['max']:.6g} px^2" in text
    assert "(no_hartley_normalisation)" in text and "returned" not in text
    text = failure("ps7_rms_error", PARTS["ps7_rms_error"].mistakes["mean_instead_of_rms"])
    assert "(mean_instead_of_rms)" in text
    assert re.search(r"a sound estimate's: [\d.]+ to [\d.]+ px", text)


def test_projective_equality_by_dividing_by_w_fails_the_self_check():
    def are_projectively_equal(a, b):
        return bool(np.allclose(a / a[-1], b / b[-1]))

    text = failure("ps1_projectively_equal", are_projectively_equal)
    assert "(divide_by_last)" in text
    assert "returned False\nexpected True" in text


def test_the_message_aligns_rows_and_marks_the_differing_entries():
    text = failure("ps1_from_homogeneous", lambda X: X[:, :-1])
    lines = text.splitlines()
    got = next(i for i, line in enumerate(lines) if "returned [" in line)
    assert "expected [" in lines[got + 1]
    assert lines[got].index("[") == lines[got + 1].index("[")  # aligned
    assert "^" in lines[got + 2]
    assert lines[got].endswith("]") and "..." not in text  # nothing cut


def test_a_stack_of_matrices_is_shown_whole_with_the_count_that_differ():
    expected = np.stack([np.eye(3), 2 * np.eye(3)])
    got = expected.copy()
    got[1, 0, 2] = 7.0
    lines = selfcheck.aligned(got, expected, {"type": "allclose", "rtol": 1e-6, "atol": 1e-8})
    assert lines[0].startswith("returned: [[[1") and "7" in lines[0]
    assert lines[1].startswith("expected: [[[1") and "7" not in lines[1]
    assert lines[2] == "(1 of 18 entries differ)"


def test_nothing_is_cut_in_a_large_answer():
    big = {"parts": {"p": {"call": "f", "kind": "function", "arg_names": ["x"], "boolean": False,
                           "compare": {"type": "allclose", "rtol": 1e-6, "atol": 1e-8},
                           "book": "x.html#y",
                           "cases": [{"args": [0.0], "expected": np.zeros((30, 4)).tolist(),
                                      "mistakes": {}}]}},
           "mistakes": {}, "book_base": ""}
    wrong = np.zeros((30, 4))
    wrong[29, 3] = 7.5
    with pytest.raises(selfcheck.SelfCheckFailed) as info:
        selfcheck.self_check("p", lambda x: wrong, big)
    text = str(info.value)
    assert "row 29: returned [" in text and "7.5]" in text


def test_blank_exception_and_bad_values_say_so_in_one_sentence():
    def blank(points):
        raise NotImplementedError()

    assert failure("ps1_to_homogeneous", blank) == (
        "ps1_to_homogeneous: not answered yet (NotImplementedError)")

    def broken(points):
        value = points[7, 7]
        return value

    text = failure("ps1_to_homogeneous", broken)
    assert "raised IndexError:" in text and "value = points[7, 7]" in text
    assert "Traceback" not in text
    for answer, words in ((lambda X: None, "returned None"),
                          (lambda X: np.full((len(X), 3), np.nan), "NaN"),
                          (lambda X: sp.Matrix([[1, 2]]), "sympy object"),
                          (lambda X: "hello", "string")):
        text = failure("ps1_to_homogeneous", answer)
        sentence, link = text.split("\nRead: ")  # one sentence (wrapped at 100) and the link
        assert words in sentence and "\n" not in link and sentence.endswith("."), text
    text = failure("ps1_to_homogeneous", lambda X: np.ones((len(X), 7)))
    assert "shape" in text
    text = failure("ps1_scaled_transform", lambda: 1)
    assert "function" in text


def test_no_traceback_in_ipython():
    exc = selfcheck.SelfCheckFailed("ps1_x: not answered yet (NotImplementedError)")
    assert exc._render_traceback_() == [
        "Self-check failed: ps1_x: not answered yet (NotImplementedError)"]


def test_the_shipped_module_needs_only_numpy_and_sympy(tmp_path):
    """Run from a copy of the release folder, with the reference library and coursecheck
    impossible to import."""
    folder = tmp_path / "ps1_homogeneous"
    folder.mkdir()
    for name in ("selfcheck.py", "selfcheck.json"):
        (folder / name).write_bytes((SOURCE / "ps1_homogeneous" / name).read_bytes())
    script = """
import builtins, sys
real = builtins.__import__
def guard(name, *a, **k):
    if name.split(".")[0] in ("projective_camera", "coursecheck", "scipy"):
        raise ImportError(name)
    return real(name, *a, **k)
builtins.__import__ = guard
import numpy as np
from selfcheck import self_check, SelfCheckFailed
self_check("ps1_to_homogeneous", lambda X: np.hstack([X, np.ones((len(X), 1))]))
try:
    self_check("ps1_from_homogeneous", lambda X: X[:, :-1])
except SelfCheckFailed as exc:
    print("FAILED", "(drop_w_without_dividing)" in str(exc))
"""
    out = subprocess.run([sys.executable, "-c", script], cwd=folder, capture_output=True,
                         text=True, check=True, env={"PATH": "/usr/bin"})
    assert "FAILED True" in out.stdout, out.stdout + out.stderr


def test_every_book_link_points_at_a_section_of_the_book():
    def slug(title: str) -> str:
        return re.sub(r"[^a-z0-9]+", "-", title.lower()).strip("-")

    for pid in PARTS:
        page, anchor = PARTS[pid].book.split("#")
        text = (ROOT / "book" / page.replace(".html", ".md")).read_text(encoding="utf-8")
        # Sphinx writes a label's anchor in lower case
        labels = {x.lower() for x in re.findall(r"^\(([\w-]+)\)=", text, re.M)}
        headings = {slug(t) for t in re.findall(r"^#+ (.+)$", text, re.M)}
        assert anchor in labels or anchor in headings, (pid, anchor)


def test_attempts_draw_new_cases_and_copied_values_earn_nothing(tmp_path, monkeypatch):
    """A resubmission that hard-codes attempt 0's hidden cases and their expected outputs (more
    than the feedback shows) earns nothing on attempt 1 (with this test's own course secret)."""
    secret = tmp_path / "secret"
    secret.write_text("00" * 32 + "\n")
    monkeypatch.setenv("COURSECHECK_SECRET_FILE", str(secret))
    for pid, part in PARTS.items():
        if part.kind != "function":
            continue
        seed0 = seeding.seed_for("carol", part.assignment, pid, attempt=0)
        seed1 = seeding.seed_for("carol", part.assignment, pid, attempt=1)
        assert seed0 != seed1
        cases0 = scoring.cases_for(pid, seed0)
        table = {json.dumps(c["args"]): e["value"]
                 for c, e in zip(cases0, scoring.expected_for(pid, cases0), strict=True)}
        assert scoring.cases_for(pid, seed0) == cases0  # regrading an attempt: the same

        fallback = next(iter(table.values()))

        def pasted(*args, table=table, fallback=fallback):
            key = json.dumps([np.asarray(a).tolist() for a in args])
            return np.asarray(table.get(key, fallback))

        assert scoring.score(pid, seed0, kernel.evaluate(pasted, cases0)).fraction == 1.0
        result = scoring.score(pid, seed1, kernel.evaluate(pasted, scoring.cases_for(pid, seed1)))
        assert result.fraction == 0.0, (pid, result.messages)


def test_a_sympy_answer_by_name_blank_or_given():
    data = data_of("ps1_homogeneous")
    with pytest.raises(selfcheck.SelfCheckFailed, match="not answered yet"):
        selfcheck.self_check("ps1_scaled_transform", "e_of_scaled_never_assigned", data)
    globals()["e_of_scaled"] = PARTS["ps1_scaled_transform"].reference
    try:
        selfcheck.self_check("ps1_scaled_transform", "e_of_scaled", data)
    finally:
        del globals()["e_of_scaled"]


def test_the_student_guide_shows_a_real_self_check_message():
    """book/students.md quotes the self-check of an are_projectively_equal that divides by w
    exactly as the shipped self-check prints it."""
    def are_projectively_equal(a, b):
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        return bool(np.allclose(a / a[-1], b / b[-1]))

    data = data_of("ps1_homogeneous")
    with pytest.raises(selfcheck.SelfCheckFailed) as info:
        selfcheck.self_check("ps1_projectively_equal", are_projectively_equal, data)
    message = "\n".join(info.value._render_traceback_())
    guide = (ROOT / "book" / "students.md").read_text(encoding="utf-8")
    assert f"```text\n{message}\n```" in guide


def test_stock_check_draws_the_attempt_from_the_environment(monkeypatch, capsys):
    from coursecheck import check

    pid = "ps1_to_homogeneous"
    monkeypatch.setenv("COURSECHECK_STUDENT", "dora")
    monkeypatch.setenv("COURSECHECK_ASSIGNMENT", "ps1_homogeneous")
    monkeypatch.delenv("COURSECHECK_MODE", raising=False)
    calls = []
    monkeypatch.setattr(scoring, "cases_for",
                        lambda part, seed, real=scoring.cases_for: calls.append(seed)
                        or real(part, seed))
    for attempt in ("0", "2"):
        monkeypatch.setenv("COURSECHECK_ATTEMPT", attempt)
        check(pid, lambda X: np.hstack([X, np.ones((len(X), 1))]), points=1)
    seeds = sorted(set(calls), key=calls.index)
    assert seeds == [seeding.seed_for("dora", "ps1_homogeneous", pid, attempt=0),
                     seeding.seed_for("dora", "ps1_homogeneous", pid, attempt=2)]
    assert "4 of 4" in capsys.readouterr().out


def test_a_huge_answer_is_shown_by_its_shape_and_its_wrong_entries():
    pid = "ps1_to_homogeneous"
    cases = scoring.cases_for(pid, 3)
    text = scoring.format_feedback(scoring.score_cases(
        pid, cases, kernel.evaluate(lambda X: np.zeros((5000, 3)), cases)))
    assert "an array of shape (5000, 3)" in text and len(text) < 2000
    pid = "ps2_apply_transform"
    cases = scoring.cases_for(pid, 3)
    expected = scoring.expected_for(pid, cases)
    wrong = [{"value": (np.asarray(e["value"]) + (np.arange(np.size(e["value"])) % 2).reshape(
        np.shape(e["value"]))).tolist()} for e in expected]
    text = scoring.format_feedback(scoring.score_cases(pid, cases, wrong))
    assert "entries (0, 1)" in text and "(0, 0)" not in text  # only the wrong ones
