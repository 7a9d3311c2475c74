"""Ctrl-C and SIGTERM end `autograder grade` within 10 s, kill every jail, record nothing half
done; the next run resumes.

A real `autograder grade` subprocess with real jails: every submission sleeps in its answer
cell, so the signal lands while jails run.
"""

import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import nbformat
import tiny_course as T

PATH = f"{Path(sys.executable).parent}:{os.environ.get('PATH', '')}"
STUDENTS = [f"s{i}" for i in range(6)]
SLOW_B = "import time\ntime.sleep(4)\n" + T.CORRECT["from_homogeneous_answer"]
STOP_BOUND = 10.0  # seconds, from the signal to the end of the process


def _cli(course, *args):
    return [sys.executable, "-m", "autograder", "--course", str(course), "--no-progress", *args]


def _descendants(pid):
    """Pids (with start times) of every process below ``pid``."""
    children = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        children.setdefault(int(fields[1]), []).append((int(entry.name), fields[19]))
    found, todo = [], [pid]
    while todo:
        for child in children.get(todo.pop(), []):
            found.append(child)
            todo.append(child[0])
    return found


def _alive(pid, start):
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return False
    return fields[19] == start and fields[0] != "Z"


def _journal(db):
    con = sqlite3.connect(db, timeout=30)
    try:
        return {s: r for s, r in con.execute("SELECT student, run_id FROM autograder_journal")}
    except sqlite3.OperationalError:
        return {}
    finally:
        con.close()


def _complete(db):
    """Every journaled submission has all three of its grades (nothing half recorded)."""
    con = sqlite3.connect(db, timeout=30)
    try:
        counts = dict(con.execute(
            "SELECT submitted_assignment.student_id, COUNT(grade.id) FROM grade "
            "JOIN submitted_notebook ON grade.notebook_id = submitted_notebook.id "
            "JOIN submitted_assignment ON submitted_notebook.assignment_id = "
            "submitted_assignment.id WHERE grade.auto_score IS NOT NULL "
            "OR grade.needs_manual_grade = 1 GROUP BY submitted_assignment.student_id"))
    finally:
        con.close()
    return all(counts.get(s) == 3 for s in _journal(db))


def _interrupt(course, env, signum):
    run = subprocess.Popen(_cli(course, "grade", T.ASSIGNMENT, "--jobs", "2"), env=env,
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # Wait until jails run (the run has children that are jails' processes), then a little.
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and run.poll() is None and len(_descendants(run.pid)) < 6:
        time.sleep(0.2)
    time.sleep(3)
    assert run.poll() is None, "the run ended before the signal"
    jails = _descendants(run.pid)
    sent = time.monotonic()
    run.send_signal(signum)
    try:
        out, err = run.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        run.kill()
        raise AssertionError("grade did not stop within 60 s of the signal") from None
    took = time.monotonic() - sent
    assert took <= STOP_BOUND, f"stopping took {took:.1f} s"
    assert run.returncode == 130, (run.returncode, out, err)
    assert "stopped by" in err
    deadline = time.monotonic() + 2
    while time.monotonic() < deadline and any(_alive(*j) for j in jails):
        time.sleep(0.1)
    assert not [j for j in jails if _alive(*j)], "jails outlived the run"
    return took


def test_sigint_and_sigterm_stop_grade_and_the_next_run_resumes(tmp_path, tiny_released):
    env = {**os.environ, "PATH": PATH}
    course = T.released_course(tmp_path / "course", tiny_released)
    release_nb = nbformat.read(course / "release" / T.ASSIGNMENT / f"{T.NOTEBOOK}.ipynb", 4)
    answers = dict(T.CORRECT, from_homogeneous_answer=SLOW_B)
    for student in STUDENTS:
        T.write_submission(tmp_path / "inbox", student, T.student_notebook(release_nb, answers))
    subprocess.run(_cli(course, "collect", T.ASSIGNMENT, str(tmp_path / "inbox")),
                   check=True, env=env, capture_output=True)
    db = course / "gradebook.db"

    _interrupt(course, env, signal.SIGINT)
    first = _journal(db)
    assert _complete(db)
    assert len(first) < len(STUDENTS)
    _interrupt(course, env, signal.SIGTERM)
    second = _journal(db)
    assert _complete(db)
    assert all(second[s] == run_id for s, run_id in first.items()), "regraded"

    rerun = subprocess.run(_cli(course, "grade", T.ASSIGNMENT, "--jobs", "2"), env=env,
                           capture_output=True, text=True, timeout=600)
    assert rerun.returncode == 0, rerun.stdout + rerun.stderr
    assert (f"{len(STUDENTS) - len(second)} graded, {len(second)} already graded"
            in rerun.stdout)
    final = _journal(db)
    assert set(final) == set(STUDENTS)
    assert all(final[s] == run_id for s, run_id in second.items())
    con = sqlite3.connect(db)
    try:
        scores = dict(con.execute("SELECT student, score FROM autograder_journal"))
    finally:
        con.close()
    assert scores == dict.fromkeys(STUDENTS, 5.0)
