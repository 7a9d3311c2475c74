"""Answers graded by symbolic equivalence: the protocol's ``{"expr": tree}`` result, the kernel's
encoder, the trusted rebuild and comparison, and attacks on each of them."""

from __future__ import annotations

import ast
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import sympy as sp
from coursecheck import compare, kernel, scoring
from coursecheck.compare import NotEquivalent, Symbolic, rebuild
from coursecheck.kernel import encode_expr
from coursecheck.parts import PARTS

from autograder import protocol
from autograder.protocol import Malformed, Rejected, check_expr, check_results, parse_line

ROOT = Path(__file__).resolve().parents[1]
SYMBOLIC = sorted(pid for pid, part in PARTS.items() if isinstance(part.compare, Symbolic))

x, y = sp.symbols("x y")
POSITIVE = Symbolic.from_ranges({"x": (0.5, 2.0), "y": (0.5, 2.0)})
REAL = Symbolic.from_ranges({"x": (0.5, 2.0, True), "y": (-2.0, 2.0)})


def _same(comparator, got, expected, **kw):
    return comparator.verdict(encode_expr(got), encode_expr(expected), **kw)


# --------------------------------------------------------------------------------------------
# the parts
# --------------------------------------------------------------------------------------------


def test_the_sympy_parts_are_graded_symbolically():
    assert len(SYMBOLIC) >= 5
    for pid in SYMBOLIC:
        part = PARTS[pid]
        assert part.kind == "sympy" and part.public_make_cases is not None
        (case,) = scoring.cases_for(pid, 11)
        assert set(case) == {"expr"}
        # the public cases are values at points, so the self-check gives no expression away
        assert all("subs" in c for c in part.public_make_cases(__import__("numpy").random
                                                                .default_rng(0)))


@pytest.mark.parametrize("pid", SYMBOLIC)
def test_reference_in_another_form_scores_full_marks(pid):
    """Numerator and denominator multiplied out by 1 + s^2: another form of the same answer."""
    part = PARTS[pid]
    s = sorted(part.reference.free_symbols, key=str)[0]

    def another_form(e):
        return sp.expand(sp.numer(e) * (1 + s**2)) / sp.expand(sp.denom(e) * (1 + s**2))

    # A part's answer is a Matrix or, like ps4's horizon height, a scalar expression.
    reference = part.reference
    other = (reference.applyfunc(another_form) if isinstance(reference, sp.MatrixBase)
             else another_form(reference))
    assert other != part.reference
    cases = scoring.cases_for(pid, 5)
    result = scoring.score_cases(pid, cases, kernel.evaluate(other, cases))
    assert result.fraction == 1.0, result.messages


@pytest.mark.parametrize("pid", SYMBOLIC)
def test_a_tiny_perturbation_fails_although_it_agrees_at_every_sample(pid):
    part = PARTS[pid]
    some_symbol = sorted(part.reference.free_symbols, key=str)[0]
    reference = part.reference
    ones = sp.ones(*reference.shape) if isinstance(reference, sp.MatrixBase) else 1
    wrong = reference + ones * some_symbol / 10**30
    cases = scoring.cases_for(pid, 5)
    result = scoring.score_cases(pid, cases, kernel.evaluate(wrong, cases))
    assert result.fraction == 0.0
    text = scoring.format_feedback(result)
    assert "agrees with the reference at the sample points" in text
    assert "Read: http" in text


def test_the_stated_assumptions_decide():
    # sqrt(x^2) = x holds for positive x only; Abs(y) = y does not hold for real y
    assert _same(POSITIVE, sp.sqrt(x**2), x)[0]
    assert not _same(REAL, sp.Abs(y), y)[0]
    assert _same(REAL, sp.Abs(y) ** 2, y**2)[0]


def test_a_number_typed_in_is_another_expression():
    equal, message = _same(REAL, sp.Float(0.5) * x, x / 2)
    assert equal  # 0.5 is read as written, 1/2
    equal, message = _same(REAL, sp.Float(0.3333333) * x, x / 3)
    assert not equal and "another function of the symbols" in message


def test_shape_and_undefined_symbols_are_named():
    equal, message = _same(REAL, sp.Matrix([x, y]), sp.Matrix([[x, y]]))
    assert not equal and "shape (2, 1)" in message
    equal, message = _same(REAL, x + sp.Symbol("lam"), x)
    assert not equal and "lam" in message and "does not define" in message


def test_a_mistake_of_a_symbolic_part_is_named():
    pid = "ps5_zoomed_pixel"
    wrong = PARTS[pid].mistakes["zoom_backwards"]
    cases = scoring.cases_for(pid, 2)
    result = scoring.score_cases(pid, cases, kernel.evaluate(wrong, cases))
    assert result.fraction == 0.0 and result.mistakes == ["zoom_backwards"]
    assert "K2 K1^-1 h(xi)" in scoring.format_feedback(result)


# --------------------------------------------------------------------------------------------
# the wire format
# --------------------------------------------------------------------------------------------


def test_a_tree_round_trips_through_a_result_line():
    tree = encode_expr(sp.Matrix([[sp.cos(x) ** 2 / 3, sp.pi * sp.exp(-y)], [0.25, -7]]))
    line = protocol.result_line("p", [{"expr": tree}])
    assert parse_line(line) == ("p", [{"expr": tree}])
    symbols = {"x": sp.Symbol("x", real=True), "y": sp.Symbol("y", real=True)}
    back = rebuild(tree, symbols)
    assert back == sp.ImmutableMatrix([[sp.cos(symbols["x"]) ** 2 / 3,
                                        sp.pi * sp.exp(-symbols["y"])],
                                       [sp.Rational(1, 4), -7]])


def test_a_huge_tree_is_refused_on_both_sides():
    wide = ["Add", *(["Symbol", f"x{i}"] for i in range(protocol.MAX_EXPR_NODES))]
    with pytest.raises(Malformed, match="nodes"):
        check_expr(wide)
    with pytest.raises(Rejected, match="parts"):
        encode_expr(sp.Add(*sp.symbols(f"x0:{protocol.MAX_EXPR_NODES}")))


def test_a_deep_tree_is_refused_on_both_sides():
    deep: list | int = 1
    for _ in range(protocol.MAX_EXPR_DEPTH + 5):
        deep = ["sin", deep]
    with pytest.raises(Malformed, match="deeper"):
        check_expr(deep)
    expr = x
    for _ in range(protocol.MAX_EXPR_DEPTH + 5):
        expr = sp.sin(expr)
    assert "nested deeper" in kernel.evaluate(expr, [{"expr": {}}])[0]["error"]
    # deeper than Python's recursion limit in the JSON text itself
    text = '{"part": "p", "results": [{"expr": ' + '["sin", ' * 100_000 + "1" \
        + "]" * 100_000 + "}]}"
    with pytest.raises(Malformed):
        parse_line(text)


@pytest.mark.parametrize("node", [
    ["eval", "1 + 1"], ["Function", "f"], ["__import__", "os"], ["Integral", 1, 2],
    ["Add", 1], ["Pow", 1], ["Symbol"], ["Symbol", 3], ["Matrix", 1, 1, ["Matrix", 1, 1, 2]],
    ["Rational", 1, 0], ["Rational", 1.5, 2], ["Integer", 10**41], ["Float", "1e400"],
    {"Add": [1, 2]}, "x", True, None, [], [1, 2],
])
def test_unknown_or_malformed_nodes_are_refused(node):
    with pytest.raises(Malformed):
        check_results([{"expr": node}])


@pytest.mark.parametrize("name", ["__import__", "_x", "os.system", "x y", "", "a" * 41,
                                  "x\x00", "λ", "1x"])
def test_symbol_names_must_be_plain_identifiers(name):
    with pytest.raises(Malformed, match="identifier"):
        check_expr(["Symbol", name])
    result = kernel.evaluate(sp.Symbol(name) + 1 if name else sp.Symbol("a") + sp.Dummy(),
                             [{"expr": {}}])
    assert "error" in result[0]


def test_the_kernel_refuses_what_the_tree_cannot_say():
    for answer in (sp.I * x, sp.Function("g")(x), sp.Integral(x, x), sp.oo * x, sp.nan,
                   lambda: x, "x + 1", [x]):
        (res,) = kernel.evaluate(answer, [{"expr": {}}])
        assert "error" in res, answer


def test_a_forged_tree_from_a_jail_is_an_error_not_a_crash():
    pid = SYMBOLIC[0]
    cases = scoring.cases_for(pid, 1)
    result = scoring.score_cases(pid, cases, [{"expr": ["eval", "__import__('os')"]}])
    assert result.fraction == 0.0
    assert "malformed expression" in scoring.format_feedback(result)


def test_big_exponents_and_slow_simplification_are_bounded():
    equal, message = _same(REAL, x ** 1000, x ** 1000)
    assert not equal and "exponent" in message
    # equal, but only expanding two polynomials of degree 32 in four variables shows it
    a, b, c, d = sp.symbols("a b c d")
    heavy = (a + b + c + d) ** 16 * (a - b + c - d) ** 16 - ((a + c) ** 2 - (b + d) ** 2) ** 16
    quick = Symbolic.from_ranges({s: (-1.0, 1.0) for s in "abcd"}, timeout=0.2)
    equal, message = quick.verdict(encode_expr(a + heavy), encode_expr(a))
    assert not equal and "too complex" in message
    # 16 MiB on top of what the child inherits, and time to spare: the memory limit ends it.
    # In a fresh process: the child may first fill the free part of the heap it inherits,
    # which after other tests can be hundreds of MiB.
    out = subprocess.run([sys.executable, "-c", MEMORY_PROBE], capture_output=True, text=True,
                         timeout=300, env={**os.environ, "PYTHONPATH": os.pathsep.join(
                             [str(ROOT / "exercises"), str(ROOT / "lib")])})
    assert out.returncode == 0, out.stderr
    equal, message, ordinary = json.loads(out.stdout)
    assert not equal and "too complex" in message and "too large" in message, message
    assert ordinary  # a small budget still leaves room for the work an ordinary answer needs


#: The memory case of the test above, run in a fresh interpreter.
MEMORY_PROBE = """
import json
import os
import subprocess
import sys
import sympy as sp
from coursecheck.compare import Symbolic
from coursecheck.kernel import encode_expr
a, b, c, d = sp.symbols("a b c d")
heavy = (a + b + c + d) ** 16 * (a - b + c - d) ** 16 - ((a + c) ** 2 - (b + d) ** 2) ** 16
tight = Symbolic.from_ranges({s: (-1.0, 1.0) for s in "abcd"}, memory=16 * 1024**2,
                             timeout=120.0)
equal, message = tight.verdict(encode_expr(a + heavy), encode_expr(a))
ordinary = tight.verdict(encode_expr(sp.sqrt(a**2) + b - b), encode_expr(sp.Abs(a)))[0]
print(json.dumps([equal, message, ordinary]))
"""


def test_the_trusted_side_never_parses_or_evaluates_text():
    """compare.py rebuilds from constructors: no sympify, parse_expr, eval, exec or lambdify."""
    tree = ast.parse((ROOT / "exercises" / "coursecheck" / "compare.py").read_text())
    called = {n.func.attr if isinstance(n.func, ast.Attribute) else getattr(n.func, "id", "")
              for n in ast.walk(tree) if isinstance(n, ast.Call)}
    assert not called & {"sympify", "S", "parse_expr", "eval", "exec", "lambdify", "srepr",
                         "__import__"}
    with pytest.raises(NotEquivalent, match="does not define"):
        rebuild(["Symbol", "os"], {})


def test_trees_are_plain_json():
    tree = encode_expr(sp.Matrix([sp.sqrt(2) * x / 7, sp.E ** y]))
    assert json.loads(json.dumps(tree)) == tree
    assert compare.MAX_EXPONENT >= 2


def _verdict_in(queue):
    queue.put(_same(POSITIVE, sp.sqrt(x**2) + y, x + y))


def test_works_inside_a_daemonic_worker_process():
    """A cluster worker may be daemonic, where multiprocessing may start no children."""
    import multiprocessing

    context = multiprocessing.get_context("fork")
    queue = context.Queue()
    worker = context.Process(target=_verdict_in, args=(queue,), daemon=True)
    worker.start()
    assert queue.get(timeout=60) == (True, "")
    worker.join()
