"""``autograder grade``: grade every submission of an assignment, in parallel, resumably.

Flow for one submission (worker thread, trusted):

1. read each of the student's notebooks strictly and rebuild the notebook to execute from the
   release's structure (:func:`autograder.grading.notebooks.rebuild`);
2. draw each part's cases with the course's checker (``checker.cases(student, assignment,
   part)``) and hand notebook, answer names and cases to a pre-booted jail;
3. phase 1 runs the notebook (feedback, visible tests); phase 2, in a fresh interpreter in a
   fresh jail, runs the notebook's non-test code as a script and calls each part's answer on
   its cases: those results, re-validated with :mod:`autograder.protocol`, are what the
   checker scores (:mod:`autograder.grading.results`), and a part whose test cell did not
   end "ok" in phase 1 gets 0.

Where the jails run is the engine's business (:mod:`autograder.grading.engines`): a pool on
this machine by default, or the workers of a Dask cluster (``--cluster``); the grader only
calls ``pool.run`` and cannot tell them apart.

The main thread alone writes: the autograded notebooks (test cells carry the release's text
and the trusted feedback; every output made inert) and then, in one transaction, the grades
and the journal row. A rerun skips every submission whose journal row matches the
submission's digest, so a run killed at any moment and started again grades each submission
exactly once. A submission that cannot be recorded is recorded as 0 with the reason (so a
rerun does not fail on it forever), and the run goes on.
"""

from __future__ import annotations

import concurrent.futures
import datetime as dt
import hashlib
import json
import math
import os
import signal
import sys
import threading
import uuid
from dataclasses import dataclass, field
from pathlib import Path

import nbformat
from nbgrader import utils as nbutils
from tqdm import tqdm

from autograder import protocol
from autograder.course.checker import (
    BudgetedChecker,
    CheckerError,
    ScoringBudget,
    ScoringOverrun,
    load_checker,
)
from autograder.course.directory import (
    Course,
    CourseError,
    atomic_write,
    grade_id_of,
    is_solution,
    is_test,
    nb_meta,
    remove_tree,
)
from autograder.gradebook.database import is_sqlite
from autograder.gradebook.writer import (
    GradebookWriter,
    SchemaError,
    backup,
    check_schema,
    expected_schema,
    run_lock,
)
from autograder.grading import notebooks as nbs
from autograder.grading.engines import engine_for
from autograder.grading.results import (
    cell_failures,
    cell_label,
    output_cut_cells,
    score_part,
    validated,
    zero_reasons,
)
from autograder.intake.stamps import read_attempt, read_stamp, stamp_bytes, submission_digest
from autograder.jail.pool import (
    Limits,
    SandboxError,
    SandboxPool,
    SandboxSettings,
    Zygote,
    sandbox_available,
)
from autograder.tables import Column, format_rows


@dataclass
class SubmissionResult:
    """What grading one submission produced (held until the main thread records it)."""

    student: str
    digest: str
    timestamp: object = None
    notebooks: dict = field(default_factory=dict)  # name -> autograded notebook
    grades: dict = field(default_factory=dict)
    comments: dict = field(default_factory=dict)
    score: float = 0.0
    max_score: float = 0.0
    seeds: dict = field(default_factory=dict)
    attempt: int = 0
    mistakes: dict = field(default_factory=dict)  # part -> named mistakes
    sources: dict = field(default_factory=dict)  # notebook -> {answer cell: sha256 of source}
    status: list = field(default_factory=list)
    failed: str | None = None  # grading itself failed: nothing is recorded, a rerun retries


class Interrupted(Exception):
    """SIGINT or SIGTERM asked the run to stop."""


class StopSignals:
    """Turn SIGINT and SIGTERM into :class:`Interrupted`, never inside a critical section.

    Recording one submission (files, then one gradebook transaction) is a critical section: a
    signal that arrives during it is held until it ends, so nothing is recorded half done.
    Installed only in the main thread (signal handlers can only be set there).
    """

    def __init__(self):
        self.pending = None
        self.depth = 0
        self.previous = {}

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self.previous[sig] = signal.signal(sig, self._handle)
        return self

    def __exit__(self, *exc):
        for sig, handler in self.previous.items():
            signal.signal(sig, handler)
        return False

    def _handle(self, signum, frame):
        self.pending = signal.Signals(signum).name
        if self.depth == 0:
            raise Interrupted(self.pending)

    def critical(self):
        """Context manager: hold signals until the block ends."""
        return _Critical(self)


class _Critical:
    def __init__(self, stop):
        self.stop = stop

    def __enter__(self):
        self.stop.depth += 1

    def __exit__(self, *exc):
        self.stop.depth -= 1
        if self.stop.depth == 0 and self.stop.pending and exc[0] is None:
            raise Interrupted(self.stop.pending)
        return False


def kernel_files(checker) -> dict:
    """Return the files on a jailed kernel's sys.path: the checker's and the protocol."""
    files = dict(checker.kernel_files())
    files["autograder/__init__.py"] = ""
    files["autograder/protocol.py"] = Path(protocol.__file__).read_text(encoding="utf-8")
    return files


def sandbox_settings(checker, options) -> SandboxSettings:
    """Build the run's :class:`SandboxSettings` from the checker and the options."""
    limits = Limits(cpu_seconds=options.cpu_limit, memory_bytes=options.memory_limit,
                    processes=options.process_limit)
    common = {"cell_timeout": options.cell_timeout,
              "notebook_timeout": options.notebook_timeout,
              "output_limit": options.output_limit, "max_restarts": options.max_restarts,
              "preimport": list(checker.preimport), "limits": limits}
    return SandboxSettings(kernel_files=kernel_files(checker), evaluator=checker.evaluator,
                           forbidden_modules=list(checker.trusted_modules),
                           packages=[*options.jail_packages, *checker.preimport],
                           require_cgroups=not getattr(options, "allow_missing_cgroups", False),
                           **common)


class Grader:
    """Grades the submissions of one assignment.

    Parameters
    ----------
    course : Course
    assignment : str
    options : autograder.config.Autograder, optional
        Limits, timeouts and the checker's import string (default: the course's config).
    checker : object, optional
        The course's checker (default: loaded from ``options.checker``).
    settings : SandboxSettings, optional
        Default: built from the checker and the options.

    """

    def __init__(self, course: Course, assignment: str, options=None, checker=None,
                 settings: SandboxSettings | None = None):
        self.course = course
        self.assignment = course.check_assignment(assignment)
        self.structures = course.structure(assignment)
        self.options = options if options is not None else course.options()
        self.checker = checker if checker is not None else load_checker(self.options.checker)
        try:
            self.parts = dict(self.checker.parts(self.assignment))
        except Exception as exc:
            raise CheckerError(f"the checker cannot list the parts of {assignment}: "
                               f"{type(exc).__name__}: {exc}") from None
        self.settings = settings or sandbox_settings(self.checker, self.options)
        # The worker threads call the checker through this: scoring in a killable worker per
        # part, within the course's budget and under no lock; its other calls serialised.
        self.scorer = BudgetedChecker(self.checker, ScoringBudget(
            self.options.score_timeout, self.options.score_memory))
        self.files = course.data_files(assignment)
        self.fingerprint = course.fingerprint(assignment)
        self._engine = None
        self.in_force = None  # the pool's limits line, recorded with each grade

    # -- one submission (worker threads) -----------------------------------------------------

    def grade_one(self, pool: SandboxPool, student: str, folder: Path, digest: str):
        """Grade one submission; never raises."""
        result = SubmissionResult(student=student, digest=digest)
        try:
            result.timestamp, note = read_stamp(self.course, self.assignment, student, folder)
            result.attempt = read_attempt(self.course, self.assignment, student)
            if note:
                result.status.append(note)
            for structure in self.structures:
                self._grade_notebook(pool, structure, student, folder, result)
        except SandboxError as exc:
            result.failed = protocol.clean_text(exc, 500)
        except Exception as exc:  # a bug here must not stop the class: report, retry later
            result.failed = protocol.clean_text(f"grader error: {type(exc).__name__}: {exc}",
                                                500)
        return result

    def _grade_notebook(self, pool, structure, student, folder, result):
        name = structure.name
        student_nb, why = _read_submitted(folder, name)
        if why:
            result.status.append(why)
        nb, test_cells, notes = nbs.rebuild(
            structure, student_nb, {part: spec.answer for part, spec in self.parts.items()})
        result.status.extend(f"{name}: {note}" for note in notes)
        seeds, cases, answers, broken = self._draw_cases(structure, student, result.attempt)
        result.seeds.update(seeds)
        run = _JailRun()
        if student_nb is not None:
            run = self._run_in_jail(pool, nb, test_cells, answers, result, name)
            nb = run.nb
        problems = {}
        for part, extra in broken.items():
            problems.setdefault(part, []).extend(extra)
        grades = self._score_parts(structure, nb, test_cells, run, why, seeds, cases, answers,
                                   problems, result)
        comments, sources = _other_graded_cells(nb, grades)
        result.max_score += structure.max_score
        result.grades[name] = grades
        result.comments[name] = comments
        result.sources[name] = sources
        result.notebooks[name] = nb

    def _draw_cases(self, structure, student, attempt):
        """Draw each tested part's hidden cases through the checker.

        Parameters
        ----------
        structure : Structure
            The notebook's release structure (its ``tests``: part -> points).
        student : str
            Whose cases.
        attempt : int
            The submission's attempt (a resubmission draws new cases).

        Returns
        -------
        seeds, cases, answers : dict
            By part: the seed drawn, the cases, and what phase 2 calls (``answer``, ``kind``,
            ``cases``).
        broken : dict
            By part the checker does not know: why it cannot be scored.

        """
        seeds, cases, answers, broken = {}, {}, {}, {}
        for part in structure.tests:
            spec = self.parts.get(part)
            if spec is None:
                broken[part] = [f"{part} is not a part the course's checker knows; it cannot "
                                "be scored"]
                continue
            seeds[part], cases[part] = self.scorer.cases(student, self.assignment, part,
                                                         attempt)
            answers[part] = {"answer": spec.answer, "kind": spec.kind,
                             "cases": list(cases[part])}
        return seeds, cases, answers, broken

    def _run_in_jail(self, pool, nb, test_cells, answers, result, name):
        """Run the rebuilt notebook and its answers in a jail; tell what failed.

        Parameters
        ----------
        pool : engine
            Where the jail runs (``pool.run``).
        nb : nbformat.NotebookNode
            The rebuilt notebook.
        test_cells : dict
            Part -> the index of its test cell.
        answers : dict
            What phase 2 calls, by part.
        result : Result
            The submission's result; the jail's events are added to its status.
        name : str
            The notebook's name.

        Returns
        -------
        run : _JailRun
            The statuses, results and events of the run, the notebook with its outputs.

        """
        response = pool.run(nb, sorted(test_cells.values()), answers, self.files)
        raw = response.get("results")
        raw = raw if isinstance(raw, dict) else {}
        statuses = list(response["statuses"])
        events = [protocol.clean_text(e, 500) for e in response.get("events", [])]
        phase2 = [protocol.clean_text(e, 500) for e in _strings(response, "phase2_events")]
        # The parts phase 2 found undefined, with the status line that said so.
        said = response.get("missing") if isinstance(response.get("missing"), dict) else {}
        missing_lines = {part: f"{name}: phase 2: {protocol.clean_text(text, 500)}"
                         for part, text in said.items()
                         if isinstance(part, str) and isinstance(text, str)}
        executed = response.get("notebook") or {}
        failures, notes = self._say_what_failed(nb, executed, statuses, result, name)
        result.status.extend(f"{name}: {event}" for event in events)
        result.status.extend(f"{name}: phase 2: {event}" for event in phase2)
        raw, statuses = self._retry_without_fatal_cells(nb, test_cells, answers, statuses,
                                                        bool(phase2), raw, result, name)
        nb = self._take_outputs(nb, executed, result, name)
        for index, note in notes.items():
            # Shown under the cell's own output (a KeyboardInterrupt is our time limit).
            nb.cells[index].outputs.append(nbformat.v4.new_output(
                "stream", name="stderr", text=f"[autograder: {note}; cells are counted "
                "from the top of the notebook, from 1]\n"))
        return _JailRun(nb=nb, statuses=statuses, raw=raw, events=events, phase2=phase2,
                        missing_lines=missing_lines, failures=failures)

    def _score_parts(self, structure, nb, test_cells, run, why, seeds, cases, answers,
                     problems, result):
        """Score each tested part through the checker and put its feedback in its test cell.

        Parameters
        ----------
        structure : Structure
            The notebook's release structure.
        nb : nbformat.NotebookNode
            The notebook (its test cells are replaced by their feedback cells).
        test_cells : dict
            Part -> the index of its test cell.
        run : _JailRun
            What the jail said (empty if the notebook was not run).
        why : str or None
            Why the notebook could not be read (every part is 0 for it).
        seeds, cases, answers : dict
            By part, as :meth:`_draw_cases` drew them.
        problems : dict
            By part, what already makes it 0.
        result : Result
            The submission's result: score, mistakes and status are added.

        Returns
        -------
        grades : dict
            Part -> its score.

        """
        grades = {}
        statuses, raw, phase2, missing_lines = (run.statuses, run.raw, run.phase2,
                                                run.missing_lines)
        release_by_id = {grade_id_of(c): c for c in structure.release.cells if grade_id_of(c)}
        for part, points in structure.tests.items():
            index = test_cells[part]
            status = statuses[index] if statuses and index < len(statuses) else "not-run"
            results, bad = validated(raw.get(part)) if part in raw else (None, None)
            # Each part on its own: what failed in its answer's cell or its test cell.
            answer = answers.get(part, {}).get("answer")
            missing, why_zero, explained = zero_reasons(
                part, answer, status, run.failures, nb.cells, test_cells,
                run.events + [f"phase 2: {e}" for e in phase2], set(missing_lines))
            if explained and missing_lines.get(part) in result.status:
                # Phase 2's "is not defined" said only half of it, which this now says whole.
                result.status.remove(missing_lines[part])
            missing = why or bad or missing or _no_result(part, phase2)
            scoring = (self.scorer, self.assignment, part, points, cases.get(part, []),
                       results, status, missing)
            try:
                outcome = score_part(*scoring, problems.get(part, ()), seeds.get(part, 0),
                                     why_zero=why_zero)
            except ScoringOverrun as overrun:  # the part is 0, with the reason
                outcome = score_part(*scoring, [*problems.get(part, ()), str(overrun)],
                                     seeds.get(part, 0), why_zero=why_zero)
            grades[part] = outcome.score
            if outcome.mistakes:
                result.mistakes[part] = outcome.mistakes
            result.score += outcome.score
            if outcome.problems:
                result.status.append(f"{part}: 0 ({'; '.join(outcome.problems)})")
            nb.cells[index] = nbs.feedback_cell(nb.cells[index], outcome.feedback,
                                                release_by_id[part])
        return grades

    def _say_what_failed(self, nb, executed, statuses, result, name):
        """Return :func:`~autograder.grading.results.cell_failures` and a note per cell to show.

        Each is said in the run's details and noted under its cell (``notes``: index -> text).
        Cells are named from our rebuilt notebook (trusted metadata), causes read from the
        executed one's outputs. A failed test cell is said in its part's line and feedback
        instead; a cell whose output was cut at the output limit is said too (it costs
        nothing).
        """
        cells = executed.get("cells") if isinstance(executed, dict) else None
        if not isinstance(cells, list) or len(cells) != len(nb.cells):
            cells = [{}] * len(nb.cells)
        merged = [{"cell_type": ours.cell_type, "metadata": ours.metadata, "source": ours.source,
                   "outputs": theirs.get("outputs") if isinstance(theirs, dict) else None}
                  for ours, theirs in zip(nb.cells, cells, strict=True)]
        failures = cell_failures(merged, statuses, self.settings.cell_timeout,
                                 self.settings.limits.memory_bytes)
        notes = {index: failure.text() for index, failure in failures.items()
                 if not is_test(nb.cells[index])}
        for index in output_cut_cells(merged):
            cut = f"output limit reached in {cell_label(nb.cells, index)}; the rest was cut"
            notes[index] = f"{notes[index]}; {cut}" if index in notes else cut
        result.status.extend(f"{name}: {note}" for note in notes.values())
        return failures, notes

    def _retry_without_fatal_cells(self, nb, test_cells, answers, statuses, phase2_said, raw,
                                   result, name):
        """Run the notebook once more without the cells that killed the kernel or timed out.

        Phase 2 runs the whole notebook as one script before calling any part, so code that
        ends the interpreter (``os._exit``, a cell that ignores its time limit) costs every
        part, also those whose test cell passed in phase 1, where the kernel was restarted
        past that cell (as stock nbgrader goes on after a dead kernel). And phase 1 stops where
        the notebook's time or its restarts run out: the test cells after that did not run,
        through no fault of theirs. At most one more run per notebook, with the cells that died
        or timed out in phase 1 left empty, for the parts whose test cell ended "ok" and got no
        results, and for those whose test cell did not run: these take their test cell's status
        from this run (their visible tests decide, as for every part), and its results if the
        first run had none. A part whose answer needs a left-out cell fails there, as it should.

        Returns
        -------
        raw : dict
            The results, by part.
        statuses : list of str
            Phase 1's statuses, those of the re-run test cells replaced.

        """
        fatal = [i for i, status in enumerate(statuses)
                 if status in ("died", "timeout", "timeout-killed")]
        not_run = {part for part, index in test_cells.items()
                   if index < len(statuses) and statuses[index] == "not-run"}
        if not fatal or not (not_run or phase2_said):
            return raw, statuses
        wanted = {part: spec for part, spec in answers.items()
                  if part in not_run or (part not in raw and test_cells[part] < len(statuses)
                                         and statuses[test_cells[part]] == "ok")}
        if not wanted:
            return raw, statuses
        again_nb = nbformat.from_dict(json.loads(json.dumps(nb)))
        for index in fatal:
            again_nb.cells[index].source = ""
        pool = self._engine.one_off()
        try:
            again = pool.run(again_nb, sorted(test_cells.values()), wanted, self.files)
        finally:
            pool.close()
        found = again.get("results") if isinstance(again.get("results"), dict) else {}
        raw = dict(raw)
        raw.update({part: found[part] for part in wanted if part in found and part not in raw})
        again_statuses = again.get("statuses") if isinstance(again.get("statuses"), list) else []
        statuses = list(statuses)
        for part in not_run & set(wanted):
            index = test_cells[part]
            statuses[index] = (again_statuses[index] if index < len(again_statuses)
                               and isinstance(again_statuses[index], str) else "not-run")
        cells = ", ".join(str(i + 1) for i in fatal)
        result.status.append(f"{name}: run again without cell(s) {cells} (the kernel died or "
                             f"timed out there) for {', '.join(wanted)}")
        return raw, statuses

    def _take_outputs(self, nb, executed, result, name):
        """Copy the executed notebook's outputs into our own rebuilt cells, made inert.

        The executed notebook came back from a jail: only its code cells' outputs and
        execution counts are read, cell by cell, and sanitized; everything else (sources,
        metadata, markdown) stays ours.
        """
        cells = executed.get("cells") if isinstance(executed, dict) else None
        if not isinstance(cells, list) or len(cells) != len(nb.cells):
            result.status.append(f"{name}: the executed notebook did not come back whole; "
                                 "outputs not shown")
            return nb
        notes = []
        for cell, done in zip(nb.cells, cells, strict=True):
            if cell.cell_type != "code" or not isinstance(done, dict):
                continue
            cell.outputs, cut = nbs.clean_outputs(done.get("outputs"))
            notes.extend(cut)
            count = done.get("execution_count")
            cell.execution_count = count if type(count) is int and 0 <= count < 10**9 else None
        for note in dict.fromkeys(notes):
            result.status.append(f"{name}: {note}")
        return nb

    # -- the run (main thread) ---------------------------------------------------------------

    def run(self, jobs: int | None = None, force: bool = False, students=None,
            progress: bool = True, sink=None, zygote=None, pool_factory=None, engine=None):
        """Grade every submission not already graded; return one row per submission.

        Parameters
        ----------
        jobs : int, optional
            Submissions graded at once (default: the options' ``jobs``, else one per core).
        force : bool
            Regrade submissions the journal says are done.
        students : iterable of str, optional
            Only these students.
        progress : bool
            Show a tqdm progress bar on stderr.
        sink : callable, optional
            Called with each row as it is recorded.
        zygote : autograder.jail.pool.Zygote, optional
            A sandbox zygote started earlier (closed by this run).
        pool_factory : callable, optional
            ``pool_factory(settings, warm, total)`` instead of a real :class:`SandboxPool`
            (tests of the trusted side give a fake one; no jail is started then).
        engine : optional
            Where the jails run (:mod:`autograder.grading.engines`); default: the Dask
            cluster of the
            options' ``cluster`` if one is named, else a local pool of ``jobs`` jails.

        Returns
        -------
        rows : list of dict
            ``student``, ``score``, ``max_score``, ``status`` and ``result`` ("graded",
            "skipped" or "failed").

        Raises
        ------
        CourseError
            The course, the gradebook (its schema) or the sandbox is not fit to grade.
        Interrupted
            SIGINT or SIGTERM: every jail is killed, nothing is recorded half done.

        """
        jobs = jobs or self.options.jobs or len(os.sched_getaffinity(0))
        url = self.course.db_url
        # Every check that needs nothing but this machine comes before the cluster is asked.
        expected = expected_schema() if is_sqlite(url) else None
        try:
            check_schema(url, expected, "before the run")
        except SchemaError as exc:
            raise CourseError(str(exc)) from None
        local = engine is None and pool_factory is None and not self.options.cluster
        if local:
            problem = sandbox_available()
            if problem:
                raise CourseError(problem)
            if zygote is None:
                zygote = Zygote()  # started first: it imports its modules while we read
        try:
            if engine is None:
                engine = engine_for(self.options, self.settings, jobs, zygote, pool_factory)
                zygote = None  # the engine's now
            self._engine = engine
            with StopSignals() as stop, run_lock(self.course, self.assignment):
                return self._locked_run(engine, force, students, progress, sink, stop,
                                        expected)
        finally:
            if zygote is not None:
                zygote.close()  # the pool closes it too; closing twice is harmless
            if engine is not None:
                engine.close()

    def _locked_run(self, engine, force, students, progress, sink, stop, expected):
        course = self.course
        url = course.db_url
        writer = GradebookWriter(course)
        try:
            if not writer.has_assignment(self.assignment):
                raise CourseError(f"{self.assignment} is not in the gradebook: run "
                                  f"`autograder release {self.assignment}` first")
            backup(url if not is_sqlite(url) else course.db_path, course.state / "backups")
            rows = self._run(writer, engine, force, students, progress, sink, stop)
        finally:
            writer.close()
        try:
            check_schema(url, expected, "after the run")
        except SchemaError as exc:
            raise CourseError(str(exc)) from None
        return rows

    def _run(self, writer, engine, force, students, progress, sink, stop):
        journal = writer.journal(self.assignment)
        wanted = set(students) if students else None
        rows, todo = [], []
        for student, folder in self.course.submissions(self.assignment):
            if wanted is not None and student not in wanted:
                continue
            digest = submission_digest(self.fingerprint, folder, self.structures,
                                       stamp_bytes(self.course, self.assignment, student))
            if not force and journal.get(student, (None,))[0] == digest:
                rows.append({"student": student, "result": "skipped",
                             "status": "already graded (journal)", "score": None,
                             "max_score": None})
                continue
            todo.append((student, folder, digest))
        run_id = dt.datetime.now(dt.UTC).strftime("%Y%m%dT%H%M%SZ-") + uuid.uuid4().hex[:6]
        if not todo:
            return rows
        jobs = engine.jobs
        pool = engine.open(len(todo) * len(self.structures))
        self.in_force = getattr(pool, "in_force", None)
        executor = concurrent.futures.ThreadPoolExecutor(max_workers=jobs)
        bar = tqdm(total=len(todo), unit="submission", desc="grading", file=sys.stderr,
                   dynamic_ncols=True, disable=not progress)
        try:
            self_test = getattr(pool, "self_test", None)
            if self_test is not None:
                # Proves, in a real jail, that the trusted modules cannot be imported and the
                # checkout is not visible; a jail that fails it grades nobody.
                try:
                    self_test()
                except SandboxError as exc:
                    raise CourseError(f"the sandbox failed its self-test, nothing graded: "
                                      f"{exc}") from None
            queue_ = iter(todo)
            pending = set()

            def fill():
                # A bounded window keeps memory flat however large the class is.
                while len(pending) < 2 * jobs:
                    try:
                        student, folder, digest = next(queue_)
                    except StopIteration:
                        return
                    pending.add(executor.submit(self.grade_one, pool, student, folder,
                                                digest))

            fill()
            while pending:
                done, _ = concurrent.futures.wait(
                    pending, timeout=0.5, return_when=concurrent.futures.FIRST_COMPLETED)
                for future in done:
                    pending.discard(future)
                    with stop.critical():
                        row = self._record(writer, future.result(), run_id)
                    rows.append(row)
                    if sink:
                        sink(row)
                    bar.update(1)
                fill()
        except BaseException:
            # Interrupted (or a bug): end the running jails now rather than wait for them;
            # what was not recorded is graded by the next run.
            executor.shutdown(wait=False, cancel_futures=True)
            pool.close()
            self.scorer.stop()  # the threads waiting on a verdict return at once
            raise
        finally:
            bar.close()
            pool.close()
            executor.shutdown(wait=True)
        rows.sort(key=lambda r: r["student"])
        return rows

    def _record(self, writer, result: SubmissionResult, run_id: str) -> dict:
        """Record one graded submission; never raises for what is in the submission.

        Everything recorded has been made safe (strings, numbers). If recording still fails,
        the submission is recorded as 0 with the reason (the same input would fail the same
        way on every run, so retrying it forever helps nobody); if even that fails it is
        reported as failed and the run goes on.
        """
        if result.failed:
            if not self._failed_before(result):
                return {"student": result.student, "result": "failed",
                        "status": result.failed, "score": None, "max_score": None}
            # The same submission failed the same way in an earlier run: it is its content,
            # not a passing problem; record 0 with the reason instead of failing forever.
            zero = self._zero(result, f"grading failed twice ({result.failed}); recorded as 0 "
                                      "(`grade --force --student ID` retries)")
            reason = result.failed
        else:
            try:
                return self._write(writer, result, run_id)
            except (CourseError, Interrupted):
                raise
            except Exception as exc:  # noqa: BLE001 - whatever the content broke, go on
                reason = protocol.clean_text(f"{type(exc).__name__}: {exc}", 300)
            zero = self._zero(result, f"could not be recorded ({reason}); recorded as 0")
        try:
            return self._write(writer, zero, run_id)
        except (CourseError, Interrupted):
            raise
        except Exception as exc:  # noqa: BLE001
            return {"student": result.student, "result": "failed",
                    "status": protocol.clean_text(
                        f"could not be recorded: {reason}; then {type(exc).__name__}: {exc}",
                        500),
                    "score": None, "max_score": None}

    def _failed_before(self, result: SubmissionResult) -> bool:
        """Note this failure; tell whether the same submission failed the same way before."""
        path = self.course.state / "failures" / f"{self.assignment}.json"
        try:
            seen = json.loads(path.read_text(encoding="utf-8"))
            seen = seen if isinstance(seen, dict) else {}
        except (OSError, ValueError):
            seen = {}
        key = f"{result.student}:{result.digest}"
        before = seen.get(key) == result.failed
        seen[key] = result.failed
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write(path, json.dumps(seen, indent=0).encode("utf-8"))
        return before

    def _zero(self, result: SubmissionResult, status: str) -> SubmissionResult:
        """Return the submission as 0 on every autograded part (written answers left manual)."""
        grades, comments = {}, {}
        for structure in self.structures:
            grades[structure.name], comments[structure.name] = {}, {}
            for cell in structure.release.cells:
                gid = grade_id_of(cell)
                meta = nb_meta(cell)
                if gid is None:
                    continue
                if is_test(cell):
                    grades[structure.name][gid] = 0.0
                elif meta.get("grade") or meta.get("task"):
                    grades[structure.name][gid] = None
                if is_solution(cell) or meta.get("task"):
                    comments[structure.name][gid] = None
        return SubmissionResult(
            student=result.student, digest=result.digest, timestamp=result.timestamp,
            notebooks={}, max_score=sum(st.max_score for st in self.structures),
            seeds=result.seeds, attempt=result.attempt, grades=grades, comments=comments,
            status=[status])

    def _write(self, writer, result: SubmissionResult, run_id: str) -> dict:
        course = self.course
        grades = {nb: {protocol.clean_text(gid): _number(v) for gid, v in g.items()}
                  for nb, g in result.grades.items()}
        comments = {nb: {protocol.clean_text(gid): (None if v is None
                                                    else protocol.clean_text(v, 10_000))
                         for gid, v in c.items()}
                    for nb, c in result.comments.items()}
        score = sum(v for g in grades.values() for v in g.values() if v is not None)
        status = protocol.clean_text("; ".join(dict.fromkeys(result.status)) or "ok", 20_000)
        seeds = {protocol.clean_text(k): int(v) for k, v in result.seeds.items()
                 if type(v) is int and 0 <= v < 2**64}
        max_score = _number(result.max_score) or 0.0
        target = course.step("autograded", result.student, self.assignment)
        staging = course.state / "tmp" / uuid.uuid4().hex
        staging.mkdir(parents=True)
        try:
            for name, nb in result.notebooks.items():
                data = nbformat.writes(nbformat.from_dict(nbs.clean_strings(nb)))
                atomic_write(staging / f"{name}.ipynb", data.encode("utf-8"))
            if result.timestamp is not None:
                atomic_write(staging / "timestamp.txt",
                             f"{result.timestamp.isoformat(' ')}\n".encode())
            writer.record(self.assignment, result.student, result.timestamp, grades, comments,
                          {"digest": result.digest, "run_id": run_id, "score": score,
                           "max_score": max_score, "seeds": seeds,
                           "status": f"{status}; {self.in_force}" if self.in_force else status,
                           "attempt": result.attempt, "mistakes": result.mistakes},
                          sources={nb: {protocol.clean_text(gid): digest
                                        for gid, digest in hashes.items()}
                                   for nb, hashes in result.sources.items()})
        except BaseException:
            remove_tree(staging)
            raise
        # The gradebook is committed: put the autograded notebooks in place (a crash right
        # here leaves the previous ones, which the next --force regrade replaces).
        if result.notebooks:
            remove_tree(target)
            target.parent.mkdir(parents=True, exist_ok=True)
            os.replace(staging, target)
        else:
            remove_tree(staging)
        return {"student": result.student, "result": "graded", "status": status,
                "score": score, "max_score": max_score, "attempt": result.attempt}


def _no_result(part: str, phase2_events) -> str:
    """Say why phase 2 sent no results for a part (from what phase 2 said, if anything)."""
    if phase2_events:
        return ("the kernel died or stopped in phase 2 before the grader's call of the "
                f"answer returned ({phase2_events[-1]})")
    return "the grader's call of the answer returned nothing (is the answer defined?)"


def _strings(response: dict, key: str) -> list:
    """Return the strings of a list in a jail's response (anything else is dropped)."""
    value = response.get(key)
    return [v for v in value if isinstance(v, str)] if isinstance(value, list) else []


def _number(value):
    """Return a grade as a finite float (range-checked before conversion), or None."""
    if value is None:
        return None
    if type(value) is int and abs(value) > 2**53:
        raise ValueError("a grade is out of range")
    number = float(value)
    if not math.isfinite(number) or abs(number) > 1e9:
        raise ValueError(f"a grade is not a finite number ({number})")
    return number


@dataclass
class _JailRun:
    """What a jail's run of one notebook said; empty when the notebook was not run."""

    nb: object = None
    statuses: list | None = None
    raw: dict = field(default_factory=dict)
    events: list = field(default_factory=list)
    phase2: list = field(default_factory=list)
    missing_lines: dict = field(default_factory=dict)
    failures: dict = field(default_factory=dict)


def _read_submitted(folder: Path, name: str):
    """Read a student's notebook strictly.

    Parameters
    ----------
    folder : Path
        The submission's folder.
    name : str
        The notebook's name (without ``.ipynb``).

    Returns
    -------
    student_nb : nbformat.NotebookNode or None
        The notebook, None if it is missing or unreadable.
    why : str or None
        Why it is None.

    """
    path = folder / f"{name}.ipynb"
    if not path.is_file():
        return None, f"{name}.ipynb was not submitted"
    try:
        return nbs.read_student_notebook(path.read_bytes()), None
    except nbs.BadNotebook as exc:
        return None, f"{name}.ipynb: {exc}"
    except OSError as exc:
        return None, f"{name}.ipynb unreadable: {exc.strerror}"


def _other_graded_cells(nb, grades: dict):
    """Grade the notebook's graded cells that are not test cells, as nbgrader does.

    Parameters
    ----------
    nb : nbformat.NotebookNode
        The graded notebook.
    grades : dict
        Grade id -> score; the manually graded and task cells are added (None: to grade).

    Returns
    -------
    comments : dict
        Grade id -> "No response." for an answer left as released, else None.
    sources : dict
        Grade id -> SHA-256 of an answer cell's text.

    """
    comments, sources = {}, {}
    for cell in nb.cells:
        gid = grade_id_of(cell)
        if gid is None or is_test(cell):
            continue
        meta = nb_meta(cell)
        if meta.get("grade") or meta.get("task"):
            grades[gid] = (nbutils.determine_grade(cell)[0]
                           if meta.get("grade") and is_solution(cell) else None)
        if is_solution(cell) or meta.get("task"):
            same = meta.get("checksum") == nbutils.compute_checksum(cell)
            comments[gid] = "No response." if same and not meta.get("task") else None
        if is_solution(cell):
            # A person's grade and comment stay with this text (gradebook.record).
            sources[gid] = hashlib.sha256(cell.source.encode("utf-8")).hexdigest()
    return comments, sources


def format_table(rows, verbose: bool = False) -> str:
    """Format the run's table: one line per submission with its score or why it failed.

    Details longer than 300 characters are cut unless ``verbose``.
    """
    columns = [Column("student"), Column("score", ">", width=13), Column("result", width=7),
               Column("details", limit=None if verbose else 300,
                      more="... (--verbose for all)")]
    return format_rows(columns, [
        (row["student"],
         "" if row["score"] is None else f"{row['score']:g} / {row['max_score']:g}",
         row["result"], row["status"]) for row in rows], rule=40)


def rows_json(rows) -> str:
    """Return the rows as JSON (for scripts and tests)."""
    return json.dumps(rows, indent=1)


__all__ = ["Grader", "Interrupted", "format_table", "rows_json", "submission_digest"]
