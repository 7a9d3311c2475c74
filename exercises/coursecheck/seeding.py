"""Seeds for the hidden test cases: one integer per (student, assignment, part, attempt), keyed
by a course secret so that nobody can draw a student's hidden cases from the public ids.

The secret is 32 random bytes in ``exercises/.course_secret`` (git-ignored, mode 600, created
with :mod:`secrets` on first use; ``$COURSECHECK_SECRET_FILE`` names another file, which is how
the tests use their own). Only the trusted side reads it: the grading process, and the kernel of
stock ``nbgrader autograde`` on the instructor's machine. No release ships it (the release holds
the notebook and its public self-check data only).
"""

from __future__ import annotations

import hashlib
import hmac
import os
import secrets
from pathlib import Path

import numpy as np

__all__ = ["seed_for", "rng_for", "course_secret", "secret_path"]

#: Where the course secret lives unless ``$COURSECHECK_SECRET_FILE`` says otherwise.
DEFAULT_SECRET = Path(__file__).resolve().parents[1] / ".course_secret"


def secret_path() -> Path:
    """Return the path of the course secret (``$COURSECHECK_SECRET_FILE`` or the default)."""
    return Path(os.environ.get("COURSECHECK_SECRET_FILE") or DEFAULT_SECRET)


def course_secret() -> bytes:
    """Return the course secret, creating it (mode 600) on first use.

    Two processes that start at once agree: the file is created exclusively, and the loser reads
    what the winner wrote.
    """
    path = secret_path()
    try:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    except FileExistsError:
        pass
    else:
        with os.fdopen(fd, "w", encoding="ascii") as out:
            out.write(secrets.token_hex(32) + "\n")
    for _ in range(50):  # a file just created by another process may still be empty
        text = path.read_text(encoding="ascii").strip()
        if text:
            return bytes.fromhex(text)
        import time

        time.sleep(0.01)
    raise RuntimeError(f"the course secret {path} is empty")


def seed_for(student_id: str, assignment_id: str, part_id: str, attempt: int = 0) -> int:
    """Return the seed of the hidden cases of one part for one student and attempt.

    The seed is the first 8 bytes (big-endian) of HMAC-SHA256, keyed by the course secret, of
    the four ids (the attempt as a decimal number) joined by the ASCII unit separator: the same
    on every machine of the course and in every Python process (unlike ``hash``), different for
    every student, part and attempt, and unpredictable without the secret.

    Parameters
    ----------
    student_id : str
        The nbgrader student id (``"instructor"`` outside of ``autograded/``).
    assignment_id : str
        The nbgrader assignment id, for example ``"ps3_rotations_extrinsics"``.
    part_id : str
        The part id, equal to the test cell's nbgrader ``grade_id``.
    attempt : int, optional (default: 0)
        The attempt number, ``>= 0`` (0 for the first submission).

    Returns
    -------
    seed : int
        A non-negative integer below ``2**64``.

    Examples
    --------
    >>> seed_for("alice", "ps1_homogeneous", "ps1_to_homogeneous") == seed_for(
    ...     "alice", "ps1_homogeneous", "ps1_to_homogeneous")
    True
    >>> seed_for("alice", "ps1_homogeneous", "p") != seed_for("bob", "ps1_homogeneous", "p")
    True
    >>> seed_for("alice", "ps1_homogeneous", "p", attempt=1) != seed_for("alice",
    ...     "ps1_homogeneous", "p")
    True
    """
    for name, value in (("student_id", student_id), ("assignment_id", assignment_id),
                        ("part_id", part_id)):
        if not isinstance(value, str):
            raise TypeError(f"{name} must be a str, got {type(value).__name__}")
    if type(attempt) is not int or attempt < 0:
        raise ValueError(f"attempt must be an int >= 0, got {attempt!r}")
    text = "\x1f".join((student_id, assignment_id, part_id, str(attempt)))
    digest = hmac.new(course_secret(), text.encode("utf-8"), hashlib.sha256).digest()
    return int.from_bytes(digest[:8], "big")


def rng_for(seed: int) -> np.random.Generator:
    """Return the numpy Generator (PCG64) that draws the cases for ``seed``.

    Parameters
    ----------
    seed : int
        A seed from :func:`seed_for`.

    Returns
    -------
    rng : numpy.random.Generator
        A fresh generator; the same seed always gives the same stream.
    """
    return np.random.Generator(np.random.PCG64(seed))
