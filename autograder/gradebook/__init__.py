"""The gradebook.

The gradebook: writes and schema checks (:mod:`.writer`), SQLite and PostgreSQL
(:mod:`.database`), and the state of manual grading (:mod:`.manual`).
"""
