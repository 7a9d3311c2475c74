"""First code of a jailed IPython kernel (copied into the jail as ``/opt/boot/kernel_boot.py``).

It runs inside bwrap, already unprivileged (uid 1000 of a user namespace that maps to the
jail's own uid outside), with no capabilities and under the seccomp filter. It applies the
resource limits, loads the modules every submission imports anyway (while the jail waits for
its job) and, before it becomes the IPython kernel, serves phase 2 from these imports (one
interpreter boot per submission, not two):

1. It keeps the kernel process's stdin and stdout (pipes to the executor) as phase 2's
   private job and result channels, puts ``/dev/null`` on fds 0-2, imports the harness
   (:mod:`autograder._harness`, ``/opt/boot/harness.py``) with its evaluator and says
   ``{"ready": true}``.
2. It reads one line: the phase-2 job, or nothing (end of file: a kernel restart, a pool's
   self-test, a notebook with nothing to call). With a job, it *is* the harness parent (not
   dumpable) and forks the child that runs the student's cells. Phase 2 is over before any
   phase-1 cell exists: the executor sends the first cell only after the last result line.
3. Then, before the kernel starts: the child is killed, and with it every process phase 2
   left (``kill(-1)`` spares only this process and the jail's pid 1, bwrap's reaper), the
   scratch folders are emptied and the work folder is put back exactly as it was before
   phase 2 (files kept in this process's memory), the channels are closed. Phase 1 sees
   what a fresh jail would show; nothing phase 1 does can reach phase 2's results, which the
   executor already holds.

It imports nothing of the grader but the harness and ``autograder.protocol``.
"""

import contextlib
import json
import os
import resource
import shutil
import signal
import sys

WORK = "/home/student/work"
SCRATCH = ("/tmp", "/dev/shm")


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


def _snapshot(root):
    """Return the folders and files under ``root`` (relative path -> bytes), no link follow."""
    folders, files = [], {}
    for dirpath, dirnames, filenames in os.walk(root):
        rel = os.path.relpath(dirpath, root)
        folders += [os.path.normpath(os.path.join(rel, d)) for d in dirnames]
        for name in filenames:
            path = os.path.join(dirpath, name)
            if os.path.isfile(path) and not os.path.islink(path):
                with open(path, "rb") as handle:
                    files[os.path.normpath(os.path.join(rel, name))] = handle.read()
    return folders, files


def _empty(root):
    """Remove everything inside ``root`` (a mount point: the folder itself stays)."""
    try:
        entries = list(os.scandir(root))
    except OSError:
        return
    for entry in entries:
        try:
            if entry.is_dir(follow_symlinks=False):
                shutil.rmtree(entry.path, ignore_errors=True)
            else:
                os.unlink(entry.path)
        except OSError:
            pass


def _restore(root, snapshot):
    """Empty ``root`` and write ``snapshot`` back (folders 0755, files read-only, as written)."""
    folders, files = snapshot
    _empty(root)
    for rel in folders:
        os.makedirs(os.path.join(root, rel), exist_ok=True)
        os.chmod(os.path.join(root, rel), 0o755)
    for rel, data in files.items():
        path = os.path.join(root, rel)
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o444)
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
        os.chmod(path, 0o444)


def _end_phase_two():
    """Kill every process phase 2 left in the jail, then reap this process's children."""
    for _ in range(2):  # a fork racing the first sweep is caught by the second
        try:
            os.kill(-1, signal.SIGKILL)  # all but this process and pid 1 (bwrap's reaper)
        except OSError:
            pass
    while True:
        try:
            os.waitpid(-1, 0)
        except ChildProcessError:
            break
        except InterruptedError:
            continue


def phase_two(settings, job_fd, out_fd):
    """Serve phase 2 on the private channels, if the executor sends a job; then clean up."""
    out = os.fdopen(out_fd, "wb")
    jobs = os.fdopen(job_fd, "rb")
    try:
        import harness

        protocol, evaluate = harness.load(settings)
        out.write(b'{"ready": true}\n')
        out.flush()
        line = jobs.readline()
    except OSError:  # nobody listens (a restarted kernel): no phase 2
        line = b""
    jobs.close()
    if line.strip():
        snapshot = _snapshot(WORK)
        try:
            harness.run(json.loads(line), evaluate, protocol, out)
        finally:
            _end_phase_two()
            for folder in (*SCRATCH, os.environ["HOME"]):
                _empty(folder)
            _restore(WORK, snapshot)
            harness.ctypes.CDLL(None).prctl(harness.PR_SET_DUMPABLE, 1, 0, 0, 0)
            with contextlib.suppress(OSError):
                out.close()
    else:
        with contextlib.suppress(OSError):
            out.close()


def main():
    """Limits, pre-imports, phase 2, then the IPython kernel (own copy of the connection)."""
    settings = json.loads(sys.argv[1])
    apply_limits(settings["limits"])
    job_fd, out_fd = os.dup(0), os.dup(1)
    devnull = os.open(os.devnull, os.O_RDWR)
    for fd in (0, 1, 2):
        os.dup2(devnull, fd)
    os.close(devnull)
    os.umask(0o077)
    preimport(settings.get("preimport", []))
    phase_two(settings, job_fd, out_fd)
    # ipykernel rewrites its connection file; the bound one is read-only. Copied only now:
    # the home folder was phase 2's to write.
    own = os.path.join(os.environ["HOME"], ".connection.json")
    shutil.copyfile(settings["connection"], own)
    sys.argv = ["ipykernel_launcher", "-f", own]
    from ipykernel.kernelapp import launch_new_instance

    launch_new_instance()


if __name__ == "__main__":
    main()
