"""The executor's channels: phase 2's pipes to the boot, phase 1's output budget, stamps.

Split from :mod:`autograder.jail.executor.run`, which imports these (in the zygote, once per run):
:class:`Phase2` sends the job to the jail's boot and reads its result lines,
:class:`OutputBudget` and :class:`Client` cap every kind of phase-1 output, and
:func:`stamp` notes when each stage of a job ended (``AUTOGRADER_TIMING_LOG``).
"""

import contextlib
import json
import os
import select
import time

import nbclient
import nbformat

from autograder.jail import image as jail


def _size(obj):
    return len(json.dumps(obj, default=str))


class OutputBudget:
    """Bytes of output kept per cell and per notebook, across kernel restarts."""

    def __init__(self, notebook_limit, cell_limit):
        self.notebook_limit = notebook_limit
        self.cell_limit = cell_limit
        self.used = 0
        self.per_cell = {}
        self.cut_cells = set()

    def take(self, cell_index, size):
        """Whether ``size`` more bytes fit; if so they are counted."""
        cell_used = self.per_cell.get(cell_index, 0)
        if self.used + size > self.notebook_limit or cell_used + size > self.cell_limit:
            return False
        self.used += size
        self.per_cell[cell_index] = cell_used + size
        return True


def _cut_note(outs, cell_index, budget):
    if cell_index in budget.cut_cells:
        return
    budget.cut_cells.add(cell_index)
    outs.append(nbformat.v4.new_output(
        "stream", name="stderr",
        text=f"[autograder: output cut here: over the limit of {budget.cell_limit} bytes per "
             f"cell or {budget.notebook_limit} bytes per notebook]\n"))


class Client(nbclient.NotebookClient):
    """NotebookClient whose every kind of output counts against one budget.

    Only nbclient's public methods (``output``, ``process_message``) and hooks
    (``on_cell_executed``) are used. At a cell's time limit nbclient interrupts the kernel and
    makes up an error reply from ``error_on_timeout``; its ``ename`` is random per client, so
    no exception a cell raises itself can pass for it.
    """

    def __init__(self, *args, budget, **kwargs):
        self.timeout_marker = f"autograder-time-limit-{os.urandom(8).hex()}"
        kwargs["error_on_timeout"] = {"ename": self.timeout_marker, "evalue": "cell timed out",
                                      "traceback": []}
        super().__init__(*args, on_cell_executed=self._note_reply, **kwargs)
        self.budget = budget
        self.timed_out = False
        self._shown = {}  # display_id -> [(cell index, output)] as output() kept them

    def _note_reply(self, cell, cell_index, execute_reply):
        content = (execute_reply or {}).get("content") or {}
        if content.get("ename") == self.timeout_marker:
            self.timed_out = True

    def output(self, outs, msg, display_id, cell_index):
        """Keep an output only while the cell's output budget lasts; past it, one note."""
        if not self.budget.take(cell_index, _size(msg.get("content", {}))):
            _cut_note(outs, cell_index, self.budget)
            return None
        out = super().output(outs, msg, display_id, cell_index)
        if display_id and out is not None:
            self._shown.setdefault(display_id, []).append((cell_index, out))
        return out

    def process_message(self, msg, cell, cell_index):
        """Count what a message with a display id adds to the outputs it updates.

        A display with an id (``display_data``, ``execute_result`` or ``update_display_data``)
        replaces the data of every output already shown with that id, in any cell: the growth
        is counted against each one's cell, and a message that does not fit is dropped whole,
        with the cut note.
        """
        content = msg.get("content") or {}
        transient = content.get("transient")
        display_id = transient.get("display_id") if isinstance(transient, dict) else None
        if display_id and msg.get("msg_type") in (
                "execute_result", "display_data", "update_display_data"):
            new = _size(content.get("data", {})) + _size(content.get("metadata", {}))
            for cell_idx, old in self._shown.get(display_id, []):
                outputs = self.nb["cells"][cell_idx]["outputs"]
                if not any(o is old for o in outputs):
                    continue  # cleared since: nbclient no longer updates it
                grow = new - _size(old.get("data", {})) - _size(old.get("metadata", {}))
                if grow > 0 and not self.budget.take(cell_idx, grow):
                    _cut_note(outputs, cell_idx, self.budget)
                    return None
        return super().process_message(msg, cell, cell_index)


STAMPS = {}


def cpu_by_process():
    """CPU seconds (own, reaped children) of this uid's processes, by command (profiling)."""
    found = {}
    tick = os.sysconf("SC_CLK_TCK")
    for entry in os.listdir("/proc"):
        try:
            if not entry.isdigit() or os.stat(f"/proc/{entry}").st_uid != os.getuid():
                continue
            with open(f"/proc/{entry}/stat", encoding="ascii", errors="replace") as handle:
                name, rest = handle.read().rsplit(")", 1)
            fields = rest.split()
            with open(f"/proc/{entry}/cmdline", "rb") as handle:
                argv = handle.read().split(b"\0")
        except OSError:
            continue
        label = b" ".join(argv[:3]).decode(errors="replace")[-60:] or name
        found[f"{entry} {label}"] = [round((int(fields[11]) + int(fields[12])) / tick, 2),
                                     round((int(fields[13]) + int(fields[14])) / tick, 2)]
    return found


def stamp(name):
    """Note when a stage ended (CLOCK_MONOTONIC, comparable across the machine's processes)."""
    STAMPS[name] = round(time.monotonic(), 4)


class Phase2:
    """Phase 2's channels: the first kernel's stdin (the job) and stdout (result lines)."""

    def __init__(self, settings, process):
        self.settings = settings
        self.proc = process  # with its kernel's connection file (Runner.launch)
        self.sent_job = False
        #: Part -> the event saying its answer was not defined after the notebook ran.
        self.missing = {}
        self.fd = self.proc.stdout.fileno()
        os.set_blocking(self.fd, False)

    def _lines(self, deadline, limit):
        """Yield the harness's lines until EOF or ``deadline``; bounded in total size."""
        total = 0
        pending = bytearray()
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                yield None
                return
            ready, _, _ = select.select([self.fd], [], [], left)
            if not ready:
                continue
            try:
                chunk = os.read(self.fd, 1 << 16)
            except BlockingIOError:
                continue
            if not chunk:
                return
            total += len(chunk)
            if total > limit:
                yield b"__overflow__"
                return
            start = len(pending)
            pending += chunk
            cut = pending.find(b"\n", start)
            while cut >= 0:
                yield bytes(pending[:cut])
                del pending[:cut + 1]
                cut = pending.find(b"\n")

    def wait_ready(self, timeout):
        """Return whether the boot said it is ready within ``timeout`` seconds."""
        for line in self._lines(time.monotonic() + timeout, 1 << 16):
            if line is None:
                return False
            with contextlib.suppress(ValueError):
                if json.loads(line).get("ready"):
                    return True
        return False

    def run(self, job, cells, events):
        """Send the script job; return ``({part: results}, done)`` from the harness's lines.

        What phase 2 says (time limits, refused results...) is appended to ``events``, and
        each part whose answer the notebook did not define to :attr:`missing`.
        """
        results = {}
        request = json.dumps({"cells": cells, "cell_timeout": job["cell_timeout"],
                              "notebook_timeout": job["notebook_timeout"],
                              "env": jail.jail_env({"MPLBACKEND": "Agg"})}).encode()
        try:
            # Two frames: the cells (the boot reads exactly them before it forks the
            # student's child), then the cases, read only after the fork.
            self.sent_job = True
            _write_frame(self.proc.stdin, request)
            _write_frame(self.proc.stdin, json.dumps(job["answers"]).encode())
            self.proc.stdin.flush()
        except OSError:
            events.append("the grader's interpreter was gone before it started")
            return results, False  # the caller unpacks (results, done) on every path
        deadline = time.monotonic() + job["notebook_timeout"] + 10
        done = False
        for line in self._lines(deadline, self.settings["results_limit"]):
            if line is None:
                events.append("time limit reached; the grader's interpreter was "
                              "killed")
                break
            if line == b"__overflow__":
                events.append("results over their size limit; later ones dropped")
                break
            try:
                document = json.loads(line)
            except ValueError:
                events.append("a malformed line from the grader's interpreter")
                continue
            if not isinstance(document, dict):
                continue
            if "part" in document and isinstance(document.get("part"), str):
                if document["part"] in results:
                    events.append(f"{document['part']} answered twice; first kept")
                else:
                    results[document["part"]] = document.get("results")
            elif "event" in document:
                events.append(str(document["event"])[:300])
                if isinstance(document.get("missing"), str):
                    self.missing[document["missing"]] = events[-1]
            elif document.get("stage") == "cells":
                stamp("phase2-cells")
            elif document.get("done"):
                done = True  # the boot process goes on to the kernel: no end of file
                break
        if not done:
            events.append("the grader's interpreter ended before it finished")
            self.hand_over(self.proc, job_sent=True, connection=False)  # killed next
        else:
            self.close()
        return results, done

    def close(self):
        """Hand the boot over to the kernel: no job (if none was sent), then the connection."""
        self.hand_over(self.proc, job_sent=self.sent_job)

    @staticmethod
    def hand_over(process, job_sent=False, connection=True):
        """Send the boot its kernel's connection file, then close the channels.

        An empty job frame goes first if no job was sent (the boot then skips phase 2).

        Sent only when phase 2 is over: the boot reads it after it killed phase 2's last
        process, so phase 2 never holds the kernel's key.
        """
        with contextlib.suppress(OSError):
            if not job_sent:
                _write_frame(process.stdin, b"")
            if connection:
                _write_frame(process.stdin, process.connection)
        for pipe in (process.stdin, process.stdout):
            with contextlib.suppress(OSError):
                pipe.close()


def _write_frame(pipe, data):
    """Write one frame of the boot's channel: the length on a line, then the bytes."""
    pipe.write(b"%d\n" % len(data) + data)
