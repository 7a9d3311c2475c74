"""Trusted side of the sandbox: start jailed kernels, hand them one job each, kill them.

Every submission runs in its own jail (see :mod:`autograder._executor`): a process tree in
fresh mount, network and pid namespaces whose root file system is a tmpfs showing only the
Python installation and the virtualenv, read-only. Its kernel runs under an unprivileged
uid of its own with resource limits. A :class:`SandboxPool` keeps jails booted ahead of
need, so a submission does not wait for a kernel to start; each jail is used once.
"""

from __future__ import annotations

import json
import os
import queue
import selectors
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

JAIL_MOUNTPOINT = "/tmp/autograder-jail"  # an empty directory each jail mounts its root on


class SandboxError(RuntimeError):
    """The sandbox could not be started or did not answer."""


@dataclass
class Limits:
    """Resource limits of one kernel (applied with setrlimit in the kernel process)."""

    cpu_seconds: int = 120
    memory_bytes: int = 2 * 1024**3
    processes: int = 64
    file_bytes: int = 16 * 1024**2
    open_files: int = 256


@dataclass
class SandboxSettings:
    """What every jail of a grading run shares.

    Parameters
    ----------
    shim : dict
        File name -> text of the kernel's ``coursecheck`` package (emit mode only).
    cell_timeout, notebook_timeout : float
        Seconds of wall time per cell and per notebook.
    output_limit : int
        Bytes of cell output kept per notebook.
    preimport : list of str
        Modules the kernel imports before it is handed a notebook.

    """

    shim: dict
    cell_timeout: float = 30.0
    notebook_timeout: float = 180.0
    output_limit: int = 1024**2
    results_limit: int = 4 * 1024**2
    max_restarts: int = 2
    preimport: list = field(default_factory=lambda: ["numpy"])
    limits: Limits = field(default_factory=Limits)
    startup_timeout: float = 60.0
    uid_base: int | None = None  # default: a block of uids of this run's own (see below)


CGROUP_ROOT = Path("/sys/fs/cgroup")


class _Cgroup:
    """Best-effort cgroup (v1 or v2) of one jail: one CPU, a pids and a memory cap.

    setrlimit already bounds each process; the cgroup bounds the jail as a whole, so a fork
    bomb cannot take the CPU other submissions are graded with. Where cgroups cannot be
    written the jail runs without one.
    """

    def __init__(self, name, limits: Limits):
        self.paths = []
        self.name = name
        values = {
            "cpu": {"cpu.cfs_period_us": "100000", "cpu.cfs_quota_us": "100000"},
            "pids": {"pids.max": str(limits.processes * 2)},
            "memory": {"memory.limit_in_bytes": str(int(limits.memory_bytes * 1.5))},
        }
        if (CGROUP_ROOT / "cgroup.controllers").exists():  # cgroup v2: one hierarchy
            values = {"": {"cpu.max": "100000 100000", "pids.max": str(limits.processes * 2),
                           "memory.max": str(int(limits.memory_bytes * 1.5))}}
        for controller, settings in values.items():
            path = CGROUP_ROOT / controller / name if controller else CGROUP_ROOT / name
            try:
                path.mkdir()
            except OSError:
                continue
            self.paths.append(path)
            for key, value in settings.items():
                try:
                    (path / key).write_text(value)
                except OSError:
                    pass

    def remove(self):
        """Remove the (by now empty) cgroups."""
        for path in self.paths:
            for _ in range(50):
                try:
                    path.rmdir()
                    break
                except FileNotFoundError:
                    break
                except OSError:
                    time.sleep(0.05)


def remove_stale_cgroups():
    """Remove cgroups and logs left by runs that were killed (their jails are gone)."""
    for path in Path(tempfile.gettempdir()).glob("autograder-[lz]*-*"):
        pid = path.name.split("-")[2]
        if pid.isdigit() and not Path(f"/proc/{pid}").exists():
            if path.is_dir():
                shutil.rmtree(path, ignore_errors=True)
            else:
                path.unlink(missing_ok=True)
    for parent in [CGROUP_ROOT / c for c in ("cpu", "pids", "memory")] + [CGROUP_ROOT]:
        for path in parent.glob("autograder-*") if parent.is_dir() else []:
            pid = path.name.split("-")[1]
            if pid.isdigit() and not Path(f"/proc/{pid}").exists():
                try:
                    path.rmdir()
                except OSError:
                    pass


def sandbox_available():
    """Return None if jails can be built here, else the reason they cannot."""
    if os.geteuid() != 0:
        return "the sandbox needs root (mount and network namespaces, chroot, setuid)"
    if not hasattr(socket, "send_fds"):
        return "the sandbox needs Python 3.9 or newer (socket.send_fds)"
    return None


def _binds():
    """Directories the jail shows read-only: the system and this Python installation."""
    paths = ["/usr", "/etc"]
    for prefix in {sys.base_prefix, sys.prefix, sys.exec_prefix}:
        paths.append(os.path.realpath(prefix))
        paths.append(os.path.abspath(prefix))
    paths.append(os.path.dirname(os.path.realpath(sys.executable)))
    unique = []
    for path in paths:
        if not any(path == p or path.startswith(p.rstrip("/") + "/") for p in unique):
            unique = [p for p in unique if not p.startswith(path.rstrip("/") + "/")]
            unique.append(path)
    return unique


class _UidAllocator:
    """Hands out distinct uids so no two live jails share an RLIMIT_NPROC budget."""

    def __init__(self, base, count):
        self.free = queue.Queue()
        for uid in range(base, base + count):
            self.free.put(uid)

    def take(self):
        return self.free.get()

    def give(self, uid):
        self.free.put(uid)


class Zygote:
    """A root process with the executor's modules imported, forking one jail per request.

    Importing nbclient and jupyter_client costs a couple of CPU seconds; paying it once per
    run instead of once per submission is most of what makes the sandbox cheap.
    """

    def __init__(self, log_path: Path | None = None):
        self.own_log = None
        if log_path is None:
            fd, name = tempfile.mkstemp(prefix=f"autograder-zygote-{os.getpid()}-",
                                        suffix=".log")
            os.close(fd)
            log_path = self.own_log = Path(name)
        self.sock, child = socket.socketpair(socket.AF_UNIX, socket.SOCK_SEQPACKET)
        self.lock = threading.Lock()
        with open(log_path, "ab") as log:
            self.proc = subprocess.Popen(
                [sys.executable, "-m", "autograder._executor", "--zygote", str(child.fileno())],
                pass_fds=[child.fileno()], stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                stderr=log, start_new_session=True, cwd="/",
                env={"PATH": os.environ.get("PATH", "/usr/bin:/bin"), "LANG": "C.UTF-8",
                     "PYTHONDONTWRITEBYTECODE": "1"},
            )
        child.close()

    def spawn(self, request: dict, fds) -> int:
        """Fork a jail with ``fds`` as its stdin, stdout and log; return its pid."""
        with self.lock:
            socket.send_fds(self.sock, [json.dumps(request).encode()], list(fds))
            answer = self.sock.recv(4096)
        if not answer:
            raise SandboxError("the sandbox zygote is gone")
        return json.loads(answer)["pid"]

    def close(self):
        """Stop the zygote (jails it started end on their own when their pipes close)."""
        self.sock.close()
        try:
            self.proc.wait(5)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        if self.own_log is not None:
            self.own_log.unlink(missing_ok=True)


class Sandbox:
    """One jail: boots when created, runs one job, then is gone."""

    def __init__(self, settings: SandboxSettings, uid: int, log_dir: Path, zygote: Zygote):
        self.settings = settings
        self.uid = uid
        self.log_path = log_dir / f"jail-{uid}-{time.monotonic_ns()}.log"
        os.makedirs(JAIL_MOUNTPOINT, exist_ok=True)
        here = Path(__file__).parent
        config = {
            "mountpoint": JAIL_MOUNTPOINT,
            "binds": _binds(),
            "uid": uid,
            "python": sys.executable,
            "venv": sys.prefix,
            "shim": settings.shim,
            "launcher": (here / "_launcher.py").read_text(encoding="utf-8"),
            "limits": asdict(settings.limits),
            "cell_timeout": settings.cell_timeout,
            "output_limit": settings.output_limit,
            "results_limit": settings.results_limit,
            "preimport": settings.preimport,
            "startup_timeout": settings.startup_timeout,
        }
        self._log = open(self.log_path, "wb")  # noqa: SIM115 - closed in close()
        self.cgroup = _Cgroup(f"autograder-{os.getpid()}-{uid}-{time.monotonic_ns()}",
                              settings.limits)
        in_r, in_w = os.pipe()
        out_r, out_w = os.pipe()
        try:
            self.pid = zygote.spawn({"cgroups": [str(p) for p in self.cgroup.paths]},
                                    [in_r, out_w, self._log.fileno()])
        finally:
            os.close(in_r)
            os.close(out_w)
        self.stdin = os.fdopen(in_w, "wb")
        self.stdout_fd = out_r
        self._buffer = b""
        self.closed = False
        self._close_lock = threading.Lock()
        self._send(config)
        self.ready = False

    def _send(self, document):
        try:
            self.stdin.write(json.dumps(document).encode() + b"\n")
            self.stdin.flush()
        except BrokenPipeError:
            raise SandboxError(f"the sandbox exited early{self._log_tail()}") from None

    def _read_line(self, timeout, limit=256 * 1024**2):
        """Read one protocol line, or raise SandboxError after ``timeout`` seconds."""
        deadline = time.monotonic() + timeout
        fd = self.stdout_fd
        with selectors.DefaultSelector() as selector:
            selector.register(fd, selectors.EVENT_READ)
            while b"\n" not in self._buffer:
                left = deadline - time.monotonic()
                if left <= 0:
                    raise SandboxError("the sandbox did not answer in time")
                if not selector.select(left):
                    continue
                chunk = os.read(fd, 1 << 20)
                if not chunk:
                    raise SandboxError(f"the sandbox exited early{self._log_tail()}")
                self._buffer += chunk
                if len(self._buffer) > limit:
                    raise SandboxError("the sandbox sent too much data")
        line, self._buffer = self._buffer.split(b"\n", 1)
        document = json.loads(line)
        if "fatal" in document:
            raise SandboxError(f"sandbox failure: {document['fatal']}")
        return document

    def _log_tail(self):
        try:
            self._log.flush()
            text = self.log_path.read_bytes()[-2000:].decode("utf-8", "replace").strip()
        except OSError:
            return ""
        return f": {text.splitlines()[-1]}" if text else ""

    def wait_ready(self):
        """Block until the kernel is up."""
        if not self.ready:
            document = self._read_line(self.settings.startup_timeout + 15)
            if not document.get("ready"):
                raise SandboxError(f"unexpected answer from the sandbox: {document!r:.200}")
            self.ready = True

    def run(self, notebook, cases, test_cells, files=None):
        """Execute ``notebook`` and return the executor's response.

        Parameters
        ----------
        notebook : dict
            The notebook to execute (already rebuilt from the trusted structure).
        cases : dict
            Part id -> list of cases, written to the kernel's cases file.
        test_cells : list of int
            Indices of test cells (not replayed after a kernel restart).
        files : dict, optional
            Relative path -> base64 data of files to put next to the notebook.

        """
        self.wait_ready()
        settings = self.settings
        self._send({
            "notebook": notebook,
            "cases": cases,
            "test_cells": test_cells,
            "files": files or {},
            "cell_timeout": settings.cell_timeout,
            "notebook_timeout": settings.notebook_timeout,
            "max_restarts": settings.max_restarts,
        })
        # The executor enforces the notebook limit; this is the backstop if it cannot.
        slack = settings.notebook_timeout + 30 * (settings.max_restarts + 1) + 30
        return self._read_line(slack)

    def close(self):
        """Kill the whole jail (its init dies, so does every process in it)."""
        with self._close_lock:
            if self.closed:
                return
            self.closed = True
        for kill in (os.killpg, os.kill):
            try:
                kill(self.pid, signal.SIGKILL)
            except OSError:
                pass
        for close in (self.stdin.close, lambda: os.close(self.stdout_fd)):
            try:
                close()
            except OSError:
                pass
        self.cgroup.remove()
        self._log.close()
        try:
            self.log_path.unlink()
        except OSError:
            pass


class SandboxPool:
    """Jails booted ahead of need; :meth:`run` takes one, uses it once and kills it.

    Parameters
    ----------
    settings : SandboxSettings
    warm : int
        How many jails to keep booting or ready while jobs run.
    total : int
        How many jobs will be run in all (no jail is booted beyond that).
    zygote : Zygote, optional
        One started earlier (it then imports while the caller does other work); the pool
        closes it.

    """

    def __init__(self, settings: SandboxSettings, warm: int, total: int,
                 zygote: Zygote | None = None):
        self.settings = settings
        self.log_dir = Path(tempfile.mkdtemp(prefix=f"autograder-logs-{os.getpid()}-"))
        self.zygote = zygote or Zygote(self.log_dir / "zygote.log")
        count = 2 * warm + 4
        # Concurrent runs (two courses graded at once) must not share uids either.
        base = settings.uid_base or 200_000 + (os.getpid() % 20_000) * max(100, count)
        self.uids = _UidAllocator(base, count)
        self.lock = threading.Lock()
        self.ready = queue.Queue()
        self.active = set()
        self.remaining = total
        remove_stale_cgroups()
        for _ in range(min(warm, total)):
            self._boot()

    def _boot(self):
        with self.lock:
            if self.remaining <= 0:
                return
            self.remaining -= 1
        uid = self.uids.take()
        try:
            self.ready.put(Sandbox(self.settings, uid, self.log_dir, self.zygote))
        except Exception as exc:  # spawning failed: let the job that takes it report it
            self.uids.give(uid)
            self.ready.put(exc)

    def run(self, notebook, cases, test_cells, files=None):
        """Run one job in a pre-booted jail (booting its replacement first)."""
        sandbox = self.ready.get()
        self._boot()
        if isinstance(sandbox, Exception):
            raise SandboxError(f"could not start a sandbox: {sandbox}")
        with self.lock:
            self.active.add(sandbox)
        try:
            return sandbox.run(notebook, cases, test_cells, files)
        finally:
            with self.lock:
                self.active.discard(sandbox)
            sandbox.close()
            self.uids.give(sandbox.uid)

    def close(self):
        """Kill every jail of the pool, running or waiting (their jobs fail)."""
        with self.lock:
            self.remaining = 0
            active = list(self.active)
        for sandbox in active:
            sandbox.close()
        while True:
            try:
                sandbox = self.ready.get_nowait()
            except queue.Empty:
                break
            if isinstance(sandbox, Sandbox):
                sandbox.close()
        self.zygote.close()
        shutil.rmtree(self.log_dir, ignore_errors=True)
