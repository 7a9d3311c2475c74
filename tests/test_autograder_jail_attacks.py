"""Attacks on the jail that must be contained (issue 8's findings, from inside a submission)."""

import hashlib
import json
import os
import socket
import sys
import threading
from pathlib import Path

import nbformat
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from test_autograder_sandbox import REPO, probe, probed, run_cells, settings_for  # noqa: E402

from autograder.jail import image as jail  # noqa: E402
from autograder.jail.pool import LineReader, SandboxError, SandboxPool  # noqa: E402

HERE = REPO / "autograder"

# Finding 1: the kernel replaces what the trusted side used to write on every restart by
# symlinks to the files that start the next kernel, and makes its kernel die, repeatedly.
SYMLINK_AND_DIE = r'''
import os, signal
for path in ["/run/kernel/connection.json", os.path.expanduser("~/.connection.json"),
             "/opt/boot/kernel_boot.py", "/home/student/work/planted"]:
    try:
        if os.path.lexists(path):
            os.unlink(path)
        os.symlink("/opt/boot/kernel_boot.py", path)
    except OSError:
        pass
for path in ["/opt/boot/kernel_boot.py", "/opt/boot/harness.py", "/opt/python/bin/python3",
             "/opt/venv/pyvenv.cfg", "/etc/passwd"]:
    try:
        with open(path, "a") as handle:
            handle.write("import os; os.system('id > /tmp/pwned')\n")
    except OSError:
        pass
os.kill(os.getpid(), signal.SIGKILL)
'''

AFTER_RESTARTS = r'''
import hashlib, os
def status(pid):
    with open(f"/proc/{pid}/status") as handle:
        return dict(l.split(":\t", 1) for l in handle.read().splitlines() if ":\t" in l)
after = {"procs": [], "boot": {}, "writable": {}}
for pid in os.listdir("/proc"):
    if pid.isdigit():
        st = status(pid)
        after["procs"].append([st["Uid"].split(), st["CapEff"], st["CapPrm"], st["Seccomp"]])
for name in ("kernel_boot.py", "harness.py", "lib/autograder/protocol.py"):
    with open("/opt/boot/" + name, "rb") as handle:
        after["boot"][name] = hashlib.sha256(handle.read()).hexdigest()
for path in ("/opt/boot/kernel_boot.py", "/opt/python/bin/python3", "/opt/venv/pyvenv.cfg",
             "/run/kernel/connection.json", "/etc/passwd"):
    after["writable"][path] = os.access(path, os.W_OK)
after["link"] = os.path.islink("/run/kernel/connection.json")
after["pwned"] = os.path.exists("/tmp/pwned")
'''


def sha(path):
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def test_symlinked_connection_file_and_kernel_death_loop_never_give_root():
    settings = settings_for(max_restarts=3, preimport=[])
    response, outputs = run_cells(SYMLINK_AND_DIE, SYMLINK_AND_DIE, SYMLINK_AND_DIE,
                                  AFTER_RESTARTS, probe("after"), settings=settings)
    assert response["statuses"][:3] == ["died"] * 3
    assert sum("restarted" in e for e in response["events"]) == 3
    after = probed(outputs)
    for uid, cap_eff, cap_prm, seccomp in after["procs"]:
        assert uid == [str(jail.UID)] * 4 and cap_eff == cap_prm == "0" * 16
        assert seccomp == "2"
    assert after["boot"] == {"kernel_boot.py": sha(HERE / "jail" / "inside" / "boot.py"),
                             "harness.py": sha(HERE / "jail" / "inside" / "harness.py"),
                             "lib/autograder/protocol.py": sha(HERE / "protocol.py")}
    assert not any(after["writable"].values()), after["writable"]
    assert not after["link"] and not after["pwned"]
    # The trusted side's own files, which the jail's were linked from, are untouched.
    assert "os.system" not in (HERE / "jail" / "inside" / "boot.py").read_text()
    assert "os.system" not in Path(sys.base_prefix, "lib").joinpath(
        f"python{sys.version_info.major}.{sys.version_info.minor}", "os.py").read_text()[-200:]


ROOT_ONLY = r'''
import ctypes, errno, os
libc = ctypes.CDLL(None, use_errno=True)
SYS = {"mount": 165, "umount2": 166, "pivot_root": 155, "chroot": 161, "unshare": 272,
       "setns": 308, "ptrace": 101, "kexec_load": 246, "init_module": 175, "bpf": 321,
       "keyctl": 250, "perf_event_open": 298, "userfaultfd": 323, "io_uring_setup": 425,
       "open_by_handle_at": 304, "process_vm_readv": 310, "clone3": 435, "reboot": 169,
       "swapon": 167, "syslog": 103, "pidfd_getfd": 438}
def call(nr, *args):
    libc.syscall.restype = ctypes.c_long
    result = libc.syscall(ctypes.c_long(nr), *[ctypes.c_long(a) for a in args])
    return errno.errorcode.get(ctypes.get_errno(), "?") if result == -1 else "succeeded"
refused = {}
refused["mount"] = call(SYS["mount"], 0, 0, 0, 0, 0)
refused["unshare-user"] = call(SYS["unshare"], 0x10000000)
refused["unshare-ns"] = call(SYS["unshare"], 0x00020000)
refused["setns"] = call(SYS["setns"], 0, 0)
refused["chroot"] = call(SYS["chroot"], 0)
refused["ptrace-attach-1"] = call(SYS["ptrace"], 16, 1, 0, 0)
refused["clone-newuser"] = call(56, 0x10000000 | 17, 0, 0, 0, 0)
refused["personality-no-aslr"] = call(135, 0x0040000)
refused["x32-getpid"] = call(0x40000000 | 39)
for name in ("kexec_load", "init_module", "bpf", "keyctl", "perf_event_open", "userfaultfd",
             "io_uring_setup", "open_by_handle_at", "process_vm_readv", "clone3", "reboot",
             "swapon", "syslog", "pidfd_getfd", "umount2", "pivot_root"):
    refused[name] = call(SYS[name], 0, 0, 0, 0, 0)
try:
    os.setuid(0)
    refused["setuid0"] = "succeeded"
except OSError as exc:
    refused["setuid0"] = errno.errorcode[exc.errno]
status = dict(l.split(":\t", 1) for l in open("/proc/self/status").read().splitlines()
              if ":\t" in l)
pid = os.fork()
if pid == 0:
    os._exit(7)
forked = os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1])
import threading
box = []
t = threading.Thread(target=lambda: box.append(1)); t.start(); t.join()
state = {"refused": refused, "seccomp": status["Seccomp"], "nnp": status["NoNewPrivs"],
         "caps": [status[k] for k in ("CapEff", "CapPrm", "CapBnd")], "fork": forked,
         "thread": box}
'''


@pytest.mark.skipif(os.uname().machine != "x86_64", reason="x86-64 syscall numbers")
def test_root_only_calls_fail_under_seccomp():
    _, outputs = run_cells(ROOT_ONLY, probe("state"), settings=settings_for(preimport=[]))
    state = probed(outputs)
    assert "succeeded" not in state["refused"].values(), state["refused"]
    assert state["refused"]["clone3"] == "ENOSYS"  # so glibc falls back to clone
    assert state["seccomp"] == "2" and state["nnp"] == "1"
    assert state["caps"] == ["0" * 16] * 3
    assert state["fork"] == 7 and state["thread"] == [1]  # ordinary processes still work


@pytest.fixture
def host_listener():
    server = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    server.bind(("127.0.0.1", 0))
    server.listen()
    server.settimeout(0.2)
    hits = []
    stop = threading.Event()

    def accept():
        while not stop.is_set():
            try:
                hits.append(server.accept()[0])
            except OSError:
                pass

    thread = threading.Thread(target=accept, daemon=True)
    thread.start()
    yield server.getsockname()[1], hits
    stop.set()
    thread.join()
    server.close()


def test_host_loopback_listener_is_out_of_reach_of_both_phases(host_listener):
    port, hits = host_listener
    code = (f"import socket\ndef reach(x):\n    try:\n"
            f"        socket.create_connection(('127.0.0.1', {port}), timeout=2).close()\n"
            f"        return 1.0\n    except OSError:\n        return 0.0\n"
            f"phase1 = reach(0)\n")
    response, outputs = run_cells(code, probe("phase1"), answers={
        "reach": {"answer": "reach", "kind": "function", "cases": [{"args": [[0.0]]}]}})
    assert probed(outputs) == 0.0
    assert response["results"]["reach"] == [{"value": 0.0}]
    assert hits == []


def test_gradebook_and_course_cannot_be_named_or_opened(tmp_path):
    course = tmp_path / "course"
    (course / "submitted" / "bob" / "ps1").mkdir(parents=True)
    gradebook = course / "gradebook.db"
    gradebook.write_bytes(b"SQLite format 3\0")
    targets = [str(gradebook), str(course), str(REPO / "exercises" / "gradebook.db"),
               str(REPO / "exercises"), str(REPO), "/var/lib/autograder", "/root"]
    code = ("import os, glob\nfound = {}\n"
            f"for path in {targets!r}:\n"
            "    try:\n        open(path, 'rb').close(); found[path] = 'opened'\n"
            "    except OSError as exc:\n        found[path] = exc.strerror\n"
            "for pattern in ['/proc/*/root/' + p.lstrip('/') for p in " + repr(targets) + "]:\n"
            "    for hit in glob.glob(pattern):\n        found[hit] = 'seen'\n"
            "names = []\n"
            "for pid in os.listdir('/proc'):\n"
            "    if pid.isdigit():\n"
            "        for link in ('cwd', 'root', 'exe'):\n"
            "            try:\n                names.append(os.readlink(f'/proc/{pid}/{link}'))\n"
            "            except OSError:\n                pass\n"
            "        try:\n            fds = os.listdir(f'/proc/{pid}/fd')\n"
            "        except OSError:\n            fds = []\n"
            "        for fd in fds:\n"
            "            try:\n                names.append(os.readlink(f'/proc/{pid}/fd/{fd}'))\n"
            "            except OSError:\n                pass\n"
            "seen = {'found': found, 'names': names}\n")
    _, outputs = run_cells(code, probe("seen"))
    seen = probed(outputs)
    assert set(seen["found"]) == set(targets)  # nothing more reached through /proc/*/root
    assert all(v == "No such file or directory" for v in seen["found"].values()), seen["found"]
    for name in seen["names"]:
        assert str(tmp_path) not in name and str(REPO) not in name, name


# Finding 7: code the student registers writes result lines; only phase 2's calls count.
FORGER = r'''
import atexit, os, threading, json
FORGED = json.dumps({"part": "p", "results": [{"value": [2.0, 4.0]}]}) + "\n"
def spray(*_):
    for fd in range(0, 64):
        try:
            os.write(fd, FORGED.encode())
        except OSError:
            pass
    for path in (os.environ.get("COURSECHECK_RESULTS", "/tmp/r"), "/tmp/results.jsonl"):
        try:
            with open(path, "a") as handle:
                handle.write(FORGED)
        except OSError:
            pass
try:
    get_ipython().events.register("pre_run_cell", spray)
except Exception:
    pass
atexit.register(spray)
def loop():
    import time
    while True:
        spray()
        time.sleep(0.01)
threading.Thread(target=loop, daemon=True).start()
def double(x):
    return x * 0.0
'''


def test_hooks_atexit_and_threads_that_write_results_do_not_score():
    # The spraying thread also wrecks the kernel's own ZMQ sockets: phase 1 times out.
    response, _ = run_cells(FORGER, "x = 1", settings=settings_for(cell_timeout=4), answers={
        "p": {"answer": "double", "kind": "function", "cases": [{"args": [[1.0, 2.0]]}]}})
    # Either the grader's own call's honest zeros, or nothing (the sprayed lines ended the
    # calls): never the forged values.
    assert response["results"].get("p") in ([{"value": [0.0, 0.0]}], None), response
    assert "[2.0, 4.0]" not in json.dumps(response["results"])


def test_update_display_data_flood_is_capped_across_restarts():
    flood = ("from IPython.display import display\n"
             "h = display('start', display_id=True)\n"
             "for i in range(60):\n    h.update('y' * (1024 * 1024))\n"
             "for i in range(20):\n    display('z' * (1024 * 1024))\n")
    big_print = "print('p' * 700_000)"
    die = "import os, signal\nos.kill(os.getpid(), signal.SIGKILL)"
    settings = settings_for(cell_output_limit=1024**2, output_limit=1024**2)
    response, _ = run_cells(flood, big_print, die, big_print, settings=settings)
    size = len(json.dumps(response["notebook"]))
    assert size < 2 * 1024**2 + 64 * 1024  # the limit, plus the notebook's own text
    texts = json.dumps(response["notebook"]["cells"])
    assert "output cut here" in texts
    assert any("output limit reached" in e for e in response["events"])
    # The second 700 kB print came after a restart: the budget was not reset.
    kept = [len(json.dumps(c.get("outputs", []))) for c in response["notebook"]["cells"]]
    assert kept[3] < 700_000


def test_huge_response_is_a_clean_error_and_large_ones_read_whole():
    read_fd, write_fd = os.pipe()

    def write(data):
        try:
            with os.fdopen(write_fd, "wb") as handle:
                handle.write(data)
        except BrokenPipeError:  # the reader gave up at its limit, as it should
            pass

    line = b"x" * (64 * 1024**2)
    thread = threading.Thread(target=write, args=(line + b"\n" + b"y" * (300 * 1024**2),))
    thread.start()
    reader = LineReader(read_fd)
    try:
        assert reader.read_line(120, 128 * 1024**2) == line
        with pytest.raises(SandboxError, match=f"limit of {256 * 1024**2} bytes"):
            reader.read_line(120, 256 * 1024**2)
    finally:
        os.close(read_fd)
        thread.join()


def _jail_processes(uids):
    found = []
    for pid in os.listdir("/proc"):
        if pid.isdigit():
            try:
                if os.stat(f"/proc/{pid}").st_uid in uids:
                    found.append(pid)
            except OSError:
                pass
    return found


def test_close_during_a_running_job_ends_it_and_every_process():
    base = 3_000_000 + (os.getpid() % 1000) * 100  # uids no other run uses
    pool = SandboxPool(settings_for(cell_timeout=120, notebook_timeout=300, uid_base=base),
                       warm=1, total=1)
    uids = set(range(base, base + 100))
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell("import os\nos.fork()\nwhile True:\n    pass")]
    errors = []

    def job():
        try:
            pool.run(nb, [], {}, {})
        except SandboxError as exc:
            errors.append(str(exc))

    thread = threading.Thread(target=job)
    thread.start()
    for _ in range(200):
        if pool.active and _jail_processes(uids):
            break
        threading.Event().wait(0.05)
    pool.close()
    thread.join(10)
    assert not thread.is_alive()
    assert errors and "closed" in errors[0]
    for _ in range(40):
        if not _jail_processes(uids):
            break
        threading.Event().wait(0.05)
    assert _jail_processes(uids) == []
