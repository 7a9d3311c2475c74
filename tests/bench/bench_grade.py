"""Benchmark grading throughput (a script, not collected by pytest).

Run as root with ``PATH=.venv/bin:$PATH python tests/bench/bench_grade.py [--n 40]
[--jobs N] [--assignment ps1_homogeneous]``. It builds one synthetic class of N submissions
(correct, blank and catalogued-mistake notebooks from tests/exercises_class.py, repeated) and
times, in the same run and on the same class:

* stock ``nbgrader autograde`` (one notebook at a time, in-kernel scoring);
* ``autograder grade --jobs N`` (sandboxed, parallel, scoring outside the kernel);
* the floor: every notebook ``autograder grade`` executes (the rebuilt notebook, emit mode,
  cases prepared beforehand) run once in a fresh kernel by nbclient, one after the other, in
  this one Python process, nothing else.

It prints submissions per minute for each and the ratios against the targets: at least 2x
stock nbgrader, and at least 80% of the ideal, ``floor time / jobs``.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "tests"))


def _run(cmd, cwd, env):
    started = time.perf_counter()
    proc = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True)
    elapsed = time.perf_counter() - started
    if proc.returncode not in (0, 1):
        raise SystemExit(f"{cmd[:4]} failed:\n{proc.stdout[-2000:]}\n{proc.stderr[-2000:]}")
    return elapsed, proc


def build_class(root: Path, assignment: str, n: int, env) -> Path:
    """A course with ``n`` submissions of ``assignment`` in submitted/."""
    from exercises_class import make_class

    course = root / "course"
    (course / "source").mkdir(parents=True)
    shutil.copy(REPO / "exercises" / "nbgrader_config.py", course)
    shutil.copytree(REPO / "exercises" / "source" / assignment, course / "source" / assignment)
    subprocess.run([sys.executable, "-m", "autograder", "--course", str(course), "release",
                    assignment], check=True, env=env, capture_output=True)
    made = sorted(make_class(course, assignment))
    templates = {s: (course / "submitted" / s / assignment / f"{assignment}.ipynb").read_bytes()
                 for s in made}
    shutil.rmtree(course / "submitted")
    for i in range(n):
        kind = made[i % len(made)]
        target = course / "submitted" / f"student{i:04d}" / assignment
        target.mkdir(parents=True)
        (target / f"{assignment}.ipynb").write_bytes(templates[kind])
    return course


def floor(course: Path, assignment: str) -> float:
    """Execute every rebuilt notebook once, sequentially, with plain nbclient."""
    import nbclient
    from coursecheck.scoring import cases_for
    from coursecheck.seeding import seed_for

    from autograder.course.directory import Course
    from autograder.grading.notebooks import read_student_notebook, rebuild

    c = Course(course)
    (structure,) = c.structure(assignment)
    work = Path(tempfile.mkdtemp(prefix="floor-"))
    jobs = []
    for student, folder in c.submissions(assignment):  # prepared outside the timing
        nb, tests, _ = rebuild(structure, read_student_notebook(
            (folder / f"{assignment}.ipynb").read_bytes()))
        cases = {p: cases_for(p, seed_for(student, assignment, p)) for p in structure.tests}
        path = work / f"{student}.json"
        path.write_text(json.dumps(cases))
        jobs.append((nb, path))
    os.environ.update(COURSECHECK_MODE="emit", OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
    started = time.perf_counter()
    for nb, cases in jobs:
        os.environ["COURSECHECK_CASES"] = str(cases)
        os.environ["COURSECHECK_RESULTS"] = str(cases.with_suffix(".results"))
        nbclient.NotebookClient(nb, timeout=120, kernel_name="python3", allow_errors=True,
                                resources={"metadata": {"path": str(work)}}).execute()
    elapsed = time.perf_counter() - started
    for key in ("COURSECHECK_MODE", "COURSECHECK_CASES", "COURSECHECK_RESULTS"):
        os.environ.pop(key, None)
    shutil.rmtree(work, ignore_errors=True)
    return elapsed


def main(argv=None):
    """Run the benchmark and print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--n", type=int, default=40, help="submissions in the class")
    parser.add_argument("--jobs", type=int, default=len(os.sched_getaffinity(0)))
    parser.add_argument("--assignment", default="ps1_homogeneous")
    parser.add_argument("--skip-stock", action="store_true", help="do not time nbgrader")
    args = parser.parse_args(argv)
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}:{os.environ['PATH']}"}
    env.pop("COURSECHECK_MODE", None)

    root = Path(tempfile.mkdtemp(prefix="bench-grade-"))
    try:
        base = build_class(root / "base", args.assignment, args.n, env)
        ours_course = root / "ours"
        shutil.copytree(base, ours_course)
        stock_course = root / "stock"
        shutil.copytree(base, stock_course)
        print(f"class: {args.n} submissions of {args.assignment}; jobs = {args.jobs}; "
              f"cores = {os.cpu_count()}")

        t_ours, proc = _run([sys.executable, "-m", "autograder", "--course", str(ours_course),
                             "--no-progress", "grade", args.assignment, "--jobs",
                             str(args.jobs)], ours_course, env)
        peak_mb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
        summary = proc.stdout.strip().splitlines()[-1]
        t_floor = floor(base, args.assignment)
        t_stock = None
        if not args.skip_stock:
            t_stock, _ = _run([sys.executable, "-m", "nbgrader", "autograde", args.assignment,
                               "--force", f"--CourseDirectory.root={stock_course}"],
                              stock_course, env)

        def rate(t):
            return 60 * args.n / t

        print(f"autograder grade : {t_ours:8.1f} s  {rate(t_ours):7.1f} submissions/min  "
              f"({summary}; peak RSS of a child {peak_mb:.0f} MiB)")
        print(f"floor (nbclient) : {t_floor:8.1f} s  {rate(t_floor):7.1f} submissions/min  "
              f"(ideal with {args.jobs} jobs: {t_floor / args.jobs:.1f} s)")
        if t_stock is not None:
            print(f"stock nbgrader   : {t_stock:8.1f} s  {rate(t_stock):7.1f} submissions/min")
            print(f"speed-up over stock nbgrader: {t_stock / t_ours:.2f}x (target >= 2x)")
        efficiency = (t_floor / args.jobs) / t_ours
        print(f"fraction of the ideal (floor / jobs / ours): {efficiency:.0%} (target >= 80%)")
    finally:
        shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    main()
