"""The gradebook's database: SQLite (nbgrader's default) or PostgreSQL, one set of rules.

nbgrader keeps its gradebook wherever its ``db_url`` (a SQLAlchemy URL) points; the
autograder's journal and attempts tables live in the same database, written in the same
transaction as the grades. This module holds what depends on which database it is:

* :func:`check_url` and :func:`connect`: a URL we can use, and a server that answers, or one
  line that says what to fix (the password never printed);
* :func:`server_schema_problems`: PostgreSQL's side of the schema check (tables, columns,
  constraints, indexes, triggers, rules, policies, views, enum types, functions), compared
  with a schema nbgrader creates in a throwaway schema inside a transaction that is rolled
  back, so the check itself writes nothing;
* :func:`check_revision`: the gradebook's alembic revision must be the installed nbgrader's;
* :func:`copy_gradebook`: ``autograder db copy``, table by table, checked row for row.
"""

from __future__ import annotations

import datetime as dt
import hashlib
import json
import re
import uuid
from pathlib import Path

import nbgrader
from nbgrader import api
from sqlalchemy import Column, Float, Integer, MetaData, Table, Text, create_engine, inspect, text
from sqlalchemy import exc as sa_exc
from sqlalchemy.engine import make_url

from autograder.course.directory import CourseError, check_url, describe

#: The autograder's own tables, as SQLAlchemy tables (for copying; their DDL is below,
#: JOURNAL_DDL..., whose exact SQLite text the schema check compares).
OWN = MetaData()
JOURNAL = Table(
    "autograder_journal", OWN,
    *(Column(name, Text, nullable=False, primary_key=name in ("assignment", "student"))
      for name in ("assignment", "student", "digest", "run_id")),
    Column("score", Float, nullable=False), Column("max_score", Float, nullable=False),
    *(Column(name, Text, nullable=False) for name in ("status", "seeds", "graded_at")))
ATTEMPTS = Table(
    "autograder_attempts", OWN,
    Column("assignment", Text, primary_key=True), Column("student", Text, primary_key=True),
    Column("attempt", Integer, primary_key=True), Column("digest", Text, nullable=False),
    Column("score", Float, nullable=False), Column("max_score", Float, nullable=False),
    *(Column(name, Text, nullable=False) for name in ("seeds", "mistakes", "graded_at")))
ANSWERS = Table(
    "autograder_answers", OWN,
    *(Column(name, Text, primary_key=True) for name in ("assignment", "student", "notebook",
                                                         "cell")),
    *(Column(name, Text, nullable=False) for name in ("source_sha256", "superseded")))
ALEMBIC = Table("alembic_version", OWN, Column("version_num", Text, primary_key=True))

#: Seconds to wait for a database server before saying it does not answer.
CONNECT_TIMEOUT = 10


JOURNAL_DDL = """
CREATE TABLE IF NOT EXISTS autograder_journal (
    assignment TEXT NOT NULL,
    student TEXT NOT NULL,
    digest TEXT NOT NULL,
    run_id TEXT NOT NULL,
    score REAL NOT NULL,
    max_score REAL NOT NULL,
    status TEXT NOT NULL,
    seeds TEXT NOT NULL,
    graded_at TEXT NOT NULL,
    PRIMARY KEY (assignment, student)
)
"""

#: One row per graded attempt (the journal holds the latest): which attempt of a submission
#: was graded, with which seeds and score, and the named mistakes per part (JSON part ->
#: [mistake names], from the checker's Score.mistakes; the class report counts them). A table
#: of its own, so that a gradebook journaled before attempts existed keeps its journal's
#: schema.
ATTEMPTS_DDL = """
CREATE TABLE IF NOT EXISTS autograder_attempts (
    assignment TEXT NOT NULL,
    student TEXT NOT NULL,
    attempt INTEGER NOT NULL,
    digest TEXT NOT NULL,
    score REAL NOT NULL,
    max_score REAL NOT NULL,
    seeds TEXT NOT NULL,
    mistakes TEXT NOT NULL,
    graded_at TEXT NOT NULL,
    PRIMARY KEY (assignment, student, attempt)
)
"""

#: One row per answer cell of a graded submission: the SHA-256 of the cell's source when it
#: was last graded, so that a regrade keeps a person's score and comment on an answer whose
#: text did not change (nbgrader's SaveAutoGrades flags every manual grade for review again).
#: ``superseded`` is JSON: the manual work set aside, oldest first, when the text changed
#: (``[{"source_sha256", "manual_score", "extra_credit", "manual_comment"}, ...]``), so a
#: person's work is never silently lost.
ANSWERS_DDL = """
CREATE TABLE IF NOT EXISTS autograder_answers (
    assignment TEXT NOT NULL,
    student TEXT NOT NULL,
    notebook TEXT NOT NULL,
    cell TEXT NOT NULL,
    source_sha256 TEXT NOT NULL,
    superseded TEXT NOT NULL,
    PRIMARY KEY (assignment, student, notebook, cell)
)
"""


def own_ddl(dialect: str) -> list:
    """Return the autograder's ``CREATE TABLE`` statements for a database of kind ``dialect``.

    PostgreSQL's ``REAL`` is a 4-byte float; scores get 8 bytes there, as SQLite's ``REAL``
    has (SQLite's text stays as it was, which its schema check compares verbatim).
    """
    ddl = [JOURNAL_DDL, ATTEMPTS_DDL, ANSWERS_DDL]
    if dialect == "sqlite":
        return ddl
    return [d.replace(" REAL ", " DOUBLE PRECISION ") for d in ddl]


#: copy_gradebook's default (its parameter has the same name).
_OWN_DDL = own_ddl


def is_sqlite(url: str) -> bool:
    """Whether ``url`` is a SQLite file."""
    return make_url(url).get_backend_name() == "sqlite"


def sqlite_path(url: str) -> Path:
    """Return the file of a ``sqlite:///`` URL."""
    return Path(make_url(url).database)


def engine_for(url: str):
    """Return a SQLAlchemy engine for ``url`` (a server gets a connect timeout)."""
    url = check_url(url)
    args = {} if is_sqlite(url) else {"connect_timeout": CONNECT_TIMEOUT}
    return create_engine(url, future=True, connect_args=args)


def connect(url: str):
    """Return an engine whose database answered, or raise CourseError in one line."""
    engine = engine_for(url)
    if is_sqlite(url):
        return engine
    try:
        with engine.connect() as con:
            con.execute(text("SELECT 1"))
    except sa_exc.DBAPIError as exc:
        engine.dispose()
        first = str(getattr(exc, "orig", exc)).strip().splitlines()
        raise CourseError(f"cannot use the gradebook database {describe(url)}: "
                          f"{first[0] if first else type(exc).__name__}. Check the URL (--db, "
                          "c.Autograder.db_url or c.CourseDirectory.db_url), that the server "
                          "runs and that the user may log in; nothing was graded") from None
    return engine


# -- the installed nbgrader's alembic revision ---------------------------------------------

def alembic_head() -> str:
    """Return the newest revision of the installed nbgrader's migrations (read from its files).

    nbgrader runs ``alembic heads`` in a subprocess for this; reading the revision files is
    the same answer without the 2 s.
    """
    folder = Path(api.__file__).parent / "alembic" / "versions"
    revisions, parents = set(), set()
    for path in folder.glob("*.py"):
        source = path.read_text(encoding="utf-8")
        rev = re.search(r"^revision\s*=\s*['\"](\w+)['\"]", source, re.M)
        down = re.search(r"^down_revision\s*=\s*['\"](\w+)['\"]", source, re.M)
        if rev:
            revisions.add(rev.group(1))
        if down:
            parents.add(down.group(1))
    heads = sorted(revisions - parents)
    if len(heads) != 1:
        raise CourseError(f"cannot tell the installed nbgrader's alembic revision ({heads})")
    return heads[0]


def revision_problem(con) -> str | None:
    """Say why the gradebook's alembic revision is not the installed nbgrader's, or None."""
    if not inspect(con).has_table("alembic_version"):
        return None
    found = [row[0] for row in con.execute(text("SELECT version_num FROM alembic_version"))]
    head = alembic_head()
    if not found or found == [head]:
        return None
    return (f"alembic revision {', '.join(map(str, found))}, while the installed nbgrader "
            f"{nbgrader.__version__} writes {head} (another nbgrader made this gradebook: "
            "`nbgrader db upgrade` if it is older, else install the nbgrader that made it)")


# -- PostgreSQL's schema check ---------------------------------------------------------------

_KINDS = {"r": "table", "v": "view", "m": "materialized view", "p": "table", "f": "table",
          "S": "sequence"}

_CATALOG = {
    "relation": "SELECT c.relname, c.relkind, c.relrowsecurity FROM pg_class c JOIN "
                "pg_namespace n ON n.oid = c.relnamespace WHERE n.nspname = :s AND "
                "c.relkind IN ('r', 'v', 'm', 'p', 'f', 'S')",
    "column": "SELECT table_name || '.' || column_name, data_type, "
              "character_maximum_length, is_nullable, column_default FROM "
              "information_schema.columns WHERE table_schema = :s",
    "constraint": "SELECT cl.relname || '.' || co.conname, pg_get_constraintdef(co.oid) FROM "
                  "pg_constraint co JOIN pg_class cl ON cl.oid = co.conrelid JOIN "
                  "pg_namespace n ON n.oid = co.connamespace WHERE n.nspname = :s",
    "index": "SELECT indexname, indexdef FROM pg_indexes WHERE schemaname = :s",
    "trigger": "SELECT cl.relname || '.' || t.tgname, pg_get_triggerdef(t.oid) FROM "
               "pg_trigger t JOIN pg_class cl ON cl.oid = t.tgrelid JOIN pg_namespace n ON "
               "n.oid = cl.relnamespace WHERE n.nspname = :s AND NOT t.tgisinternal",
    "rule": "SELECT tablename || '.' || rulename, definition FROM pg_rules WHERE "
            "schemaname = :s",
    "policy": "SELECT tablename || '.' || policyname, cmd, qual, with_check FROM pg_policies "
              "WHERE schemaname = :s",
    "type": "SELECT t.typname, string_agg(e.enumlabel, ',' ORDER BY e.enumsortorder) FROM "
            "pg_type t JOIN pg_enum e ON e.enumtypid = t.oid JOIN pg_namespace n ON "
            "n.oid = t.typnamespace WHERE n.nspname = :s GROUP BY t.typname",
    "function": "SELECT p.proname || '(' || pg_get_function_identity_arguments(p.oid) || ')', "
                "md5(p.prosrc) FROM pg_proc p JOIN pg_namespace n ON n.oid = p.pronamespace "
                "WHERE n.nspname = :s",
}


def _pg_snapshot(con, schema: str) -> dict:
    """(kind, name) -> definition of every object in ``schema`` (first on the search path)."""
    found = {}
    for kind, sql in _CATALOG.items():
        for name, *rest in con.execute(text(sql), {"s": schema}):
            if kind == "relation":
                kind_name, rest = _KINDS[rest[0]], [f"row security {rest[1]}"]
            else:
                kind_name = kind
            definition = " ".join(str(r) for r in rest).replace(f"{schema}.", "")
            found[(kind_name, name)] = definition
    return found


def server_schema_problems(engine, own_ddl) -> list:
    """Compare a PostgreSQL gradebook's schema with the one nbgrader itself creates.

    The reference is made in a fresh schema, inside a transaction that is rolled back
    (PostgreSQL's DDL is transactional), by the same ``create_all`` nbgrader runs, plus the
    autograder's tables; the check leaves nothing behind.

    Parameters
    ----------
    engine : sqlalchemy.engine.Engine
        The gradebook's database.
    own_ddl : list of str
        The autograder's ``CREATE TABLE`` statements for PostgreSQL.

    Returns
    -------
    list of str
        ``unknown: ...`` and ``changed: ...`` entries (empty when the schema is nbgrader's).

    """
    with engine.connect() as con:
        schema = con.execute(text("SELECT current_schema()")).scalar() or "public"
        found = _pg_snapshot(con, schema)
        con.rollback()
        scratch = f"autograder_check_{uuid.uuid4().hex[:12]}"
        try:
            con.execute(text(f'CREATE SCHEMA "{scratch}"'))
            con.execute(text(f'SET LOCAL search_path TO "{scratch}"'))
            api.Base.metadata.create_all(bind=con)
            con.execute(text("CREATE TABLE alembic_version (version_num VARCHAR(32) NOT NULL)"))
            for ddl in own_ddl:
                con.execute(text(ddl))
            expected = _pg_snapshot(con, scratch)
        finally:
            con.rollback()
    return schema_differences(found, expected)


def schema_differences(found: dict, expected: dict) -> list:
    """Say which schema objects are unknown or changed: ``{(kind, name): definition}`` each.

    A missing table of a gradebook created by an older nbgrader is nbgrader's business (it
    migrates); a missing *journal* is created by the autograder. Only extra or altered objects
    are refused, on SQLite and PostgreSQL alike.
    """
    unknown = sorted(f"{kind} {name}" for kind, name in set(found) - set(expected))
    changed = sorted(f"{kind} {name}" for key in set(found) & set(expected)
                     if found[key] != expected[key] for kind, name in [key])
    problems = []
    if unknown:
        problems.append("unknown: " + ", ".join(unknown))
    if changed:
        problems.append("changed: " + ", ".join(changed))
    return problems


# -- autograder db copy ----------------------------------------------------------------------

def _tables(engine) -> list:
    """Return the gradebook's tables in the order rows can be inserted (parents first)."""
    present = set(inspect(engine).get_table_names())
    ordered = [ALEMBIC, *api.Base.metadata.sorted_tables, JOURNAL, ATTEMPTS, ANSWERS]
    return [t for t in ordered if t.name in present]


def _plain(value):
    """Return a column value as JSON-able text, the same whichever database it came from."""
    if isinstance(value, dt.datetime | dt.date | dt.time):
        return value.isoformat()
    if isinstance(value, dt.timedelta):
        return value.total_seconds()
    if isinstance(value, float):
        return repr(value)
    return value


def table_digest(con, table) -> tuple[int, str]:
    """(row count, SHA-256 of every row in primary-key order) of ``table``."""
    keys = list(table.primary_key.columns) or list(table.columns)
    rows = con.execute(table.select().order_by(*keys)).fetchall()
    digest = hashlib.sha256()
    for row in rows:
        digest.update(json.dumps([_plain(v) for v in row], default=str).encode() + b"\n")
    return len(rows), digest.hexdigest()


def copy_gradebook(source_url: str, target_url: str, replace: bool = False,
                   own_ddl=None) -> dict:
    """Copy every row of a gradebook into another database, checked row for row.

    Parameters
    ----------
    source_url, target_url : str
        SQLAlchemy URLs (``sqlite:///FILE``, ``postgresql://...``).
    replace : bool
        Empty the target's gradebook tables first; otherwise a target holding any row is
        refused.
    own_ddl : callable, optional
        ``own_ddl(dialect_name)`` -> the autograder's ``CREATE TABLE`` statements (default:
        :func:`own_ddl`).

    Returns
    -------
    dict
        Table -> rows copied (equal in count and content on both sides).

    Raises
    ------
    CourseError
        Unusable URL, unreachable server, a non-empty target without ``replace``, or a
        copy that does not read back the same (then nothing was written: one transaction).

    """
    if own_ddl is None:
        own_ddl = _OWN_DDL
    source, target = connect(source_url), connect(target_url)
    try:
        tables = _tables(source)
        with source.connect() as src, target.begin() as dst:
            api.Base.metadata.create_all(bind=dst)
            present = set(inspect(dst).get_table_names())
            if "alembic_version" not in present:
                dst.execute(text("CREATE TABLE alembic_version (version_num VARCHAR(32) "
                                 "NOT NULL)"))
            for ddl in own_ddl(dst.dialect.name):
                dst.execute(text(ddl))
            held = {t.name: dst.execute(text(f'SELECT COUNT(*) FROM "{t.name}"')).scalar()
                    for t in _tables(dst)}
            full = {name: n for name, n in held.items() if n}
            if full and not replace:
                raise CourseError(
                    f"the target {describe(target_url)} already holds a gradebook ("
                    + ", ".join(f"{name}: {n} rows" for name, n in sorted(full.items()))
                    + "); nothing copied. Give --replace to overwrite it")
            for table in reversed(_tables(dst)):
                dst.execute(table.delete())
            copied = {}
            for table in tables:
                rows = [dict(r._mapping) for r in src.execute(table.select())]
                if rows:
                    dst.execute(table.insert(), rows)
                copied[table.name] = table_digest(src, table)
            for name, (count, digest) in copied.items():
                table = next(t for t in tables if t.name == name)
                back = table_digest(dst, table)
                if back != (count, digest):
                    raise CourseError(f"the copy of table {name} does not read back the same "
                                      f"({count} rows sent, {back[0]} read back, or a row "
                                      "differs); nothing copied")
        return {name: count for name, (count, _) in copied.items()}
    finally:
        source.dispose()
        target.dispose()
