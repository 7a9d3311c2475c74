"""Writing grades into nbgrader's gradebook, one submission per transaction, with a journal.

Grades go where nbgrader's own ``SaveAutoGrades`` puts them (``Grade.auto_score`` and
``needs_manual_grade`` per grade cell, ``Comment.auto_comment`` per answer cell), so
formgrader, ``nbgrader export`` and ``nbgrader generate_feedback`` read them as usual.
The journal is a table ``autograder_journal`` in the same database (a SQLite file or
PostgreSQL, see :mod:`autograder.gradebook.database`), written in the same transaction as the
grades: a
submission is either graded and journaled, or neither.
"""

from __future__ import annotations

import datetime as dt
import fcntl
import json
import sqlite3
import tempfile
from pathlib import Path

from nbgrader import api
from sqlalchemy import create_engine, text
from sqlalchemy import exc as sa_exc

from autograder.course.directory import CourseError
from autograder.gradebook import database
from autograder.gradebook.database import ANSWERS_DDL, ATTEMPTS_DDL, JOURNAL_DDL, own_ddl

#: The PostgreSQL advisory lock that serialises creating the autograder's tables (any fixed
#: signed 64-bit number, made from the bytes of "autograd").
DDL_LOCK_KEY = int.from_bytes(b"autograd", "big") - 2**63


#: As nbgrader.api.Gradebook creates it in a new gradebook.
_ALEMBIC_DDL = "CREATE TABLE alembic_version (version_num VARCHAR(32) NOT NULL)"

# SQLite's own bookkeeping, which nbgrader does not create but SQLite may (ANALYZE).
_INTERNAL = ("sqlite_sequence", "sqlite_stat1", "sqlite_stat2", "sqlite_stat3",
             "sqlite_stat4")


class SchemaError(Exception):
    """The gradebook holds objects nbgrader and the autograder do not create."""


def _schema(con) -> dict:
    rows = con.execute("SELECT type, name, tbl_name, sql FROM sqlite_master").fetchall()
    return {(kind, name): (table, " ".join((sql or "").split()).rstrip(";"))
            for kind, name, table, sql in rows if name not in _INTERNAL}


def expected_schema() -> dict:
    """Return the schema of a gradebook as nbgrader creates it, plus the journal.

    Built at run time, with the installed nbgrader, in a fresh temporary gradebook, so it
    follows whatever version of nbgrader is installed.
    """
    with tempfile.TemporaryDirectory(prefix="autograder-schema-") as tmp:
        path = Path(tmp) / "gradebook.db"
        # What api.Gradebook.__init__ does to a new database, without the `alembic heads`
        # subprocess it runs only to fill in the version number (2.5 s; the number is not
        # part of the schema).
        engine = create_engine(f"sqlite:///{path}", future=True)
        try:
            api.Base.metadata.create_all(bind=engine)
            with engine.begin() as con:
                con.execute(text(_ALEMBIC_DDL))
                con.execute(text(JOURNAL_DDL))
                con.execute(text(ATTEMPTS_DDL))
                con.execute(text(ANSWERS_DDL))
        finally:
            engine.dispose()
        con = sqlite3.connect(path)
        try:
            return _schema(con)
        finally:
            con.close()


def check_schema(target, expected: dict | None = None, when: str = "before the run"):
    """Refuse a gradebook whose schema or alembic revision is not nbgrader's own.

    SQLite: compares ``sqlite_master`` (tables, indexes, triggers, views, and each one's SQL)
    with a gradebook freshly created by nbgrader. PostgreSQL: compares the catalogs (tables,
    columns, constraints, indexes, triggers, rules, policies, views, enum types, functions)
    with a schema nbgrader creates inside a rolled-back transaction
    (:func:`autograder.gradebook.database.server_schema_problems`). A trigger, view or table nobody
    expects could change grades behind the grader's back (zero another student's scores on
    every update), so any difference stops the command before it writes anything; so does an
    alembic revision other than the installed nbgrader's.

    Parameters
    ----------
    target : Path or str
        The course's SQLite file, or the gradebook's URL (opened read-only, or in a
        transaction that is rolled back).
    expected : dict, optional
        For SQLite: from :func:`expected_schema` (built if not given).
    when : str
        Said in the message ("before the run", "after the run").

    Raises
    ------
    SchemaError
        Naming every unknown or changed object, or the revision.
    autograder.course.directory.CourseError
        A URL that is not usable or a server that does not answer.

    """
    url = target if isinstance(target, str) else f"sqlite:///{target}"
    database.check_url(url)
    if database.is_sqlite(url):
        db_path = database.sqlite_path(url)
        if not db_path.exists():
            return
        expected = expected if expected is not None else expected_schema()
        con = sqlite3.connect(f"file:{db_path}?mode=ro", uri=True)
        try:
            found = _schema(con)
        finally:
            con.close()
        problems = database.schema_differences(found, expected)
        where, inspect_it = db_path, f"`sqlite3 {db_path} .schema`"
        restore = "restore a copy from .autograder/backups/"
    else:
        engine = database.connect(url)
        try:
            problems = database.server_schema_problems(engine, own_ddl("postgresql"))
        finally:
            engine.dispose()
        where, inspect_it = database.describe(url), "`psql URL -c '\\d'`"
        restore = "`autograder db copy` a backup from .autograder/backups/ with --replace"
    engine = database.engine_for(url)
    try:
        with engine.connect() as con:
            revision = database.revision_problem(con)
    finally:
        engine.dispose()
    if revision:
        problems.append(revision)
    if problems:
        raise SchemaError(
            f"the gradebook {where} is not as nbgrader creates it ({when}): "
            + "; ".join(problems) + f". Nothing was graded or written. Inspect it with "
            f"{inspect_it}, drop what you did not create (or {restore}) and run again.")


def backup(db, backup_dir: Path, keep: int = 10) -> Path | None:
    """Copy the gradebook into ``backup_dir``; keep the newest ``keep`` copies.

    Parameters
    ----------
    db : Path or str
        A SQLite file (copied with SQLite's online backup API) or a gradebook URL; a server
        gradebook is copied into a SQLite file by
        :func:`autograder.gradebook.database.copy_gradebook`
        (``autograder db copy BACKUP URL --replace`` puts it back).
    backup_dir : Path
        Where the copies go (``gradebook-<UTC time>.db``).
    keep : int
        How many copies to keep.

    Returns
    -------
    Path or None
        The copy (None when a SQLite gradebook does not exist yet).

    """
    url = db if isinstance(db, str) else f"sqlite:///{db}"
    backup_dir.mkdir(parents=True, exist_ok=True)
    stamp = dt.datetime.now(dt.UTC).strftime("%Y%m%dT%H%M%S%fZ")
    target = backup_dir / f"gradebook-{stamp}.db"
    if not database.is_sqlite(url):
        database.copy_gradebook(url, f"sqlite:///{target}", own_ddl=own_ddl)
        _forget_old(backup_dir, keep)
        return target
    db_path = database.sqlite_path(url)
    if not db_path.exists():
        return None
    source = sqlite3.connect(db_path)
    try:
        dest = sqlite3.connect(target)
        try:
            source.backup(dest)
        finally:
            dest.close()
    finally:
        source.close()
    _forget_old(backup_dir, keep)
    return target


def _forget_old(backup_dir: Path, keep: int):
    for old in sorted(backup_dir.glob("gradebook-*.db"))[:-keep]:
        old.unlink()


def integrity_ok(db_path: Path) -> bool:
    """Whether ``PRAGMA integrity_check`` passes."""
    con = sqlite3.connect(db_path)
    try:
        return con.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    finally:
        con.close()


def run_lock(course, assignment: str):
    """Return the lock a grading run holds: the course's (SQLite) or a shared one (a server).

    A SQLite gradebook has one writer at a time, so ``grade`` and ``collect`` exclude each
    other course-wide, as they always did. A server gradebook takes concurrent writers: runs
    on different assignments share the course lock (``collect``, which takes it exclusively,
    waits for all of them) and each holds its assignment's own.
    """
    if database.is_sqlite(course.db_url):
        return course.lock("grade")
    return _SharedLock(course, assignment)


class _SharedLock:
    """Shared hold of the course lock plus an exclusive one on the assignment (a server DB)."""

    def __init__(self, course, assignment):
        self.paths = (course.state / "grade.lock",
                      course.state / "locks" / f"grade-{assignment}.lock")
        self.assignment, self.handles = assignment, []

    def __enter__(self):
        for path, mode in zip(self.paths, (fcntl.LOCK_SH, fcntl.LOCK_EX), strict=True):
            path.parent.mkdir(parents=True, exist_ok=True)
            handle = open(path, "a+")  # noqa: SIM115 - held until __exit__
            try:
                fcntl.flock(handle, mode | fcntl.LOCK_NB)
            except BlockingIOError:
                handle.close()
                self.__exit__()
                what = ("`autograder collect`" if mode == fcntl.LOCK_SH
                        else f"another `autograder grade {self.assignment}`")
                raise CourseError(f"cannot grade: {what} is running on this course") from None
            self.handles.append(handle)
        return self

    def __exit__(self, *exc):
        for handle in self.handles:
            handle.close()
        self.handles = []
        return False


def course_id_of(course) -> str:
    """Return the course id of ``course`` (from its nbgrader_config.py)."""
    return course.course_id


def latest_attempts(db, assignment: str) -> dict:
    """Student -> (attempt, mistakes) of the attempt in the journal (the one graded last)."""
    try:
        rows = db.execute(text(
            "SELECT a.student, a.attempt, a.mistakes FROM autograder_attempts a JOIN "
            "autograder_journal j ON a.assignment = j.assignment AND a.student = j.student "
            "AND a.digest = j.digest WHERE a.assignment = :a"), {"a": assignment}).fetchall()
    except Exception:  # noqa: BLE001 - a gradebook graded before attempts existed
        db.rollback()
        return {}
    db.commit()
    found = {}
    for student, attempt, mistakes in rows:
        try:
            named = json.loads(mistakes)
        except ValueError:
            named = {}
        if student not in found or attempt > found[student][0]:
            found[student] = (attempt, named if isinstance(named, dict) else {})
    return found


def _upsert(keys, columns) -> str:
    """``ON CONFLICT`` clause replacing a row (SQLite 3.24+ and PostgreSQL read it alike)."""
    return (f" ON CONFLICT ({', '.join(keys)}) DO UPDATE SET "
            + ", ".join(f"{c} = excluded.{c}" for c in columns))


class GradebookWriter:
    """The parent process's only handle on the gradebook during a run.

    Parameters
    ----------
    course : autograder.course.directory.Course

    """

    def __init__(self, course):
        self.course = course
        self.gb = api.Gradebook(course.db_url, course_id=course_id_of(course))
        with self.gb.engine.begin() as con:
            if con.dialect.name == "postgresql":
                # Two runs that start at once (different assignments may) would both create
                # the tables: PostgreSQL's CREATE TABLE IF NOT EXISTS is not safe against a
                # concurrent one (a unique violation in pg_type). One at a time, until commit.
                con.execute(text("SELECT pg_advisory_xact_lock(:key)"), {"key": DDL_LOCK_KEY})
            for ddl in own_ddl(con.dialect.name):
                con.execute(text(ddl))

    def close(self):
        """Release the database."""
        self.gb.close()

    def has_assignment(self, assignment: str) -> bool:
        """Whether generate_assignment has put ``assignment`` into the gradebook."""
        try:
            self.gb.find_assignment(assignment)
        except api.MissingEntry:
            return False
        return True

    def latest_attempts(self, assignment: str) -> dict:
        """Student -> (attempt, {part: [mistake names]}) of each student's graded attempt."""
        return latest_attempts(self.gb.db, assignment)

    def journal(self, assignment: str) -> dict:
        """Student -> (digest, run_id) of the submissions already graded."""
        rows = self.gb.db.execute(
            text("SELECT student, digest, run_id FROM autograder_journal WHERE assignment = :a"),
            {"a": assignment},
        ).fetchall()
        self.gb.db.commit()
        return {student: (digest, run_id) for student, digest, run_id in rows}

    def ensure_student(self, student: str):
        """Create the student if the gradebook does not know them yet (commits)."""
        self.gb.update_or_create_student(student)

    @staticmethod
    def _new_submission(db, assignment_row, student_row):
        """Mirror Gradebook.add_submission, without its intermediate commit.

        Each new object is added to the session as it is made, before it is linked to an
        object already in the session: SQLAlchemy 2 no longer cascades an object into the
        session along a backref, and warns (``SAWarning: Object of type
        <SubmittedAssignment> not in session``) when an autoflush, set off by loading the
        notebooks' cells, meets one that is not there yet.
        """
        notebooks = [(nb, list(nb.grade_cells), list(nb.solution_cells), list(nb.task_cells))
                     for nb in assignment_row.notebooks]
        with db.no_autoflush:
            submission = api.SubmittedAssignment()
            db.add(submission)
            submission.assignment = assignment_row
            submission.student = student_row
            for notebook, grade_cells, solution_cells, task_cells in notebooks:
                nb = api.SubmittedNotebook()
                db.add(nb)
                nb.notebook = notebook
                nb.assignment = submission
                for cell in grade_cells:
                    db.add(api.Grade(cell_id=cell.id, notebook=nb))
                for cell in solution_cells:
                    db.add(api.Comment(cell_id=cell.id, notebook=nb))
                for cell in task_cells:
                    db.add(api.Comment(cell_id=cell.id, notebook=nb))
                    db.add(api.Grade(cell_id=cell.id, notebook=nb))
        db.flush()
        return submission

    def record(self, assignment, student, timestamp, grades, comments, journal,
               sources=None):
        """Store one graded submission and its journal row in one transaction.

        On PostgreSQL other writers work at the same time (formgrader, a run on another
        assignment): a transaction that loses a race (both create the same new student, a
        deadlock, SQLite's busy file) is rolled back and done again, at most three times.

        Parameters
        ----------
        assignment : str
            The assignment id.
        student : str
            The student id (created if the gradebook does not know them).
        timestamp : datetime.datetime or None
            The submission time (nbgrader's ``timestamp.txt``).
        grades : dict
            Notebook name -> {grade_id: auto_score or None (manual)}.
        comments : dict
            Notebook name -> {grade_id: auto_comment or None}.
        journal : dict
            ``digest``, ``run_id``, ``score``, ``max_score``, ``status``, ``seeds``;
            ``attempt`` and ``mistakes`` go, with the score, into ``autograder_attempts``.
        sources : dict, optional
            Notebook name -> {answer cell's grade_id: SHA-256 of its source}. A person's
            score and comment on an answer whose hash is the one recorded last time stay, and
            the answer is not flagged for manual grading again; on an answer whose text
            changed they are set aside (kept in ``autograder_answers.superseded``) and the
            answer waits for a person again. Without a recorded hash (the first grading, or a
            gradebook graded before hashes were kept), nbgrader's rule holds: a manual score
            is kept and flagged for review.

        """
        for attempt in range(3):
            try:
                return self._record_once(assignment, student, timestamp, grades, comments,
                                         journal, sources or {})
            except (sa_exc.IntegrityError, sa_exc.OperationalError):
                if attempt == 2:
                    raise

    def _answer_hashes(self, assignment, student) -> dict:
        """(notebook, cell) -> (source hash, [superseded manual work]) recorded last time."""
        rows = self.gb.db.execute(text(
            "SELECT notebook, cell, source_sha256, superseded FROM autograder_answers "
            "WHERE assignment = :a AND student = :s"), {"a": assignment, "s": student})
        found = {}
        for notebook, cell, digest, superseded in rows:
            try:
                earlier = json.loads(superseded)
            except ValueError:
                earlier = []
            found[notebook, cell] = (digest, earlier if isinstance(earlier, list) else [])
        return found

    def _record_once(self, assignment, student, timestamp, grades, comments, journal,
                     sources):
        db = self.gb.db
        try:
            student_row = db.query(api.Student).filter(api.Student.id == student).one_or_none()
            if student_row is None:
                student_row = api.Student(id=student)
                db.add(student_row)
            assignment_row = self.gb.find_assignment(assignment)
            submission = db.query(api.SubmittedAssignment).filter(
                api.SubmittedAssignment.assignment_id == assignment_row.id,
                api.SubmittedAssignment.student_id == student,
            ).one_or_none()
            if submission is None:
                submission = self._new_submission(db, assignment_row, student_row)
            submission.timestamp = timestamp
            known = self._answer_hashes(assignment, student)
            for nb in submission.notebooks:
                scores, hashes = grades.get(nb.name, {}), sources.get(nb.name, {})
                recorded = {cell: known[nb.name, cell][0] for cell in hashes
                            if (nb.name, cell) in known}
                unchanged = {cell for cell, digest in recorded.items()
                             if hashes[cell] == digest}
                changed = set(recorded) - unchanged
                set_aside = {cell: {"source_sha256": recorded[cell]} for cell in changed}
                for grade in nb.grades:
                    if grade.name not in scores:
                        continue
                    if grade.name in changed:
                        set_aside[grade.name].update(manual_score=grade.manual_score,
                                                     extra_credit=grade.extra_credit)
                        grade.manual_score = grade.extra_credit = None
                    grade.auto_score = scores[grade.name]
                    if grade.name in unchanged and grade.manual_score is not None:
                        # A person graded this very text: their grade stands.
                        grade.needs_manual_grade = False
                    else:
                        # As SaveAutoGrades: a manual grade (to review) or no auto grade
                        # needs a person.
                        grade.needs_manual_grade = (grade.manual_score is not None
                                                    or grade.auto_score is None)
                texts = comments.get(nb.name, {})
                for comment in nb.comments:
                    if comment.name in changed:
                        set_aside[comment.name]["manual_comment"] = comment.manual_comment
                        comment.manual_comment = None
                    if comment.name in texts:
                        comment.auto_comment = texts[comment.name]
                for cell, digest in hashes.items():
                    earlier = known.get((nb.name, cell), (None, []))[1]
                    work = set_aside.get(cell, {})
                    if any(work.get(k) is not None for k in ("manual_score", "extra_credit",
                                                             "manual_comment")):
                        earlier = [*earlier, work]
                    db.execute(text(
                        "INSERT INTO autograder_answers (assignment, student, notebook, cell,"
                        " source_sha256, superseded) VALUES (:a, :s, :nb, :cell, :digest,"
                        " :superseded)" + _upsert(("assignment", "student", "notebook", "cell"),
                                                  ("source_sha256", "superseded"))
                    ), {"a": assignment, "s": student, "nb": nb.name, "cell": cell,
                        "digest": digest, "superseded": json.dumps(earlier)})
            now = dt.datetime.now(dt.UTC).isoformat()
            db.execute(text(
                "INSERT INTO autograder_journal (assignment, student, digest, run_id,"
                " score, max_score, status, seeds, graded_at) VALUES (:assignment, :student,"
                " :digest, :run_id, :score, :max_score, :status, :seeds, :graded_at)"
                + _upsert(("assignment", "student"), ("digest", "run_id", "score", "max_score",
                                                      "status", "seeds", "graded_at"))
            ), {
                "assignment": assignment, "student": student,
                "digest": journal["digest"], "run_id": journal["run_id"],
                "score": journal["score"], "max_score": journal["max_score"],
                "status": journal["status"], "seeds": json.dumps(journal["seeds"]),
                "graded_at": now,
            })
            db.execute(text(
                "INSERT INTO autograder_attempts (assignment, student, attempt, "
                "digest, score, max_score, seeds, mistakes, graded_at) VALUES (:assignment, "
                ":student, :attempt, :digest, :score, :max_score, :seeds, :mistakes, "
                ":graded_at)"
                + _upsert(("assignment", "student", "attempt"),
                          ("digest", "score", "max_score", "seeds", "mistakes", "graded_at"))
            ), {
                "assignment": assignment, "student": student,
                "attempt": int(journal.get("attempt", 0)), "digest": journal["digest"],
                "score": journal["score"], "max_score": journal["max_score"],
                "seeds": json.dumps(journal["seeds"]),
                "mistakes": json.dumps(journal.get("mistakes", {})), "graded_at": now,
            })
            db.commit()
        except Exception:
            db.rollback()
            raise
