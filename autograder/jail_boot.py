"""First code of a jailed IPython kernel (copied into the jail as ``/opt/boot/kernel_boot.py``).

It runs inside bwrap, already unprivileged (uid 1000 of a user namespace that maps to the
jail's own uid outside), with no capabilities and under the seccomp filter. It applies the
resource limits, loads the modules every submission imports anyway (while the kernel waits
for its job) and becomes the IPython kernel. It imports nothing of the grader.
"""

import json
import os
import resource
import shutil
import sys


def limit(name, value):
    """Set a hard and soft resource limit, never raising a limit above the current one."""
    kind = getattr(resource, name)
    _, hard = resource.getrlimit(kind)
    if hard != resource.RLIM_INFINITY:
        value = min(value, hard)
    resource.setrlimit(kind, (value, value))


def apply_limits(limits):
    """Apply the jail's per-process limits (the cgroup bounds the jail as a whole)."""
    limit("RLIMIT_CPU", limits["cpu_seconds"])
    limit("RLIMIT_AS", limits["memory_bytes"])
    limit("RLIMIT_NPROC", limits["processes"])
    limit("RLIMIT_FSIZE", limits["file_bytes"])
    limit("RLIMIT_NOFILE", limits["open_files"])
    limit("RLIMIT_CORE", 0)


def preimport(modules):
    """Import ``modules`` now; a missing one must not stop the kernel."""
    for module in modules:
        try:
            __import__(module)
        except Exception:  # noqa: BLE001
            pass


def main():
    """Limits, pre-imports, then the IPython kernel on a private copy of its connection file."""
    settings = json.loads(sys.argv[1])
    # ipykernel rewrites its connection file; the bound one is read-only.
    own = os.path.join(os.environ["HOME"], ".connection.json")
    shutil.copyfile(settings["connection"], own)
    apply_limits(settings["limits"])
    devnull = os.open(os.devnull, os.O_RDWR)
    for fd in (0, 1, 2):
        os.dup2(devnull, fd)
    os.umask(0o077)
    preimport(settings.get("preimport", []))
    sys.argv = ["ipykernel_launcher", "-f", own]
    from ipykernel.kernelapp import launch_new_instance

    launch_new_instance()


if __name__ == "__main__":
    main()
