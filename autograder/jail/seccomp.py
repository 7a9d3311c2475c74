"""The jail's seccomp filter, built with libseccomp (the ``pyseccomp`` binding).

``bwrap --seccomp FD`` loads the program it reads from FD (an array of ``struct
sock_filter``, as libseccomp's ``seccomp_export_bpf`` writes it) after it has set up the jail
and before it runs the command, so every process of the jail runs under it and cannot remove
it (filters only ever add up). The filter refuses the system calls an IPython kernel never
needs and that a jail escape or a look at other processes would start with: mounting,
namespaces, tracing, kernel keyrings, eBPF, module loading, io_uring, POSIX message queues
(they would outlive phase 2's processes in the jail's IPC namespace, and cannot be listed to
be removed), ... Everything else is allowed: the jail's namespaces, its unprivileged uid and
its read-only view are the main wall; the filter narrows the kernel surface behind it.

The refusals are flatpak's (``setup_seccomp`` in flatpak-run.c, its non-devel and
non-multiarch form) and more; libseccomp knows each architecture's numbers, so the rules are
written by name only.

* A call of another ABI than the machine's (x32, i386 through ``int 0x80`` on x86-64) fails
  with EPERM: libseccomp treats it as another architecture, which no rule allows.
* ``clone`` with any namespace flag fails with EPERM; ``clone3`` fails with ENOSYS, so glibc
  falls back to ``clone``, whose flags the filter can see (clone3 passes them in memory).
* ``personality`` only sets PER_LINUX (0), as in flatpak: no READ_IMPLIES_EXEC, no
  ADDR_NO_RANDOMIZE, no other ABI's emulation.
* ``ioctl`` TIOCSTI and TIOCLINUX (typing into, or pasting from, a terminal) fail with EPERM.
* ``socket`` and ``socketpair`` only make AF_UNIX sockets (:data:`AF_UNIX`); any other family
  fails with EAFNOSUPPORT (AF_NETLINK with EOPNOTSUPP, see :data:`AF_NETLINK`), in both
  phases.
"""

from __future__ import annotations

import errno
import functools
import tempfile

try:
    import pyseccomp as seccomp
except (ImportError, RuntimeError) as exc:  # RuntimeError: no libseccomp.so.2 on the system
    seccomp = None
    _MISSING = f"{type(exc).__name__}: {exc}"

#: The namespace flags of clone(2): CLONE_NEWTIME, NEWNS, NEWCGROUP, NEWUTS, NEWIPC, NEWUSER,
#: NEWPID, NEWNET.
CLONE_NAMESPACES = (0x80, 0x20000, 0x02000000, 0x04000000, 0x08000000, 0x10000000,
                    0x20000000, 0x40000000)

#: The calls refused with EPERM, by name. A name the machine's architecture does not have
#: (``umount`` on x86-64) is left out of the program.
REFUSED = (
    "mount", "umount", "umount2", "pivot_root", "chroot", "move_mount", "open_tree", "fsopen",
    "fsconfig", "fsmount", "fspick", "mount_setattr", "unshare", "setns", "ptrace",
    "process_vm_readv", "process_vm_writev", "pidfd_getfd", "kcmp", "keyctl", "add_key",
    "request_key", "bpf", "perf_event_open", "userfaultfd", "kexec_load", "kexec_file_load",
    "init_module", "finit_module", "delete_module", "open_by_handle_at", "name_to_handle_at",
    "io_uring_setup", "io_uring_enter", "io_uring_register", "swapon", "swapoff", "reboot",
    "acct", "quotactl", "quotactl_fd", "syslog", "settimeofday", "clock_settime", "adjtimex",
    "clock_adjtime", "sethostname", "setdomainname", "iopl", "ioperm", "uselib", "vhangup",
    "lookup_dcookie", "mq_open",
    # Issue 18's gaps (flatpak's and Docker's default denials): the LDT (old exploits'
    # favourite), NUMA placement (pages of other processes' memory), secret memory,
    # vmsplice (page-cache exploits) and sealing.
    "modify_ldt", "move_pages", "mbind", "set_mempolicy", "get_mempolicy",
    "set_mempolicy_home_node", "migrate_pages", "memfd_secret", "vmsplice", "mseal",
)

#: Numbers of refused calls that an older libseccomp does not know by name (2.5.4, Debian
#: 12's, predates mseal of Linux 6.10). Calls from 424 on have one number on every
#: architecture (alpha aside), so no table per architecture is needed for them.
UNIFIED_NUMBERS = {"mseal": 462}

#: The only socket family a jail may create (socket(2) and socketpair(2)); every other one
#: fails with EAFNOSUPPORT. The kernel and its client talk ZMQ over abstract AF_UNIX sockets
#: in the executor's empty network namespace, so no jail needs AF_INET or AF_INET6 either;
#: AF_VSOCK (which ignores network namespaces), AF_NETLINK, AF_PACKET, AF_ALG... are out.
AF_UNIX = 1
#: AF_NETLINK is refused with EOPNOTSUPP instead: getifaddrs(3) fails with that errno, which
#: libzmq takes for "no such interface" (with any other it aborts the process). ipykernel
#: binds its subprocess-output pipe to tcp://127.0.0.1, whose address libzmq first looks up
#: as an interface name; the bind then fails cleanly (forked children's output is lost).
AF_NETLINK = 16

#: ioctl requests that put bytes into a terminal's input (CVE-2017-5226) or paste a Linux
#: console's selection (CVE-2023-28100); compared on the low 32 bits, as the kernel reads them.
TIOCSTI = 0x5412
TIOCLINUX = 0x541C

#: personality(2)'s PER_LINUX, the only persona a jail may set.
PER_LINUX = 0


def syscall_number(name: str) -> int | None:
    """Return the machine's number of the call ``name``, or None where it has no such call.

    Raises
    ------
    RuntimeError
        If libseccomp is missing, or knows no call of that name and :data:`UNIFIED_NUMBERS`
        has none either (a refusal must never be dropped silently).

    """
    _require_libseccomp()
    number = seccomp.resolve_syscall(seccomp.Arch.NATIVE, name)
    if number >= 0:
        return number
    if number != -1:  # libseccomp's pseudo number: the call exists on other architectures only
        return None
    if name in UNIFIED_NUMBERS:
        return UNIFIED_NUMBERS[name]
    raise RuntimeError(f"libseccomp knows no system call named {name!r}; expected one of the "
                       f"machine's calls (a newer libseccomp, or an entry in UNIFIED_NUMBERS)")


def _require_libseccomp():
    if seccomp is None:
        raise RuntimeError(
            "the jail's seccomp filter is built with libseccomp through the pyseccomp package: "
            f"expected both installed (pip install pyseccomp; Debian: apt-get install "
            f"libseccomp2), got {_MISSING}")


def _refuse_families(rules, name):
    """Refuse ``socket``/``socketpair`` (``name``) of every family but AF_UNIX.

    libseccomp accepts one comparison per argument in a rule, so the refused families are
    disjoint ranges: 0, each one between AF_UNIX and AF_NETLINK, AF_NETLINK (with its own
    errno) and everything above. Comparisons are on all 64 bits: a family with high bits set
    (which the kernel would truncate to an int) is refused too.
    """
    afnosupport = seccomp.ERRNO(errno.EAFNOSUPPORT)
    for family in (0, *range(AF_UNIX + 1, AF_NETLINK)):
        rules.add_rule(afnosupport, name, seccomp.Arg(0, seccomp.EQ, family))
    rules.add_rule(seccomp.ERRNO(errno.EOPNOTSUPP), name, seccomp.Arg(0, seccomp.EQ, AF_NETLINK))
    rules.add_rule(afnosupport, name, seccomp.Arg(0, seccomp.GT, AF_NETLINK))


@functools.cache
def build_filter() -> bytes:
    """Return the filter program for this machine's architecture, as bwrap reads it.

    Built once per process (the zygote builds it before it forks any executor).

    Raises
    ------
    RuntimeError
        If libseccomp is missing or does not know a refused call (the jail then refuses to
        start).

    """
    _require_libseccomp()
    eperm = seccomp.ERRNO(errno.EPERM)
    rules = seccomp.SyscallFilter(seccomp.ALLOW)
    rules.set_attr(seccomp.Attr.ACT_BADARCH, eperm)
    for name in REFUSED:
        number = syscall_number(name)
        if number is not None:
            rules.add_rule(eperm, number)
    rules.add_rule(seccomp.ERRNO(errno.ENOSYS), "clone3")
    for flag in CLONE_NAMESPACES:
        rules.add_rule(eperm, "clone", seccomp.Arg(0, seccomp.MASKED_EQ, flag, flag))
    rules.add_rule(eperm, "personality", seccomp.Arg(0, seccomp.NE, PER_LINUX))
    for request in (TIOCSTI, TIOCLINUX):
        rules.add_rule(eperm, "ioctl", seccomp.Arg(1, seccomp.MASKED_EQ, 0xFFFFFFFF, request))
    for name in ("socket", "socketpair"):
        _refuse_families(rules, name)
    with tempfile.TemporaryFile() as program:
        rules.export_bpf(program)
        program.seek(0)
        return program.read()
