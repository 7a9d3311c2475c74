"""Issue 18, the jail's part: limits that failed open, socket families, seccomp gaps.

Each attack is run the way a red team ran it: a real ``autograder grade`` (in a mount
namespace of its own, where cgroups are out of reach) or real code in a real jail.
"""

import errno
import os
import re
import socket
import sqlite3
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

import tiny_course as T  # noqa: E402
from test_autograder_sandbox import probe, probed, run_cells, settings_for  # noqa: E402

from autograder.jail.pool import CgroupError, SandboxPool, cgroup_problem  # noqa: E402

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
def one_submission(tmp_path_factory, tiny_released):
    """A released course with one collected, correct submission."""
    tmp = tmp_path_factory.mktemp("cgroups")
    env = {**os.environ, "PATH": PATH}
    course = T.released_course(tmp / "course", tiny_released)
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
    first = allowed.stdout.splitlines()[0]
    assert first.startswith("autograder: limits: memory 2.00 GiB per process"), allowed.stdout
    assert first.endswith("cgroups NOT ENFORCED")
    assert "WARNING: grading WITHOUT the jails' cgroup limits" in allowed.stderr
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
    line = run.stdout.splitlines()[0]
    assert line.startswith("autograder: limits:")
    assert "memory 3.00 GiB per process, 4.50 GiB per jail" in line
    assert line.endswith("cgroups enforced")
    (_, status), = _journal(course)
    assert status.endswith("; " + line.removeprefix("autograder: "))


def test_a_pool_without_cgroups_refuses_before_it_starts_anything():
    script = ("import sys; sys.path.insert(0, 'tests')\n"
              "from test_autograder_sandbox import settings_for\n"
              "from autograder.jail.pool import CgroupError, SandboxPool\n"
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
    import autograder.jail.pool as sandbox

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


# -- item 2: only AF_UNIX sockets, in both phases ------------------------------------------

#: Every address family Linux numbers (AF_UNSPEC 0 to beyond AF_MAX), by name where Python
#: has one; AF_UNIX (1) is the one a jail may use.
FAMILIES = {number: f"family {number}" for number in range(0, 64)}
FAMILIES.update({getattr(socket, name): name for name in dir(socket)
                 if name.startswith("AF_") and isinstance(getattr(socket, name), int)
                 and getattr(socket, name) < 64})
FAMILIES.update({40: "AF_VSOCK", 44: "AF_XDP", 45: "AF_MCTP", 42: "AF_QIPCRTR", 43: "AF_SMC"})

SOCKETS = r'''
import errno, socket
def attempt(make):
    try:
        made = make()
    except OSError as exc:
        return exc.errno
    for sock in made if isinstance(made, tuple) else [made]:
        sock.close()
    return 0
def families(_):
    codes = []
    for family in range(64):
        if family == socket.AF_UNIX:
            continue
        for kind in (socket.SOCK_STREAM, socket.SOCK_DGRAM, socket.SOCK_RAW,
                     socket.SOCK_SEQPACKET):
            codes.append([family, kind, attempt(lambda: socket.socket(family, kind))])
        codes.append([family, -1, attempt(lambda: socket.socketpair(family))])
    codes.append([1, 1, attempt(lambda: socket.socket(socket.AF_UNIX, socket.SOCK_STREAM))])
    codes.append([1, -1, attempt(lambda: socket.socketpair(socket.AF_UNIX, socket.SOCK_DGRAM))])
    return [[float(x) for x in row] for row in codes]
phase1 = families(0)
'''


def _refused_families(rows):
    """Every (family name, type, errno) that the seccomp filter did not refuse.

    Refused is EAFNOSUPPORT, and EOPNOTSUPP for AF_NETLINK (see ``_seccomp.AF_NETLINK``).
    """
    *rows, unix_socket, unix_pair = rows
    assert unix_socket[2] == unix_pair[2] == 0.0, "AF_UNIX sockets must keep working"
    assert len(rows) == 63 * 5
    refusal = {socket.AF_NETLINK: errno.EOPNOTSUPP}
    return [(FAMILIES[int(f)], int(t), errno.errorcode.get(int(c), int(c)))
            for f, t, c in rows if int(c) != refusal.get(int(f), errno.EAFNOSUPPORT)]


def test_every_socket_family_but_af_unix_is_refused_in_both_phases():
    response, outputs = run_cells(SOCKETS, probe("phase1"), answers={
        "families": {"answer": "families", "kind": "function", "cases": [{"args": [0.0]}]}})
    assert _refused_families(probed(outputs)) == []
    (phase2,) = response["results"]["families"]
    assert _refused_families(phase2["value"]) == [], phase2


# -- item 7: the seccomp gaps ----------------------------------------------------------------

#: x86-64 numbers (arch/x86/entry/syscalls/syscall_64.tbl), written out here rather than
#: taken from the filter's own table, so that a wrong number there fails this test.
GAPS = {"modify_ldt": 154, "move_pages": 279, "mbind": 237, "set_mempolicy": 238,
        "get_mempolicy": 239, "set_mempolicy_home_node": 450, "memfd_secret": 447,
        "vmsplice": 278, "mseal": 462, "migrate_pages": 256, "x32 modify_ldt": 0x40000000 | 154}

SYSCALLS = r'''
import ctypes, errno
libc = ctypes.CDLL(None, use_errno=True)
libc.syscall.restype = ctypes.c_long
def call(nr):
    ctypes.set_errno(0)
    result = libc.syscall(ctypes.c_long(nr), *[ctypes.c_long(0)] * 5)
    return 0 if result != -1 else ctypes.get_errno()
def gaps(_):  # errno of each call, in GAPS' order (0: it succeeded)
    return [float(call(nr)) for nr in GAPS.values()]
phase1 = gaps(0)
'''


@pytest.fixture(scope="module")
def gap_calls():
    """What each call of :data:`GAPS` gave in a real jail: phase 1's and phase 2's."""
    response, outputs = run_cells(f"GAPS = {GAPS!r}\n" + SYSCALLS, probe("phase1"),
                                  settings=settings_for(preimport=[]), answers={
        "gaps": {"answer": "gaps", "kind": "function", "cases": [{"args": [0.0]}]}})
    (phase2,) = response["results"]["gaps"]
    def named(codes):
        return {n: errno.errorcode.get(int(c), c) for n, c in zip(GAPS, codes, strict=True)}

    return named(probed(outputs)), named(phase2["value"])


@pytest.mark.skipif(os.uname().machine != "x86_64", reason="x86-64 syscall numbers")
@pytest.mark.parametrize("name", sorted(GAPS))
def test_each_seccomp_gap_is_refused_in_both_phases(gap_calls, name):
    phase1, phase2 = gap_calls
    assert phase1[name] == "EPERM", phase1
    assert phase2[name] == "EPERM", phase2


# -- item 8 (in part): what a jail can learn -------------------------------------------------

LEARN = r'''
import importlib
mountinfo = open("/proc/self/mountinfo").read()
imports = {}
for name in INSTRUCTOR_ONLY:
    try:
        importlib.import_module(name)
        imports[name] = "imported"
    except ImportError as exc:
        imports[name] = type(exc).__name__
learned = {"mountinfo": mountinfo, "imports": imports}
'''


def test_a_jail_cannot_import_the_instructors_packages_nor_see_the_runs_folder():
    from autograder.jail import image as jail

    code = f"INSTRUCTOR_ONLY = {list(jail.INSTRUCTOR_ONLY)!r}\n" + LEARN
    _, outputs = run_cells(code, probe("learned"), settings=settings_for(preimport=[]))
    learned = probed(outputs)
    assert "nbgrader" in learned["imports"]
    assert set(learned["imports"].values()) == {"ModuleNotFoundError"}, learned["imports"]
    # The boot folder and /etc are copies in the executor's tmpfs: no bind source names the
    # run's folder, which carries the grader's pid.
    assert str(jail.RUNS) not in learned["mountinfo"]
    assert f" /{os.getpid()}-" not in learned["mountinfo"]
    assert "/view/boot /opt/boot ro," in learned["mountinfo"]


# -- issue 22 item 1: phase 2's interpreter gone before its job ------------------------------

def test_phase2_reports_an_interpreter_gone_before_its_job_as_not_done():
    # The boot died after it said it was ready: the job's write fails. The executor's _main
    # unpacks (results, done) and, not done, runs phase 1 in a fresh jail; before the fix
    # this path returned the results alone and the unpacking raised.
    from autograder.jail.executor.io import Phase2

    gone = subprocess.Popen([sys.executable, "-c", ""], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE)
    gone.wait(timeout=60)
    events = []
    job = {"cell_timeout": 5, "notebook_timeout": 5, "answers": {"f": {"answer": "f"}}}
    results, done = Phase2({"results_limit": 1 << 16}, gone).run(job, [[0, "x = 1"]], events)
    assert (results, done) == ({}, False)
    assert events == ["the grader's interpreter was gone before it started"]


# -- item 8: anonymous paths, no key phase 2 does not need -----------------------------------

EXPOSURE = r'''
import os, re
UUID = re.compile(rb"[0-9a-f]{8}-[0-9a-f]{4}-4[0-9a-f]{3}-[89ab][0-9a-f]{3}-[0-9a-f]{12}")
def _uuids(data, found):
    for match in UUID.finditer(data):
        found.add(int(match.group().replace(b"-", b"")[:12], 16))
def _memory(found):
    """Every readable mapping of this process: anonymous ones (heap, stacks) read in place
    (phase 2 is not dumpable: /proc/self/mem is closed to it), mapped files from their path
    but the image's and /usr's (read-only for every jail: the key cannot be in them)."""
    import ctypes
    with open("/proc/self/maps") as maps:
        rows = [line.split(maxsplit=5) for line in maps]
    for row in rows:
        start, end = (int(x, 16) for x in row[0].split("-"))
        name = row[5].strip() if len(row) > 5 else ""
        if row[1][0] != "r" or end - start > 1 << 28:
            continue
        if name.startswith("/") and not name.startswith(("/opt/python/", "/opt/venv/", "/usr/")):
            try:  # a file mapped from outside the read-only image and system (none expected)
                with open(name, "rb") as handle:
                    _uuids(handle.read(), found)
            except OSError:
                pass
        elif name in ("", "[heap]", "[stack]") or name.startswith("[anon"):
            _uuids(ctypes.string_at(start, end - start), found)
def exposure(_):
    """Phase 2's view: its mountinfo's bytes, then whether the kernel's connection file can
    be opened, then each UUID (the key's form) found in its environment and memory."""
    mountinfo = open("/proc/self/mountinfo", "rb").read()
    opened = 0.0
    for path in ("/run/kernel/connection.json", os.path.expanduser("~/.connection.json")):
        try:
            with open(path, "rb") as handle:
                _uuids(handle.read(), set())
            opened += 1.0
        except OSError:
            pass
    found = set()
    _uuids("\0".join(f"{k}={v}" for k, v in os.environ.items()).encode(), found)
    _memory(found)
    return [float(len(mountinfo)), *map(float, mountinfo), opened, *map(float, sorted(found))]
try:  # phase 1's kernel has its connection file (phase 2, running these cells too, has not)
    with open(os.path.expanduser("~/.connection.json")) as handle:
        key = __import__("json").load(handle)["key"]
except OSError:
    key = None
phase1 = {"mountinfo": open("/proc/self/mountinfo").read(), "key": key}
'''


def test_a_jail_learns_no_digest_pid_or_key_it_does_not_need():
    from autograder.jail import image as jail

    settings = settings_for(preimport=[], cell_timeout=120)  # phase 2 reads its memory
    response, outputs = run_cells(EXPOSURE, probe("phase1"), settings=settings,
                                  answers={"exposure": {"answer": "exposure", "kind": "function",
                                                        "cases": [{"args": [0.0]}]}})
    phase1 = probed(outputs)
    (phase2,) = response["results"]["exposure"]
    assert "value" in phase2, phase2
    values = [int(v) for v in phase2["value"]]
    size = values[0]
    phase2_mountinfo = bytes(values[1:1 + size]).decode()
    opened, candidates = values[1 + size], set(values[2 + size:])
    digests = [p.name for p in jail.IMAGES.iterdir()]
    assert digests, "no jail image was built"
    for mountinfo in (phase1["mountinfo"], phase2_mountinfo):
        assert "/opt/python" in mountinfo and "/opt/venv" in mountinfo
        assert str(jail.IMAGES) not in mountinfo and str(jail.RUNS) not in mountinfo
        assert not any(digest in mountinfo for digest in digests), mountinfo
        assert not re.search(rf"(?<!\d){os.getpid()}(?!\d)", mountinfo), mountinfo
        # What remains (see ARCHITECTURE.md): the host uid, only as the owner of bwrap's
        # own tmpfs mounts, which bwrap makes as that uid and has no option to change.
        for line in mountinfo.splitlines():
            if ",uid=" in line:  # (not ext4's resuid=, the reserved blocks' owner)
                assert line.split()[4] in {"/", "/dev", "/dev/shm", "/tmp", jail.HOME}, line
    # Phase 2 could open neither the old bound path nor the kernel's own copy (written by
    # the boot after phase 2's last process was gone), and held the key nowhere.
    assert opened == 0
    assert int(phase1["key"].replace("-", "")[:12], 16) not in candidates
    assert phase2_mountinfo.count("\n") == phase1["mountinfo"].count("\n")
