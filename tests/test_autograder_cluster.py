"""Grading on a real Dask cluster: a scheduler and workers on 127.0.0.1, started here.

The class is the synthetic ps1 class (tests/exercises_class.py). Graded once by the local
pool and once by a two-worker cluster, it must get the same scores, part by part; with one
worker SIGKILLed mid-task, every submission must still be recorded exactly once. Bad input
(no scheduler, a worker without root, a worker with another checkout, a TLS scheduler without
the client's credentials or refusing its certificate) stops the run before anything is graded,
with one line, and leaves the gradebook as it was.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest
from exercises_class import make_class
from servers import DaskCluster, free_port, make_certificates, tls_environment

from autograder.grading.engines.dask import compare_reports, worker_report

REPO = Path(__file__).resolve().parents[1]
ASSIGNMENT = "ps1_homogeneous"
PATH = f"{Path(sys.executable).parent}:{os.environ.get('PATH', '')}"


def cli(course, *args, check=True, timeout=600, env=None):
    proc = subprocess.run(
        [sys.executable, "-m", "autograder", "--course", str(course), "--no-progress", *args],
        capture_output=True, text=True, env={**os.environ, "PATH": PATH, **(env or {})},
        timeout=timeout)
    if check:
        assert proc.returncode == 0, f"autograder {args}:\n{proc.stdout}\n{proc.stderr}"
    return proc


def scores(course) -> dict:
    """(student, part) -> auto score, from the gradebook."""
    con = sqlite3.connect(course / "gradebook.db")
    try:
        rows = con.execute(
            "SELECT sa.student_id, bc.name, g.auto_score FROM grade g JOIN submitted_notebook "
            "sn ON g.notebook_id = sn.id JOIN submitted_assignment sa ON sn.assignment_id = "
            "sa.id JOIN base_cell bc ON g.cell_id = bc.id").fetchall()
    finally:
        con.close()
    found = {}
    for student, part, score in rows:
        assert (student, part) not in found, f"{student} {part} recorded twice"
        found[(student, part)] = score
    return found


def journal(course) -> dict:
    con = sqlite3.connect(course / "gradebook.db", timeout=30)
    try:
        return {s: run for s, run in con.execute(
            "SELECT student, run_id FROM autograder_journal")}
    except sqlite3.OperationalError:
        return {}
    finally:
        con.close()


def digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    """A released ps1 course with the synthetic class in submitted/ (not graded yet)."""
    course = tmp_path_factory.mktemp("cluster") / "course"
    course.mkdir()
    shutil.copy(REPO / "exercises" / "nbgrader_config.py", course)
    shutil.copytree(REPO / "exercises" / "source" / ASSIGNMENT,
                    course / "source" / ASSIGNMENT)
    cli(course, "release", ASSIGNMENT)
    expected = make_class(course, ASSIGNMENT)
    return course, expected


def copy_of(made, tmp_path, name) -> Path:
    target = tmp_path / name
    shutil.copytree(made[0], target)
    return target


@pytest.fixture(scope="module")
def cluster():
    servers = DaskCluster(workers=2)
    try:
        yield servers
    finally:
        servers.close()


@pytest.fixture(scope="module")
def local_scores(made, tmp_path_factory):
    course = copy_of(made, tmp_path_factory.mktemp("local"), "course")
    cli(course, "grade", ASSIGNMENT, "--jobs", "2")
    return scores(course)


def test_cluster_grades_as_the_local_pool(made, cluster, local_scores, tmp_path):
    course = copy_of(made, tmp_path, "course")
    table = tmp_path / "rows.json"
    out = cli(course, "grade", ASSIGNMENT, "--cluster", cluster.address, "--json", str(table))
    got = scores(course)
    assert got == local_scores
    expected = made[1]
    for student, exp in expected.items():
        for part, points in exp.parts.items():
            assert got[(student, part)] == pytest.approx(points), (student, part)
    rows = json.loads(table.read_text())
    assert sorted(r["student"] for r in rows) == sorted(expected)
    assert all(r["result"] == "graded" for r in rows), rows
    # The same final table as the local pool prints.
    assert f"{len(expected)} graded, 0 already graded, 0 failed" in out.stdout
    # A second run finds everything in the journal.
    again = cli(course, "grade", ASSIGNMENT, "--cluster", cluster.address)
    assert f"0 graded, {len(expected)} already graded" in again.stdout


def _processing(address) -> dict:
    from distributed import Client

    with Client(address, timeout=30, set_as_default=False) as client:
        return client.processing()


def test_worker_killed_mid_run(made, cluster, local_scores, tmp_path):
    """SIGKILL a worker while it grades: its task is rerun elsewhere, recorded once."""
    cluster.wait_for(2)
    course = copy_of(made, tmp_path, "course")
    students = sorted(made[1])[:5]
    run = subprocess.Popen(
        [sys.executable, "-m", "autograder", "--course", str(course), "--no-progress",
         "grade", ASSIGNMENT, "--cluster", cluster.address,
         *(arg for student in students for arg in ("--student", student))],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env={**os.environ, "PATH": PATH})
    victim = cluster.workers[0]
    victim_address = _address_of(cluster.address, victim.pid)
    # Wait until the victim is busy with a grading task, then kill it.
    deadline = time.monotonic() + 300
    busy = False
    while time.monotonic() < deadline and run.poll() is None:
        busy = any(str(key).startswith("grade-")
                   for key in _processing(cluster.address).get(victim_address, ()))
        if busy:
            break
        time.sleep(0.2)
    assert busy, "the victim worker never ran a grading task"
    os.kill(victim.pid, signal.SIGKILL)
    victim.wait()
    out, err = run.communicate(timeout=600)
    assert run.returncode == 0, out + err
    assert f"{len(students)} graded, 0 already graded, 0 failed" in out
    got = scores(course)  # refuses a part recorded twice
    assert got == {key: v for key, v in local_scores.items() if key[0] in students}
    runs = journal(course)
    assert sorted(runs) == students and len(set(runs.values())) == 1


def _address_of(scheduler, pid) -> str:
    """The address of the worker whose process is ``pid``."""
    from distributed import Client

    with Client(scheduler, timeout=30, set_as_default=False) as client:
        pids = client.run(os.getpid)
    return next(worker for worker, found in pids.items() if found == pid)


# -- bad input: stops before grading, one line, gradebook unchanged -------------------------

def test_no_scheduler_answers(made, tmp_path, capsys):
    """Nothing listens at the address (the command line's main, in this process)."""
    from autograder.cli import main

    course = copy_of(made, tmp_path, "course")
    before = digest(course / "gradebook.db")
    address = f"tcp://127.0.0.1:{free_port()}"
    capsys.readouterr()
    status = main(["--course", str(course), "--no-progress", "grade", ASSIGNMENT, "--cluster",
                   address])
    assert status == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and address in lines[0] and "does not answer" in lines[0], lines
    assert digest(course / "gradebook.db") == before
    assert not (course / "autograded").exists()


def test_workers_without_root_or_with_another_checkout(made, tmp_path):
    """A worker that is not root and one that imports another autograder: both named."""
    other = tmp_path / "other"
    shutil.copytree(REPO / "autograder", other / "autograder",
                    ignore=shutil.ignore_patterns("__pycache__"))
    with open(other / "autograder" / "jail" / "image.py", "a") as handle:
        handle.write("\n# a local change on one grading machine\n")
    servers = DaskCluster(workers=0)
    try:
        # An honest unprivileged worker: the same command, dropped to nobody by setpriv.
        servers.add_worker(prefix=["setpriv", "--reuid=65534", "--regid=65534",
                                   "--clear-groups"], name="unprivileged")
        old = os.environ.get("PYTHONPATH")
        os.environ["PYTHONPATH"] = str(other)
        try:
            servers.add_worker(name="stale")
        finally:
            if old is None:
                os.environ.pop("PYTHONPATH")
            else:
                os.environ["PYTHONPATH"] = old
        servers.wait_for(2)
        course = copy_of(made, tmp_path, "course")
        before = digest(course / "gradebook.db")
        proc = cli(course, "grade", ASSIGNMENT, "--cluster", servers.address, check=False)
        assert proc.returncode == 2
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1, lines
        line = lines[0]
        assert "cannot build jails (uid 65534)" in line and "needs root" in line
        assert "runs another version: autograder" in line
        assert line.count("worker tcp://127.0.0.1:") == 2  # each worker named
        assert digest(course / "gradebook.db") == before
        assert not (course / "autograded").exists()
    finally:
        servers.close()


def test_compare_reports_names_each_difference():
    mine = worker_report()
    theirs = json.loads(json.dumps(mine))
    theirs["packages"]["numpy"] = "0.0.1"
    theirs["python"] = "CPython 3.9.0"
    problems = compare_reports(mine, {"tcp://10.0.0.7:4000": theirs,
                                      "tcp://10.0.0.8:4000": mine,
                                      "tcp://10.0.0.9:4000": "gone"})
    assert len(problems) == 2
    assert problems[0].startswith("worker tcp://10.0.0.7:4000")
    assert "numpy 0.0.1 (here" in problems[0] and "CPython 3.9.0" in problems[0]
    assert "tcp://10.0.0.9:4000 did not report" in problems[1]


def test_cluster_over_tls_accepts_only_the_cas_certificates(made, local_scores, tmp_path):
    """A scheduler and worker that speak TLS and accept only what the course's CA signed, as
    the README sets them up: a client with the CA's certificate grades as the local pool; with
    no credentials, or with a certificate the CA did not sign, the run stops before grading
    anything, with one line, and the gradebook is unchanged."""
    certs = make_certificates(tmp_path / "certs")
    servers = DaskCluster(workers=1, tls=certs)
    try:
        course = copy_of(made, tmp_path, "course")
        students = sorted(made[1])[:3]
        only = [arg for student in students for arg in ("--student", student)]
        gradebook = course / "gradebook.db"
        before = digest(gradebook) if gradebook.exists() else None
        refusals = {
            "no credentials": ({}, "distributed.comm.tls.ca-file"),
            "a certificate the CA did not sign": (
                tls_environment(certs["ca"], *certs["stranger"]), "TLS certificate"),
        }
        for what, (env, says) in refusals.items():
            run = cli(course, "grade", ASSIGNMENT, "--cluster", servers.address, *only,
                      check=False, env=env)
            assert run.returncode == 2, (what, run.stdout, run.stderr)
            assert says in run.stderr and "nothing was graded" in run.stderr, (what, run.stderr)
            assert len(run.stderr.strip().splitlines()) == 1, (what, run.stderr)
            assert (digest(gradebook) if gradebook.exists() else None) == before, what
        out = cli(course, "grade", ASSIGNMENT, "--cluster", servers.address, *only,
                  env=servers.client_tls)
        assert f"{len(students)} graded, 0 already graded, 0 failed" in out.stdout
        assert scores(course) == {key: points for key, points in local_scores.items()
                                  if key[0] in students}
    finally:
        servers.close()
