"""Issue 18, the jail's part: limits that failed open, socket families, seccomp gaps.

Each attack is run the way a red team ran it: a real ``autograder grade`` (in a mount
namespace of its own, where cgroups are out of reach) or real code in a real jail.
"""

import os
import sqlite3
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from test_autograder_sandbox import probe, probed, run_cells, settings_for  # noqa: E402

from autograder import testing as T  # noqa: E402
from autograder.sandbox import CgroupError, SandboxPool, cgroup_problem  # noqa: E402

PATH = f"{Path(sys.executable).parent}:{os.environ.get('PATH', '')}"


# -- item 1: limits fail closed ------------------------------------------------------------

def _cli(course, *args):
    return [sys.executable, "-m", "autograder", "--course", str(course), "--no-progress", *args]


def _without_cgroups(argv):
    """``argv`` in a mount namespace of its own whose /sys/fs/cgroup is an empty read-only
    tmpfs (a container without cgroup delegation)."""
    script = 'mount -t tmpfs -o ro,mode=755 none /sys/fs/cgroup && exec "$@"'
    return ["unshare", "--mount", "--propagation", "private", "sh", "-c", script, "sh", *argv]


@pytest.fixture(scope="module")
def one_submission(tmp_path_factory):
    """A released course with one collected, correct submission."""
    tmp = tmp_path_factory.mktemp("cgroups")
    env = {**os.environ, "PATH": PATH}
    course = T.make_course(tmp / "course")
    subprocess.run(_cli(course, "release", T.ASSIGNMENT), check=True, env=env,
                   capture_output=True)
    release_nb = nbformat.read(course / "release" / T.ASSIGNMENT / f"{T.NOTEBOOK}.ipynb", 4)
    T.write_submission(tmp / "inbox", "alice", T.student_notebook(release_nb, T.CORRECT))
    subprocess.run(_cli(course, "collect", T.ASSIGNMENT, str(tmp / "inbox")), check=True,
                   env=env, capture_output=True)
    return course, env


def _journal(course):
    con = sqlite3.connect(course / "gradebook.db", timeout=30)
    try:
        return con.execute("SELECT student, status FROM autograder_journal").fetchall()
    except sqlite3.OperationalError:  # no journal table: nothing was ever recorded
        return []
    finally:
        con.close()


def test_grade_refuses_without_cgroups_and_grades_when_told_to_loudly(one_submission):
    course, env = one_submission
    refused = subprocess.run(_without_cgroups(_cli(course, "grade", T.ASSIGNMENT)), env=env,
                             capture_output=True, text=True, timeout=600)
    assert refused.returncode == 2, (refused.stdout, refused.stderr)
    assert "cannot create the jail's cgroup /sys/fs/cgroup/" in refused.stderr
    assert "nothing was graded" in refused.stderr
    assert "--allow-missing-cgroups" in refused.stderr
    assert "writable /sys/fs/cgroup" in refused.stderr
    assert _journal(course) == []
    assert not (course / "autograded").exists()

    allowed = subprocess.run(
        _without_cgroups(_cli(course, "grade", T.ASSIGNMENT, "--allow-missing-cgroups")),
        env=env, capture_output=True, text=True, timeout=600)
    assert allowed.returncode == 0, (allowed.stdout, allowed.stderr)
    start = allowed.stderr.splitlines()
    assert any(line.startswith("autograder: limits: memory 2.00 GiB per process")
               and line.endswith("cgroups NOT ENFORCED") for line in start), allowed.stderr
    assert any("WARNING: grading WITHOUT the jails' cgroup limits" in line for line in start)
    assert "WARNING: graded WITHOUT the jails' cgroup limits" in allowed.stdout
    (student, status), = _journal(course)
    assert student == "alice"
    assert "cgroups NOT ENFORCED (allowed by allow_missing_cgroups" in status


def test_grade_with_cgroups_prints_and_records_the_limits_in_force(one_submission):
    course, env = one_submission
    run = subprocess.run(_cli(course, "grade", T.ASSIGNMENT, "--force", "--memory-limit",
                              str(3 * 1024**3)), env=env, capture_output=True, text=True,
                         timeout=600)
    assert run.returncode == 0, (run.stdout, run.stderr)
    assert "WARNING" not in run.stderr + run.stdout
    line, = [x for x in run.stderr.splitlines() if x.startswith("autograder: limits:")]
    assert "memory 3.00 GiB per process, 4.50 GiB per jail" in line
    assert line.endswith("cgroups enforced")
    (_, status), = _journal(course)
    assert status.endswith("; " + line.removeprefix("autograder: "))


def test_a_pool_without_cgroups_refuses_before_it_starts_anything():
    script = ("import sys; sys.path.insert(0, 'tests')\n"
              "from test_autograder_sandbox import settings_for\n"
              "from autograder.sandbox import CgroupError, SandboxPool\n"
              "try:\n    SandboxPool(settings_for(), warm=1, total=1)\n"
              "except CgroupError as exc:\n    print('REFUSED', exc)\n")
    run = subprocess.run(_without_cgroups([sys.executable, "-c", script]),
                         cwd=Path(__file__).resolve().parents[1], capture_output=True,
                         text=True, timeout=300)
    assert run.stdout.startswith("REFUSED the jails' memory, pids and CPU limits cannot be "
                                 "enforced: cannot create the jail's cgroup"), run
    assert "nothing was graded" in run.stdout


def test_cgroups_are_available_here():
    # The other tests of this file are about enforcement; without cgroups they prove nothing.
    assert cgroup_problem(settings_for().limits) is None


MEMORY_HOGS = r'''
import os, time
children = []
for _ in range(4):
    pid = os.fork()
    if pid == 0:
        block = b"x" * int(1.2 * 1024**3)  # touched, not only reserved
        time.sleep(3)
        os._exit(0 if len(block) else 1)
    children.append(pid)
survived = sum(os.waitstatus_to_exitcode(os.waitpid(p, 0)[1]) == 0 for p in children)
'''


def test_four_children_of_1_2_gib_do_not_all_survive_the_jail_memory_cap():
    settings = settings_for(preimport=[], cell_timeout=60)
    response, outputs = run_cells(MEMORY_HOGS, probe("survived"), settings=settings)
    # 4.8 GiB in all against 3 GiB per jail: the cgroup's OOM killer ends some (or the
    # kernel itself, which then counts as died).
    if response["statuses"][0] == "ok":
        assert probed(outputs) < 4
    else:
        assert response["statuses"][0] == "died", response["statuses"]


def test_a_jail_that_cannot_join_its_cgroup_does_not_start(monkeypatch):
    # The executor's join is checked, not assumed: a cgroup removed under it is fatal.
    import autograder.sandbox as sandbox

    original = sandbox._Cgroup.__init__

    def vanishing(self, name, limits, enforce=True):
        original(self, name, limits, enforce)
        self.remove()  # gone before the executor joins it

    monkeypatch.setattr(sandbox._Cgroup, "__init__", vanishing)
    pool = SandboxPool(settings_for(), warm=1, total=1)
    try:
        with pytest.raises(sandbox.SandboxError, match="cannot join the jail's cgroup"):
            pool.self_test()
    finally:
        pool.close()
    assert issubclass(CgroupError, sandbox.SandboxError)
