"""The nbgrader course directory: where things are, and the trusted structure of an assignment.

The structure of what is graded (which cells are tests, their points, the hidden test code)
is read from the course's ``source/`` and ``release/`` folders only, never from a student's
notebook.
"""

from __future__ import annotations

import fcntl
import hashlib
import os
import re
import shutil
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

import nbformat
from traitlets.config import Config
from traitlets.config.loader import ConfigFileNotFound, PyFileConfigLoader

from autograder.config import load

#: Bumped when a change to the grader could change a score: forces a regrade.
GRADER_VERSION = "2"

STUDENT_ID = re.compile(r"^[A-Za-z0-9._@-]{1,64}$")


class CourseError(Exception):
    """A problem with the course or the command line that stops the command."""


def valid_student_id(student_id: str) -> str | None:
    """Return None if ``student_id`` is acceptable, else the reason it is not."""
    if not isinstance(student_id, str) or not student_id:
        return "empty student id"
    if not STUDENT_ID.match(student_id):
        return "student id may only hold letters, digits and . _ - @ (at most 64)"
    if ".." in student_id or student_id.startswith("."):
        return "student id may not start with '.' or contain '..'"
    return None


def nbgrader_command(*args):
    """Return the command line of an nbgrader app, run with this virtualenv's tools on PATH."""
    return [sys.executable, "-m", "nbgrader", *args]


def nbgrader_env(course=None):
    """Environment for nbgrader subprocesses: it shells out to ``alembic``.

    With ``course``, the password of the gradebook URL that :meth:`Course.nbgrader_flags`
    leaves out of the command line is handed to libpq as ``PGPASSWORD``.
    """
    env = dict(os.environ)
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    if course is not None and course.overrides_nbgrader_db:
        from sqlalchemy.engine import make_url  # SQLAlchemy: not at the CLI's start-up

        password = make_url(course.db_url).password
        if password:
            env["PGPASSWORD"] = str(password)
    return env


def run_nbgrader(course, *args, check=True):
    """Run an nbgrader app on ``course``; raise CourseError with its log if it fails."""
    proc = subprocess.run(
        nbgrader_command(*args, f"--CourseDirectory.root={course.root}",
                         *course.nbgrader_flags()),
        cwd=course.root, env=nbgrader_env(course), capture_output=True, text=True,
    )
    if check and proc.returncode != 0:
        tail = "\n".join((proc.stdout + proc.stderr).strip().splitlines()[-15:])
        raise CourseError(f"nbgrader {args[0]} failed:\n{tail}")
    return proc


def describe(url: str) -> str:
    """Return ``url`` safe to print (password hidden)."""
    from sqlalchemy.engine import make_url  # SQLAlchemy: not at the CLI's start-up

    try:
        return make_url(url).render_as_string(hide_password=True)
    except Exception:  # noqa: BLE001 - not a URL at all: say what came, cut
        return repr(str(url)[:80])


def check_url(url: str) -> str:
    """Return ``url`` if it names a SQLite file or a PostgreSQL database, else raise.

    ``postgresql://`` comes back as ``postgresql+psycopg2://``: SQLAlchemy 2.1 reads a bare
    ``postgresql://`` as psycopg 3, and the course installs psycopg2.

    Raises
    ------
    CourseError
        One line naming what was expected and what came.

    Examples
    --------
    >>> check_url("postgresql://grader@db.example.org/course")
    'postgresql+psycopg2://grader@db.example.org/course'
    >>> check_url("mysql://x/y")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    autograder.course.directory.CourseError: the gradebook URL must be sqlite:///FILE or ...

    """
    from sqlalchemy.engine import make_url  # SQLAlchemy: not at the CLI's start-up

    hint = ("(set --db, c.Autograder.db_url or c.CourseDirectory.db_url)")
    try:
        parsed = make_url(url)
    except Exception:  # noqa: BLE001 - whatever SQLAlchemy says, the fix is the same
        parsed = None
    backend = parsed.get_backend_name() if parsed is not None else None
    drivername = parsed.drivername if parsed is not None else None
    ok = (backend == "sqlite" and parsed.database) or (
        drivername in ("postgresql", "postgresql+psycopg2") and parsed.database)
    if not ok:
        raise CourseError("the gradebook URL must be sqlite:///FILE or "
                          "postgresql://USER@HOST[:PORT]/DATABASE, not "
                          f"{describe(url)} {hint}")
    if drivername == "postgresql":
        return parsed.set(drivername="postgresql+psycopg2").render_as_string(
            hide_password=False)
    return url


def nb_meta(cell) -> dict:
    """Return the nbgrader metadata of a cell, or {} when absent or malformed."""
    meta = cell.get("metadata", {})
    meta = meta.get("nbgrader", {}) if isinstance(meta, dict) else {}
    return meta if isinstance(meta, dict) else {}


def grade_id_of(cell) -> str | None:
    """Return the cell's nbgrader grade_id if it is a non-empty string."""
    gid = nb_meta(cell).get("grade_id")
    return gid if isinstance(gid, str) and gid else None


def is_test(cell) -> bool:
    """Tell whether a cell is an autograder test cell: graded, code, not a solution."""
    meta = nb_meta(cell)
    return bool(meta.get("grade")) and not meta.get("solution") and cell.cell_type == "code"


def is_solution(cell) -> bool:
    """Tell whether the student writes the cell's content (an answer cell)."""
    return bool(nb_meta(cell).get("solution"))


@dataclass
class NotebookStructure:
    """The trusted structure of one notebook of an assignment.

    Attributes
    ----------
    name : str
        Notebook name without ``.ipynb``.
    source, release : nbformat.NotebookNode
        The instructor's version (with hidden tests and solutions) and the students' one.
    tests : dict
        Test grade_id -> points, in notebook order.
    solutions : dict
        Solution grade_id -> cell type.

    """

    name: str
    source: nbformat.NotebookNode
    release: nbformat.NotebookNode
    tests: dict = field(default_factory=dict)
    solutions: dict = field(default_factory=dict)

    @property
    def max_score(self) -> float:
        """Points of every graded cell (tests and manually graded answers)."""
        total = 0.0
        for cell in self.release.cells:
            meta = nb_meta(cell)
            if meta.get("grade") or meta.get("task"):
                total += float(meta.get("points", 0) or 0)
        return total


class Course:
    """An nbgrader course directory.

    Parameters
    ----------
    root : path-like
        The directory holding ``nbgrader_config.py``, ``source/`` and the other steps.
    db_url : str, optional
        The gradebook's SQLAlchemy URL for this command (``--db``), overriding
        ``c.Autograder.db_url`` and nbgrader's ``c.CourseDirectory.db_url``.

    """

    def __init__(self, root, db_url: str | None = None):
        self.root = Path(root).resolve()
        self._db_url = db_url or None
        if not (self.root / "source").is_dir():
            raise CourseError(f"{self.root} is not an nbgrader course (no source/ folder)")
        self.state = self.root / ".autograder"

    def config(self):
        """Return the whole config of nbgrader_config.py (loaded as nbgrader does)."""
        self._config()
        return self._full_config

    def options(self, args=None):
        """Return the autograder's options (:class:`autograder.config.Autograder`).

        Parameters
        ----------
        args : argparse.Namespace, optional
            Command-line overrides.

        """
        return load(self.config(), args)

    def lock(self, command: str):
        """Hold the course's lock (the same for ``grade`` and ``collect``) while in the block.

        Raises
        ------
        CourseError
            If another command holds it.

        """
        return _CourseLock(self.state / "grade.lock", command)

    def _config(self):
        """Return the CourseDirectory section of nbgrader_config.py (loaded as nbgrader does)."""
        if not hasattr(self, "_course_config"):
            try:
                config = PyFileConfigLoader("nbgrader_config.py",
                                            path=str(self.root)).load_config()
            except ConfigFileNotFound:
                config = Config()
            except Exception as exc:
                raise CourseError(f"cannot load {self.root / 'nbgrader_config.py'}: {exc}"
                                  ) from None
            self._full_config = config
            self._course_config = config.CourseDirectory
        return self._course_config

    @property
    def course_id(self) -> str:
        """The course id nbgrader_config.py sets, or nbgrader's default."""
        return str(self._config().get("course_id", "default_course"))

    @property
    def db_url(self) -> str:
        """The gradebook's URL.

        ``--db``, else ``c.Autograder.db_url``, else nbgrader's own
        ``c.CourseDirectory.db_url``, else ``sqlite:///<course>/gradebook.db``.
        """
        self._config()
        url = (self._db_url or self._full_config.Autograder.get("db_url")
               or self._config().get("db_url"))
        return check_url(str(url)) if url else f"sqlite:///{self.root / 'gradebook.db'}"

    @property
    def db_path(self) -> Path | None:
        """The gradebook's SQLite file, or None for a server database (PostgreSQL)."""
        url = self.db_url
        if not url.startswith("sqlite:///"):
            return None
        return Path(url[len("sqlite:///"):])

    @property
    def nbgrader_db_url(self) -> str | None:
        """The ``c.CourseDirectory.db_url`` that nbgrader_config.py sets (None: not set).

        That is nbgrader's own setting, the one formgrader reads, as the file writes it.
        """
        own = self._config().get("db_url")
        return str(own) if own else None

    @property
    def overrides_nbgrader_db(self) -> bool:
        """Whether this command's gradebook is not the one nbgrader_config.py gives nbgrader."""
        return self.db_url != self.nbgrader_db_url

    def nbgrader_flags(self) -> list:
        """Return the flags that make an nbgrader subprocess use this command's gradebook.

        A server URL's password is left out: any local user can read a command line (in
        /proc); :func:`nbgrader_env` passes it to libpq as ``PGPASSWORD`` instead.
        """
        if not self.overrides_nbgrader_db:
            return []
        from sqlalchemy.engine import URL, make_url  # SQLAlchemy: not at the CLI's start-up

        url = make_url(self.db_url)
        if url.password:
            url = URL.create(url.drivername, username=url.username, host=url.host,
                             port=url.port, database=url.database, query=url.query)
        return [f"--CourseDirectory.db_url={url.render_as_string(hide_password=False)}"]

    def assignments(self) -> list:
        """Return the assignment ids that have a source folder."""
        return sorted(p.name for p in (self.root / "source").iterdir()
                      if p.is_dir() and not p.name.startswith("."))

    def check_assignment(self, assignment: str) -> str:
        """Return ``assignment`` if it exists, else raise CourseError naming the known ones."""
        if assignment not in self.assignments():
            known = ", ".join(self.assignments()) or "none"
            raise CourseError(f"unknown assignment {assignment!r} (known: {known})")
        return assignment

    def step(self, name: str, student: str | None, assignment: str) -> Path:
        """``<root>/<step>/<student>/<assignment>`` (or ``<root>/<step>/<assignment>``)."""
        if student is None:
            return self.root / name / assignment
        return self.root / name / student / assignment

    def structure(self, assignment: str) -> list:
        """Return the trusted structure of every notebook of ``assignment``.

        Raises
        ------
        CourseError
            If the assignment has not been released (``autograder release`` first) or its
            release does not match its source.

        """
        self.check_assignment(assignment)
        source_dir = self.step("source", None, assignment)
        release_dir = self.step("release", None, assignment)
        notebooks = []
        for path in sorted(source_dir.glob("*.ipynb")):
            release_path = release_dir / path.name
            if not release_path.exists():
                raise CourseError(
                    f"{assignment} has no release of {path.name}: run "
                    f"`autograder release {assignment}` first")
            source = nbformat.read(path, as_version=4)
            release = nbformat.read(release_path, as_version=4)
            if len(source.cells) != len(release.cells) or any(
                grade_id_of(a) != grade_id_of(b)
                for a, b in zip(source.cells, release.cells, strict=True)
            ):
                raise CourseError(f"release of {path.name} does not match its source: "
                                  f"run `autograder release {assignment}` again")
            structure = NotebookStructure(path.stem, source, release)
            for cell in release.cells:
                gid = grade_id_of(cell)
                if gid is None:
                    continue
                if is_test(cell):
                    structure.tests[gid] = float(nb_meta(cell).get("points", 0) or 0)
                elif is_solution(cell):
                    structure.solutions.setdefault(gid, cell.cell_type)
            notebooks.append(structure)
        if not notebooks:
            raise CourseError(f"assignment {assignment} has no notebooks in source/")
        return notebooks

    def data_files(self, assignment: str) -> dict:
        """Relative path -> bytes of the non-notebook files the release ships."""
        release_dir = self.step("release", None, assignment)
        files = {}
        for path in sorted(release_dir.rglob("*")):
            rel = path.relative_to(release_dir)
            if path.is_file() and path.suffix != ".ipynb" and not any(
                part.startswith(".") for part in rel.parts
            ):
                files[str(rel)] = path.read_bytes()
        return files

    def fingerprint(self, assignment: str) -> str:
        """Digest of what the grading of ``assignment`` depends on besides the submission."""
        digest = hashlib.sha256(GRADER_VERSION.encode())
        for step in ("source", "release"):
            folder = self.step(step, None, assignment)
            for path in sorted(folder.rglob("*")):
                if path.is_file():
                    digest.update(str(path.relative_to(folder)).encode() + b"\0")
                    digest.update(path.read_bytes())
        return digest.hexdigest()

    def submissions(self, assignment: str):
        """Yield ``(student_id, folder)`` for every submission, sorted by student id."""
        submitted = self.root / "submitted"
        if not submitted.is_dir():
            return
        for student_dir in sorted(submitted.iterdir()):
            folder = student_dir / assignment
            if folder.is_dir() and valid_student_id(student_dir.name) is None:
                yield student_dir.name, folder


class _CourseLock:
    """An exclusive ``flock`` on the course's lock file, refused at once if taken."""

    def __init__(self, path: Path, command: str):
        self.path, self.command, self.handle = path, command, None

    def __enter__(self):
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.handle = open(self.path, "a+")  # noqa: SIM115 - held until __exit__
        try:
            fcntl.flock(self.handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            self.handle.seek(0)
            holder = self.handle.read(200).strip() or "another command"
            self.handle.close()
            raise CourseError(f"cannot {self.command}: {holder} is running on this course "
                              "(one of grade and collect at a time)") from None
        self.handle.seek(0)
        self.handle.truncate()
        self.handle.write(f"`autograder {self.command}` (pid {os.getpid()})")
        self.handle.flush()
        return self

    def __exit__(self, *exc):
        self.handle.close()
        return False


def atomic_write(path: Path, data: bytes):
    """Write ``data`` to ``path`` so that a reader sees the old or the new file, whole."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    with open(tmp, "wb") as handle:
        handle.write(data)
        handle.flush()
        os.fsync(handle.fileno())
    os.replace(tmp, path)


def remove_tree(path: Path):
    """Remove a directory tree if it exists."""
    shutil.rmtree(path, ignore_errors=True)
