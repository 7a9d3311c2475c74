"""The jail's seccomp filter: a small classic-BPF program, written by hand (no dependency).

``bwrap --seccomp FD`` loads the program it reads from FD (an array of ``struct
sock_filter``) after it has set up the jail and before it runs the command, so every process
of the jail runs under it and cannot remove it (filters only ever add up). The filter refuses
the system calls an IPython kernel never needs and that a jail escape or a look at other
processes would start with: mounting, namespaces, tracing, kernel keyrings, eBPF, module
loading, io_uring, POSIX message queues (they would outlive phase 2's processes in the jail's
IPC namespace, and cannot be listed to be removed), ... Everything else is allowed: the
jail's namespaces, its unprivileged uid and its read-only view are the main wall; the filter
narrows the kernel surface behind it.

* Another architecture than the machine's (i386 via ``int 0x80`` on x86-64) kills the process;
  the x32 ABI (syscall numbers with bit 30 set) fails with EPERM.
* ``clone`` with any namespace flag fails with EPERM; ``clone3`` fails with ENOSYS, so glibc
  falls back to ``clone``, whose flags the filter can see (clone3 passes them in memory).
* ``personality`` only queries or sets PER_LINUX (0): no READ_IMPLIES_EXEC, no ADDR_NO_RANDOMIZE.
* ``socket`` and ``socketpair`` only make AF_UNIX sockets (:data:`AF_UNIX`); any other family
  fails with EAFNOSUPPORT (AF_NETLINK with EOPNOTSUPP, see :data:`AF_NETLINK`), in both
  phases.
"""

from __future__ import annotations

import errno
import platform
import struct

# struct seccomp_data offsets and classic-BPF opcodes (linux/filter.h, linux/seccomp.h).
_NR, _ARCH, _ARG0 = 0, 4, 16  # the low 32 bits of args[0] on a little-endian machine
_LD_W_ABS = 0x20
_JEQ = 0x15
_JSET = 0x45
_RET = 0x06
RET_KILL_PROCESS = 0x80000000
RET_ALLOW = 0x7FFF0000
RET_ERRNO = 0x00050000

#: The namespace flags of clone(2): CLONE_NEWTIME, NEWNS, NEWCGROUP, NEWUTS, NEWIPC, NEWUSER,
#: NEWPID, NEWNET.
CLONE_NAMESPACES = 0x80 | 0x20000 | 0x02000000 | 0x04000000 | 0x08000000 | 0x10000000 \
    | 0x20000000 | 0x40000000

#: The refused calls by name; numbers per architecture below.
REFUSED = (
    "mount", "umount2", "pivot_root", "chroot", "move_mount", "open_tree", "fsopen",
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

_TABLES = {
    "x86_64": {
        "arch": 0xC000003E, "x32": True,
        "clone": 56, "clone3": 435, "personality": 135,
        "mount": 165, "umount2": 166, "pivot_root": 155, "chroot": 161, "move_mount": 429,
        "open_tree": 428, "fsopen": 430, "fsconfig": 431, "fsmount": 432, "fspick": 433,
        "mount_setattr": 442, "unshare": 272, "setns": 308, "ptrace": 101,
        "process_vm_readv": 310, "process_vm_writev": 311, "pidfd_getfd": 438, "kcmp": 312,
        "keyctl": 250, "add_key": 248, "request_key": 249, "bpf": 321,
        "perf_event_open": 298, "userfaultfd": 323, "kexec_load": 246,
        "kexec_file_load": 320, "init_module": 175, "finit_module": 313,
        "delete_module": 176, "open_by_handle_at": 304, "name_to_handle_at": 303,
        "io_uring_setup": 425, "io_uring_enter": 426, "io_uring_register": 427,
        "swapon": 167, "swapoff": 168, "reboot": 169, "acct": 163, "quotactl": 179,
        "quotactl_fd": 443, "syslog": 103, "settimeofday": 164, "clock_settime": 227,
        "adjtimex": 159, "clock_adjtime": 305, "sethostname": 170, "setdomainname": 171,
        "iopl": 172, "ioperm": 173, "uselib": 134, "vhangup": 153, "lookup_dcookie": 212,
        "mq_open": 240, "modify_ldt": 154, "move_pages": 279, "mbind": 237,
        "set_mempolicy": 238, "get_mempolicy": 239, "set_mempolicy_home_node": 450,
        "migrate_pages": 256, "memfd_secret": 447, "vmsplice": 278, "mseal": 462,
        "socket": 41, "socketpair": 53,
    },
    "aarch64": {
        "arch": 0xC00000B7, "x32": False,
        "clone": 220, "clone3": 435, "personality": 92,
        "mount": 40, "umount2": 39, "pivot_root": 41, "chroot": 51, "move_mount": 429,
        "open_tree": 428, "fsopen": 430, "fsconfig": 431, "fsmount": 432, "fspick": 433,
        "mount_setattr": 442, "unshare": 97, "setns": 268, "ptrace": 117,
        "process_vm_readv": 270, "process_vm_writev": 271, "pidfd_getfd": 438, "kcmp": 272,
        "keyctl": 219, "add_key": 217, "request_key": 218, "bpf": 280,
        "perf_event_open": 241, "userfaultfd": 282, "kexec_load": 104,
        "kexec_file_load": 294, "init_module": 105, "finit_module": 273,
        "delete_module": 106, "open_by_handle_at": 265, "name_to_handle_at": 264,
        "io_uring_setup": 425, "io_uring_enter": 426, "io_uring_register": 427,
        "swapon": 224, "swapoff": 225, "reboot": 142, "acct": 89, "quotactl": 60,
        "quotactl_fd": 443, "syslog": 116, "settimeofday": 170, "clock_settime": 112,
        "adjtimex": 171, "clock_adjtime": 266, "sethostname": 161, "setdomainname": 162,
        "mq_open": 180, "move_pages": 239, "mbind": 235, "set_mempolicy": 237,
        "get_mempolicy": 236, "set_mempolicy_home_node": 450, "migrate_pages": 238,
        "memfd_secret": 447, "vmsplice": 75, "mseal": 462, "socket": 198, "socketpair": 199,
    },
}


def _op(code, k, jt=0, jf=0):
    return struct.pack("<HBBI", code, jt, jf, k)


def build_filter(machine: str | None = None) -> bytes:
    """Return the filter program for ``machine`` (default: this one) as bwrap reads it.

    Raises
    ------
    RuntimeError
        For an architecture the table does not cover (the jail then refuses to start).

    """
    machine = machine or platform.machine()
    table = _TABLES.get(machine)
    if table is None:
        raise RuntimeError(f"no seccomp table for the {machine} architecture")
    eperm = RET_ERRNO | errno.EPERM
    prog = [
        _op(_LD_W_ABS, _ARCH),
        _op(_JEQ, table["arch"], jt=1, jf=0),
        _op(_RET, RET_KILL_PROCESS),
        _op(_LD_W_ABS, _NR),
    ]
    if table["x32"]:
        prog += [_op(_JSET, 0x40000000, jt=0, jf=1), _op(_RET, eperm)]
    for name in REFUSED:
        if name in table:
            prog += [_op(_JEQ, table[name], jt=0, jf=1), _op(_RET, eperm)]
    prog += [_op(_JEQ, table["clone3"], jt=0, jf=1), _op(_RET, RET_ERRNO | errno.ENOSYS)]
    for name in ("socket", "socketpair"):  # both end here: the accumulator then holds arg 0
        prog += [
            _op(_JEQ, table[name], jt=0, jf=6),
            _op(_LD_W_ABS, _ARG0),
            _op(_JEQ, AF_UNIX, jt=3, jf=0),
            _op(_JEQ, AF_NETLINK, jt=0, jf=1),
            _op(_RET, RET_ERRNO | errno.EOPNOTSUPP),
            _op(_RET, RET_ERRNO | errno.EAFNOSUPPORT),
            _op(_RET, RET_ALLOW),
        ]
    prog += [
        _op(_JEQ, table["clone"], jt=0, jf=4),
        _op(_LD_W_ABS, _ARG0),
        _op(_JSET, CLONE_NAMESPACES, jt=0, jf=1),
        _op(_RET, eperm),
        _op(_RET, RET_ALLOW),
        _op(_JEQ, table["personality"], jt=0, jf=5),
        _op(_LD_W_ABS, _ARG0),
        _op(_JEQ, 0xFFFFFFFF, jt=2, jf=0),
        _op(_JEQ, 0, jt=1, jf=0),
        _op(_RET, eperm),
        _op(_RET, RET_ALLOW),
        _op(_RET, RET_ALLOW),
    ]
    return b"".join(prog)
