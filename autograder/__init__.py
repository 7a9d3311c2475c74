"""Hardened, parallel, resumable grading of an nbgrader course.

Student code runs in jails of its own (see :mod:`autograder.jail.pool`): the notebook once for
feedback and visible tests, then, in a fresh interpreter, the grader's own calls of the graded
names on the hidden cases. The course is known only through its checker
(:mod:`autograder.course.checker`), which the trusted process uses to draw cases and score. The
command line is :mod:`autograder.cli`; its options are :mod:`autograder.config`.
"""

__all__ = ["__version__"]
__version__ = "0.1.0"
