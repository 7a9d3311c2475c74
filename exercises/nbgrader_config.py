"""nbgrader configuration of the course's exercises (run nbgrader from this folder)."""

import os

c = get_config()  # noqa: F821 - provided by traitlets when it loads this file

_here = os.path.dirname(os.path.abspath(__file__))

c.CourseDirectory.course_id = "projective-camera"
c.CourseDirectory.root = _here
c.CourseDirectory.db_url = "sqlite:///" + os.path.join(_here, "gradebook.db")
c.CourseDirectory.ignore = [".ipynb_checkpoints", "*.pyc", "__pycache__", "feedback"]

# Students need not be registered beforehand: autograde --create adds them.
c.Autograde.create_student = True
c.GenerateAssignment.create_assignment = True

# Generous timeouts: a test cell draws hidden cases and scores them with the reference library.
c.ExecutePreprocessor.timeout = 120
c.ExecutePreprocessor.startup_timeout = 120
c.ClearSolutions.code_stub = {"python": "# YOUR CODE HERE\nraise NotImplementedError()"}
c.ClearSolutions.text_stub = "YOUR ANSWER HERE"

# The hardened autograder (autograder/): the course's checker, and its limits (each can be
# overridden on the command line of `autograder grade`, see `autograder grade --help`).
c.Autograder.checker = "coursecheck.grading:CHECKER"
c.Autograder.cell_timeout = 30.0
c.Autograder.notebook_timeout = 180.0
c.Autograder.output_limit = 1024**2

# The book's address: every "Read:" link of a self-check and of the feedback starts with it.
# `make site` serves the book here (`make site PORT=N` stamps its own port into the release it
# makes); set the public address when the book is published elsewhere, then run
# `python exercises/build_source.py` and release again.
c.Course.book_url = "http://127.0.0.1:8000/"
