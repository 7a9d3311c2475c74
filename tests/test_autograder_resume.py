"""A grading run SIGKILLed part-way and started again grades everyone exactly once."""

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
STUDENTS = {f"s{i:02d}": kind for i, kind in enumerate(
    ["correct", "blank", "mistake", "correct", "mistake", "blank", "correct", "correct",
     "mistake", "correct"])}
EXPECTED = {"correct": 5.0, "blank": 0.0, "mistake": 2.0}


def _cli(course, *args):
    return [sys.executable, "-m", "autograder", "--course", str(course), "--no-progress", *args]


def _journal(db):
    con = sqlite3.connect(db, timeout=30)
    try:
        return {s: (r, score) for s, r, score in con.execute(
            "SELECT student, run_id, score FROM autograder_journal")}
    except sqlite3.OperationalError:
        return {}
    finally:
        con.close()


def _jail_processes(pid):
    """Processes still in the cgroups of the jails the run ``pid`` started."""
    left = []
    for path in Path("/sys/fs/cgroup/pids").glob(f"autograder-{pid}-*"):
        try:
            left += (path / "cgroup.procs").read_text().split()
        except OSError:
            pass
    return left


def test_sigkill_then_rerun(tmp_path, tiny_released):
    env = {**os.environ, "PATH": PATH}
    course = T.released_course(tmp_path / "course", tiny_released)
    release_nb = nbformat.read(course / "release" / T.ASSIGNMENT / f"{T.NOTEBOOK}.ipynb", 4)
    answers = {"correct": T.CORRECT, "blank": {},
               "mistake": dict(T.CORRECT, from_homogeneous_answer=T.MISTAKE_DROP_W)}
    for student, kind in STUDENTS.items():
        T.write_submission(tmp_path / "inbox", student,
                           T.student_notebook(release_nb, answers[kind]))
    subprocess.run(_cli(course, "collect", T.ASSIGNMENT, str(tmp_path / "inbox")),
                   check=True, env=env, capture_output=True)
    db = course / "gradebook.db"

    run = subprocess.Popen(_cli(course, "grade", T.ASSIGNMENT, "--jobs", "2"), env=env,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 300
    while len(_journal(db)) < 3 and time.monotonic() < deadline and run.poll() is None:
        time.sleep(0.05)
    os.kill(run.pid, signal.SIGKILL)
    run.wait()
    first = _journal(db)
    assert 3 <= len(first) < len(STUDENTS), "the kill should land part-way"

    # The killed run's jails notice their parent is gone and end themselves.
    deadline = time.monotonic() + 30
    while _jail_processes(run.pid) and time.monotonic() < deadline:
        time.sleep(0.5)
    assert _jail_processes(run.pid) == []

    rerun = subprocess.run(_cli(course, "grade", T.ASSIGNMENT, "--jobs", "2"), env=env,
                           capture_output=True, text=True)
    assert rerun.returncode == 0, rerun.stdout + rerun.stderr
    assert f"{len(STUDENTS) - len(first)} graded, {len(first)} already graded" in rerun.stdout
    final = _journal(db)
    assert set(final) == set(STUDENTS)
    for student, (run_id, score) in final.items():
        assert score == EXPECTED[STUDENTS[student]], student
        if student in first:
            assert run_id == first[student][0], "graded twice"

    con = sqlite3.connect(db)
    try:
        assert con.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
        assert con.execute("SELECT COUNT(*) FROM submitted_assignment").fetchone()[0] == len(
            STUDENTS)
        per_part = con.execute(
            "SELECT student.id, base_cell.name, COUNT(*) FROM grade "
            "JOIN submitted_notebook ON grade.notebook_id = submitted_notebook.id "
            "JOIN submitted_assignment ON submitted_notebook.assignment_id = "
            "submitted_assignment.id "
            "JOIN student ON submitted_assignment.student_id = student.id "
            "JOIN base_cell ON grade.cell_id = base_cell.id "
            "GROUP BY student.id, base_cell.name").fetchall()
        assert len(per_part) == 3 * len(STUDENTS)
        assert all(count == 1 for *_, count in per_part)
        totals = dict(con.execute(
            "SELECT student.id, SUM(grade.auto_score) FROM grade "
            "JOIN submitted_notebook ON grade.notebook_id = submitted_notebook.id "
            "JOIN submitted_assignment ON submitted_notebook.assignment_id = "
            "submitted_assignment.id "
            "JOIN student ON submitted_assignment.student_id = student.id "
            "GROUP BY student.id").fetchall())
    finally:
        con.close()
    assert totals == {s: EXPECTED[k] for s, k in STUDENTS.items()}
    assert list((course / ".autograder" / "backups").glob("gradebook-*.db"))
