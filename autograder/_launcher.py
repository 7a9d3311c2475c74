"""Kernel launcher that runs inside the jail, as root, just before the kernel starts.

The executor copies this file into the jail and names it in the kernel spec, so it is the
first code of the kernel process. It drops privileges, applies resource limits and then
becomes the IPython kernel. It imports nothing of ours: the kernel never sees the
``autograder`` package.
"""

import ctypes
import json
import os
import resource
import sys


def _limit(name, value):
    """Set a hard and soft resource limit, never raising a limit above the current one."""
    kind = getattr(resource, name)
    soft, hard = resource.getrlimit(kind)
    if hard != resource.RLIM_INFINITY:
        value = min(value, hard)
    resource.setrlimit(kind, (value, value))


def main():
    """Drop to the sandbox user, limit resources and start the IPython kernel."""
    settings = json.loads(sys.argv[1])
    connection_file = sys.argv[2]
    uid = settings["uid"]
    # The connection file belongs to root (mode 600); the kernel needs its own copy.
    with open(connection_file, encoding="utf-8") as handle:
        connection = handle.read()
    own_copy = os.path.join(settings["home"], ".kernel-connection.json")
    fd = os.open(own_copy, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    with os.fdopen(fd, "w", encoding="utf-8") as handle:
        handle.write(connection)
    os.chown(own_copy, uid, uid)

    # No process of the kernel may gain privileges again (setuid binaries, file caps).
    libc = ctypes.CDLL(None, use_errno=True)
    libc.prctl(38, 1, 0, 0, 0)  # PR_SET_NO_NEW_PRIVS
    os.setgroups([])
    os.setresgid(uid, uid, uid)
    os.setresuid(uid, uid, uid)

    limits = settings["limits"]
    _limit("RLIMIT_CPU", limits["cpu_seconds"])
    _limit("RLIMIT_AS", limits["memory_bytes"])
    _limit("RLIMIT_NPROC", limits["processes"])
    _limit("RLIMIT_FSIZE", limits["file_bytes"])
    _limit("RLIMIT_NOFILE", limits["open_files"])
    _limit("RLIMIT_CORE", 0)

    # The kernel talks over ZMQ only: its standard streams lead nowhere.
    devnull = os.open(os.devnull, os.O_RDWR)
    for fd in (0, 1, 2):
        os.dup2(devnull, fd)
    os.closerange(3, 4096)
    os.chdir(settings["work"])
    os.umask(0o077)

    # Modules every submission imports anyway, loaded while the kernel waits for its job.
    for module in settings.get("preimport", []):
        try:
            __import__(module)
        except Exception:  # noqa: BLE001 - a missing module must not stop the kernel
            pass
    sys.argv = ["ipykernel_launcher", "-f", own_copy]
    from ipykernel.kernelapp import launch_new_instance

    launch_new_instance()


if __name__ == "__main__":
    main()
