"""Benchmark grading on a Dask cluster and the gradebook's write rate (a script, not a test).

Run as root with ``PATH=.venv/bin:$PATH python tests/bench/bench_cluster.py [--n 20]
[--assignment ps1_homogeneous] [--writes 300]``. In one run, on this machine:

1. the same synthetic class (tests/exercises_class.py, repeated to N submissions) graded by
   the local pool (``autograder grade --jobs 2``) and by a local Dask cluster of two
   single-threaded workers (``--cluster``), at equal cores; the goal: Dask's overhead at
   most 10 %. The client's CPU time per submission is measured in the cluster run (the
   client then runs no jail);
2. the scheduler's cost per task: trivial tasks (``Client.submit`` then ``as_completed``),
   throughput and one-at-a-time round trip;
3. the gradebook's write rate: ``GradebookWriter.record`` (one submission, its grades and the
   journal in one transaction) on SQLite and on PostgreSQL (a throwaway ``initdb`` server
   with fsync on, as a real one would be);
4. from those, a projection of the wall time of 1,500 submissions on 1, 10 and 50 workers
   (one jail slot each, as measured here), and the first bottleneck.

Prints ``uptime`` before and after: the machine may be shared.
"""

from __future__ import annotations

import argparse
import datetime as dt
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
sys.path.insert(0, str(REPO / "tests" / "bench"))

from bench_grade import build_class  # noqa: E402
from servers import DaskCluster, Postgres  # noqa: E402


def uptime() -> str:
    return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()


def timed_grade(course: Path, assignment: str, env, *args):
    """(wall seconds, client CPU seconds incl. its children, stdout) of one grading run."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    started = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "autograder", "--course", str(course),
                           "--no-progress", "grade", assignment, *args],
                          env=env, capture_output=True, text=True)
    wall = time.perf_counter() - started
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode not in (0, 1):
        raise SystemExit(f"grade {args} failed:\n{proc.stdout[-2000:]}\n{proc.stderr[-2000:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, proc.stdout


def record_times(course: Path) -> list:
    """Seconds since the epoch at which each submission was recorded (the journal)."""
    import sqlite3

    con = sqlite3.connect(course / "gradebook.db")
    try:
        stamps = [dt.datetime.fromisoformat(t).timestamp()
                  for (t,) in con.execute("SELECT graded_at FROM autograder_journal")]
    finally:
        con.close()
    return sorted(stamps)


def scheduler_cost(address: str, n: int = 2000) -> tuple[float, float]:
    """(seconds per task in a burst of n, seconds per one-at-a-time round trip)."""
    import operator

    from distributed import Client, as_completed

    with Client(address) as client:  # as_completed looks for the default client
        client.submit(operator.neg, 0, pure=False).result()  # warm the connection
        started = time.perf_counter()
        futures = [client.submit(operator.neg, i, pure=False) for i in range(n)]
        for _ in as_completed(futures):
            pass
        burst = (time.perf_counter() - started) / n
        started = time.perf_counter()
        for i in range(200):
            client.submit(operator.neg, i, pure=False).result()
        single = (time.perf_counter() - started) / 200
    return burst, single


def write_rate(root: Path, url: str | None, writes: int, env) -> float:
    """Submissions recorded per second by GradebookWriter.record (one transaction each)."""
    import tiny_course as T

    from autograder.course.directory import Course
    from autograder.gradebook.writer import GradebookWriter

    course = T.make_course(root)
    if url:
        with open(course / "nbgrader_config.py", "a") as handle:
            handle.write(f"c.CourseDirectory.db_url = {url!r}\n")
    subprocess.run([sys.executable, "-m", "autograder", "--course", str(course), "release",
                    T.ASSIGNMENT], check=True, env=env, capture_output=True)
    writer = GradebookWriter(Course(course))
    try:
        stamp = dt.datetime(2026, 12, 1, 12, 0, 0)
        started = time.perf_counter()
        for i in range(writes):
            writer.record(T.ASSIGNMENT, f"student{i:05d}", stamp,
                          {T.NOTEBOOK: {"ps1_to_homogeneous": 2.0,
                                        "ps1_from_homogeneous": 1.5, "written_answer": None}},
                          {T.NOTEBOOK: {"to_homogeneous_answer": None,
                                        "from_homogeneous_answer": None,
                                        "written_answer": None}},
                          {"digest": f"{i:064x}", "run_id": "bench", "score": 3.5,
                           "max_score": 6.0, "status": "ok",
                           "seeds": {"ps1_to_homogeneous": i, "ps1_from_homogeneous": i},
                           "attempt": 0, "mistakes": {}})
        return writes / (time.perf_counter() - started)
    finally:
        writer.close()


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=20, help="submissions in the class")
    parser.add_argument("--assignment", default="ps1_homogeneous")
    parser.add_argument("--writes", type=int, default=300, help="records per database")
    args = parser.parse_args(argv)
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}:{os.environ['PATH']}"}
    print(f"load before: {uptime()}")
    root = Path(tempfile.mkdtemp(prefix="bench-cluster-"))
    cluster = None
    pg = None
    try:
        made = build_class(root / "made", args.assignment, args.n, env)
        local, dask = root / "local", root / "dask"
        shutil.copytree(made, local)
        shutil.copytree(made, dask)

        cluster = DaskCluster(workers=2)
        start_local = time.time()
        t_local, _, out_local = timed_grade(local, args.assignment, env, "--jobs", "2")
        print(f"local pool: {t_local:.1f} s", flush=True)
        start_dask = time.time()
        t_dask, cpu_client, out_dask = timed_grade(dask, args.assignment, env, "--cluster",
                                                   cluster.address)
        print(f"Dask: {t_dask:.1f} s, client CPU {cpu_client:.1f} s", flush=True)
        times_local, times_dask = record_times(local), record_times(dask)
        # The client's fixed cost (start, imports, checks of the cluster and the schema): the
        # same command again, with everything already in the journal.
        _, cpu_fixed, _ = timed_grade(dask, args.assignment, env, "--cluster",
                                      cluster.address)
        for name, out in (("local", out_local), ("dask", out_dask)):
            tail = out.strip().splitlines()[-3:]
            if f"{args.n} graded" not in "\n".join(tail):
                raise SystemExit(f"the {name} run did not grade all {args.n}: {tail}")
        burst, single = scheduler_cost(cluster.address)
        cluster.close()
        cluster = None

        rate_sqlite = write_rate(root / "w-sqlite", None, args.writes, env)
        pg = Postgres(fsync=True)
        rate_pg = write_rate(root / "w-pg", pg.create_database("bench"), args.writes, env)
    finally:
        if cluster is not None:
            cluster.close()
        if pg is not None:
            pg.close()
        shutil.rmtree(root, ignore_errors=True)
    print(f"load after:  {uptime()}")

    n = args.n
    overhead = t_dask / t_local - 1
    print(f"\n{args.assignment}, {n} submissions, 2 cores")
    print(f"  local pool, --jobs 2:            {t_local:6.1f} s  "
          f"({60 * n / t_local:5.1f} submissions/min)")
    print(f"  Dask, 2 workers x 1 thread:      {t_dask:6.1f} s  "
          f"({60 * n / t_dask:5.1f} submissions/min)")
    print(f"  Dask overhead:                   {100 * overhead:+6.1f} %  (goal: at most +10 %)")
    steady = {}
    for name, times, start in (("local pool", times_local, start_local),
                               ("Dask", times_dask, start_dask)):
        steady[name] = (times[-1] - times[0]) / (len(times) - 1)
        print(f"  {name}: first record after {times[0] - start:5.1f} s, then "
              f"{steady[name]:5.2f} s per submission")
    print(f"  Dask overhead per submission after the first: "
          f"{100 * (steady['Dask'] / steady['local pool'] - 1):+.1f} %")
    client = max(0.0, cpu_client - cpu_fixed) / n
    print(f"  client CPU per submission (Dask run): {1000 * client:6.0f} ms, plus "
          f"{cpu_fixed:.1f} s per run")
    print(f"scheduler, trivial tasks: {1e3 * burst:.2f} ms per task in a burst of 2000, "
          f"{1e3 * single:.2f} ms per one-at-a-time round trip")
    print(f"gradebook writes (one submission per transaction): SQLite {rate_sqlite:.0f}/s, "
          f"PostgreSQL (fsync on) {rate_pg:.0f}/s")

    # Projection: a worker is one jail slot as here; a submission costs it `slot` seconds
    # (the local run's wall time per submission per job). The client's work per submission
    # (reading, cases, scoring, recording) is serial in one process, the scheduler's per
    # task is serial in the scheduler, the database's per write is serial per transaction.
    slot = 2 * steady["local pool"]
    costs = {"the client (reading, cases, scoring: one process)": client,
             "the Dask scheduler": burst,
             "the gradebook (PostgreSQL writes)": 1 / rate_pg}
    first, per = max(costs.items(), key=lambda kv: kv[1])
    print("\nprojection for 1,500 submissions (one jail slot per worker):")
    for workers in (1, 10, 50):
        wall = max(1500 * slot / workers, *(1500 * c for c in costs.values()))
        limit = "workers" if 1500 * slot / workers >= 1500 * per else first
        print(f"  {workers:3d} worker(s): {wall / 60:7.1f} min  (limited by {limit})")
    print(f"  first bottleneck: {first}, {1e3 * per:.0f} ms per submission, reached at "
          f"about {slot / per:.0f} workers ({1500 * per / 60:.1f} min for 1,500)")


if __name__ == "__main__":
    main()
