"""The sandbox executor: one per jail, root only until it has set the jail up.

The trusted parent starts one *zygote* per run (``python -m autograder.jail.executor.run --zygote
FD``), which imports nbclient and jupyter_client once and forks an executor per submission,
which, still root:

1. joins the jail's cgroups (and checks it is in them: a failed join ends the jail),
   unshares a network namespace (empty, ``lo`` down: it holds only the abstract AF_UNIX
   sockets of the kernel's ZMQ channels; nothing of the host is reachable) and a mount
   namespace in which a
   fresh tmpfs covers ``/var/lib/autograder`` and shows the jail image (as read-only
   overlays, whose mountinfo lines name no digest) and copies of the run's boot folder and
   ``/etc`` at a private *view* (so the unprivileged bwrap can bind them; their real parents
   stay root-only);
2. drops to the jail's own uid (``setgroups([])``, ``setresgid``, ``setresuid``,
   no-new-privileges, not dumpable) *before* any kernel exists. From then on nothing of the
   jail runs as root.

As that uid it starts the IPython kernel through ``bwrap`` (:mod:`autograder.jail.image`): an
unprivileged user namespace, every namespace unshared but the (empty) network one, no
capability, a seccomp filter, its own pid namespace (the kernel cannot see or signal the
executor). A restart is a new bwrap; the old one's pid namespace dies with it.

Phase 2 runs first, in the kernel's own jail, from the kernel's own boot (one interpreter,
numpy and sympy imported once per submission; see :mod:`autograder.jail.inside.boot`): the boot
process, the jail's pid 1 (``bwrap --as-pid-1``: no process of the jail can signal it and no
reaper of bwrap's holds its pipes), waits for the phase-2 job on the kernel's stdin and
writes the result lines on its stdout, then clears the jail of everything phase 2 left and
forks the IPython kernel. The first phase-1 cell is sent only after phase 2's last line, so
no phase-1 code exists while phase 2 runs. Phase 1's shim gets a cases file with no case
for any part (its results are never read, so the hidden cases never enter phase 1). If the
boot did not survive phase 2 (the cgroup's memory limit), phase 1 runs in a fresh jail with
a fresh copy of the job's files.

It talks to the parent over its pipes, one JSON document per line: settings, ready, job, response.
"""

import asyncio
import contextlib
import ctypes
import faulthandler
import json
import os
import queue
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from base64 import b64decode
from pathlib import Path

# jsonschema (nbformat imports it) compiles rfc3987_syntax's grammars when it is imported, a
# second of CPU at every run's start, for IRI formats that no notebook schema uses.
sys.modules.setdefault("rfc3987_syntax", None)

import jupyter_client.kernelspec  # noqa: E402
import jupyter_client.manager  # noqa: E402
import jupyter_client.provisioning  # noqa: E402
import nbclient  # noqa: E402
import nbclient.exceptions  # noqa: E402
import nbformat  # noqa: E402
import zmq  # noqa: E402
import zmq.asyncio  # noqa: E402,F401 - imported in the zygote, once per run

from autograder.jail import image as jail  # noqa: E402
from autograder.jail.executor.io import (  # noqa: E402
    STAMPS,
    Client,
    OutputBudget,
    Phase2,
    cpu_by_process,
    stamp,
)

MS_RDONLY = 1
MS_NOSUID = 2
MS_NODEV = 4
MS_REMOUNT = 32
MS_BIND = 4096
MS_REC = 16384
MS_PRIVATE = 1 << 18
CLONE_NEWNS = 0x00020000
CLONE_NEWNET = 0x40000000
PR_SET_DUMPABLE = 4
PR_SET_NO_NEW_PRIVS = 38
O_PATH = getattr(os, "O_PATH", 0o10000000)

VIEW = str(jail.STATE / "view")  # inside the executor's mount namespace only
PRIVATE = str(jail.STATE / "jail")  # the executor's own folder (its uid, 0700)
SECCOMP_FD = 9

_libc = ctypes.CDLL(None, use_errno=True)


def _mount(source, target, fstype=None, flags=0, data=None):
    """Call mount(2), raising OSError on failure."""
    def encode(text):
        return text.encode() if text is not None else None

    if _libc.mount(encode(source), encode(target), encode(fstype), flags, encode(data)) != 0:
        err = ctypes.get_errno()
        raise OSError(err, f"mount {source} on {target}: {os.strerror(err)}")


def _blocked_ancestor(path):
    """Return the first ancestor of ``path`` others cannot traverse (``/root``), or None."""
    current = "/"
    for part in os.path.normpath(path).split("/")[1:]:
        current = os.path.join(current, part)
        if not os.stat(current).st_mode & 0o001:
            return current
    return None


def expose_interpreter(paths):
    """Make ``paths`` (this interpreter, the venv) reachable for the dropped executor.

    The executor keeps importing lazily after it dropped root; a base interpreter under a
    0700 folder (pyenv in ``/root``) would then be unreadable. In the executor's own mount
    namespace, such a folder is covered by a tmpfs holding only binds of ``paths``.
    """
    blocked = {}
    for path in paths:
        ancestor = _blocked_ancestor(path)
        if ancestor is not None:
            fd = os.open(path, O_PATH | os.O_DIRECTORY)
            blocked.setdefault(ancestor, []).append((path, fd))
    for ancestor, binds in blocked.items():
        _mount("tmpfs", ancestor, "tmpfs", MS_NOSUID | MS_NODEV, "size=1m,mode=755")
        for path, fd in binds:
            os.makedirs(path, 0o755, exist_ok=True)
            _mount(f"/proc/self/fd/{fd}", path, None, MS_BIND | MS_REC)
            _mount(None, path, None, MS_REMOUNT | MS_BIND | MS_RDONLY | MS_NOSUID)
            os.close(fd)


def setup_as_root(settings):
    """Namespaces, the private view and the executor's folders; then drop to the jail uid."""
    uid = settings["uid"]
    if _libc.unshare(CLONE_NEWNS | CLONE_NEWNET) != 0:
        raise OSError(ctypes.get_errno(), "unshare")
    _mount(None, "/", None, MS_REC | MS_PRIVATE)
    expose_interpreter(sorted({os.path.realpath(sys.base_prefix), os.path.realpath(sys.prefix),
                               str(Path(__file__).resolve().parents[3])}))
    # Opened before the tmpfs hides their real (root-only) parents.
    image_fd = os.open(settings["image"], O_PATH | os.O_DIRECTORY | os.O_NOFOLLOW)
    boot_fd = os.open(settings["boot"], O_PATH | os.O_DIRECTORY | os.O_NOFOLLOW)
    _mount("tmpfs", str(jail.STATE), "tmpfs", MS_NOSUID | MS_NODEV,
           f"size={settings.get('scratch_mb', 512)}m,mode=755")
    target = f"{VIEW}/image"
    os.makedirs(target, 0o755)
    _mount(f"/proc/self/fd/{image_fd}", target, None, MS_BIND | MS_REC)
    _mount(None, target, None, MS_REMOUNT | MS_BIND | MS_RDONLY | MS_NOSUID | MS_NODEV)
    # A bind's mountinfo line names its source's path in its filesystem (the image's digest,
    # whatever the bind's own name): the jail binds read-only overlays instead, whose line
    # names only their lower folders as given here, fixed names of this view. (An overlay
    # without an upper folder needs two lower ones: the second is empty.)
    os.mkdir(f"{VIEW}/empty", 0o555)
    for name in ("python", "venv"):
        os.mkdir(f"{VIEW}/{name}", 0o755)
        _mount("overlay", f"{VIEW}/{name}", "overlay", MS_RDONLY | MS_NOSUID | MS_NODEV,
               f"lowerdir={target}/{name}:{VIEW}/empty")
    # The boot folder and /etc are small: copied into this tmpfs, so that no bind source the
    # jail's mountinfo shows names the run's folder (its pid); the jail binds them read-only.
    shutil.copytree(f"/proc/self/fd/{boot_fd}", f"{VIEW}/boot", symlinks=True)
    shutil.copytree(f"{target}/etc", f"{VIEW}/etc", symlinks=True)
    for fd in (image_fd, boot_fd):
        os.close(fd)
    os.chmod(VIEW, 0o755)
    os.mkdir(PRIVATE, 0o700)
    for sub in ("work1", "work2", "runtime", "home"):
        os.mkdir(f"{PRIVATE}/{sub}", 0o755 if sub.startswith("work") else 0o700)
        os.chown(f"{PRIVATE}/{sub}", uid, uid)
    fd = os.open(f"{PRIVATE}/seccomp.bpf", os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    os.write(fd, jail.seccomp_program())
    os.fchown(fd, uid, uid)
    os.close(fd)
    os.chown(PRIVATE, uid, uid)
    drop_privileges(uid)


def drop_privileges(uid):
    """Become ``uid`` for good: no groups, no capabilities, no way back, not dumpable."""
    os.setgroups([])
    os.setresgid(uid, uid, uid)
    os.setresuid(uid, uid, uid)
    if os.getresuid() != (uid, uid, uid) or os.getresgid() != (uid, uid, uid):
        raise RuntimeError("could not drop privileges")
    _libc.prctl(PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0)
    _libc.prctl(PR_SET_DUMPABLE, 0, 0, 0, 0)
    os.environ.clear()
    os.environ.update({"PATH": "/usr/bin:/bin", "LANG": "C.UTF-8", "HOME": f"{PRIVATE}/home",
                       "JUPYTER_RUNTIME_DIR": f"{PRIVATE}/runtime",
                       "JUPYTER_CONFIG_DIR": f"{PRIVATE}/home/.jupyter",
                       "JUPYTER_DATA_DIR": f"{PRIVATE}/home/.jupyter-data",
                       "JUPYTER_PLATFORM_DIRS": "1"})
    os.chdir(PRIVATE)


def jail_command(settings, work, share_net, env, extra=()):
    """``/bin/sh`` opening the seccomp program on fd 9, then exec'ing bwrap."""
    args = jail.bwrap_args(VIEW, work, share_net, env, SECCOMP_FD, extra)
    return ["/bin/sh", "-c", f'exec "$@" {SECCOMP_FD}<"$0"', f"{PRIVATE}/seccomp.bpf", *args]


def safe_write_files(root, files):
    """Write ``files`` (relative path -> base64) under ``root``, read-only, no link follow."""
    for name, data in files.items():
        parts = [p for p in name.split("/") if p not in ("", ".")]
        if not parts or any(p == ".." for p in parts):
            continue
        dir_fd = os.open(root, os.O_RDONLY | os.O_DIRECTORY | os.O_NOFOLLOW)
        try:
            for part in parts[:-1]:
                with contextlib.suppress(FileExistsError):
                    os.mkdir(part, 0o755, dir_fd=dir_fd)
                next_fd = os.open(part, os.O_RDONLY | os.O_DIRECTORY | os.O_NOFOLLOW,
                                  dir_fd=dir_fd)
                os.close(dir_fd)
                dir_fd = next_fd
            fd = os.open(parts[-1], os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW,
                         0o444, dir_fd=dir_fd)
            with os.fdopen(fd, "wb") as handle:
                handle.write(b64decode(data))
        finally:
            os.close(dir_fd)


class Runner:
    """Owns one kernel (restarted as a new jail when needed) and executes one notebook."""

    def __init__(self, settings):
        self.settings = settings
        env = jail.jail_env()
        boot = json.dumps({"limits": settings["limits"], "preimport": settings["preimport"],
                           "evaluator": settings["evaluator"]})
        # One kernel spec per work folder: work1 for the jail phase 2 ran in, work2 for a
        # fresh jail after phase 2 ended its own (work1 is then as phase 2 left it).
        for work in ("work1", "work2"):
            # --as-pid-1: the boot is the jail's pid 1, which no process of the jail can
            # signal, and nothing else holds its stdin and stdout (phase 2's channels).
            argv = jail_command(settings, f"{PRIVATE}/{work}", True, env, [
                "--as-pid-1",
            ]) + [f"{jail.VENV}/bin/python", "-s", f"{jail.BOOT}/kernel_boot.py", boot]
            os.makedirs(f"{PRIVATE}/kernels/{work}", exist_ok=True)
            with open(f"{PRIVATE}/kernels/{work}/kernel.json", "w", encoding="utf-8") as fh:
                json.dump({"argv": argv, "display_name": "autograder jail",
                           "language": "python", "interrupt_mode": "message", "env": {}}, fh)
        self.ksm = jupyter_client.kernelspec.KernelSpecManager(
            kernel_dirs=[f"{PRIVATE}/kernels"], ensure_native_kernel=False)
        self.work = "work1"
        self.budget = OutputBudget(settings["output_limit"], settings["cell_output_limit"])
        self.client = None
        self.starts = 0
        self.progress = None

    async def start(self, nb):
        """Start a fresh kernel (a fresh jail, no phase 2) and its client for notebook ``nb``."""
        await self.launch(nb, phase2=False)
        await self.connect()

    async def launch(self, nb, phase2=True):
        """Start a fresh jail whose boot waits for a phase-2 job (``phase2``) or goes on."""
        km = jupyter_client.manager.AsyncKernelManager(
            kernel_name=self.work, kernel_spec_manager=self.ksm)
        self.starts += 1
        km.connection_file = f"{PRIVATE}/runtime/kernel-{self.starts}.json"
        # ZMQ over abstract AF_UNIX sockets (no file to plant a link at), which live in the
        # network namespace the jail shares with this executor and nobody else: the jail
        # needs no AF_INET at all, and the seccomp filter refuses it (see _seccomp).
        km.transport = "ipc"
        km.ip = f"@kernel-{self.starts}"
        self.client = Client(
            nb, km=km, timeout=self.settings["cell_timeout"],
            startup_timeout=self.settings.get("startup_timeout", 60),
            interrupt_on_timeout=True, allow_errors=True, record_timing=False, iopub_timeout=2,
            raise_on_iopub_timeout=False, kernel_name=self.work,
            resources={"metadata": {"path": PRIVATE}}, budget=self.budget,
        )
        await self.client.async_start_new_kernel(cwd=PRIVATE, stdin=subprocess.PIPE,
                                                 stdout=subprocess.PIPE)
        process = km.provisioner.process
        with open(km.connection_file, "rb") as handle:
            process.connection = handle.read()  # sent after phase 2 (see Phase2.close)
        if not phase2:  # no job: the boot goes on to the kernel at once
            Phase2.hand_over(process)
        return process

    async def connect(self):
        """Wait until the launched kernel answers; set up its client."""
        km = self.client.km
        kc = km.client()
        # The kernel binds its ports only after phase 2: ZMQ retries a refused connection
        # after RECONNECT_IVL, 100 ms by default, which every submission would wait out.
        kc.context.setsockopt(zmq.RECONNECT_IVL, 10)
        kc.start_channels()
        try:
            await self._wait_ready(kc, km, self.settings.get("startup_timeout", 60))
        except Exception:
            threading.Thread(target=kc.stop_channels, daemon=True).start()
            raise
        kc.allow_stdin = False
        self.client.kc = kc
        # A kernel that wrecks its own ZMQ connections (garbage written into their file
        # descriptors) leaves a DEALER socket with no peer, whose send would block forever.
        sockets = [getattr(km, "_control_socket", None)] + [
            getattr(getattr(kc, name, None), "socket", None)
            for name in ("shell_channel", "control_channel", "stdin_channel")]
        for sock in sockets:
            if sock is not None:
                with contextlib.suppress(Exception):
                    sock.setsockopt(zmq.SNDTIMEO, 1000)  # a live local kernel takes it at once
                    sock.setsockopt(zmq.LINGER, 0)

    @staticmethod
    async def _wait_ready(kc, km, timeout):
        """Return once the kernel answered a kernel_info request on shell *and* iopub.

        jupyter_client's ``wait_for_ready`` ends by waiting for iopub to stay quiet for 0.2 s,
        on every kernel start. The iopub status messages of the request answered prove the
        subscription is live as well; later cells only read messages of their own requests.
        """
        deadline = time.monotonic() + timeout
        asked = set()  # a late answer to an earlier request counts as well
        while time.monotonic() < deadline:
            asked.add(kc.kernel_info())
            try:
                while True:
                    reply = await kc.get_shell_msg(timeout=1)
                    if reply["parent_header"].get("msg_id") in asked:
                        break
            except queue.Empty:
                if not await km.is_alive():
                    raise RuntimeError("the kernel died before it answered") from None
                continue  # not up yet: ask again
            until = time.monotonic() + 0.5
            while (left := until - time.monotonic()) > 0:
                try:
                    message = await kc.get_iopub_msg(timeout=left)
                except queue.Empty:
                    break
                if message["parent_header"].get("msg_id") in asked:
                    return
        raise RuntimeError(f"the kernel did not answer in {timeout:.0f} s")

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
        """SIGKILL the kernel's bwrap: its pid namespace, every process in it, dies."""
        km = self.client.km
        with contextlib.suppress(Exception):
            km.provisioner.process.kill()  # first: a wrecked kernel's sockets may block
        kc = self.client.kc
        if kc is not None:  # joins the channel threads: never on the event loop's thread
            threading.Thread(target=kc.stop_channels, daemon=True).start()
        with contextlib.suppress(Exception):
            await asyncio.wait_for(km.shutdown_kernel(now=True), 3)

    async def execute(self, job):
        """Execute the job's notebook (phase 1); return statuses and events."""
        nb = nbformat.from_dict(job["notebook"])
        self.client.nb = nb
        test_cells = set(job["test_cells"])
        deadline = time.monotonic() + job["notebook_timeout"]
        cell_timeout = job["cell_timeout"]
        statuses = ["not-run"] * len(nb.cells)
        events = []
        self.progress = (nb, statuses, events)  # what the watchdog reports if we get stuck
        executed = []  # indices of non-test cells that ran, replayed after a restart
        restarts = 0
        index = 0
        # Events name a cell as a student counts it: from 1, every cell of the notebook.
        while index < len(nb.cells):
            cell = nb.cells[index]
            if cell.cell_type != "code" or not cell.source.strip():
                statuses[index] = "skipped"
                index += 1
                continue
            left = deadline - time.monotonic()
            if left <= 1:
                events.append(f"notebook time limit reached before cell {index + 1}")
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
                events.append(f"cell {index + 1}: executor error {type(exc).__name__}: "
                              f"{exc}"[:300])
            if client.timed_out:
                status = "timeout"
                if not await self.responsive(self.settings.get("interrupt_grace", 3)):
                    status = "timeout-killed"
            statuses[index] = status
            if status in ("died", "timeout-killed"):
                what = "died" if status == "died" else "ignored the interrupt and was killed"
                await self.hard_kill()
                if restarts >= job.get("max_restarts", 2):
                    events.append(f"kernel {what} in cell {index + 1}; no restarts left")
                    break
                restarts += 1
                events.append(f"kernel {what} in cell {index + 1}; restarted")
                await self.restart(nb, executed, deadline)
            elif index not in test_cells:
                executed.append(index)
            index += 1
        if self.budget.cut_cells:
            events.append(f"output limit reached in {len(self.budget.cut_cells)} cell(s); "
                          "the rest of their output was cut")
        return nb, statuses, events

    async def restart(self, nb, executed, deadline):
        """Start a new kernel and replay the cells that had run, outputs discarded."""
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


_ANSWERED = threading.Lock()


def _answer(out, document):
    """Write the one response line (from the job or from the watchdog, whichever is first)."""
    if not _ANSWERED.acquire(blocking=False):
        return False
    out.write(json.dumps(document) + "\n")
    out.flush()
    return True


def _watchdog(runner, out, seconds):
    """Answer with what ran so far and end the jail if the job is stuck past ``seconds``."""
    time.sleep(seconds)
    events = [f"the executor was stuck and stopped after {seconds:.0f} s"]
    try:
        nb, statuses, old = runner.progress
        document = {"notebook": json.loads(json.dumps(nb)), "statuses": list(statuses),
                    "results": {}, "events": list(old) + events, "seconds": seconds}
    except Exception:  # noqa: BLE001 - it changed under us: report without it
        document = {"fatal": events[0]}
    with contextlib.suppress(Exception):
        _answer(out, document)
    os._exit(4)


def _script_cells(nb, test_cells):
    """Return the sources of the notebook's non-test code cells, in order."""
    return [(i, c.get("source", "")) for i, c in enumerate(nb["cells"])
            if c.get("cell_type") == "code" and i not in test_cells]


async def _main(settings, out, log_fd):
    stamp("setup")
    runner = Runner(settings)
    phase2 = Phase2(settings, await runner.launch(nbformat.v4.new_notebook()))
    if not phase2.wait_ready(settings.get("startup_timeout", 60)):
        raise RuntimeError("the jail's interpreter did not start")
    if not settings.get("phase2", True):
        phase2.close()
        phase2 = None
    stamp("ready")
    out.write(json.dumps({"ready": True}) + "\n")
    out.flush()
    line = await asyncio.get_running_loop().run_in_executor(None, sys.stdin.readline)
    if not line:
        await runner.shutdown()
        return
    job = json.loads(line)
    stamp("job")
    threading.Thread(target=_watch_parent, daemon=True).start()
    limit = 2 * job["notebook_timeout"] + 30 * (job.get("max_restarts", 2) + 1)
    threading.Thread(target=_watchdog, args=(runner, out, limit), daemon=True).start()
    files = job.get("files", {})
    # Written before any student code ran: the jail has only run the boot script.
    safe_write_files(f"{PRIVATE}/work1", files)
    started = time.monotonic()
    # Phase 2 needs nothing from phase 1: it runs first, to its last line, before the
    # kernel exists (the boot process becomes the kernel only after it).
    callable_parts = {p: a for p, a in job.get("answers", {}).items() if a.get("answer")}
    phase2_events, results, done, fresh_jail = [], {}, True, None
    if phase2 is not None and callable_parts:
        cells = _script_cells(job["notebook"], set(job["test_cells"]))
        results, done = await asyncio.get_running_loop().run_in_executor(
            None, phase2.run, {**job, "answers": callable_parts}, cells, phase2_events)
    elif phase2 is not None:
        phase2.close()
    stamp("phase2")
    if done:
        try:
            await runner.connect()
        except Exception:  # noqa: BLE001 - phase 2's code took the kernel with it
            done = False
    if not done:
        await runner.hard_kill()
        fresh_jail = "phase 2 ended its jail's kernel; phase 1 ran in a fresh jail"
        runner.work = "work2"  # the job's files, as phase 2 never touched them
        safe_write_files(f"{PRIVATE}/work2", files)
        await runner.start(runner.client.nb)
    stamp("kernel")
    nb, statuses, events = await runner.execute(job)
    stamp("cells")
    if settings.get("timing"):
        STAMPS["cpu_by_process"] = cpu_by_process()
    if fresh_jail:
        events.append(fresh_jail)
    # Phase 2's events apart from phase 1's: the grader decides on them, never on their text.
    response = {"notebook": nb, "statuses": statuses, "results": results, "events": events,
                "phase2_events": phase2_events,
                "missing": phase2.missing if phase2 is not None else {},
                "seconds": round(time.monotonic() - started, 3), "timing": STAMPS}
    # Answered before the kernel is stopped: the parent kills the whole jail next anyway.
    _answer(out, response)
    await runner.shutdown()


def serve(settings_line=None, cgroups=()):
    """Run one jail's executor: stdin/stdout are the pipes to the parent, stderr the log.

    ``cgroups`` are the jail's cgroup folders, joined first (see :func:`join_cgroups`).
    """
    out = os.fdopen(os.dup(1), "w", encoding="utf-8")
    os.dup2(2, 1)  # stray prints of libraries must not corrupt the protocol stream
    settings = json.loads(settings_line or sys.stdin.readline())
    faulthandler.register(signal.SIGUSR1, all_threads=True)  # a stuck executor's stacks
    try:
        join_cgroups(cgroups)
        setup_as_root(settings)
        asyncio.run(_main(settings, out, 2))
    except BaseException as exc:
        with contextlib.suppress(Exception):
            out.write(json.dumps({"fatal": f"{type(exc).__name__}: {exc}"}) + "\n")
            out.flush()
    finally:
        os._exit(0)


def _spawn_child(request, fds):
    """In a fresh fork of the zygote: become the executor of one jail."""
    stamp("forked")
    signal.signal(signal.SIGCHLD, signal.SIG_DFL)
    os.setsid()
    stdin_fd, stdout_fd, log_fd = fds
    os.dup2(log_fd, 2)
    os.dup2(stdin_fd, 0)
    os.dup2(stdout_fd, 1)
    os.closerange(3, 65536)
    sys.stdin = open(0, encoding="utf-8", closefd=False)  # noqa: SIM115
    serve(cgroups=request.get("cgroups", []))


def join_cgroups(paths):
    """Move this process into each of the jail's cgroups and check that it is a member.

    Everything the jail starts inherits them. A join that fails (or does not show) is fatal:
    the jail would otherwise run with its limits per process only.
    """
    pid = str(os.getpid())
    for path in paths:
        procs = os.path.join(path, "cgroup.procs")
        try:
            with open(procs, "w", encoding="ascii") as handle:
                handle.write(pid)
            with open(procs, encoding="ascii") as handle:
                members = handle.read().split()
        except OSError as exc:
            raise OSError(exc.errno, f"cannot join the jail's cgroup {path}: "
                                     f"{os.strerror(exc.errno)}") from None
        if pid not in members:
            raise RuntimeError(f"the executor is not in its cgroup {path} after joining it")


def _warm_up():
    """Do once here what every executor would otherwise do after its fork.

    nbformat compiles its JSON-schema validator on first use (0.2 s of CPU), jupyter_client's
    provisioner factory reads every installed distribution's entry points (30 ms), and the
    event loop's thread pool imports modules lazily.
    """
    nbformat.validate(nbformat.v4.new_notebook())
    jupyter_client.provisioning.KernelProvisionerFactory.instance()
    # The seccomp program, built here once with libseccomp and inherited by every executor.
    # Without libseccomp each executor fails instead, with the reason (see _seccomp).
    with contextlib.suppress(RuntimeError):
        jail.seccomp_program()
    import concurrent.futures.thread  # noqa: F401 - run_in_executor's pool
    import encodings.unicode_escape  # noqa: F401

    with contextlib.suppress(ImportError):
        import psutil  # noqa: F401 - jupyter_client's provisioner, when it kills a kernel


def zygote(sock_fd):
    """Fork an executor for each request on the socket; everything heavy is imported already.

    Each request is one SOCK_SEQPACKET message (JSON) carrying three file descriptors: the
    executor's stdin, stdout and log. The answer is ``{"pid": ...}`` of the forked child,
    whose process group the parent kills to end the jail.
    """
    _warm_up()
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
    """Entry point: ``python -m autograder.jail.executor.run --zygote FD``."""
    if len(sys.argv) == 3 and sys.argv[1] == "--zygote":
        zygote(int(sys.argv[2]))
    else:
        serve()


if __name__ == "__main__":
    main()
