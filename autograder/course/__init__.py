"""The course as the grader knows it.

The nbgrader course directory (:mod:`.directory`), the checker seam through which the
grader knows the course (:mod:`.checker`), and release (:mod:`.release`).
"""
