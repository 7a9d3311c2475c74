"""Measure the learning loop on the synthetic class (a script, not a test).

For every assignment, the submissions of the synthetic class (``tests/exercises_class.py``:
correct, blank, one per catalogued mistake, the partial variants) are run in this process, cell
by cell, like a student runs the notebook before hand-in (the self-check cells import the
``selfcheck.py`` shipped next to the source notebook). It prints:

* the share of mistake submissions whose self-check fails before hand-in, on a part the mistake
  breaks (goal: all), and the share whose self-check message names the mistake;
* the share of mistake submissions whose graded feedback (``scoring.format_feedback`` on the
  student's hidden cases) names the mistake (goal: all);
* what a resubmission earns that pastes the values of attempt k into attempt k + 1: a lookup
  table of attempt k's hidden inputs and expected outputs (more than the feedback shows), scored
  on attempt k + 1's cases (goal: no points);
* the correct submissions' and the blank submissions' self-check outcomes (all pass; all say
  ``not answered yet``).

Run: ``PATH=$PWD/.venv/bin:$PATH python tests/bench/bench_learning_loop.py``.
"""

from __future__ import annotations

import contextlib
import io
import json
import re
import sys
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path[:0] = [str(ROOT / "tests"), str(ROOT / "exercises")]

import nbformat  # noqa: E402
import numpy as np  # noqa: E402
from coursecheck import kernel, scoring, seeding  # noqa: E402
from coursecheck.parts import ASSIGNMENTS, PARTS, parts_of  # noqa: E402
from exercises_class import MISTAKE_VARIANTS, PARTIAL_VARIANTS, solution_cells  # noqa: E402

SOURCE = ROOT / "exercises" / "source"
_BEGIN = re.compile(r"^(\s*)### BEGIN SOLUTION\s*$")


def blank_cells(nb) -> dict:
    """grade id -> the release's version of a solution cell (the solution replaced by
    ``raise NotImplementedError()``, as nbgrader writes it)."""
    out = {}
    for cell in nb.cells:
        meta = cell.metadata.get("nbgrader", {})
        if meta.get("solution") and cell.cell_type == "code":
            lines, keep, skipping = cell.source.splitlines(), [], False
            for line in lines:
                m = _BEGIN.match(line)
                if m:
                    indent = m.group(1)
                    keep += [f"{indent}# YOUR CODE HERE", f"{indent}raise NotImplementedError()"]
                    skipping = True
                elif "### END SOLUTION" in line:
                    skipping = False
                elif not skipping:
                    keep.append(line)
            out[meta["grade_id"]] = "\n".join(keep)
    return out


def run_self_checks(nb, replace: dict) -> dict:
    """Run the notebook's code cells in order (solution cells from ``replace``); return
    part id -> the self-check's message ("" when it passed)."""
    namespace: dict = {"__name__": "__main__"}
    found = {}
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()), \
            warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for cell in nb.cells:
            if cell.cell_type != "code":
                continue
            meta = cell.metadata.get("nbgrader", {})
            gid = meta.get("grade_id", "")
            source = replace.get(gid, cell.source)
            if meta.get("grade") and not meta.get("solution"):
                continue  # the graded cells run at grading time, not here
            try:
                exec(compile(source, f"<{gid}>", "exec"), namespace)  # our own notebooks
                if gid.endswith("_selfcheck"):  # it printed its verdict and went on
                    part = gid[: -len("_selfcheck")]
                    verdict = sys.modules["selfcheck"].verdicts()[part]
                    found[part] = "" if verdict.status == "pass" else verdict.message
            except Exception as exc:  # a failing self-check (or a broken cell) is measured
                if gid.endswith("_selfcheck"):
                    found[gid[: -len("_selfcheck")]] = f"{type(exc).__name__}: {exc}"
    return found


def feedback_names(student: str, assignment: str, mistake: str) -> tuple[bool, list]:
    """Whether the graded feedback of some part the mistake breaks names it; the broken parts."""
    named, broken = False, []
    for pid, part in parts_of(assignment).items():
        if mistake not in part.mistakes:
            continue
        seed = seeding.seed_for(student, assignment, pid)
        cases = scoring.cases_for(pid, seed)
        result = scoring.score(pid, seed, kernel.evaluate(part.mistakes[mistake], cases))
        if result.fraction < 1:
            broken.append(pid)
            named = named or f"({mistake})" in scoring.format_feedback(result)
    return named, broken


def pasted_points(student: str, attempt: int) -> tuple[float, float]:
    """Points (earned, possible) on attempt + 1 of a lookup table of attempt's cases."""
    earned = possible = 0.0
    for pid, part in PARTS.items():
        if part.kind != "function":
            continue
        seed_k = seeding.seed_for(student, part.assignment, pid, attempt=attempt)
        seed_next = seeding.seed_for(student, part.assignment, pid, attempt=attempt + 1)
        cases = scoring.cases_for(pid, seed_k)
        table = {json.dumps(c["args"]): e["value"]
                 for c, e in zip(cases, scoring.expected_for(pid, cases), strict=True)}
        fallback = next(iter(table.values()))

        def pasted(*args, table=table, fallback=fallback):
            return np.asarray(table.get(json.dumps([np.asarray(a).tolist() for a in args]),
                                        fallback))

        result = scoring.score(pid, seed_next,
                               kernel.evaluate(pasted, scoring.cases_for(pid, seed_next)))
        earned += result.fraction
        possible += 1
    return earned, possible


def main() -> int:
    start = time.perf_counter()
    sys.path.insert(0, "")
    totals = {"mistakes": 0, "selfcheck_fails": 0, "selfcheck_names": 0, "feedback_names": 0,
              "correct_pass": 0, "correct": 0, "blank_says": 0, "blank_parts": 0,
              "partial_fails": 0, "partial": 0}
    missed = []
    for assignment in ASSIGNMENTS:
        folder = SOURCE / assignment
        sys.path.insert(0, str(folder))
        sys.modules.pop("selfcheck", None)
        nb = nbformat.read(folder / f"{assignment}.ipynb", as_version=4)
        solutions = solution_cells(nb)
        correct = run_self_checks(nb, solutions)
        totals["correct"] += len(correct)
        totals["correct_pass"] += sum(1 for m in correct.values() if not m)
        blank = run_self_checks(nb, blank_cells(nb))
        totals["blank_parts"] += len(blank)
        totals["blank_says"] += sum("not answered yet (NotImplementedError)" in m
                                    for m in blank.values())
        for mistake, cells in MISTAKE_VARIANTS[assignment].items():
            student = f"mistake-{mistake}"
            replace = dict(solutions, **{f"{f}_code": code for f, code in cells.items()})
            messages = run_self_checks(nb, replace)
            named, broken = feedback_names(student, assignment, mistake)
            if not broken:
                continue  # the variant breaks nothing graded in this assignment
            totals["mistakes"] += 1
            fails = [pid for pid in broken if messages.get(pid)]
            totals["selfcheck_fails"] += bool(fails)
            totals["selfcheck_names"] += any(f"({mistake})" in messages[p] for p in fails)
            totals["feedback_names"] += named
            if not fails or not named:
                missed.append(f"{assignment}/{mistake}: self-check fails on {fails}, "
                              f"feedback names it: {named}")
        for function, code in PARTIAL_VARIANTS.get(assignment, {}).values():
            messages = run_self_checks(nb, dict(solutions, **{f"{function}_code": code}))
            totals["partial"] += 1
            totals["partial_fails"] += any(messages.get(pid) for pid, p in PARTS.items()
                                           if p.call == function)
        sys.path.remove(str(folder))
    earned, possible = pasted_points("bench-student", 0)
    t = totals
    print(f"mistake submissions: {t['mistakes']} (every catalogued mistake that breaks a part)")
    print(f"  self-check fails before hand-in: {t['selfcheck_fails']}/{t['mistakes']} "
          f"({100 * t['selfcheck_fails'] / t['mistakes']:.0f}%)")
    print(f"  self-check message names the mistake: {t['selfcheck_names']}/{t['mistakes']} "
          f"({100 * t['selfcheck_names'] / t['mistakes']:.0f}%)")
    print(f"  graded feedback names the mistake: {t['feedback_names']}/{t['mistakes']} "
          f"({100 * t['feedback_names'] / t['mistakes']:.0f}%)")
    print(f"partial submissions whose self-check fails: {t['partial_fails']}/{t['partial']}")
    print(f"correct submissions: {t['correct_pass']}/{t['correct']} self-checks pass")
    print(f"blank submissions: {t['blank_says']}/{t['blank_parts']} self-checks say "
          "'not answered yet (NotImplementedError)'")
    print(f"pasting attempt 0's hidden values into attempt 1: {earned:g} of {possible:g} "
          f"part credits ({100 * earned / possible:.1f}%)")
    for line in missed:
        print("  missed:", line)
    print(f"({time.perf_counter() - start:.1f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
