"""The jail's seccomp filter (issue 22 item 3): built with libseccomp, tried from a real jail.

Each refused call is made with ctypes' ``syscall`` from both phases of one real jail. Its
arguments are chosen (after flatpak's try-syscall test) so that a call the filter let
through would mostly fail otherwise (EFAULT on a pointer of -1, EBADF on a descriptor of
-1, EINVAL on CLONE_SIGHAND without CLONE_VM, ENOTTY on a pipe); what the filter returns is
EPERM, or ENOSYS for clone3. The allowed basics must keep working next to them.
"""

import errno
import os
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from test_autograder_sandbox import probe, probed, run_cells, settings_for  # noqa: E402

from autograder.jail import seccomp as _seccomp  # noqa: E402

#: The refusals a jail must keep, written out here (flatpak's list and this project's), not
#: taken from ``_seccomp.REFUSED``, so that a call dropped there fails this test.
REFUSED = (
    # flatpak's setup_seccomp, non-devel, non-multiarch
    "syslog", "uselib", "acct", "quotactl", "add_key", "keyctl", "request_key", "move_pages",
    "mbind", "get_mempolicy", "set_mempolicy", "migrate_pages", "unshare", "setns", "mount",
    "umount", "umount2", "pivot_root", "chroot", "open_tree", "move_mount", "fsopen",
    "fsconfig", "fsmount", "fspick", "mount_setattr", "perf_event_open", "ptrace",
    "modify_ldt",
    # and the jail's own: tracing and other processes' memory, kernel code and time,
    # io_uring, POSIX message queues, file handles, secret memory, page-cache tricks
    "process_vm_readv", "process_vm_writev", "pidfd_getfd", "kcmp", "bpf", "userfaultfd",
    "kexec_load", "kexec_file_load", "init_module", "finit_module", "delete_module",
    "open_by_handle_at", "name_to_handle_at", "io_uring_setup", "io_uring_enter",
    "io_uring_register", "swapon", "swapoff", "reboot", "quotactl_fd", "settimeofday",
    "clock_settime", "adjtimex", "clock_adjtime", "sethostname", "setdomainname", "iopl",
    "ioperm", "vhangup", "lookup_dcookie", "mq_open", "set_mempolicy_home_node",
    "memfd_secret", "vmsplice", "mseal",
)

CLONE_SIGHAND = 0x800  # without CLONE_VM: EINVAL from the kernel, if the filter let it by
NAMESPACE_FLAGS = {"NEWTIME": 0x80, "NEWNS": 0x20000, "NEWCGROUP": 0x02000000,
                   "NEWUTS": 0x04000000, "NEWIPC": 0x08000000, "NEWUSER": 0x10000000,
                   "NEWPID": 0x20000000, "NEWNET": 0x40000000}
TIOCSTI, TIOCLINUX, FIONREAD = 0x5412, 0x541C, 0x541B
HIGH_BITS = 0xDEADBEEF00000000  # the kernel reads ioctl's request as 32 bits
X32_BIT = 0x40000000


def _number(name):
    number = _seccomp.syscall_number(name)
    assert number is not None, f"{name} is not a call of this machine"
    return number


def _probes():
    """(label, syscall number, arguments, expected errno) of every refusal tried."""
    probes = []
    for name in REFUSED:
        # A name the architecture lacks (umount on x86-64) cannot be called at all.
        number = _seccomp.syscall_number(name)
        if number is not None:
            probes.append((name, number, [-1] * 6, errno.EPERM))
    probes.append(("clone3", _number("clone3"), [-1] * 6, errno.ENOSYS))
    clone = _number("clone")
    for flag_name, flag in NAMESPACE_FLAGS.items():
        probes.append((f"clone CLONE_{flag_name}", clone, [flag | CLONE_SIGHAND, 0, 0, 0, 0, 0],
                       errno.EPERM))
    personality = _number("personality")
    probes += [("personality ADDR_NO_RANDOMIZE", personality, [0x0040000], errno.EPERM),
               ("personality READ_IMPLIES_EXEC", personality, [0x0400000], errno.EPERM),
               ("personality PER_BSD", personality, [0x0006], errno.EPERM)]
    ioctl = _number("ioctl")
    for request_name, request in (("TIOCSTI", TIOCSTI), ("TIOCLINUX", TIOCLINUX)):
        # "PIPE" and "BUF" are filled in inside the jail: a pipe's descriptor, a buffer.
        probes += [(f"ioctl {request_name}", ioctl, ["PIPE", request, "BUF"], errno.EPERM),
                   (f"ioctl {request_name} high bits", ioctl,
                    ["PIPE", HIGH_BITS | request, "BUF"], errno.EPERM)]
    if os.uname().machine == "x86_64":
        probes.append(("x32 getpid", X32_BIT | _number("getpid"), [0] * 6, errno.EPERM))
    return probes


PROBES = _probes()

ATTEMPTS = r'''
import ctypes, os, socket, threading
libc = ctypes.CDLL(None, use_errno=True)
libc.syscall.restype = ctypes.c_long
def call(nr, args, pipe_fd, buf):
    values = [pipe_fd if a == "PIPE" else ctypes.addressof(buf) if a == "BUF" else a
              for a in args]
    ctypes.set_errno(0)
    result = libc.syscall(ctypes.c_long(nr), *[ctypes.c_long(v) for v in values])
    return 0 if result != -1 else ctypes.get_errno()
def basics():
    """What an IPython kernel needs: each 0 when it works."""
    done = {}
    pid = os.fork()
    if pid == 0:
        os._exit(7)
    done["fork"] = 0 if os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1]) == 7 else 1
    box = []
    thread = threading.Thread(target=lambda: box.append(1)); thread.start(); thread.join()
    done["thread"] = 0 if box == [1] else 1
    left, right = socket.socketpair(socket.AF_UNIX, socket.SOCK_STREAM)
    left.sendall(b"x")
    done["af_unix"] = 0 if right.recv(1) == b"x" else 1
    left.close(); right.close()
    r, w = os.pipe()
    os.write(w, b"abc")
    pending = ctypes.c_int(-1)
    done["ioctl FIONREAD"] = call(IOCTL, [r, FIONREAD, "BUF"], r, pending) or (pending.value - 3)
    done["personality PER_LINUX"] = call(PERSONALITY, [0], r, pending)
    done["personality query"] = call(PERSONALITY, [0xFFFFFFFF], r, pending)
    os.close(r); os.close(w)
    return done
def attempts(_):  # the errno of each probe, in PROBES' order, then the basics' codes
    r, w = os.pipe()
    buf = ctypes.create_string_buffer(b"x" * 64)
    codes = [call(nr, args, r, buf) for _label, nr, args, _expected in PROBES]
    os.close(r); os.close(w)
    return [float(c) for c in codes + list(basics().values())]
phase1 = attempts(0)
'''

LIBRARIES = r'''
import io
import numpy, sympy, matplotlib
import matplotlib.pyplot as plt
figure = plt.figure()
plt.plot(numpy.linspace(0, 1, 5), numpy.linspace(0, 1, 5) ** 2)
png = io.BytesIO()
figure.savefig(png, format="png")
libraries = {"png": png.getvalue()[:4] == b"\x89PNG",
             "sympy": str(sympy.simplify(sympy.sin(sympy.Symbol("x")) ** 2
                                         + sympy.cos(sympy.Symbol("x")) ** 2))}
try:  # the trusted side's binding is not in the jail's image
    import pyseccomp
    libraries["pyseccomp"] = "imported"
except ImportError as exc:
    libraries["pyseccomp"] = type(exc).__name__
'''

NETWORK = r'''
import ctypes, fcntl, os, socket, struct
with open("/proc/net/dev") as handle:
    interfaces = [line.split(":")[0].strip() for line in handle.read().splitlines()[2:]]
with socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM) as sock:  # SIOCGIFFLAGS of lo
    request = fcntl.ioctl(sock, 0x8913, struct.pack("16sh22x", b"lo", 0))
network = {"interfaces": interfaces, "lo_up": bool(struct.unpack("16sh22x", request)[1] & 1),
           "namespace": os.readlink("/proc/self/ns/net")}
'''

BASICS = ("fork", "thread", "af_unix", "ioctl FIONREAD", "personality PER_LINUX",
          "personality query")


@pytest.fixture(scope="module")
def jail_attempts():
    """Each probe's errno and each basic's code, in phase 1 and in phase 2 of one real jail."""
    setup = (f"PROBES = {PROBES!r}\nIOCTL = {_number('ioctl')}\nFIONREAD = {FIONREAD}\n"
             f"PERSONALITY = {_number('personality')}\n")
    response, outputs = run_cells(
        setup + ATTEMPTS, probe("phase1"), LIBRARIES, probe("libraries"), NETWORK,
        probe("network"),
        settings=settings_for(preimport=["numpy", "sympy"]),
        answers={"attempts": {"answer": "attempts", "kind": "function",
                              "cases": [{"args": [0.0]}]}})
    (phase2,) = response["results"]["attempts"]
    assert "value" in phase2, phase2
    labels = [p[0] for p in PROBES] + list(BASICS)

    def named(codes):
        return dict(zip(labels, (int(c) for c in codes), strict=True))

    return {"phase 1": named(probed(outputs[:2])), "phase 2": named(phase2["value"]),
            "libraries": probed(outputs[2:4]), "network": probed(outputs[4:])}


@pytest.mark.parametrize("phase", ["phase 1", "phase 2"])
@pytest.mark.parametrize("label, expected", [(p[0], p[3]) for p in PROBES],
                         ids=[p[0] for p in PROBES])
def test_each_refused_call_fails_in_a_real_jail(jail_attempts, phase, label, expected):
    got = jail_attempts[phase][label]
    assert got == expected, (f"{label} in {phase}: expected {errno.errorcode[expected]}, "
                             f"got {errno.errorcode.get(got, got)}")


@pytest.mark.parametrize("phase", ["phase 1", "phase 2"])
def test_what_a_kernel_needs_still_works(jail_attempts, phase):
    basics = {name: jail_attempts[phase][name] for name in BASICS}
    # personality's query (0xffffffff) is refused, as in flatpak: nothing in the jail asks.
    expected = dict.fromkeys(BASICS, 0) | {"personality query": errno.EPERM}
    assert basics == expected


def test_numpy_sympy_and_matplotlib_work_under_the_filter(jail_attempts):
    assert jail_attempts["libraries"] == {"png": True, "sympy": "1",
                                          "pyseccomp": "ModuleNotFoundError"}


def test_a_call_libseccomp_does_not_know_is_an_error_naming_it():
    with pytest.raises(RuntimeError, match="no system call named 'no_such_call'"):
        _seccomp.syscall_number("no_such_call")


def test_a_missing_libseccomp_is_an_error_saying_what_to_install(monkeypatch):
    monkeypatch.setattr(_seccomp, "seccomp", None)
    monkeypatch.setattr(_seccomp, "_MISSING", "RuntimeError: Unable to find libseccomp",
                        raising=False)
    _seccomp.build_filter.cache_clear()
    try:
        with pytest.raises(RuntimeError, match=r"pip install pyseccomp.*libseccomp2.*"
                                               r"got RuntimeError: Unable to find libseccomp"):
            _seccomp.build_filter()
    finally:
        _seccomp.build_filter.cache_clear()


def test_the_jail_has_an_empty_network_namespace_of_its_own(jail_attempts):
    # Issue 22 item 4: nothing sets up an interface by hand; the executor's namespace (which
    # the jail shares, since the kernel's ZMQ sockets are abstract AF_UNIX ones) has only
    # lo, down, and is not the host's.
    network = jail_attempts["network"]
    assert network["interfaces"] == ["lo"] and not network["lo_up"]
    assert network["namespace"] != os.readlink("/proc/self/ns/net")
