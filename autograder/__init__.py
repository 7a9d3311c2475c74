"""Hardened, parallel, resumable grading of an nbgrader course.

Student code runs in a sandboxed kernel of its own (see :mod:`autograder.sandbox`); test
cells only emit the student's results, which the trusted process scores with coursecheck.
The command line is :mod:`autograder.cli`.
"""

__all__ = ["__version__"]
__version__ = "0.1.0"
