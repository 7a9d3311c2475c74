"""Phase 2: the grader's own calls of the graded names, before any phase-1 code exists.

Copied into the jail as ``/opt/boot/harness.py``. The kernel jail's boot
(:mod:`autograder.jail.inside.boot`) imports it after its pre-imports and calls :func:`run` before
it becomes the kernel (one interpreter per submission); :func:`main` runs it on its own. It
imports nothing of the grader but ``autograder.protocol`` and the course's evaluator
(``module:function``), both before any student code exists.

1. The harness process (the *parent*, which never runs student code) applies the limits,
   pre-imports, says ``{"ready": true}`` and waits for its job on stdin: the notebook's
   non-test code cells (the parts' names and cases come only after the fork, see :func:`run`,
   so the child never holds them).
2. It makes itself non-dumpable (no other process of its uid can read its memory or its file
   descriptors through /proc; ptrace and process_vm_* are refused by seccomp anyway) and
   forks the *child*, which first replaces the result channel (stdout), stdin and stderr by
   /dev/null, then executes the cells in order as a script in one namespace (IPython magics
   and shell escapes dropped; each cell in try/except).
3. Per part, the parent asks the child over a private pipe to call the evaluator on the part's
   name and cases, validates what comes back with ``protocol.check_results`` and writes one
   ``protocol.result_line`` itself. Per-cell and per-part time limits are the parent's: it
   interrupts (SIGINT) the child, then kills it; the executor enforces the total.

What this does not protect against: the child is the student's code, so what it returns for a
call is whatever that code computes (it may monkeypatch the evaluator or the pipe writer). The
parent only accepts well-formed results of the part it asked for, in its order, one result per
case, echoing the call's fresh random nonce: a line that anything else in the child writes into
the pipe without first digging the nonce out of the child's memory ends the calls. The child can
kill itself (and the parent, run on its own; not in the kernel's boot, which is the jail's pid 1):
that loses the student's own results, nobody else's. Phase 1 starts only after phase 2's last
line, so nothing registered there (IPython hooks, atexit handlers, threads) exists here.
"""

import builtins
import ctypes
import importlib
import json
import os
import re
import select
import signal
import sys
import time

PR_SET_DUMPABLE = 4
_MAGIC = re.compile(r"^\s*[%!]")


def script_source(source):
    """``source`` without IPython magics and shell escapes; also whether any were dropped."""
    lines = source.splitlines()
    if lines and lines[0].lstrip().startswith("%%"):
        return "", True
    kept = [line for line in lines if not _MAGIC.match(line)]
    return "\n".join(kept), len(kept) != len(lines)


class Channel:
    """JSON lines over a pipe, read in time linear in their size, with deadlines."""

    def __init__(self, read_fd, write_fd, limit):
        self.read_fd = read_fd
        self.write_fd = write_fd
        self.limit = limit
        self.pending = bytearray()

    def send(self, document):
        """Write one JSON line to the grader."""
        data = (json.dumps(document, allow_nan=False) + "\n").encode()
        while data:
            data = data[os.write(self.write_fd, data):]

    def receive(self, timeout):
        """Return the next document, ``None`` at the deadline, ``EOFError`` when the pipe closed."""
        deadline = time.monotonic() + timeout
        scanned = 0
        while True:
            cut = self.pending.find(b"\n", scanned)
            if cut >= 0:
                line = bytes(self.pending[:cut])
                del self.pending[:cut + 1]
                try:
                    document = json.loads(line)
                except ValueError:
                    return {}
                return document if isinstance(document, dict) else {}
            scanned = len(self.pending)
            if scanned > self.limit:
                raise EOFError("line over its size limit")
            left = deadline - time.monotonic()
            if left <= 0:
                return None
            ready, _, _ = select.select([self.read_fd], [], [], left)
            if not ready:
                continue
            chunk = os.read(self.read_fd, 1 << 16)
            if not chunk:
                raise EOFError("closed")
            self.pending += chunk


def child(job, evaluate, channel):
    """Run the student's cells, then answer the parent's calls (this is untrusted code)."""
    devnull = os.open(os.devnull, os.O_RDWR)
    for fd in (0, 1, 2):
        os.dup2(devnull, fd)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    namespace = {"__name__": "__main__", "__builtins__": builtins,
                 "display": lambda *a, **k: None, "get_ipython": lambda: None}
    for index, source in job["cells"]:
        text, dropped = script_source(source)
        channel.send({"cell": index, "start": True})
        status = "ok"
        try:
            exec(compile(text, f"<cell {index}>", "exec"), namespace)  # noqa: S102
        except KeyboardInterrupt:
            status = "timeout"
        except BaseException:  # noqa: BLE001 - a student's error, exit or anything else
            status = "error"
        channel.send({"cell": index, "status": status, "dropped": dropped})
    channel.send({"cells_done": True})
    while True:
        request = channel.receive(3600)
        if not request:
            os._exit(0)
        part, name, nonce = request["part"], request["answer"], request["nonce"]
        if name not in namespace:
            channel.send({"part": part, "nonce": nonce, "missing": True})
            continue
        try:
            results = evaluate(namespace[name], request["cases"])
            channel.send({"part": part, "nonce": nonce, "results": results})
        except BaseException as exc:  # noqa: BLE001
            channel.send({"part": part, "nonce": nonce, "failed": f"{type(exc).__name__}"})


def _stop(pid, channel, grace):
    """Interrupt the child; whether it answered (a message) within ``grace`` seconds."""
    try:
        os.kill(pid, signal.SIGINT)
        return channel.receive(grace)
    except (OSError, EOFError):
        return None


def _tampered(event, where):
    """Tell that the child's code wrote into the private channel, ``where``."""
    event(f"something in the notebook's code wrote into the grader's private channel "
          f"({where}); nothing is graded")


def _follow_cells(job, pid, channel, deadline, event):
    """Follow the child through the notebook's cells, each within its time limit.

    Parameters
    ----------
    job : dict
        The job (``cells``, ``cell_timeout``, ``notebook_timeout``).
    pid : int
        The child's pid (to stop it at a cell's time limit).
    channel : Channel
        The private channel to the child.
    deadline : float
        The notebook's deadline, on ``time.monotonic``.
    event : callable
        Writes an event line.

    Returns
    -------
    dropped : list of int or None
        The cells (counted from 1) magics and shell escapes were left out of; None when the
        run ends here (a time limit, tampering), the event already written.

    """
    cell_timeout = job["cell_timeout"]
    dropped = []
    # Cells are named as the student counts them: from 1, every cell of the notebook.
    # The child's messages must come exactly in this order; anything else is tampering,
    # and nothing but the expected message moves a time limit.
    for index, _ in job["cells"]:
        start = channel.receive(max(0.0, min(deadline - time.monotonic(), cell_timeout)))
        if start != {"cell": index, "start": True}:
            if start is None:
                event(f"the notebook's time limit of {job['notebook_timeout']:g} s was "
                      f"reached before cell {index + 1}")
            else:
                _tampered(event, f"before cell {index + 1}")
            return None
        cell_deadline = min(time.monotonic() + cell_timeout, deadline)
        message = channel.receive(max(0.0, cell_deadline - time.monotonic()))
        if message is None:
            message = _stop(pid, channel, 2)
            if message is None:
                event(f"cell {index + 1} did not stop at its time limit of "
                      f"{cell_timeout:g} s; nothing is graded")
                return None
        if message.get("cell") != index or message.get("status") not in (
                "ok", "error", "timeout"):
            _tampered(event, f"in cell {index + 1}")
            return None
        if message.get("dropped"):
            dropped.append(index + 1)
    if channel.receive(max(0.0, min(deadline - time.monotonic(), 5))) != {
            "cells_done": True}:
        _tampered(event, "after the last cell")
        return None
    return dropped


def _call_answer(part, spec, cell_timeout, pid, channel, deadline, out, protocol, emit,
                 event):
    """Have the child call one part's answer on its cases; write its result line if valid.

    Parameters
    ----------
    part : str
        The part.
    spec : dict
        Its ``answer`` (the name to call) and ``cases``.
    cell_timeout : float
        The time limit of one call, in seconds.
    pid : int
        The child's pid (to stop it at the time limit).
    channel : Channel
        The private channel to the child.
    deadline : float
        The notebook's deadline, on ``time.monotonic``.
    out : binary file
        Where the result line goes.
    protocol : module
        ``autograder.protocol``: the results' validation and their line.
    emit, event : callable
        Write a document, an event line.

    Returns
    -------
    go_on : bool
        Whether the remaining parts are called (False: the child is not to be trusted any
        more, or did not stop; the event already written).

    """
    left = deadline - time.monotonic()
    if left <= 0:
        event(f"{part}: no time left to call {spec['answer']}")
        return True
    # A fresh nonce per call: a line some other code of the child wrote into the pipe
    # (a thread, an atexit handler) does not carry it, and ends the calls.
    nonce = os.urandom(16).hex()
    channel.send({"part": part, "answer": spec["answer"], "cases": spec["cases"],
                  "nonce": nonce})
    reply = channel.receive(min(left, cell_timeout))
    interrupted = reply is None
    if interrupted:
        reply = _stop(pid, channel, 2)
        if reply is None:
            event(f"{part}: calling {spec['answer']} did not end in time")
            return False
    if reply.get("part") != part or reply.get("nonce") != nonce:
        event(f"{part}: an answer that is not the reply to the call of "
              f"{spec['answer']}; this and the remaining parts are not graded")
        return False
    if reply.get("missing"):
        emit({"event": f"{part}: {spec['answer']} is not defined after running the "
              "notebook", "missing": part})
        return True
    if "failed" in reply:
        # Our own interrupt at the time limit arrives as a KeyboardInterrupt.
        event(f"{part}: calling {spec['answer']} reached the time limit of "
              f"{min(left, cell_timeout):.3g} s" if interrupted
              else f"{part}: the evaluator failed ({reply['failed']})")
        return True
    try:
        results = protocol.check_results(reply.get("results"))
        if len(results) != len(spec["cases"]):
            raise protocol.Malformed("not one result per case")
        line = protocol.result_line(part, results)
    except (protocol.Malformed, protocol.Rejected, TypeError, ValueError) as exc:
        event(f"{part}: results refused ({exc})")
        return True
    out.write((line + "\n").encode())
    out.flush()
    return True


def parent(job, pid, channel, out, protocol):
    """Drive the child, validate its answers and write the result lines."""
    def emit(document):
        out.write((json.dumps(document) + "\n").encode())
        out.flush()

    def event(text):
        emit({"event": text[:300]})

    cell_timeout = job["cell_timeout"]
    deadline = time.monotonic() + job["notebook_timeout"]
    try:
        dropped = _follow_cells(job, pid, channel, deadline, event)
        if dropped is None:
            return
        emit({"stage": "cells"})  # for the executor's timing stamps only
        if dropped:
            event(f"IPython magics and shell escapes were left out of cell(s) {dropped}")
        for part, spec in job["answers"].items():
            if not _call_answer(part, spec, cell_timeout, pid, channel, deadline, out,
                                protocol, emit, event):
                return
    except EOFError:
        event("the notebook's code ended the interpreter before every part was called")
    finally:
        emit({"done": True})


def load(settings):
    """Import ``autograder.protocol`` and the course's evaluator (before any student code)."""
    protocol = importlib.import_module("autograder.protocol")
    module, _, function = settings["evaluator"].partition(":")
    evaluate = getattr(importlib.import_module(module), function)
    return protocol, evaluate


def _close_all_but(keep):
    """Close every descriptor above 2 but ``keep`` (the child inherits none of the parent's)."""
    low = 3
    for fd in sorted(keep):
        os.closerange(low, fd)
        low = fd + 1
    os.closerange(low, 65536)


def run(job, evaluate, protocol, out, answers=None):
    """Fork the child, drive it and write the result lines on ``out``; return when done.

    The caller (this file's :func:`main`, or the kernel's boot script, which becomes the
    IPython kernel afterwards) has already applied the limits and imported everything.
    ``answers``, if given, is called in the parent after the fork and returns the parts to
    call with their cases (``job["answers"]`` otherwise): the child, which is the student's
    code, then never holds another part's cases in its memory, only each call's own.
    """
    ctypes.CDLL(None).prctl(PR_SET_DUMPABLE, 0, 0, 0, 0)
    to_child = os.pipe()
    to_parent = os.pipe()
    pid = os.fork()
    if pid == 0:
        try:
            _close_all_but({to_child[0], to_parent[1]})
            if job.get("env") is not None:
                os.environ.clear()
                os.environ.update(job["env"])
            child(job, evaluate, Channel(to_child[0], to_parent[1], protocol.MAX_LINE))
        finally:
            os._exit(0)
    os.close(to_child[0])
    os.close(to_parent[1])
    signal.signal(signal.SIGPIPE, signal.SIG_IGN)
    try:
        if answers is not None:
            try:
                job = {**job, "answers": answers()}
            except (OSError, ValueError):
                job = {**job, "answers": {}}
        parent(job, pid, Channel(to_parent[0], to_child[1], protocol.MAX_LINE), out, protocol)
    finally:
        try:
            os.kill(pid, signal.SIGKILL)
        except OSError:
            pass
        os.close(to_parent[0])
        os.close(to_child[1])


def main():
    """Boot (limits, imports), wait for the job, then fork and drive the child."""
    settings = json.loads(sys.argv[1])
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    import kernel_boot  # the boot folder's file next to this one, on sys.path only now

    out = os.fdopen(os.dup(1), "wb")
    kernel_boot.apply_limits(settings["limits"])
    kernel_boot.preimport(settings.get("preimport", []))
    protocol, evaluate = load(settings)
    sys.path.pop(0)
    out.write(b'{"ready": true}\n')
    out.flush()
    job = json.loads(sys.stdin.buffer.readline())
    try:
        run(job, evaluate, protocol, out)
    finally:
        os._exit(0)


if __name__ == "__main__":
    main()
