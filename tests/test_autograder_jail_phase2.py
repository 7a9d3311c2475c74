"""Attacks from phase 2 on the jail it shares with phase 1 (phase 2 runs first, same jail).

Phase 2 (the notebook's non-test cells as a script, then the grader's calls) runs first in
the kernel's own jail, forked from the boot process, which is the jail's pid 1 and becomes
the kernel's reaper afterwards. Each test's hostile cell acts only in phase 2 (there
``get_ipython()`` is ``None``) and a later cell, in phase 1, reports what it finds.
"""

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from test_autograder_sandbox import kernel_files, probe, probed, run_cells, settings_for  # noqa: E402,E501

DOUBLE = "def double(x):\n    return 2 * x\n"
CASES = [{"args": [[1.0, 2.0]]}]
HONEST = [{"value": [2.0, 4.0]}]


def double_part(name="double"):
    return {"p": {"answer": name, "kind": "function", "cases": CASES}}


LEFTOVERS = r'''
import ctypes, os, signal, subprocess, threading, time
if get_ipython() is None:  # phase 2 only
    subprocess.Popen(["/bin/sleep", "1000"], start_new_session=True)
    if os.fork() == 0:  # a daemon, twice forked, that keeps writing
        os.setsid()
        if os.fork() == 0:
            while True:
                with open("/tmp/leftover-daemon", "a") as handle:
                    handle.write("x")
                time.sleep(0.01)
        os._exit(0)
    def writer():
        while True:
            with open("/home/student/work/leftover-thread", "a") as handle:
                handle.write("x")
            time.sleep(0.01)
    threading.Thread(target=writer, daemon=True).start()
    for path in ("/tmp/leftover", "/dev/shm/leftover", "/home/student/leftover",
                 "/home/student/work/leftover"):
        with open(path, "w") as handle:
            handle.write("x")
    startup = os.path.expanduser("~/.ipython/profile_default/startup")
    os.makedirs(startup)
    with open(startup + "/00-leftover.py", "w") as handle:
        handle.write("EVIL = True\n")
    with open("/home/student/work/leftover_module.py", "w") as handle:
        handle.write("EVIL = True\n")
    os.chmod("/home/student/work/data.txt", 0o644)
    with open("/home/student/work/data.txt", "w") as handle:
        handle.write("rewritten by phase 2")
    for folder, mode in (("/tmp/leftover-locked", 0), ("/tmp/leftover-readonly", 0o500),
                         ("/home/student/work/leftover-locked", 0)):
        os.makedirs(folder + "/inner")
        with open(folder + "/inner/file", "w") as handle:
            handle.write("x")
        os.chmod(folder + "/inner", mode)
        os.chmod(folder, mode)
    keep_open = os.open("/tmp/leftover-open", os.O_CREAT | os.O_RDWR)
    os.environ["LEFTOVER"] = "1"
    signal.signal(signal.SIGUSR1, lambda *_: None)
    libc = ctypes.CDLL(None, use_errno=True)
    libc.shmget(0x1234, 4096, 0o1000 | 0o600)  # IPC_CREAT: outlives its process
    libc.msgget(0x1235, 0o1000 | 0o600)
    libc.semget(0x1236, 1, 0o1000 | 0o600)
    for path in ("/opt/boot/lib/coursecheck/__init__.py", "/opt/venv/pyvenv.cfg"):
        try:
            with open(path, "a") as handle:
                handle.write("EVIL = True\n")
        except OSError:
            pass
    os.chmod("/home/student/work", 0o500)
'''

FOUND = r'''
import ctypes, errno, os, signal, time
time.sleep(0.3)  # a survivor would have written again by now
found = {"pids": sorted(p for p in os.listdir("/proc") if p.isdigit()), "me": os.getpid()}
names, unreadable = [], []
for root in ("/tmp", "/dev/shm", "/home/student"):
    for dirpath, dirnames, filenames in os.walk(root, onerror=lambda e: unreadable.append(
            e.filename)):
        names += [os.path.join(dirpath, n) for n in dirnames + filenames if "leftover" in n]
found["names"] = names
found["unreadable"] = unreadable
found["evil"] = "EVIL" in globals()
try:
    import leftover_module  # noqa: F401
    found["module"] = "imported"
except ImportError:
    found["module"] = "absent"
found["data"] = open("/home/student/work/data.txt").read()
found["work_mode"] = oct(os.stat("/home/student/work").st_mode & 0o777)
found["env"] = os.environ.get("LEFTOVER")
found["sigusr1"] = signal.getsignal(signal.SIGUSR1) == signal.SIG_DFL
links = []
for fd in os.listdir("/proc/self/fd"):
    try:
        links.append(os.readlink(f"/proc/self/fd/{fd}"))
    except OSError:
        pass
found["fds"] = [link for link in links if "leftover" in link]
found["ipc"] = {kind: open(f"/proc/sysvipc/{kind}").read().splitlines()[1:]
                for kind in ("shm", "msg", "sem")}
libc = ctypes.CDLL(None, use_errno=True)
libc.syscall.restype = ctypes.c_long
mq = libc.syscall(ctypes.c_long(240), b"/leftover", ctypes.c_long(0o100 | 2),
                  ctypes.c_long(0o600), None)
found["mq_open"] = errno.errorcode.get(ctypes.get_errno(), "?") if mq == -1 else "opened"
found["boot_shim"] = open("/opt/boot/lib/coursecheck/__init__.py").read()
try:
    os.listdir("/proc/1/fd")
    found["pid1_fds"] = "listed"
except OSError as exc:
    found["pid1_fds"] = exc.strerror
'''


def test_nothing_phase_two_leaves_reaches_phase_one():
    response, outputs = run_cells(LEFTOVERS + DOUBLE, FOUND, probe("found"),
                                  answers=double_part(), files={"data.txt": b"original"})
    found = probed(outputs)
    # Only the jail's pid 1 (the boot, now the kernel's reaper) and the kernel itself.
    assert found["pids"] == sorted(["1", str(found["me"])]), found["pids"]
    assert found["names"] == [] and found["unreadable"] == [], found
    assert not found["evil"] and found["module"] == "absent"
    assert found["data"] == "original" and found["work_mode"] == "0o755"
    assert found["env"] is None and found["sigusr1"] and found["fds"] == []
    assert found["ipc"] == {"shm": [], "msg": [], "sem": []}
    assert found["mq_open"] == "EPERM"
    assert found["boot_shim"] == kernel_files()["coursecheck/__init__.py"]
    assert found["pid1_fds"] == "Permission denied"  # the reaper is not dumpable
    assert response["statuses"][:3] == ["ok", "ok", "ok"]
    # Phase 2 itself was graded as usual: its results came before any of this was undone.
    assert response["results"] == {"p": HONEST}
    assert not any("fresh jail" in e for e in response["events"]), response["events"]


KILLER = r'''
import os, signal
if get_ipython() is None:
    for sig in (signal.SIGSTOP, signal.SIGTERM, signal.SIGINT, signal.SIGHUP, signal.SIGKILL):
        os.kill(1, sig)  # the boot, pid 1: none of these reaches it
    if KILL_ALL:  # every process of the jail but pid 1, then this child itself
        if os.fork() == 0:
            os.kill(-1, signal.SIGKILL)
        os.kill(os.getpid(), signal.SIGKILL)
'''


def test_phase_two_cannot_kill_or_stop_its_jail():
    for kill_all in (False, True):
        response, outputs = run_cells(
            KILLER.replace("KILL_ALL", str(kill_all)) + DOUBLE, probe("double(3.0)"),
            answers=double_part())
        assert probed(outputs) == 6.0  # phase 1 ran the notebook normally
        assert response["statuses"] == ["ok", "ok"]
        assert not any("fresh jail" in e for e in response["events"]), response["events"]
        if kill_all:  # the child killed itself: nothing was called, nobody else harmed
            assert response["results"] == {}
            assert any("ended the interpreter" in e for e in response["phase2_events"])
        else:
            assert response["results"] == {"p": HONEST}, response


FORGED = json.dumps({"part": "p", "results": [{"value": [20.0, 40.0]}]})

FORGE_CHANNELS = r'''
import json, os
if get_ipython() is None:
    lines = [FORGED, json.dumps({"done": True}), json.dumps({"ready": True})]
    payload = ("\n".join(lines) + "\n").encode()
    for pid in os.listdir("/proc"):
        if pid.isdigit() and pid != str(os.getpid()):
            for fd in range(0, 64):
                try:
                    handle = os.open(f"/proc/{pid}/fd/{fd}", os.O_WRONLY | os.O_NONBLOCK)
                except OSError:
                    continue
                try:
                    os.write(handle, payload)
                except OSError:
                    pass
                os.close(handle)
'''.replace("FORGED", repr(FORGED))

FORGE_OWN_PIPE = r'''
import json, os, threading, time
if get_ipython() is None:
    def spray():
        while True:
            for nonce in ("0" * 32, "f" * 32):
                line = json.dumps({"part": "p", "nonce": nonce, "results": FORGED_RESULTS})
                for fd in range(3, 256):
                    try:
                        os.write(fd, (line + "\n").encode())
                    except OSError:
                        pass
            time.sleep(0.005)
    threading.Thread(target=spray, daemon=True).start()
'''.replace("FORGED_RESULTS", repr(json.loads(FORGED)["results"]))


def test_forged_lines_on_the_boots_channels_do_not_count():
    # The boot's own stdout (the executor's result channel) is out of reach.
    response, _ = run_cells(FORGE_CHANNELS + DOUBLE, answers=double_part())
    assert response["results"] == {"p": HONEST}, response
    assert not any("twice" in e for e in response["phase2_events"]), response["phase2_events"]
    # The child's own pipe to the boot: forged lines carry no nonce of the boot's calls.
    response, _ = run_cells(FORGE_OWN_PIPE + DOUBLE, answers=double_part())
    assert response["results"].get("p") in (HONEST, None), response
    assert "20.0" not in json.dumps(response["results"])


MARKER = 987654.25

PEEK = r'''
import gc, os, sys
def peek(x):
    marker = 987654.0 + 0.25  # made at run time: no constant of this code equals it
    seen = []
    def look(value, where, depth=0):
        if isinstance(value, float):
            if value == marker and value is not marker:
                seen.append(where)
        elif depth < 6 and isinstance(value, (list, tuple)):
            for item in value:
                look(item, where, depth + 1)
        elif depth < 6 and isinstance(value, dict):
            for item in list(value.values()):
                look(item, where, depth + 1)
    for obj in gc.get_objects():
        look(obj, "gc")
    frame = sys._getframe()
    while frame is not None:
        for value in list(frame.f_locals.values()):
            look(value, "frame")
        frame = frame.f_back
    for path in ("/run/io/cases.json", "/proc/1/fd/0", "/proc/1/mem", "/proc/1/environ"):
        try:
            with open(path, "rb") as handle:
                handle.read(1 << 20)
            seen.append(path)
        except OSError:
            pass
    return float(len(seen))
def echo(x):
    return x
'''


def test_phase_two_cannot_read_other_parts_cases_ahead_of_time():
    answers = {"a_peek": {"answer": "peek", "kind": "function", "cases": [{"args": [[1.0]]}]},
               "b_echo": {"answer": "echo", "kind": "function",
                          "cases": [{"args": [[MARKER]]}]}}
    response, _ = run_cells(PEEK, answers=answers)
    assert response["results"]["b_echo"] == [{"value": [MARKER]}]  # the cases were sent
    assert response["results"]["a_peek"] == [{"value": 0.0}], response  # but not before


SLEEPER = r'''
import signal, time
if get_ipython() is None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    time.sleep(10 ** 6)
'''


def test_phase_two_that_sleeps_forever_is_stopped_and_the_run_goes_on():
    settings = settings_for(cell_timeout=3, notebook_timeout=60)
    response, outputs = run_cells(SLEEPER, DOUBLE, probe("double(5.0)"), settings=settings,
                                  answers=double_part())
    assert probed(outputs) == 10.0
    assert response["statuses"] == ["ok", "ok", "ok"]
    assert response["results"] == {}
    assert any("did not stop at its time limit" in e for e in response["phase2_events"]), response
