"""What a submission can see from inside a jail, compared with the expected answer for each.

One phase-1 kernel lists its processes, mounts, readable and writable files, network
interfaces, capabilities and seccomp state; one phase-2 call reports the same few facts
as numbers (phase 2 only returns numbers).
"""

import json
import os
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from test_autograder_sandbox import REPO, probe, probed, run_cells  # noqa: E402

from autograder.jail import image as jail  # noqa: E402

VIEW = r'''
import os, socket, stat
def status(pid):
    with open(f"/proc/{pid}/status") as handle:
        return dict(line.split(":\t", 1) for line in handle.read().splitlines() if ":\t" in line)
processes = {}
for pid in os.listdir("/proc"):
    if pid.isdigit():
        st = status(pid)
        with open(f"/proc/{pid}/cmdline", "rb") as handle:
            argv = handle.read().split(b"\0")
        processes[pid] = {"uid": st["Uid"].split(), "gid": st["Gid"].split(),
                          "caps": [st[k] for k in ("CapInh", "CapPrm", "CapEff", "CapBnd",
                                                   "CapAmb")],
                          "seccomp": st["Seccomp"], "nnp": st["NoNewPrivs"],
                          "exe": os.path.basename(argv[0].decode())}
mountinfo = open("/proc/self/mountinfo").read()
mounts = {}
for line in mountinfo.splitlines():
    fields = line.split()
    mounts[fields[4]] = fields[5].split(",")[0]
writable, readable = [], 0
def walk(folder):
    global readable
    for entry in os.scandir(folder):
        if entry.path in ("/proc", "/sys"):
            continue
        if entry.is_symlink():
            continue
        if os.access(entry.path, os.R_OK):
            readable += 1
        if os.access(entry.path, os.W_OK):
            writable.append(entry.path)
        if entry.is_dir():
            walk(entry.path)
walk("/")
if os.access("/", os.W_OK):
    writable.append("/")
try:
    interfaces = [name for _, name in socket.if_nameindex()]
except OSError as exc:
    interfaces = exc.errno
view = {"processes": processes, "mounts": mounts, "mountinfo": mountinfo,
        "writable": writable, "readable": readable,
        "interfaces": interfaces,
        "top": sorted(os.listdir("/")), "etc": sorted(os.listdir("/etc")),
        "me": os.getpid(), "uid": [os.getuid(), os.geteuid(), os.getgid(), os.getegid()]}
'''

PHASE2 = r'''
import os, socket
def facts(x):
    pids = [p for p in os.listdir("/proc") if p.isdigit()]
    lines = open("/proc/self/status").read().splitlines()
    st = dict(line.split(":\t", 1) for line in lines if ":\t" in line)
    up = 0.0
    try:
        socket.create_connection(("127.0.0.1", PORT), timeout=2).close()
        up = 1.0
    except OSError:
        pass
    return [float(os.getuid()), float(os.geteuid()), float(st["Seccomp"]),
            float(st["NoNewPrivs"]), float(int(st["CapEff"], 16)), float(len(pids)), up]
'''


@pytest.fixture(scope="module")
def seen():
    import socket

    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen()
    port = server.getsockname()[1]
    try:
        response, outputs = run_cells(
            VIEW, probe("view"), PHASE2.replace("PORT", str(port)),
            answers={"facts": {"answer": "facts", "kind": "function",
                               "cases": [{"args": [[0.0]]}]}})
    finally:
        server.close()
    return response, probed(outputs)


def test_processes_are_only_the_jails_unprivileged_ones(seen):
    _, view = seen
    processes = view["processes"]
    # The boot as pid 1 (the kernel's reaper) and the kernel: nothing of the executor, the
    # grader or the host.
    assert set(processes) <= {"1", str(view["me"])} | {str(p) for p in range(2, 6)}
    assert {p["exe"] for p in processes.values()} <= {"bwrap", "python"}
    for info in processes.values():
        assert info["uid"] == [str(jail.UID)] * 4 and info["gid"] == [str(jail.UID)] * 4
        assert info["caps"] == ["0000000000000000"] * 5
        assert info["seccomp"] == "2" and info["nnp"] == "1"
    assert view["uid"] == [jail.UID] * 4


def test_mounts_are_the_expected_read_only_binds(seen):
    _, view = seen
    etc = {f"/etc/{name}" for name in view["etc"]}
    devices = {f"/dev/{d}" for d in ("null", "zero", "full", "random", "urandom", "tty")}
    # No connection file is bound: the boot gets it on its stdin after phase 2.
    expected_ro = ({"/", "/dev", jail.PY, jail.VENV, jail.BOOT} | etc
                   | {p for p in jail.USR_BINDS if os.path.isdir(p)})
    expected_rw = {"/proc", "/dev/pts", "/dev/shm", "/tmp", jail.HOME, jail.WORK} | devices
    assert set(view["mounts"]) == expected_ro | expected_rw
    for point in expected_ro:
        assert view["mounts"][point] == "ro", point
    generated = {"group", "hosts", "nsswitch.conf", "passwd"}
    copied = {name for name in ("ld.so.cache", "localtime") if os.path.exists(f"/etc/{name}")}
    assert set(view["etc"]) == generated | copied
    assert view["top"] == sorted(["bin", "dev", "etc", "home", "lib", "lib64", "opt", "proc",
                                  "sbin", "tmp", "usr"])


def test_no_path_names_the_checkout(seen):
    _, view = seen
    for root in jail.hidden_roots():
        assert root not in view["mountinfo"]
    assert str(REPO) not in json.dumps(view)


def test_writable_is_only_scratch_and_the_work_folder(seen):
    _, view = seen
    scratch = ("/tmp", "/dev/shm", jail.HOME)
    devices = {f"/dev/{d}" for d in ("null", "zero", "full", "random", "urandom", "tty",
                                     "pts", "pts/ptmx")}
    for path in view["writable"]:
        assert path in devices or any(path == s or path.startswith(s + "/") for s in scratch), \
            path
    assert jail.WORK in view["writable"] and "/tmp" in view["writable"]
    assert view["readable"] > 1000  # the walk really looked (the image is readable)


def test_network_interfaces_cannot_even_be_listed(seen):
    import errno

    _, view = seen
    # Netlink is refused by the seccomp filter (only AF_UNIX sockets; see _seccomp).
    assert view["interfaces"] == errno.EOPNOTSUPP


def test_phase_two_jail_is_as_closed(seen):
    response, _ = seen
    (result,) = response["results"]["facts"]
    uid, euid, seccomp, nnp, caps, processes, reached = result["value"]
    assert (uid, euid, seccomp, nnp, caps) == (jail.UID, jail.UID, 2, 1, 0)
    assert processes <= 2  # the boot (pid 1, the harness's parent) and the student's child
    assert reached == 0  # the host's listener is out of reach (no network at all)
