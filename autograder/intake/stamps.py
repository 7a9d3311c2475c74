"""A submission's identity for grading: the collector's stamp, its attempt and its digest.

``autograder collect`` writes one stamp per submission into the course's state
(``.autograder/stamps/ASSIGNMENT/STUDENT.json``), where no upload can put anything: the
submission time and the *attempt*, 0 for a first submission and one more each time collect
replaces it (1, 2, ...). The attempt picks the hidden cases (``checker.cases(student,
assignment, part, attempt)``), so values copied from the feedback of one attempt are worth
nothing on the next; the same attempt always draws the same cases, so a regrade is identical.
"""

from __future__ import annotations

import datetime as dt
import hashlib
import json
from pathlib import Path

from nbgrader import utils as nbutils

__all__ = ["stamp_path", "read_attempt", "read_stamp", "submission_digest", "stamp_bytes",
           "MAX_ATTEMPT"]

#: More resubmissions than any course allows; a stamp above it is not the collector's.
MAX_ATTEMPT = 10_000


def stamp_path(course, assignment: str, student: str) -> Path:
    """Where the collector keeps a submission's stamp: the course's state, not submitted/."""
    return course.state / "stamps" / assignment / f"{student}.json"


def _read(course, assignment, student):
    try:
        doc = json.loads(stamp_path(course, assignment, student).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return doc if isinstance(doc, dict) else None


def read_attempt(course, assignment: str, student: str) -> int:
    """Return the attempt of the collected submission (0 without a stamp or for the first)."""
    doc = _read(course, assignment, student) or {}
    attempt = doc.get("attempt", 0)
    return attempt if type(attempt) is int and 0 <= attempt <= MAX_ATTEMPT else 0


def stamp_bytes(course, assignment, student) -> bytes:
    """Return the stamp file's bytes (in the digest: a new attempt is a new submission)."""
    try:
        return stamp_path(course, assignment, student).read_bytes()[:1000]
    except OSError:
        return b""


def submission_digest(fingerprint: str, folder: Path, structures, stamp: bytes = b"") -> str:
    """Digest of a submission's notebooks, its collector stamp and what grading depends on."""
    digest = hashlib.sha256(fingerprint.encode())
    digest.update(b"stamp\0" + stamp + b"\0")
    for structure in structures:
        path = folder / f"{structure.name}.ipynb"
        digest.update(structure.name.encode() + b"\0")
        try:
            digest.update(path.read_bytes() if path.is_file() else b"<missing>")
        except OSError:
            digest.update(b"<unreadable>")
    return digest.hexdigest()


def _parse_stamp(text):
    try:
        stamp = nbutils.parse_utc(text)
    except (ValueError, TypeError, OverflowError):
        return None
    return stamp if 1970 <= stamp.year <= 9999 else None


def read_stamp(course, assignment: str, student: str, folder: Path):
    """Return ``(timestamp, note)``: the collector's stamp of a submission, never the student's.

    A submission put into ``submitted/`` by hand has no stamp: the newest modification time of
    its notebooks is taken, and the note says so.
    """
    doc = _read(course, assignment, student)
    if doc is not None and "timestamp" in doc:
        stamp = _parse_stamp(doc["timestamp"])
        if stamp is not None:
            return stamp, None
    times = [p.stat().st_mtime for p in folder.glob("*.ipynb") if p.is_file()]
    if not times:
        return None, "no collector stamp"
    stamp = dt.datetime.fromtimestamp(max(times), dt.UTC).replace(tzinfo=None)
    return stamp, "not collected by `autograder collect`: submission time from the files"
