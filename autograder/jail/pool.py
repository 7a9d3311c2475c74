"""Trusted side of the sandbox: start jails, hand them one job each, kill them.

Every submission runs in jails of its own (see :mod:`autograder.jail.executor.run` and
:mod:`autograder.jail.image`): bubblewrap sandboxes started by an executor that has dropped from
root to a uid of its own before any kernel exists, in an empty network namespace, under a
seccomp filter, seeing only a read-only image of the Python installation (no global
site-packages, nothing naming the checkout) and the course's kernel files. Phase 2 runs
first: the notebook's non-test cells as a script in a child of the jail's boot process (its
pid 1), then the grader's calls of each part's name on its cases; only those results are
returned. Then the boot clears the jail and becomes the IPython kernel of phase 1 (outputs,
feedback, visible tests). A :class:`SandboxPool` keeps jails booted ahead of need; each is
used once. ``AUTOGRADER_TIMING_LOG=FILE`` appends every job's stage stamps and CPU to FILE.
"""

from __future__ import annotations

import base64
import errno
import json
import os
import queue
import select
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

import nbformat

from autograder.config import LIMITS
from autograder.jail import image as jail
from autograder.jail.inside import self_test

#: The autograder package (``protocol.py`` and ``jail/inside/`` are copied into each jail).
PACKAGE = Path(__file__).resolve().parents[1]
TIMING_LOG = os.environ.get("AUTOGRADER_TIMING_LOG")  # a file to append each job's stamps to


class SandboxError(RuntimeError):
    """The sandbox could not be started, did not answer, or was closed."""


class SandboxExited(SandboxError):
    """The sandbox's end of the pipe closed: it exited (its log's tail says why)."""


@dataclass
class Limits:
    """Resource limits of every process in a jail (setrlimit) and of the jail (cgroup)."""

    cpu_seconds: int = LIMITS["cpu_limit"]
    memory_bytes: int = LIMITS["memory_limit"]
    processes: int = LIMITS["process_limit"]
    file_bytes: int = 16 * 1024**2
    open_files: int = 256


@dataclass
class SandboxSettings:
    """What every jail of a grading run shares.

    Parameters
    ----------
    kernel_files : dict
        Relative path -> text of the files put on the kernel's ``sys.path`` (the checker's
        ``kernel_files``); ``autograder/protocol.py`` is added.
    evaluator : str
        ``"module:function"`` called in phase 2 as ``function(answer, cases)``.
    preimport : list of str
        Modules imported before any student code (kernel and phase 2).
    forbidden_modules : list of str
        Modules that must not be importable in a jail (:meth:`SandboxPool.self_test`).
    cell_timeout, notebook_timeout : float
        Seconds of wall time per cell and per notebook (each phase).
    output_limit, cell_output_limit : int
        Bytes of output kept per notebook and per cell, across kernel restarts.
    results_limit : int
        Bytes of phase-2 result lines read per notebook.
    response_limit : int
        Largest response line accepted from a jail.
    packages : list of str, optional
        The distributions student code may import (``c.Autograder.jail_packages`` and the
        checker's preimport): the image holds them and what they require, nothing else of
        site-packages. ``None``: everything but the forbidden and the instructor's packages.

    """

    kernel_files: dict
    evaluator: str
    preimport: list = field(default_factory=lambda: ["numpy"])
    forbidden_modules: list = field(default_factory=list)
    cell_timeout: float = LIMITS["cell_timeout"]
    notebook_timeout: float = LIMITS["notebook_timeout"]
    output_limit: int = LIMITS["output_limit"]
    cell_output_limit: int = 256 * 1024
    results_limit: int = 16 * 1024**2
    response_limit: int = 64 * 1024**2
    max_restarts: int = LIMITS["max_restarts"]
    limits: Limits = field(default_factory=Limits)
    startup_timeout: float = 60.0
    uid_base: int | None = None  # default: a block of uids of this run's own (see below)
    hidden_paths: list = field(default_factory=list)  # more paths no jail may name
    packages: list | None = None  # what student code may import (None: all but the forbidden)
    require_cgroups: bool = True  # False: the run opted out of the jails' cgroup limits


CGROUP_ROOT = Path("/sys/fs/cgroup")

#: What to do when the jails' cgroups cannot be made, said with every refusal.
CGROUP_ADVICE = ("run the grader as root where it may create cgroups (on the host, or in a "
                 "container with cgroup delegation and a writable /sys/fs/cgroup), or grade "
                 "without these limits on purpose with --allow-missing-cgroups "
                 "(c.Autograder.allow_missing_cgroups = True)")


class CgroupError(SandboxError):
    """A jail's cgroup could not be created, limited or joined: its limits would not hold."""


def _os_reason(exc: OSError) -> str:
    """``EROFS (Read-only file system)`` for an OSError."""
    code = errno.errorcode.get(exc.errno, str(exc.errno))
    return f"{code} ({exc.strerror})"


class _Cgroup:
    """The cgroup (v1 or v2) of one jail: one CPU, a pids and a memory cap, all or nothing.

    setrlimit already bounds each process; the cgroup bounds the jail as a whole, so a fork
    bomb cannot take the CPU other submissions are graded with and forked children cannot
    add up to more memory than one jail's. Every limit is written and read back; if any
    cannot be, what was made is removed and :class:`CgroupError` names the file and errno.
    ``enforce=False`` (the run opted out) makes no cgroup at all.
    """

    def __init__(self, name, limits: Limits, enforce=True):
        self.paths = []
        self.name = name
        if not enforce:
            return
        try:
            for controller, settings in cgroup_plan(limits).items():
                path = CGROUP_ROOT / controller / name if controller else CGROUP_ROOT / name
                try:
                    path.mkdir()
                except OSError as exc:
                    raise CgroupError(f"cannot create the jail's cgroup {path}: "
                                      f"{_os_reason(exc)}") from None
                self.paths.append(path)
                for key, value in settings.items():
                    try:
                        (path / key).write_text(value)
                        found = (path / key).read_text().strip()
                    except OSError as exc:
                        raise CgroupError(f"cannot set the limit {path / key} to {value}: "
                                          f"{_os_reason(exc)}") from None
                    if found != value:
                        raise CgroupError(f"the limit {path / key} reads {found!r} after "
                                          f"{value!r} was written")
        except CgroupError:
            self.remove()
            raise

    def kill(self):
        """SIGKILL every process still in the jail's cgroup (host pids)."""
        for path in self.paths:
            try:
                pids = (path / "cgroup.procs").read_text().split()
            except OSError:
                continue
            for pid in pids:
                try:
                    os.kill(int(pid), signal.SIGKILL)
                except (OSError, ValueError):
                    pass

    def cpu_seconds(self):
        """CPU time the jail's processes used (cgroup v1 cpuacct or v2 cpu.stat), or None."""
        for path in self.paths:
            try:
                return int((path / "cpuacct.usage").read_text()) / 1e9
            except (OSError, ValueError):
                pass
            try:
                for line in (path / "cpu.stat").read_text().splitlines():
                    if line.startswith("usage_usec"):
                        return int(line.split()[1]) / 1e6
            except (OSError, ValueError):
                pass
        return None

    def remove(self):
        """Remove the (by now empty) cgroups."""
        for path in self.paths:
            for _ in range(40):
                try:
                    path.rmdir()
                    break
                except FileNotFoundError:
                    break
                except OSError:
                    time.sleep(0.05)


def jail_memory_bytes(limits: Limits) -> int:
    """Return the jail's memory cap: 1.5 times one process's RLIMIT_AS, in whole pages."""
    page = os.sysconf("SC_PAGE_SIZE")
    return int(limits.memory_bytes * 1.5) // page * page


def cgroup_plan(limits: Limits) -> dict:
    """Return controller folder ("" for cgroup v2's one hierarchy) -> {limit file: value}.

    The memory cap (:func:`jail_memory_bytes`) is shared by the boot, the kernel and what
    they fork, in whole pages as the kernel stores it; pids are twice one uid's
    RLIMIT_NPROC; the CPU is one core.
    """
    memory = str(jail_memory_bytes(limits))
    pids = str(limits.processes * 2)
    if (CGROUP_ROOT / "cgroup.controllers").exists():  # cgroup v2: one hierarchy
        return {"": {"cpu.max": "100000 100000", "pids.max": pids, "memory.max": memory}}
    plan = {"cpu": {"cpu.cfs_period_us": "100000", "cpu.cfs_quota_us": "100000"},
            "pids": {"pids.max": pids},
            "memory": {"memory.limit_in_bytes": memory}}
    if TIMING_LOG:  # profiling: the jail's CPU time (cgroup v1 keeps it apart)
        plan["cpuacct"] = {}
    return plan


def cgroup_problem(limits: Limits) -> str | None:
    """Return None if a jail's cgroup with ``limits`` can be made here, else why not.

    Makes (and removes) a probe cgroup exactly as a jail's is made; the executors' joining
    is checked by every jail itself (and so by the run's self-test).
    """
    try:
        probe = _Cgroup(f"autograder-{os.getpid()}-probe-{time.monotonic_ns()}", limits)
    except CgroupError as exc:
        return f"the jails' memory, pids and CPU limits cannot be enforced: {exc}"
    probe.remove()
    return None


def cgroup_refusal(problem: str) -> str:
    """Return the refusal of a run that requires cgroups: ``problem`` and what to do."""
    return f"{problem}; nothing was graded: {CGROUP_ADVICE}"


def describe_limits(settings: SandboxSettings, cgroups: str) -> str:
    """One line of the limits a run's jails get; ``cgroups`` says whether the cgroup holds."""
    limits = settings.limits
    gib = 1024**3
    return (f"limits: memory {limits.memory_bytes / gib:.2f} GiB per process, "
            f"{jail_memory_bytes(limits) / gib:.2f} GiB per jail; processes "
            f"{limits.processes} per jail uid, {limits.processes * 2} per jail; CPU "
            f"{limits.cpu_seconds} s per process, 1 core per jail; timeouts "
            f"{settings.cell_timeout:g} s per cell, "
            f"{settings.notebook_timeout:g} s per notebook; output {settings.output_limit} "
            f"bytes per notebook, {settings.cell_output_limit} per cell; cgroups {cgroups}")


def cgroups_on_workers(settings: SandboxSettings) -> str:
    """Return what :func:`describe_limits` says of cgroups on a cluster's workers.

    Each worker's pool checks its own cgroups (and refuses without them) before its first
    jail; the client only knows whether the run requires them.
    """
    return ("required on every worker" if settings.require_cgroups
            else "not required on the workers (allow_missing_cgroups)")


def remove_stale_cgroups():
    """Remove cgroups and logs left by runs that were killed (their jails are gone)."""
    for path in Path(tempfile.gettempdir()).glob("autograder-[lz]*-*"):
        pid = path.name.split("-")[2]
        if pid.isdigit() and not Path(f"/proc/{pid}").exists():
            if path.is_dir():
                shutil.rmtree(path, ignore_errors=True)
            else:
                path.unlink(missing_ok=True)
    for parent in [CGROUP_ROOT / c for c in ("cpu", "cpuacct", "pids", "memory")] + [CGROUP_ROOT]:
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
        return "the sandbox needs root (it sets up each jail, then drops to a uid of its own)"
    if not os.access(jail.BWRAP, os.X_OK):
        return f"the sandbox needs bubblewrap ({jail.BWRAP}): apt-get install bubblewrap"
    if not hasattr(socket, "send_fds"):
        return "the sandbox needs Python 3.9 or newer (socket.send_fds)"
    return None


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
    """A root process with the executor's modules imported, forking one executor per jail.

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
                [sys.executable, "-m", "autograder.jail.executor.run",
                 "--zygote", str(child.fileno())],
                pass_fds=[child.fileno()], stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                stderr=log, start_new_session=True, cwd="/",
                env={"PATH": "/usr/bin:/bin", "LANG": "C.UTF-8",
                     "PYTHONDONTWRITEBYTECODE": "1",
                     "PYTHONPATH": str(PACKAGE.parent)},
            )
        child.close()

    def spawn(self, request: dict, fds) -> int:
        """Fork an executor with ``fds`` as its stdin, stdout and log; return its pid."""
        with self.lock:
            socket.send_fds(self.sock, [json.dumps(request).encode()], list(fds))
            answer = self.sock.recv(4096)
        if not answer:
            raise SandboxError("the sandbox zygote is gone")
        return json.loads(answer)["pid"]

    def close(self):
        """Stop the zygote (executors it started end when their pipes close)."""
        self.sock.close()
        try:
            self.proc.wait(2)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        if self.own_log is not None:
            self.own_log.unlink(missing_ok=True)


class LineReader:
    """Reads newline-terminated documents from a pipe in time linear in their size.

    Chunks are kept in a list and only the new chunk is scanned for the newline; a line over
    ``limit`` bytes is a clean :class:`SandboxError` naming the limit. Every wait also watches
    ``wake_fd``: once it is readable (the pool was closed) the reader gives up at once.
    """

    def __init__(self, fd, wake_fd=None):
        self.fd = fd
        self.wake_fd = wake_fd
        self.chunks = []
        self.size = 0

    def read_line(self, timeout, limit, what="the sandbox"):
        """Return one line (without its newline) or raise SandboxError."""
        deadline = time.monotonic() + timeout
        watch = [self.fd] + ([self.wake_fd] if self.wake_fd is not None else [])
        while True:
            if self.chunks:
                last = self.chunks[-1]
                cut = last.find(b"\n")
                if cut >= 0:
                    head = b"".join(self.chunks[:-1]) + last[:cut]
                    rest = last[cut + 1:]
                    self.chunks = [rest] if rest else []
                    self.size = len(rest)
                    return head
            left = deadline - time.monotonic()
            if left <= 0:
                raise SandboxError(f"{what} did not answer in time")
            ready, _, _ = select.select(watch, [], [], left)
            if self.wake_fd is not None and self.wake_fd in ready:
                raise SandboxError("the sandbox pool was closed")
            if not ready:
                continue
            chunk = os.read(self.fd, 1 << 20)
            if not chunk:
                raise SandboxExited(f"{what} exited early")
            cut = chunk.find(b"\n")
            if cut >= 0 and self.size + cut > limit or cut < 0 and self.size + len(chunk) > limit:
                raise SandboxError(f"{what} sent a response over the limit of {limit} bytes "
                                   f"(SandboxSettings.response_limit)")
            self.chunks.append(chunk)  # only the last chunk can hold a newline
            self.size += len(chunk)


class Sandbox:
    """One jail (an executor, its kernel and its phase-2 interpreter): one job, then gone."""

    def __init__(self, settings: SandboxSettings, uid: int, log_dir: Path, zygote: Zygote,
                 image: Path, boot: Path, wake_fd=None, phase2=True, cgroups=True):
        self.settings = settings
        self.uid = uid
        self.timing = {"created": round(time.monotonic(), 4)}
        self.log_path = log_dir / f"jail-{uid}-{time.monotonic_ns()}.log"
        config = {
            "uid": uid,
            "image": str(image),
            "boot": str(boot / "boot"),
            "limits": asdict(settings.limits),
            "cell_timeout": settings.cell_timeout,
            "output_limit": settings.output_limit,
            "cell_output_limit": settings.cell_output_limit,
            "results_limit": settings.results_limit,
            "preimport": list(settings.preimport),
            "evaluator": settings.evaluator,
            "startup_timeout": settings.startup_timeout,
            "phase2": phase2,
            "timing": bool(TIMING_LOG),
        }
        # First: a jail whose cgroup cannot be made is not started (see SandboxPool).
        self.cgroup = _Cgroup(f"autograder-{os.getpid()}-{uid}-{time.monotonic_ns()}",
                              settings.limits, enforce=cgroups)
        self._log = open(self.log_path, "wb")  # noqa: SIM115 - closed in close()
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
        self.reader = LineReader(out_r, wake_fd)
        self.closed = False
        self._close_lock = threading.Lock()
        self._send(config)
        self.ready = False

    def _send(self, document):
        try:
            self.stdin.write(json.dumps(document).encode() + b"\n")
            self.stdin.flush()
        except (BrokenPipeError, ValueError):
            raise SandboxExited(f"the sandbox exited early{self._log_tail()}") from None

    def _read(self, timeout, limit):
        try:
            line = self.reader.read_line(timeout, limit)
        except SandboxExited as exc:
            raise SandboxExited(f"{exc}{self._log_tail()}") from None
        try:
            document = json.loads(line)
        except ValueError:
            raise SandboxError("the sandbox sent a malformed response") from None
        if not isinstance(document, dict):
            raise SandboxError("the sandbox sent a malformed response")
        if "fatal" in document:
            raise SandboxError(f"sandbox failure: {document['fatal']}")
        return document

    def _log_tail(self):
        try:
            self._log.flush()
            text = self.log_path.read_bytes()[-2000:].decode("utf-8", "replace").strip()
        except (OSError, ValueError):
            return ""
        return f": {text.splitlines()[-1]}" if text else ""

    def wait_ready(self):
        """Block until the kernel and the phase-2 interpreter are up."""
        if not self.ready:
            document = self._read(self.settings.startup_timeout + 15, 1 << 16)
            if not document.get("ready"):
                raise SandboxError(f"unexpected answer from the sandbox: {document!r:.200}")
            self.ready = True

    def run(self, notebook, test_cells, answers, files=None):
        """Execute ``notebook`` (phase 1), call the answers (phase 2); return the response."""
        self.timing["taken"] = round(time.monotonic(), 4)
        self.wait_ready()
        settings = self.settings
        self._send({
            "notebook": notebook,
            "test_cells": list(test_cells),
            "answers": answers,
            "files": {name: base64.b64encode(data).decode() if isinstance(data, bytes)
                      else data for name, data in (files or {}).items()},
            "cell_timeout": settings.cell_timeout,
            "notebook_timeout": settings.notebook_timeout,
            "max_restarts": settings.max_restarts,
        })
        # The executor enforces each limit; this is the backstop if it cannot.
        slack = 2 * settings.notebook_timeout + 30 * (settings.max_restarts + 1) + 60
        response = self._read(slack, settings.response_limit)
        self.timing["response"] = round(time.monotonic(), 4)
        for key in ("notebook", "statuses", "results", "events"):
            if key not in response:
                raise SandboxError(f"the sandbox's response has no {key}")
        return response

    def kill(self):
        """SIGKILL the executor's group and whatever is left in the jail's cgroup.

        bwrap's jails die with the executor anyway (``--die-with-parent``).
        """
        for kill in (os.killpg, os.kill):
            try:
                kill(self.pid, signal.SIGKILL)
            except OSError:
                pass
        self.cgroup.kill()

    def close(self):
        """Kill the whole jail and remove what the trusted side kept of it."""
        with self._close_lock:
            if self.closed:
                return
            self.closed = True
        if TIMING_LOG:
            self.timing["cpu"] = self.cgroup.cpu_seconds()
        self.kill()
        for close in (self.stdin.close, lambda: os.close(self.stdout_fd)):
            try:
                close()
            except OSError:
                pass
        self.cgroup.remove()
        self._log.close()
        try:
            if not os.environ.get("AUTOGRADER_KEEP_JAIL_LOGS"):  # debugging a jail
                self.log_path.unlink()
        except OSError:
            pass


def _boot_files(settings: SandboxSettings) -> dict:
    """Return the boot folder's files: the kernel's sys.path and the two entry scripts."""
    files = {f"lib/{name}": text for name, text in settings.kernel_files.items()}
    files["lib/autograder/__init__.py"] = ""
    files["lib/autograder/protocol.py"] = (PACKAGE / "protocol.py").read_text(encoding="utf-8")
    files["kernel_boot.py"] = (PACKAGE / "jail" / "inside" / "boot.py").read_text(encoding="utf-8")
    files["harness.py"] = (PACKAGE / "jail" / "inside" / "harness.py").read_text(encoding="utf-8")
    return files


class SandboxPool:
    """Jails booted ahead of need; :meth:`run` takes one, uses it once and kills it.

    Parameters
    ----------
    settings : SandboxSettings
    warm : int
        How many jails to keep booting or ready while jobs run (one more if it is over 1).
    total : int
        How many jobs will be run in all (no jail is booted beyond that).
    zygote : Zygote, optional
        One started earlier (it then imports while the caller does other work); the pool
        closes it.

    """

    def __init__(self, settings: SandboxSettings, warm: int, total: int,
                 zygote: Zygote | None = None):
        self.settings = settings
        # Before anything is started: without its cgroup a jail's memory and process caps
        # hold per process only (forked children add up), so the run refuses unless it
        # opted out; then its jails get no cgroup and say so (``in_force``).
        remove_stale_cgroups()
        self.cgroup_problem = cgroup_problem(settings.limits)
        if self.cgroup_problem and settings.require_cgroups:
            raise CgroupError(cgroup_refusal(self.cgroup_problem))
        self.in_force = describe_limits(
            settings, "enforced" if self.cgroup_problem is None
            else f"NOT ENFORCED (allowed by allow_missing_cgroups: {self.cgroup_problem})")
        self.closed = False
        self._wake_r, self._wake_w = os.pipe()
        self.log_dir = Path(tempfile.mkdtemp(prefix=f"autograder-logs-{os.getpid()}-"))
        self.zygote = zygote or Zygote(self.log_dir / "zygote.log")
        jail.remove_stale_runs()
        self.image = jail.build_image(settings.forbidden_modules, settings.hidden_paths,
                                      settings.packages)
        self.boot = jail.make_boot(_boot_files(settings))
        count = 2 * warm + 6
        # Concurrent runs (two courses graded at once) must not share uids either.
        base = settings.uid_base or 200_000 + (os.getpid() % 20_000) * max(100, count)
        self.uids = _UidAllocator(base, count)
        self.lock = threading.Lock()
        self.ready = queue.Queue()
        self.active = set()
        self.cleaners = set()  # threads removing used jails' leftovers
        self.remaining = total
        # One jail more than asked for, with more than one at a time: a boot takes about as
        # long as a job, so each job's replacement would otherwise often be late.
        for _ in range(min(warm + 1 if warm > 1 else warm, total)):
            self._boot()

    def _new_sandbox(self, phase2=True):
        uid = self.uids.take()
        try:
            return Sandbox(self.settings, uid, self.log_dir, self.zygote, self.image,
                           self.boot, self._wake_r, phase2, self.cgroup_problem is None)
        except Exception:
            self.uids.give(uid)
            raise

    def _boot(self):
        with self.lock:
            if self.remaining <= 0 or self.closed:
                return
            self.remaining -= 1
        try:
            sandbox = self._new_sandbox()
        except Exception as exc:  # spawning failed: let the job that takes it report it
            self.ready.put(exc)
            return
        with self.lock:
            if not self.closed:
                self.ready.put(sandbox)
                return
        sandbox.close()  # the pool was closed while this one was being spawned
        self.uids.give(sandbox.uid)

    def _use(self, sandbox, *args):
        with self.lock:
            if self.closed:
                sandbox.close()
                raise SandboxError("the sandbox pool was closed")
            self.active.add(sandbox)
        try:
            response = sandbox.run(*args)
        finally:
            with self.lock:
                self.active.discard(sandbox)
            sandbox.kill()  # at once; the slower clean-up (cgroups, logs, the uid) follows
            cleaner = threading.Thread(target=self._dispose, args=(sandbox,), daemon=True)
            self.cleaners.add(cleaner)
            cleaner.start()
        if TIMING_LOG:  # profiling a run: every stage's end, in CLOCK_MONOTONIC seconds
            stamps = {**response.get("timing", {}), **sandbox.timing,
                      "closed": round(time.monotonic(), 4)}
            with open(TIMING_LOG, "a", encoding="utf-8") as handle:
                handle.write(json.dumps(stamps) + "\n")
        return response

    def _dispose(self, sandbox):
        """Remove a killed jail's leftovers, then hand its uid out again."""
        try:
            sandbox.close()
            self.uids.give(sandbox.uid)
        finally:
            self.cleaners.discard(threading.current_thread())

    def _boot_later(self):
        """Boot a replacement jail without holding up the job that took one."""
        threading.Thread(target=self._boot, daemon=True).start()

    def run(self, notebook, test_cells, answers, files=None):
        """Run one job in a pre-booted jail (booting its replacement meanwhile).

        Parameters
        ----------
        notebook : dict
            The notebook to execute (already rebuilt from the trusted structure).
        test_cells : list of int
            Indices of test cells (not replayed after a kernel restart, not run in phase 2).
        answers : dict
            Part id -> ``{"answer": name, "kind": kind, "cases": [...]}``.
        files : dict, optional
            Relative path -> bytes of files put next to the notebook.

        Returns
        -------
        dict
            ``notebook``, ``statuses``, ``results`` (part -> results list, from phase 2
            only; raw JSON to re-validate), ``events`` and ``seconds``.

        """
        if self.closed:
            raise SandboxError("the sandbox pool was closed")
        while True:
            try:
                sandbox = self.ready.get(timeout=0.5)
                break
            except queue.Empty:
                if self.closed:
                    raise SandboxError("the sandbox pool was closed") from None
        self._boot_later()
        if isinstance(sandbox, Exception):
            raise SandboxError(f"could not start a sandbox: {sandbox}")
        return self._use(sandbox, notebook, test_cells, answers, files)

    def self_test(self):
        """Prove in a real jail that nothing forbidden can be imported or named.

        Forbidden: the checker's trusted modules and the instructor's packages
        (:data:`autograder.jail.image.INSTRUCTOR_ONLY`).

        Raises
        ------
        SandboxError
            Naming each module that imports and each place that names a hidden path.

        """
        hidden = jail.hidden_roots(self.settings.hidden_paths)
        forbidden = [*self.settings.forbidden_modules, *jail.INSTRUCTOR_ONLY]
        # The module runs as the kernel's one cell, as text: nothing of the grader is
        # importable in a jail.
        source = ((PACKAGE / "jail" / "inside" / "self_test.py").read_text(encoding="utf-8")
                  + f"\nprint(REPORT_PREFIX + json.dumps(leaks({forbidden!r}, {hidden!r})))\n")
        nb = nbformat.v4.new_notebook()
        nb.cells = [nbformat.v4.new_code_cell(source)]
        response = self._use(self._new_sandbox(phase2=False), nb, [], {}, {})
        text = "".join(o.get("text", "") for o in response["notebook"]["cells"][0]["outputs"])
        for line in text.splitlines():
            if line.startswith(self_test.REPORT_PREFIX):
                leaks = json.loads(line[len(self_test.REPORT_PREFIX):])
                if leaks:
                    raise SandboxError("the jail is not sealed: " + "; ".join(leaks[:20]))
                return
        raise SandboxError(f"the jail's self-test did not report: {text[-500:]!r}")

    def close(self):
        """Kill every jail of the pool, running or waiting, within a second or two."""
        with self.lock:
            if self.closed:
                return
            self.closed = True
            self.remaining = 0
            active = list(self.active)
        os.write(self._wake_w, b"x")  # wakes every reader at once; never drained
        waiting = []
        while True:
            try:
                sandbox = self.ready.get_nowait()
            except queue.Empty:
                break
            if isinstance(sandbox, Sandbox):
                waiting.append(sandbox)
        for sandbox in active + waiting:  # every kill first, then the slower clean-up
            sandbox.kill()
        for sandbox in active + waiting:
            sandbox.close()
        for cleaner in list(self.cleaners):
            cleaner.join(5)
        self.zygote.close()
        shutil.rmtree(self.boot, ignore_errors=True)
        shutil.rmtree(self.log_dir, ignore_errors=True)
