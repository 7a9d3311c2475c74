"""``autograder grade``: grade every submission of an assignment, in parallel, resumably.

Flow for one submission (worker thread, trusted):

1. read each of the student's notebooks strictly and rebuild the notebook to execute from the
   release's structure (:func:`autograder.notebooks.rebuild`);
2. draw each part's cases with ``coursecheck.scoring.cases_for(part, seed_for(student,
   assignment, part))`` and hand notebook and cases to a pre-booted jail;
3. read back the result lines the kernel wrote, keep those that are well formed, come from
   the part's own test cell and are not repeated, and score them with
   ``coursecheck.scoring.score`` (:mod:`autograder.results`).

The main thread alone writes: the autograded notebooks (test cells carry the release's text
and the trusted feedback) and then, in one transaction, the grades and the journal row.
A rerun skips every submission whose journal row matches the submission's digest, so a run
killed at any moment and started again grades each submission exactly once.
"""

from __future__ import annotations

import concurrent.futures
import datetime as dt
import fcntl
import hashlib
import json
import os
import sys
import threading
import uuid
from dataclasses import dataclass, field
from pathlib import Path

import nbformat
from nbgrader import utils as nbutils

from . import notebooks as nbs
from .course import (
    Course,
    CourseError,
    atomic_write,
    grade_id_of,
    is_solution,
    is_test,
    nb_meta,
    remove_tree,
)
from .gradebook import GradebookWriter, backup
from .results import collect_results, score_part
from .sandbox import SandboxError, SandboxPool, SandboxSettings, Zygote, sandbox_available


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
    status: list = field(default_factory=list)
    failed: str | None = None  # grading itself failed: nothing is recorded, a rerun retries


#: coursecheck and the reference library are called from the worker threads; they import
#: lazily and cache, so calls into them are serialised (they are cheap next to a kernel).
_SCORING = threading.Lock()


def _import_reference():
    """Import coursecheck and every module of the reference library, in this thread.

    Lazy imports of a package with import cycles, racing in several threads, can see a
    half-initialised module; importing everything up front avoids that.
    """
    import importlib
    import pkgutil

    import coursecheck.parts
    import coursecheck.scoring  # noqa: F401

    try:
        import projective_camera
    except ImportError:
        return
    for info in pkgutil.walk_packages(projective_camera.__path__, "projective_camera."):
        importlib.import_module(info.name)


def shim_files() -> dict:
    """Return the kernel's ``coursecheck``: the emit shim as ``__init__.py`` and ``kernel.py``."""
    import coursecheck

    folder = Path(coursecheck.__file__).parent
    return {
        "__init__.py": (folder / "emit_shim.py").read_text(encoding="utf-8"),
        "kernel.py": (folder / "kernel.py").read_text(encoding="utf-8"),
    }


def submission_digest(fingerprint: str, folder: Path, structures) -> str:
    """Digest of a submission's notebooks and of what grading it depends on."""
    digest = hashlib.sha256(fingerprint.encode())
    for structure in structures:
        path = folder / f"{structure.name}.ipynb"
        digest.update(structure.name.encode() + b"\0")
        try:
            digest.update(path.read_bytes() if path.is_file() else b"<missing>")
        except OSError:
            digest.update(b"<unreadable>")
    return digest.hexdigest()


def _read_timestamp(folder: Path):
    path = folder / "timestamp.txt"
    try:
        return nbutils.parse_utc(path.read_text(encoding="utf-8").strip())
    except (OSError, ValueError, TypeError, OverflowError):
        return None


def _why_missing(status: str, events: list) -> str:
    if status == "not-run":
        tail = f" ({events[-1]})" if events else ""
        return f"the test cell did not run{tail}"
    if status == "error":
        return "the test cell raised an error before recording the answer"
    if status.startswith("timeout"):
        return "the test cell ran out of time"
    if status == "died":
        return "the kernel died in the test cell"
    return "the test cell recorded no answer"


class Grader:
    """Grades the submissions of one assignment.

    Parameters
    ----------
    course : Course
    assignment : str
    settings : SandboxSettings, optional

    """

    def __init__(self, course: Course, assignment: str, settings: SandboxSettings | None = None):
        self.course = course
        self.assignment = course.check_assignment(assignment)
        self.structures = course.structure(assignment)
        self.settings = settings or SandboxSettings(shim=shim_files(),
                                                    preimport=["numpy", "sympy"])
        files = course.data_files(assignment)
        import base64

        self.files = {name: base64.b64encode(data).decode() for name, data in files.items()}
        self.fingerprint = course.fingerprint(assignment)
        _import_reference()

    # -- one submission (worker threads) -----------------------------------------------------

    def grade_one(self, pool: SandboxPool, student: str, folder: Path, digest: str):
        """Grade one submission; never raises."""
        from coursecheck.scoring import cases_for
        from coursecheck.seeding import seed_for

        result = SubmissionResult(student=student, digest=digest,
                                  timestamp=_read_timestamp(folder))
        try:
            for structure in self.structures:
                self._grade_notebook(pool, structure, student, folder, result,
                                     seed_for, cases_for)
        except SandboxError as exc:
            result.failed = str(exc)
        except Exception as exc:  # a bug here must not stop the class: report, retry later
            result.failed = f"grader error: {type(exc).__name__}: {exc}"
        return result

    def _grade_notebook(self, pool, structure, student, folder, result, seed_for, cases_for):
        name = structure.name
        path = folder / f"{name}.ipynb"
        student_nb, why = None, None
        if not path.is_file():
            why = f"{name}.ipynb was not submitted"
        else:
            try:
                student_nb = nbs.read_student_notebook(path.read_bytes())
            except nbs.BadNotebook as exc:
                why = f"{name}.ipynb: {exc}"
            except OSError as exc:
                why = f"{name}.ipynb unreadable: {exc.strerror}"
        if why:
            result.status.append(why)
        nb, test_cells, notes = nbs.rebuild(structure, student_nb)
        result.status.extend(f"{name}: {note}" for note in notes)

        seeds, cases, broken = {}, {}, {}
        for part in structure.tests:
            seeds[part] = seed_for(student, self.assignment, part)
            try:
                with _SCORING:
                    cases[part] = cases_for(part, seeds[part])
            except KeyError:
                broken[part] = [f"{part} is not a coursecheck part; it cannot be scored"]
        result.seeds.update(seeds)

        response = None
        if student_nb is not None:
            response = pool.run(nb, cases, sorted(test_cells.values()), self.files)
            nb = nbformat.from_dict(response["notebook"])
            events = response["events"]
            result.status.extend(f"{name}: {event}" for event in events)
            chosen, problems, malformed = collect_results(response["results"], test_cells)
            if malformed:
                result.status.append(f"{name}: {malformed} malformed result line(s) ignored")
        else:
            events, chosen, problems = [], {}, {}
        for part, extra in broken.items():
            problems.setdefault(part, []).extend(extra)

        grades, comments = {}, {}
        release_by_id = {grade_id_of(c): c for c in structure.release.cells if grade_id_of(c)}
        for part, points in structure.tests.items():
            index = test_cells[part]
            status = response["statuses"][index] if response else "not-run"
            missing = why or _why_missing(status, events)
            with _SCORING:
                outcome = score_part(part, points, seeds[part], chosen.get(part),
                                     problems.get(part, ()), missing)
            grades[part] = outcome.score
            result.score += outcome.score
            if problems.get(part):
                result.status.append(f"{part}: 0 ({'; '.join(problems[part])})")
            nb.cells[index] = nbs.feedback_cell(nb.cells[index], outcome.feedback,
                                                release_by_id[part])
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
        result.max_score += structure.max_score
        result.grades[name] = grades
        result.comments[name] = comments
        result.notebooks[name] = nb

    # -- the run (main thread) ---------------------------------------------------------------

    def run(self, jobs: int, force: bool = False, students=None, progress: bool = True,
            sink=None, zygote=None):
        """Grade every submission not already graded; return one row per submission.

        Parameters
        ----------
        jobs : int
            Submissions graded at once.
        force : bool
            Regrade submissions the journal says are done.
        students : iterable of str, optional
            Only these students.
        progress : bool
            Show a tqdm progress bar on stderr.
        sink : callable, optional
            Called with each row as it is recorded.
        zygote : autograder.sandbox.Zygote, optional
            A sandbox zygote started earlier (closed by this run).

        Returns
        -------
        rows : list of dict
            ``student``, ``score``, ``max_score``, ``status`` and ``result`` ("graded",
            "skipped" or "failed").

        """
        problem = sandbox_available()
        if problem:
            raise CourseError(problem)
        if zygote is None:
            # Started first: it imports the executor's modules while we read the course.
            zygote = Zygote()
        try:
            return self._locked_run(jobs, force, students, progress, sink, zygote)
        finally:
            zygote.close()

    def _locked_run(self, jobs, force, students, progress, sink, zygote):
        course = self.course
        course.state.mkdir(parents=True, exist_ok=True)
        lock = open(course.state / "grade.lock", "w")  # noqa: SIM115 - held for the run
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise CourseError("another `autograder grade` is running on this course") from None
        writer = GradebookWriter(course)
        try:
            if not writer.has_assignment(self.assignment):
                raise CourseError(f"{self.assignment} is not in the gradebook: run "
                                  f"`autograder release {self.assignment}` first")
            backup(course.db_path, course.state / "backups")
            return self._run(writer, jobs, force, students, progress, sink, zygote)
        finally:
            writer.close()
            lock.close()

    def _run(self, writer, jobs, force, students, progress, sink, zygote):
        journal = writer.journal(self.assignment)
        wanted = set(students) if students else None
        rows, todo = [], []
        for student, folder in self.course.submissions(self.assignment):
            if wanted is not None and student not in wanted:
                continue
            digest = submission_digest(self.fingerprint, folder, self.structures)
            if not force and journal.get(student, (None,))[0] == digest:
                rows.append({"student": student, "result": "skipped",
                             "status": "already graded (journal)", "score": None,
                             "max_score": None})
                continue
            todo.append((student, folder, digest))
        run_id = dt.datetime.now(dt.UTC).strftime("%Y%m%dT%H%M%SZ-") + uuid.uuid4().hex[:6]
        if not todo:
            return rows
        pool = SandboxPool(self.settings, warm=jobs, total=len(todo) * len(self.structures),
                           zygote=zygote)
        bar = _progress(len(todo), progress)
        try:
            with concurrent.futures.ThreadPoolExecutor(max_workers=jobs) as executor:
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

                try:
                    fill()
                    while pending:
                        done, _ = concurrent.futures.wait(
                            pending, return_when=concurrent.futures.FIRST_COMPLETED)
                        for future in done:
                            pending.discard(future)
                            row = self._record(writer, future.result(), run_id)
                            rows.append(row)
                            if sink:
                                sink(row)
                            bar.update(1)
                        fill()
                except BaseException:
                    # Interrupted: end the running jails now rather than wait for them.
                    for future in pending:
                        future.cancel()
                    pool.close()
                    raise
        finally:
            bar.close()
            pool.close()
        rows.sort(key=lambda r: r["student"])
        return rows

    def _record(self, writer, result: SubmissionResult, run_id: str) -> dict:
        if result.failed:
            return {"student": result.student, "result": "failed", "status": result.failed,
                    "score": None, "max_score": None}
        course = self.course
        target = course.step("autograded", result.student, self.assignment)
        staging = course.state / "tmp" / uuid.uuid4().hex
        staging.mkdir(parents=True)
        for name, nb in result.notebooks.items():
            atomic_write(staging / f"{name}.ipynb", nbformat.writes(nb).encode("utf-8"))
        stamp = course.step("submitted", result.student, self.assignment) / "timestamp.txt"
        if stamp.is_file():
            atomic_write(staging / "timestamp.txt", stamp.read_bytes())
        remove_tree(target)
        target.parent.mkdir(parents=True, exist_ok=True)
        os.replace(staging, target)
        status = "; ".join(dict.fromkeys(result.status)) or "ok"
        writer.record(self.assignment, result.student, result.timestamp, result.grades,
                      result.comments, {
                          "digest": result.digest, "run_id": run_id,
                          "score": result.score, "max_score": result.max_score,
                          "status": status, "seeds": result.seeds,
                      })
        return {"student": result.student, "result": "graded", "status": status,
                "score": result.score, "max_score": result.max_score}


class _NoBar:
    def update(self, n):
        pass

    def close(self):
        pass


def _progress(total, enabled):
    if not enabled:
        return _NoBar()
    from tqdm import tqdm

    return tqdm(total=total, unit="submission", desc="grading", file=sys.stderr,
                dynamic_ncols=True)


def format_table(rows) -> str:
    """Format the run's table: one line per submission with its score or why it failed."""
    width = max([len("student")] + [len(r["student"]) for r in rows])
    lines = [f"{'student':<{width}}  {'score':>13}  result   details", "-" * (width + 40)]
    for row in rows:
        score = ("" if row["score"] is None
                 else f"{row['score']:g} / {row['max_score']:g}")
        details = row["status"]
        if len(details) > 300:
            details = details[:297] + "..."
        lines.append(f"{row['student']:<{width}}  {score:>13}  {row['result']:<7}  {details}")
    return "\n".join(lines)


def rows_json(rows) -> str:
    """Return the rows as JSON (for scripts and tests)."""
    return json.dumps(rows, indent=1)


__all__ = ["Grader", "format_table", "rows_json", "shim_files", "submission_digest"]
