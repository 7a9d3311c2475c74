"""Stable seeds for the hidden test cases: one integer per (student, assignment, part, attempt)."""

from __future__ import annotations

import hashlib

import numpy as np

__all__ = ["seed_for", "rng_for"]


def seed_for(student_id: str, assignment_id: str, part_id: str, attempt: int = 0) -> int:
    """Return the seed of the hidden cases of one part for one student and attempt.

    The seed is the first 8 bytes (big-endian) of the SHA-256 digest of the three ids joined by
    the ASCII unit separator (and, for ``attempt > 0``, the attempt number after one more
    separator), so it is the same on every machine and in every Python process (unlike
    ``hash``), two students practically never share hidden inputs, and every attempt draws a
    fresh variant while attempt 0 keeps the seed the course has always used.

    Parameters
    ----------
    student_id : str
        The nbgrader student id (``"instructor"`` outside of ``autograded/``).
    assignment_id : str
        The nbgrader assignment id, for example ``"ps3_rotations_extrinsics"``.
    part_id : str
        The part id, equal to the test cell's nbgrader ``grade_id``.
    attempt : int, optional (default: 0)
        The attempt number, ``>= 0``.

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
    ids = (student_id, assignment_id, part_id) + ((str(attempt),) if attempt else ())
    text = "\x1f".join(ids)
    digest = hashlib.sha256(text.encode("utf-8")).digest()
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
