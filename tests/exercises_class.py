"""A synthetic class of submissions for an assignment, built from its source and release.

``make_class(course_dir, assignment)`` writes
``submitted/<student>/<assignment>/<assignment>.ipynb`` for

* ``correct``: the release with every solution cell replaced by the source's solution;
* ``blank``: the release notebook, unchanged;
* ``mistakes-<k>``: the correct submission with the solution cell of each function some
  mistakes corrupt replaced by the catalogued wrong variants (``MISTAKE_VARIANTS``, derived from
  ``coursecheck.mistakes.MISTAKES``). Every mistake that a visible test lets through somewhere
  is in exactly one such submission (one that every visible test catches is never named by the
  hidden tests, so it has no place in a class that checks the naming). The mistakes of one
  submission touch no common part (no part *uses* the functions of two of them), so each
  breaks and is named as if it were alone; the mistakes that can be named are grouped into
  as few submissions as that allows (:func:`mistake_groups`; each submission is a notebook
  that every grading test runs, and grading the class is most of several tests' time);
  :func:`holder` finds a mistake's submission,
* ``partial-<name>``: a variant right on only some hidden cases (``PARTIAL_VARIANTS``), which
  must get partial credit,

and returns, per student, the expected points of every autograded part. The expectation is
computed from the parts registry, not hard-coded: a mistake in function ``F`` loses exactly the
points of the parts whose ``Part.uses`` contain ``F`` (checked here by scoring the mistake on
the student's own hidden cases; a mistake right on some cases, such as dividing by w, keeps
partial credit there).

The course directory must hold ``source/<assignment>/`` and ``release/<assignment>/`` (run
``nbgrader generate_assignment`` first). Reused by the autograder's tests.

Computing the expectation (scoring every mistake on its student's hidden cases, running the
visible tests in this process) is most of ``make_class``'s time, and several test files build the
same class (stock nbgrader's release and the autograder's differ only in metadata that no code
cell reads). With ``cache`` (a folder, e.g. the session-wide one of the ``class_cache`` fixture
in ``tests/conftest.py``) each of those results is kept on disk, keyed by everything it is
computed from, and computed once per folder even by concurrent pytest-xdist workers (a lock
file per result).
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

import nbformat
from coursecheck.mistakes import MISTAKES, variant_source
from coursecheck.parts import ASSIGNMENTS, PARTS, notebook_of, parts_of

__all__ = ["MISTAKE_VARIANTS", "PARTIAL_VARIANTS", "Expected", "holder", "make_class",
           "mistake_groups", "part_points", "solution_cells"]

_SOLUTION_MARK = re.compile(r"^\s*### (BEGIN|END) SOLUTION\s*$")

def _mistake_variants() -> dict:
    """assignment -> mistake -> {function: the wrong solution cell}, from the catalogue."""
    out = {}
    for assignment in ASSIGNMENTS:
        functions = set(notebook_of(assignment).functions)
        # sympy answers are notebook variables, with a solution cell of their own
        functions |= {p.call for p in parts_of(assignment).values() if p.kind == "sympy"}
        out[assignment] = {
            m.name: {f: variant_source(m.name, f) for f in m.variants if f in functions}
            for m in MISTAKES.values() if any(f in functions for f in m.variants)
        }
    return out


#: assignment -> mistake name -> {function whose solution cell is replaced: the wrong cell},
#: derived from ``coursecheck.mistakes`` (each variant's own source).
MISTAKE_VARIANTS: dict[str, dict[str, dict[str, str]]] = _mistake_variants()


#: assignment -> student -> (function, code) of a variant that is right on only some hidden
#: cases; its expected points are computed by scoring it in this process on the student's cases.
PARTIAL_VARIANTS: dict[str, dict[str, tuple[str, str]]] = {
    "ps1_homogeneous": {
        "partial-divide_by_w": ("are_projectively_equal", '''
def are_projectively_equal(a, b):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    # right for finite points; at infinity this divides by zero (nan: never equal)
    return bool(np.allclose(a / a[-1], b / b[-1]))
'''),
    },
}


def _cached(cache, compute, *args):
    """``compute(*args)``, kept in the folder ``cache`` (``None``: no cache) as JSON under a key
    made of the function's name, its JSON arguments, the working directory (the visible tests
    run in it) and a digest of the course secret (it draws the hidden cases); ``compute`` must
    return JSON (tuples come back as lists)."""
    from coursecheck.seeding import course_secret

    if cache is None:
        return compute(*args)
    secret = hashlib.sha256(course_secret()).hexdigest()
    text = json.dumps([compute.__name__, os.getcwd(), secret, *args], sort_keys=True)
    key = f"{compute.__name__}-{hashlib.sha256(text.encode()).hexdigest()[:32]}"
    folder = Path(cache)
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{key}.json"
    with open(folder / f"{key}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # a concurrent worker waits for the one result
        try:
            if path.exists():
                stored = json.loads(path.read_text(encoding="utf-8"))
                if stored["args"] == text:
                    return stored["result"]
            result = compute(*args)
            partial = folder / f"{key}.json.partial"
            partial.write_text(json.dumps({"args": text, "result": result}), encoding="utf-8")
            partial.replace(path)
            return json.loads(path.read_text(encoding="utf-8"))["result"]
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)


def _code_cells(nb) -> list:
    """(grade id, source) of a notebook's code cells, in order: all that
    :func:`_visible_tests_pass` reads of it."""
    return [[cell.metadata.get("nbgrader", {}).get("grade_id"), cell.source]
            for cell in nb.cells if cell.cell_type == "code"]


def _partial_points(student: str, assignment: str, function: str, code: str, points: dict):
    import numpy as np
    from coursecheck.kernel import evaluate
    from coursecheck.scoring import cases_for, score
    from coursecheck.seeding import seed_for

    namespace = {"np": np}
    exec(compile(code, f"<{student}>", "exec"), namespace)  # our own test code
    out = {}
    for pid, pts in points.items():
        if function in PARTS[pid].uses:
            if PARTS[pid].call != function:
                raise ValueError(f"{pid}: partial variants must be the part's answer itself")
            seed = seed_for(student, assignment, pid)
            results = evaluate(namespace[function], cases_for(pid, seed))
            out[pid] = round(pts * score(pid, seed, results).fraction, 4)
        else:
            out[pid] = pts
    return out


def _visible_tests_pass(nb, parts: list) -> list:
    """Return the parts among ``parts`` whose visible tests pass in ``nb`` (a release notebook
    with its solution cells filled), running its code cells in order in this process."""
    return _visible_tests_pass_in(_code_cells(nb), parts)


def _visible_tests_pass_in(cells: list, parts: list) -> list:
    """:func:`_visible_tests_pass` of the code cells ``cells`` (:func:`_code_cells`)."""
    import contextlib
    import io
    import warnings

    namespace: dict = {"__name__": "__main__"}
    passed = []
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()), \
            warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for grade_id, source in cells:
            try:
                exec(compile(source, f"<{grade_id}>", "exec"), namespace)  # our notebook
            except Exception:  # a failing visible test is what we look for
                continue
            if grade_id in parts:
                passed.append(grade_id)
    return passed


def _mistake_points(student: str, assignment: str, mistake: str, points: dict):
    """The points the mistake earns on every part when its hidden tests run, scored in this
    process on the student's own hidden cases (a mistake may be right on some cases, e.g.
    dividing by w is right for finite points), and the parts whose feedback names it."""
    from coursecheck.kernel import evaluate
    from coursecheck.scoring import cases_for, score
    from coursecheck.seeding import seed_for

    out, named = {}, []
    for pid, pts in points.items():
        if mistake not in PARTS[pid].mistakes:
            out[pid] = pts
            continue
        seed = seed_for(student, assignment, pid)
        result = score(pid, seed, evaluate(PARTS[pid].mistakes[mistake], cases_for(pid, seed)))
        out[pid] = pts if result.fraction == 1 else round(pts * result.fraction, 4)
        if result.fraction < 1 and mistake in result.mistakes:
            named.append(pid)
    return out, named


@dataclass
class Expected:
    """What grading one synthetic submission must give.

    Attributes
    ----------
    parts : dict
        Autograded part id -> expected points.
    mistakes : dict
        Catalogued mistake the submission contains -> the parts it breaks (they lose points
        and, for at least one of them, the feedback must name the mistake).
    broken : list of str
        Every part that loses points (the union of ``mistakes``' parts, or a partial
        variant's).
    """

    parts: dict = field(default_factory=dict)
    mistakes: dict = field(default_factory=dict)
    broken: list = field(default_factory=list)

    @property
    def total(self) -> float:
        """The expected score of the autograded parts."""
        return float(sum(self.parts.values()))


def _notebook(course_dir: Path, step: str, assignment: str):
    path = Path(course_dir) / step / assignment / f"{assignment}.ipynb"
    if not path.exists():
        raise FileNotFoundError(f"{path} is missing (run nbgrader generate_assignment first)")
    return nbformat.read(path, as_version=4)


def part_points(nb) -> dict:
    """Return autograded part id -> points, read from a notebook's nbgrader metadata."""
    out = {}
    for cell in nb.cells:
        meta = cell.metadata.get("nbgrader", {})
        if cell.cell_type == "code" and meta.get("grade") and not meta.get("solution"):
            out[meta["grade_id"]] = float(meta["points"])
    return out


def solution_cells(nb) -> dict:
    """Return grade id -> source (solution markers removed) of a source notebook's solutions."""
    out = {}
    for cell in nb.cells:
        meta = cell.metadata.get("nbgrader", {})
        if meta.get("solution"):
            lines = [ln for ln in cell.source.splitlines() if not _SOLUTION_MARK.match(ln)]
            out[meta["grade_id"]] = "\n".join(lines)
    return out


def _fill(release, solutions: dict, replace: dict | None = None):
    nb = nbformat.from_dict(release)
    for cell in nb.cells:
        meta = cell.metadata.get("nbgrader", {})
        if meta.get("solution"):
            grade_id = meta["grade_id"]
            cell.source = (replace or {}).get(grade_id, solutions[grade_id])
    return nb


def _write(course_dir: Path, student: str, assignment: str, nb) -> None:
    """Write a submission: the notebook and, as a student hands in the whole folder, the
    release's other files (the self-check module and its public data)."""
    import shutil

    target = Path(course_dir) / "submitted" / student / assignment
    target.mkdir(parents=True, exist_ok=True)
    nbformat.write(nb, target / f"{assignment}.ipynb")
    for extra in sorted((Path(course_dir) / "release" / assignment).iterdir()):
        if extra.is_file() and extra.suffix != ".ipynb":
            shutil.copyfile(extra, target / extra.name)


def _touched(assignment: str, mistake: str) -> set:
    """The parts of ``assignment`` whose ``Part.uses`` name a function ``mistake`` replaces."""
    cells = set(MISTAKE_VARIANTS[assignment][mistake])
    return {pid for pid, part in parts_of(assignment).items() if cells & set(part.uses)}


def mistake_groups(assignment: str, mistakes=None) -> list:
    """Group the assignment's catalogued mistakes so that no two in a group touch a part, in as
    few groups as possible.

    A mistake touches the parts whose ``Part.uses`` name a function it replaces. The groups are
    a colouring of the graph of mistakes that touch a common part with the fewest colours: a
    search over the mistakes in a fixed order (those that touch most parts first, then by name)
    that puts each into the first group it fits or a new one, backtracking while fewer groups
    are possible, and stopping at the lower bound (the most mistakes touching one part). Each
    submission is a notebook that every grading test runs, so fewer groups is less of the
    suite's time; the first colouring with the fewest groups is taken, so the grouping is the
    same on every run.

    Parameters
    ----------
    assignment : str
        The assignment id.
    mistakes : iterable of str, optional
        The mistakes to group (default: every entry of ``MISTAKE_VARIANTS[assignment]``).

    Returns
    -------
    groups : list of list of str
        Mistake names, each mistake in exactly one group.
    """
    parts = parts_of(assignment)
    names = list(MISTAKE_VARIANTS.get(assignment, {})) if mistakes is None else list(mistakes)
    touched = {mistake: _touched(assignment, mistake) for mistake in names}
    order = sorted(touched, key=lambda m: (-len(touched[m]), m))
    floor = max([sum(pid in t for t in touched.values()) for pid in parts] + [1])
    best: list = [None]

    def place(i: int, groups: list) -> bool:  # True: the lower bound is reached, stop
        if best[0] is not None and len(groups) >= len(best[0]):
            return False
        if i == len(order):
            best[0] = [list(group) for group in groups]
            return len(groups) <= floor
        mistake = order[i]
        for group in groups:
            if not any(touched[mistake] & touched[other] for other in group):
                group.append(mistake)
                done = place(i + 1, groups)
                group.pop()
                if done:
                    return True
        groups.append([mistake])
        done = place(i + 1, groups)
        groups.pop()
        return done

    if order:
        place(0, [])
    return best[0] or []


def holder(expected: dict, mistake: str) -> str:
    """Return the student of ``expected`` (as :func:`make_class` returns it, or its
    ``__dict__`` form) whose submission contains ``mistake``."""
    for student, exp in expected.items():
        mistakes = exp["mistakes"] if isinstance(exp, dict) else exp.mistakes
        if mistake in mistakes:
            return student
    raise KeyError(f"no submission of this class contains the mistake {mistake!r}")


def _replacements(assignment: str, mistakes: list, solutions: dict) -> dict:
    """Solution cell id -> wrong source, for every function the ``mistakes`` replace."""
    replace = {}
    for mistake in mistakes:
        for function, code in MISTAKE_VARIANTS[assignment][mistake].items():
            if f"{function}_code" not in solutions:
                raise KeyError(f"{assignment}: no solution cell {function}_code")
            replace[f"{function}_code"] = code
    return replace


def _kept_mistakes(student: str, assignment: str, group: list, points: dict, shown: dict,
                   cache) -> dict:
    """The mistakes of ``group`` that ``student``'s submission carries: mistake -> (its points
    per part on the student's hidden cases, the parts it breaks, those of them whose visible
    tests pass). A mistake is kept when the hidden tests name it on some part whose visible
    tests let it through (else the visible tests catch it wherever it is named)."""
    kept = {}
    for mistake in group:
        parts, named = _cached(cache, _mistake_points, student, assignment, mistake, points)
        broken = [pid for pid in points if parts[pid] < points[pid]]
        visible = [pid for pid in shown[mistake] if pid in broken]
        if set(visible) & set(named):
            kept[mistake] = (parts, broken, visible)
    return kept


def make_class(course_dir, assignment: str, cache=None) -> dict:
    """Write the synthetic submissions of one assignment and return what grading must give.

    Parameters
    ----------
    course_dir : path-like
        An nbgrader course directory with ``source/<assignment>`` and ``release/<assignment>``.
    assignment : str
        The assignment id.
    cache : path-like, optional
        A folder keeping the expensive part of the expectation between calls (see the module's
        docstring); results are the same with or without it.

    Returns
    -------
    expected : dict
        Student id -> :class:`Expected` (per-part points, the mistakes, the broken parts).
    """
    course_dir = Path(course_dir)
    source = _notebook(course_dir, "source", assignment)
    release = _notebook(course_dir, "release", assignment)
    points = part_points(source)
    registered = parts_of(assignment)
    if set(points) != set(registered):
        raise ValueError(f"{assignment}: notebook parts {sorted(points)} differ from the "
                         f"registry {sorted(registered)}")
    solutions = solution_cells(source)

    expected = {}
    correct = _fill(release, solutions)
    if sorted(_cached(cache, _visible_tests_pass_in, _code_cells(correct), list(points))) \
            != sorted(points):
        raise ValueError(f"{assignment}: the solutions fail visible tests when run here")
    _write(course_dir, "correct", assignment, correct)
    expected["correct"] = Expected(parts=dict(points))
    _write(course_dir, "blank", assignment, nbformat.from_dict(release))
    expected["blank"] = Expected(parts={pid: 0.0 for pid in points})

    # A mistake can be named only where a visible test lets it through: the visible tests of
    # each mistake alone (they do not depend on the student), once for every part.
    shown = {}
    for mistake in MISTAKE_VARIANTS.get(assignment, {}):
        nb = _fill(release, solutions, _replacements(assignment, [mistake], solutions))
        shown[mistake] = _cached(cache, _visible_tests_pass_in, _code_cells(nb), list(points))
    pool = [m for m in MISTAKE_VARIANTS.get(assignment, {})
            if set(shown[m]) & _touched(assignment, m)]
    while True:
        groups = [_kept_mistakes(f"mistakes-{k}", assignment, group, points, shown, cache)
                  for k, group in enumerate(mistake_groups(assignment, pool), start=1)]
        carried = [m for group in groups for m in group]
        if set(carried) == set(pool) or len(mistake_groups(assignment, carried)) \
                >= sum(1 for group in groups if group):
            break
        pool = carried  # some are not named where their visible tests pass: regroup the rest
    for k, kept in enumerate(groups, start=1):  # the student whose seeds they were scored on
        if not kept:
            continue
        student = f"mistakes-{k}"
        parts = dict(points)
        for own, broken, visible in kept.values():
            for pid in broken:  # a failing visible assert costs the part (stock nbgrader)
                parts[pid] = own[pid] if pid in visible else 0.0
        nb = _fill(release, solutions, _replacements(assignment, list(kept), solutions))
        _write(course_dir, student, assignment, nb)
        expected[student] = Expected(
            parts=parts, mistakes={m: broken for m, (_, broken, _) in kept.items()},
            broken=[pid for pid in points if parts[pid] < points[pid]])
    for student, (function, code) in PARTIAL_VARIANTS.get(assignment, {}).items():
        nb = _fill(release, solutions, {f"{function}_code": code.strip("\n")})
        _write(course_dir, student, assignment, nb)
        parts = _cached(cache, _partial_points, student, assignment, function, code, points)
        broken = [pid for pid in points if function in PARTS[pid].uses]
        expected[student] = Expected(parts=parts, broken=broken)
    return expected
