"""First code of a jailed IPython kernel (copied into the jail as ``/opt/boot/kernel_boot.py``).

It runs inside bwrap, already unprivileged (uid 1000 of a user namespace that maps to the
jail's own uid outside), with no capabilities and under the seccomp filter, as the jail's
pid 1 (``bwrap --as-pid-1``): no process of the jail can kill, stop or signal it (the kernel
drops signals to a pid-1 process that has no handler for them), and every process the jail
makes is its child or is re-parented to it. It applies the resource limits, loads the modules
every submission imports anyway (while the jail waits for its job) and, before the IPython
kernel starts, serves phase 2 from these imports (one interpreter boot per submission):

1. It keeps its stdin and stdout (pipes to the executor, which only this process holds: there
   is no bwrap reaper holding them) as phase 2's private job and result channels, puts
   ``/dev/null`` on fds 0-2, imports the harness (:mod:`autograder.jail.inside.harness`,
   ``/opt/boot/harness.py``) with its evaluator and says ``{"ready": true}``.
2. It reads the job's first part, the notebook's cells (a length, then exactly that many
   bytes, so nothing more sits in this process's memory), or nothing (end of file: a kernel
   restart, a pool's self-test, a notebook with nothing to call). With a job it *is* the
   harness parent (not dumpable) and forks the child that runs the student's cells; only then
   does it read the second part, every part's cases, which the child never holds. Phase 2 is
   over before any phase-1 cell exists: the executor sends the first cell only after the last
   result line.
3. Then: every process phase 2 left is killed and reaped (``kill(-1)``, then ``waitpid`` until
   no child is left, which as pid 1 means no process is left), System V IPC objects are
   removed, the scratch folders are emptied and the work folder is put back exactly as it was
   before phase 2 (files kept in this process's memory). Only now does it read the last frame
   of its stdin, the kernel's connection file with its HMAC key, which phase 2 therefore
   never had in a file, a descriptor or its memory; the channels are closed.
4. It writes the connection file to home, forks the IPython kernel and stays the jail's
   reaper (not dumpable, no descriptor of value) until the kernel exits, then exits with
   it, which ends the jail.

Phase 1 sees what a fresh jail would show; nothing phase 1 does can reach phase 2's results,
which the executor already holds. It imports nothing of the grader but the harness and
``autograder.protocol``.
"""

import contextlib
import ctypes
import gc
import json
import os
import resource
import shutil
import signal
import stat
import sys

WORK = "/home/student/work"
SCRATCH = ("/tmp", "/dev/shm")
PR_SET_DUMPABLE = 4
IPC_RMID = 0
_HEADER_LIMIT = 20  # digits of the first part's length
KERNEL_MODULES = ("ipykernel.kernelapp", "ipykernel.ipkernel", "ipykernel.zmqshell",
                  "ipykernel.debugger", "IPython.core.completerlib", "IPython.core.debugger",
                  "IPython.extensions.storemagic", "tornado.platform.asyncio")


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


def _empty(root, mode, keep=()):
    """Remove everything inside ``root`` but ``keep`` (``root`` is a mount point, left ``mode``).

    Every folder is first made the owner's to list and write (this process has the files'
    uid), so a folder the student made unreadable or read-only is emptied as well. No other
    process exists by now, so nothing can swap a folder for a link between check and chmod.
    """
    with contextlib.suppress(OSError):
        os.chmod(root, 0o700)
    for dirpath, dirnames, _ in os.walk(root):
        for name in dirnames:
            path = os.path.join(dirpath, name)
            if not os.path.islink(path):
                with contextlib.suppress(OSError):
                    os.chmod(path, 0o700)
    try:
        entries = list(os.scandir(root))
    except OSError:
        entries = []
    for entry in entries:
        if entry.path in keep:
            continue
        try:
            if entry.is_dir(follow_symlinks=False):
                shutil.rmtree(entry.path, ignore_errors=True)
            else:
                os.unlink(entry.path)
        except OSError:
            pass
    with contextlib.suppress(OSError):
        os.chmod(root, mode)


def _restore(root, snapshot, mode):
    """Empty ``root`` and write ``snapshot`` back (folders 0755, files read-only, as written)."""
    folders, files = snapshot
    _empty(root, mode)
    for rel in folders:
        os.makedirs(os.path.join(root, rel), exist_ok=True)
        os.chmod(os.path.join(root, rel), 0o755)
    for rel, data in files.items():
        path = os.path.join(root, rel)
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o444)
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
        os.chmod(path, 0o444)


def _remove_ipc():
    """Remove the System V IPC objects phase 2 made (they outlive their processes).

    The jail has an IPC namespace of its own, so these are phase 2's; POSIX message queues,
    which cannot be listed without mounting, are refused by the seccomp filter instead.
    """
    libc = ctypes.CDLL(None, use_errno=True)
    for kind, call in (("shm", libc.shmctl), ("msg", libc.msgctl), ("sem", libc.semctl)):
        try:
            with open(f"/proc/sysvipc/{kind}", encoding="ascii") as handle:
                rows = handle.read().splitlines()[1:]
        except OSError:
            continue
        for row in rows:
            fields = row.split()
            if len(fields) > 1 and fields[1].isdigit():
                if kind == "sem":
                    call(int(fields[1]), 0, IPC_RMID, None)
                else:
                    call(int(fields[1]), IPC_RMID, None)


def _end_phase_two():
    """Kill and reap every process phase 2 left in the jail."""
    for _ in range(2):  # fork() fails once a kill is pending; the second sweep is a margin
        with contextlib.suppress(OSError):
            os.kill(-1, signal.SIGKILL)  # every process of the jail but this one
    # As the jail's pid 1 every process left is our child or was re-parented to us: no child
    # left means no process left. (Run elsewhere, only our own children are reaped.)
    while True:
        try:
            os.waitpid(-1, 0)
        except ChildProcessError:
            break
        except InterruptedError:
            continue


def _read_frame(fd):
    """Read one frame of the executor's channel: a length line, then that many bytes.

    Read unbuffered, so that what follows (the cases, the connection) is still in the pipe,
    not in this process's memory, when the child is forked. None at end of file.
    """
    header = b""
    while not header.endswith(b"\n"):
        byte = os.read(fd, 1)
        if not byte or len(header) > _HEADER_LIMIT:
            return None
        header += byte
    if not header.strip().isdigit():
        return None
    size, chunks = int(header), []
    while size > 0:
        chunk = os.read(fd, min(size, 1 << 20))
        if not chunk:
            return None
        chunks.append(chunk)
        size -= len(chunk)
    return b"".join(chunks)


def _read_cells(fd):
    """Read the job's first part, the cells; None for no job (an empty frame, end of file)."""
    frame = _read_frame(fd)
    return json.loads(frame) if frame else None


def _reader_of_cases(fd):
    """Return a function reading the job's second part (the parts' cases), once.

    Its ``unread`` attribute says whether the frame is still in the pipe (the harness did not
    get as far as the fork): it must be skipped, never taken for the connection frame.
    """
    def read():
        read.unread = False
        return json.loads(_read_frame(fd) or b"{}")
    read.unread = True
    return read


def phase_two(settings, job_fd, out_fd):
    """Serve phase 2 on the private channels, if the executor sends a job; then clean up."""
    out = os.fdopen(out_fd, "wb")
    import harness

    protocol, evaluate = harness.load(settings)
    with contextlib.suppress(OSError):  # nobody listens (a restarted kernel): no phase 2
        out.write(b'{"ready": true}\n')
        out.flush()
    try:  # read in every case: without a job, an empty frame comes before the connection
        job = _read_cells(job_fd)
    except (OSError, ValueError):
        job = None
    if job is not None:
        modes = {path: stat.S_IMODE(os.stat(path).st_mode)
                 for path in (*SCRATCH, os.environ["HOME"], WORK)}
        snapshot = _snapshot(WORK)
        cases = _reader_of_cases(job_fd)
        try:
            harness.run(job, evaluate, protocol, out, answers=cases)
        finally:
            _end_phase_two()
            _remove_ipc()
            for folder in (*SCRATCH, os.environ["HOME"]):
                _empty(folder, modes[folder], keep=(WORK,))
            _restore(WORK, snapshot, modes[WORK])
    # The kernel's connection file (its HMAC key) comes only now, when no process of phase 2
    # is left: phase 2 never had it in a file, its memory or a descriptor.
    try:
        if job is not None and cases.unread:
            _read_frame(job_fd)
        connection = _read_frame(job_fd)
    except OSError:
        connection = None
    for close in (out.close, lambda: os.close(job_fd)):
        with contextlib.suppress(OSError):
            close()
    return connection


def become_kernel(connection):
    """Fork the IPython kernel; stay the jail's reaper until it exits, then exit with it.

    ``connection`` is the kernel's connection file (bytes), written only now: the home
    folder was phase 2's to write (O_EXCL: nothing phase 2 planted there survived).
    """
    own = os.path.join(os.environ["HOME"], ".connection.json")
    fd = os.open(own, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o600)
    with os.fdopen(fd, "wb") as handle:
        handle.write(connection)
    kernel = os.fork()
    if kernel == 0:
        ctypes.CDLL(None).prctl(PR_SET_DUMPABLE, 1, 0, 0, 0)  # an ordinary kernel process
        signal.signal(signal.SIGINT, signal.default_int_handler)
        # No input history: nothing reads it, and it is an SQLite file and a thread.
        sys.argv = ["ipykernel_launcher", "-f", own, "--HistoryManager.enabled=False"]
        from ipykernel.kernelapp import launch_new_instance

        try:
            launch_new_instance()
        finally:
            os._exit(0)
    ctypes.CDLL(None).prctl(PR_SET_DUMPABLE, 0, 0, 0, 0)  # the kernel cannot read or patch us
    os.closerange(3, 65536)
    while True:
        try:
            pid, status = os.waitpid(-1, 0)
        except ChildProcessError:
            os._exit(0)
        except InterruptedError:
            continue
        if pid == kernel:  # our exit ends the pid namespace: every process left dies
            code = os.waitstatus_to_exitcode(status)
            os._exit(code if code >= 0 else 128 - code)


def main():
    """Limits, pre-imports, phase 2, then the IPython kernel (its connection sent last)."""
    settings = json.loads(sys.argv[1])
    # A pid-1 process gets only the signals it handles; Python handles SIGINT.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    apply_limits(settings["limits"])
    job_fd, out_fd = os.dup(0), os.dup(1)
    devnull = os.open(os.devnull, os.O_RDWR)
    for fd in (0, 1, 2):
        os.dup2(devnull, fd)
    os.close(devnull)
    os.umask(0o077)
    preimport(settings.get("preimport", []))
    # The kernel's own modules too, while the jail waits for its job: the kernel then starts
    # after phase 2 without importing (these are over half of its start-up time).
    preimport(KERNEL_MODULES)
    # Everything imported so far is shared by the forks (phase 2's child, the kernel): kept
    # out of their garbage collections, it is neither scanned nor copied on write by them.
    gc.freeze()
    connection = phase_two(settings, job_fd, out_fd)
    if not connection:  # the executor is gone: no kernel to serve
        os._exit(1)
    become_kernel(connection)


if __name__ == "__main__":
    main()
