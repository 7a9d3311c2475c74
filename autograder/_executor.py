"""The sandbox executor: runs as root inside fresh mount, network and pid namespaces.

The trusted parent starts one *zygote* per run (``python -m autograder._executor --zygote
FD``), which imports nbclient and jupyter_client once and forks a jail per submission: the
fork calls unshare(2) for new mount, network and pid namespaces and forks again, so the jail's
init is pid 1 of its own pid namespace (like ``unshare --fork``) and dies, with everything it
started, when the parent kills it. The jail talks to the parent over the pipes it was handed,
one JSON document per line:

1. reads the settings line, builds the jail (a tmpfs root holding read-only binds of the
   Python installation and the virtualenv, fresh ``/tmp`` and ``/proc``, nothing of the
   course), chroots into it, brings up the loopback interface (the namespace has no other)
   and starts the kernel through ``_launcher.py``, which drops to an unprivileged uid;
2. writes ``{"ready": true}``;
3. reads one job line (notebook, cases, data files, timeouts), executes the notebook cell
   by cell and writes the executed notebook and the result lines the kernel emitted, each
   tagged with the index of the cell that was running when it appeared;
4. exits, which ends the pid namespace and so every process the kernel started.

Nothing here is secret: the job carries no expected answers. The executor only has to
stay in control of the kernel (timeouts, hard kill, bounded output).
"""

import asyncio
import contextlib
import ctypes
import fcntl
import json
import os
import signal
import socket
import struct
import sys
import threading
import time
from base64 import b64decode

import jupyter_client.kernelspec
import jupyter_client.manager
import nbclient
import nbclient.exceptions
import nbformat
import zmq.asyncio  # noqa: F401 - imported before chroot: nothing can be imported after it

MS_RDONLY = 1
MS_NOSUID = 2
MS_NODEV = 4
MS_REMOUNT = 32
MS_BIND = 4096
MS_REC = 16384
MS_PRIVATE = 1 << 18

JAIL_WORK = "/sandbox/work"
JAIL_HOME = "/sandbox/home"
JAIL_IO = "/sandbox/io"
JAIL_SHIM = "/sandbox/shim"
CASES_FILE = JAIL_IO + "/cases.json"
RESULTS_FILE = JAIL_IO + "/results.jsonl"

_libc = ctypes.CDLL(None, use_errno=True)


def _mount(source, target, fstype=None, flags=0, data=None):
    """Call mount(2), raising OSError on failure."""
    def encode(text):
        return text.encode() if text is not None else None

    if _libc.mount(encode(source), encode(target), encode(fstype), flags, encode(data)) != 0:
        err = ctypes.get_errno()
        raise OSError(err, f"mount {source} on {target}: {os.strerror(err)}")


def _bind_readonly(source, target):
    """Bind ``source`` at ``target`` read-only and without setuid bits."""
    if os.path.isdir(source):
        os.makedirs(target, exist_ok=True)
    else:
        os.makedirs(os.path.dirname(target), exist_ok=True)
        open(target, "a").close()
    _mount(source, target, None, MS_BIND | MS_REC)
    _mount(None, target, None, MS_REMOUNT | MS_BIND | MS_RDONLY | MS_NOSUID)


def build_jail(settings):
    """Build the jail's root file system and chroot into it.

    Parameters
    ----------
    settings : dict
        The settings line: ``mountpoint`` (an empty directory), ``binds`` (read-only
        directories to show), ``uid``, ``jail_size_mb``, ``shim`` (file name -> text of
        the kernel's ``coursecheck`` shim) and ``launcher`` (text of ``_launcher.py``).

    """
    root = settings["mountpoint"]
    # Private propagation first: none of the mounts below may leak to the host.
    _mount(None, "/", None, MS_REC | MS_PRIVATE)
    size = settings.get("jail_size_mb", 256)
    _mount("tmpfs", root, "tmpfs", MS_NOSUID | MS_NODEV, f"size={size}m,mode=755")
    for top in ("bin", "lib", "lib32", "lib64", "libx32", "sbin"):
        if os.path.islink("/" + top):
            os.symlink(os.readlink("/" + top), os.path.join(root, top))
    # Fresh scratch file systems first, so that a bind below them (a checkout under /tmp,
    # say) stays visible instead of being hidden by the tmpfs.
    for name, mode in (("/tmp", 0o1777), ("/dev/shm", 0o1777), ("/var/tmp", 0o1777)):
        os.makedirs(root + name, exist_ok=True)
        _mount("tmpfs", root + name, "tmpfs", MS_NOSUID | MS_NODEV, f"size=64m,mode={mode:o}")
    for source in settings["binds"]:
        if os.path.exists(source):
            _bind_readonly(source, root + source)
    os.makedirs(root + "/dev", exist_ok=True)
    for device in ("null", "zero", "full", "random", "urandom"):
        target = f"{root}/dev/{device}"
        open(target, "a").close()
        _mount(f"/dev/{device}", target, None, MS_BIND)
    os.makedirs(root + "/proc", exist_ok=True)
    _mount("proc", root + "/proc", "proc", MS_NOSUID | MS_NODEV)
    os.chroot(root)
    os.chdir("/")

    uid = settings["uid"]
    for path, owner, mode in (
        ("/sandbox", 0, 0o755),
        (JAIL_WORK, uid, 0o700),
        (JAIL_HOME, uid, 0o700),
        (JAIL_IO, 0, 0o755),
        (JAIL_SHIM + "/coursecheck", 0, 0o755),
        ("/sandbox/kernels/sandbox", 0, 0o755),
        ("/sandbox/runtime", 0, 0o700),
    ):
        os.makedirs(path, exist_ok=True)
        os.chown(path, owner, owner)
        os.chmod(path, mode)
    for name, text in settings["shim"].items():
        with open(f"{JAIL_SHIM}/coursecheck/{name}", "w", encoding="utf-8") as handle:
            handle.write(text)
    with open("/sandbox/launcher.py", "w", encoding="utf-8") as handle:
        handle.write(settings["launcher"])
    results_fd = os.open(RESULTS_FILE, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    os.fchown(results_fd, uid, uid)
    os.close(results_fd)


def bring_up_loopback():
    """Set ``lo`` up: the kernel and this client talk over TCP on 127.0.0.1."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        request = struct.pack("16sH22x", b"lo", 0)
        flags = struct.unpack("16sH22x", fcntl.ioctl(sock, 0x8913, request))[1]  # SIOCGIFFLAGS
        fcntl.ioctl(sock, 0x8914, struct.pack("16sH22x", b"lo", flags | 1))  # SIOCSIFFLAGS
    finally:
        sock.close()


def kill_uid(uid, rounds=3):
    """SIGKILL every process of ``uid`` in this pid namespace (fork bombs included)."""
    for _ in range(rounds):
        pid = os.fork()
        if pid == 0:
            try:
                os.setresuid(uid, uid, uid)
                os.kill(-1, signal.SIGKILL)
            finally:
                os._exit(0)
        os.waitpid(pid, 0)
        time.sleep(0.02)
    # Reap what died: the executor is the namespace's init and inherits orphans.
    with contextlib.suppress(ChildProcessError):
        while os.waitpid(-1, os.WNOHANG)[0]:
            pass


class _Client(nbclient.NotebookClient):
    """NotebookClient with bounded output and a record of timeouts."""

    def __init__(self, *args, output_limit, **kwargs):
        super().__init__(*args, **kwargs)
        self.output_limit = output_limit
        self.output_used = 0
        self.truncated = False
        self.timed_out = False

    def output(self, outs, msg, display_id, cell_index):
        size = len(json.dumps(msg.get("content", {}), default=str))
        self.output_used += size
        if self.output_used > self.output_limit:
            if not self.truncated:
                self.truncated = True
                outs.append(
                    nbformat.v4.new_output(
                        "stream", name="stderr",
                        text="[autograder: output limit reached, further output dropped]\n",
                    )
                )
            return None
        return super().output(outs, msg, display_id, cell_index)

    async def _async_handle_timeout(self, timeout, cell=None):
        self.timed_out = True
        return await super()._async_handle_timeout(timeout, cell)


class ResultsTail:
    """Reads the lines the kernel appends to the results file, safely.

    The kernel owns the file and may replace it by a symlink, a FIFO or a huge file; the
    reader never follows links, never blocks and reads a bounded number of bytes.
    """

    def __init__(self, path, limit):
        self.path = path
        self.offset = 0
        self.pending = b""
        self.limit = limit
        self.overflow = False

    def read(self):
        """Return the complete new lines since the last call."""
        try:
            fd = os.open(self.path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK)
        except OSError:
            return []
        try:
            if not _is_regular(fd):
                return []
            size = os.fstat(fd).st_size
            if size < self.offset:  # truncated by the kernel: what it erased is gone
                self.offset = size
                self.pending = b""
            budget = self.limit - self.offset
            if budget <= 0:
                self.overflow = self.overflow or size > self.offset
                return []
            os.lseek(fd, self.offset, os.SEEK_SET)
            chunk = os.read(fd, min(size - self.offset, budget))
        finally:
            os.close(fd)
        self.offset += len(chunk)
        data = self.pending + chunk
        *lines, self.pending = data.split(b"\n")
        return [line.decode("utf-8", "replace") for line in lines if line.strip()]


def _is_regular(fd):
    import stat

    return stat.S_ISREG(os.fstat(fd).st_mode)


class Runner:
    """Owns one kernel and executes one notebook in it."""

    def __init__(self, settings):
        self.settings = settings
        self.uid = settings["uid"]
        spec = {
            "argv": [
                settings["python"], "/sandbox/launcher.py",
                json.dumps({
                    "uid": self.uid,
                    "home": JAIL_HOME,
                    "work": JAIL_WORK,
                    "limits": settings["limits"],
                    "preimport": settings.get("preimport", []),
                }),
                "{connection_file}",
            ],
            "display_name": "autograder sandbox",
            "language": "python",
            "env": self.kernel_env(),
        }
        with open("/sandbox/kernels/sandbox/kernel.json", "w", encoding="utf-8") as handle:
            json.dump(spec, handle)
        self.ksm = jupyter_client.kernelspec.KernelSpecManager(
            kernel_dirs=["/sandbox/kernels"], ensure_native_kernel=False
        )
        self.client = None

    def kernel_env(self):
        """Environment of the kernel: nothing inherited from the instructor."""
        venv_bin = os.path.join(self.settings["venv"], "bin")
        return {
            "PATH": f"{venv_bin}:/usr/local/bin:/usr/bin:/bin",
            "HOME": JAIL_HOME,
            "USER": "student",
            "IPYTHONDIR": JAIL_HOME + "/.ipython",
            "JUPYTER_CONFIG_DIR": JAIL_HOME + "/.jupyter",
            "JUPYTER_DATA_DIR": JAIL_HOME + "/.local/share/jupyter",
            "JUPYTER_RUNTIME_DIR": JAIL_HOME + "/.runtime",
            "MPLCONFIGDIR": JAIL_HOME + "/.matplotlib",
            "MPLBACKEND": "module://matplotlib_inline.backend_inline",
            "PYTHONPATH": JAIL_SHIM,
            "PYTHONNOUSERSITE": "1",
            "PYTHONHASHSEED": "0",
            "PYTHONDONTWRITEBYTECODE": "1",
            "OPENBLAS_NUM_THREADS": "1",
            "OMP_NUM_THREADS": "1",
            "MKL_NUM_THREADS": "1",
            "TMPDIR": "/tmp",
            "LANG": "C.UTF-8",
            "COURSECHECK_MODE": "emit",
            "COURSECHECK_CASES": CASES_FILE,
            "COURSECHECK_RESULTS": RESULTS_FILE,
        }

    async def start(self, nb):
        """Start a fresh kernel and its client for notebook ``nb``."""
        km = jupyter_client.manager.AsyncKernelManager(
            kernel_name="sandbox", kernel_spec_manager=self.ksm
        )
        km.connection_file = "/sandbox/runtime/kernel.json"
        self.client = _Client(
            nb,
            km=km,
            timeout=self.settings["cell_timeout"],
            startup_timeout=self.settings.get("startup_timeout", 60),
            interrupt_on_timeout=True,
            error_on_timeout={"ename": "TimeoutError", "evalue": "cell timed out",
                              "traceback": []},
            allow_errors=True,
            record_timing=False,
            iopub_timeout=2,
            raise_on_iopub_timeout=False,
            kernel_name="sandbox",
            resources={"metadata": {"path": JAIL_WORK}},
            output_limit=self.settings["output_limit"],
        )
        await self.client.async_start_new_kernel(cwd=JAIL_WORK)
        await self.client.async_start_new_kernel_client()

    async def responsive(self, grace):
        """Whether the kernel answers a kernel_info request within ``grace`` seconds."""
        kc = self.client.kc
        try:
            msg_id = kc.kernel_info()
            deadline = time.monotonic() + grace
            while True:
                left = deadline - time.monotonic()
                if left <= 0:
                    return False
                reply = await kc.get_shell_msg(timeout=left)
                if reply["parent_header"].get("msg_id") == msg_id:
                    return True
        except Exception:
            return False

    async def hard_kill(self):
        """SIGKILL the kernel's process group and every process of the sandbox uid."""
        km = self.client.km
        with contextlib.suppress(Exception):
            self.client.kc.stop_channels()
        with contextlib.suppress(Exception):
            await asyncio.wait_for(km.shutdown_kernel(now=True), 10)
        kill_uid(self.uid)

    async def execute(self, job):
        """Execute the job's notebook; return the response document."""
        nb = nbformat.from_dict(job["notebook"])
        self.client.nb = nb
        test_cells = set(job["test_cells"])
        tail = ResultsTail(RESULTS_FILE, self.settings["results_limit"])
        deadline = time.monotonic() + job["notebook_timeout"]
        cell_timeout = job["cell_timeout"]
        statuses = ["not-run"] * len(nb.cells)
        results = []
        events = []
        executed = []  # indices of non-test cells that ran, replayed after a restart
        restarts = 0
        index = 0
        while index < len(nb.cells):
            cell = nb.cells[index]
            if cell.cell_type != "code" or not cell.source.strip():
                statuses[index] = "skipped"
                index += 1
                continue
            left = deadline - time.monotonic()
            if left <= 1:
                events.append(f"notebook time limit reached before cell {index}")
                break
            client = self.client
            client.timeout = max(1, int(min(cell_timeout, left)))
            client.timed_out = False
            status = "ok"
            try:
                await client.async_execute_cell(cell, index, execution_count=index + 1)
                if any(o.get("output_type") == "error" for o in cell.outputs):
                    status = "error"
            except nbclient.exceptions.DeadKernelError:
                status = "died"
            except Exception as exc:  # the client itself failed: treat as a dead kernel
                status = "died"
                events.append(f"cell {index}: executor error {type(exc).__name__}: {exc}"[:300])
            for line in tail.read():
                results.append([index, line])
            if client.timed_out:
                status = "timeout"
                if not await self.responsive(self.settings.get("interrupt_grace", 3)):
                    status = "timeout-killed"
                    await self.hard_kill()
                    for line in tail.read():
                        results.append([index, line])
            statuses[index] = status
            if status in ("died", "timeout-killed"):
                what = "died" if status == "died" else "ignored the interrupt and was killed"
                if status == "died":
                    await self.hard_kill()
                if restarts >= job.get("max_restarts", 2):
                    events.append(f"kernel {what} in cell {index}; no restarts left")
                    break
                restarts += 1
                events.append(f"kernel {what} in cell {index}; restarted")
                await self.restart(nb, executed, deadline)
            elif index not in test_cells:
                executed.append(index)
            index += 1
        if self.client.truncated:
            events.append("output limit reached; later output dropped")
        if tail.overflow:
            events.append("results file over its size limit; later results dropped")
        return {
            "notebook": nb,
            "statuses": statuses,
            "results": results,
            "events": events,
        }

    async def restart(self, nb, executed, deadline):
        """Start a new kernel and replay the cells that had run, outputs discarded.

        Test cells are not replayed: their results were already taken.
        """
        await self.start(nb)
        for index in executed:
            if time.monotonic() > deadline:
                return
            replay = nbformat.from_dict(dict(nb.cells[index]))
            try:
                await self.client.async_execute_cell(replay, index)
            except Exception:
                return

    async def shutdown(self):
        """Stop the kernel without waiting for it to agree."""
        if self.client is not None:
            await self.hard_kill()


def _watch_parent():
    """Exit as soon as the parent closes our stdin (it died or gave up on us)."""
    while sys.stdin.buffer.read(65536):
        pass
    os._exit(3)


async def _main(settings, out):
    runner = Runner(settings)
    placeholder = nbformat.v4.new_notebook()
    await runner.start(placeholder)
    out.write(json.dumps({"ready": True}) + "\n")
    out.flush()
    line = await asyncio.get_running_loop().run_in_executor(None, sys.stdin.readline)
    if not line:
        await runner.shutdown()
        return
    job = json.loads(line)
    threading.Thread(target=_watch_parent, daemon=True).start()
    with open(CASES_FILE, "w", encoding="utf-8") as handle:
        json.dump(job["cases"], handle)
    os.chmod(CASES_FILE, 0o644)
    for name, data in job.get("files", {}).items():
        target = os.path.join(JAIL_WORK, name)
        os.makedirs(os.path.dirname(target), exist_ok=True)
        with open(target, "wb") as handle:
            handle.write(b64decode(data))
        os.chown(target, runner.uid, runner.uid)
    started = time.monotonic()
    response = await runner.execute(job)
    response["seconds"] = round(time.monotonic() - started, 3)
    await runner.shutdown()
    out.write(json.dumps(response) + "\n")
    out.flush()


def serve(settings_line=None):
    """Run one jail: this process is already pid 1 of fresh namespaces, stdin/stdout the pipes."""
    out = os.fdopen(os.dup(1), "w", encoding="utf-8")
    os.dup2(2, 1)  # stray prints of libraries must not corrupt the protocol stream
    settings = json.loads(settings_line or sys.stdin.readline())
    try:
        build_jail(settings)
        bring_up_loopback()
        asyncio.run(_main(settings, out))
    except BaseException as exc:
        with contextlib.suppress(Exception):
            out.write(json.dumps({"fatal": f"{type(exc).__name__}: {exc}"}) + "\n")
            out.flush()
    finally:
        # As the namespace's init, leaving ends every process still in it.
        os._exit(0)


CLONE_NEWNS = 0x00020000
CLONE_NEWNET = 0x40000000
CLONE_NEWPID = 0x20000000
PR_SET_PDEATHSIG = 1


def _spawn_child(request, fds):
    """In a fresh fork of the zygote: enter the namespaces and become the jail's init."""
    signal.signal(signal.SIGCHLD, signal.SIG_DFL)
    os.setsid()
    for path in request.get("cgroups", []):
        with contextlib.suppress(OSError), open(os.path.join(path, "cgroup.procs"), "w") as fh:
            fh.write(str(os.getpid()))
    stdin_fd, stdout_fd, log_fd = fds
    os.dup2(log_fd, 2)
    os.dup2(stdin_fd, 0)
    os.dup2(stdout_fd, 1)
    os.closerange(3, 65536)
    if _libc.unshare(CLONE_NEWNS | CLONE_NEWNET | CLONE_NEWPID) != 0:
        err = ctypes.get_errno()
        os.write(1, json.dumps({"fatal": f"unshare: {os.strerror(err)}"}).encode() + b"\n")
        os._exit(1)
    pid = os.fork()
    if pid == 0:
        # pid 1 of the new pid namespace; dies with the process the parent kills.
        _libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        sys.stdin = open(0, encoding="utf-8", closefd=False)  # noqa: SIM115
        serve()
    os.close(0)
    os.close(1)
    os.waitpid(pid, 0)
    os._exit(0)


def zygote(sock_fd):
    """Fork a jail for each request on the socket; everything heavy is imported already.

    Each request is one SOCK_SEQPACKET message (JSON) carrying three file descriptors: the
    jail's stdin, stdout and log. The answer is ``{"pid": ...}`` of the forked child, whose
    process group the parent kills to end the jail.
    """
    sock = socket.socket(fileno=sock_fd)

    def reap(*_):
        with contextlib.suppress(ChildProcessError):
            while os.waitpid(-1, os.WNOHANG)[0]:
                pass

    signal.signal(signal.SIGCHLD, reap)
    while True:
        try:
            msg, fds, _, _ = socket.recv_fds(sock, 1 << 16, 3)
        except OSError:
            break
        if not msg:
            break  # the parent is gone
        request = json.loads(msg)
        pid = os.fork()
        if pid == 0:
            try:
                sock.close()
                _spawn_child(request, fds)
            finally:
                os._exit(1)
        for fd in fds:
            os.close(fd)
        sock.send(json.dumps({"pid": pid}).encode())
        reap()
    os._exit(0)


def main():
    """Entry point: ``python -m autograder._executor --zygote FD``."""
    if len(sys.argv) == 3 and sys.argv[1] == "--zygote":
        zygote(int(sys.argv[2]))
    else:
        serve()


if __name__ == "__main__":
    main()
