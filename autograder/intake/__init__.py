"""From an LMS download to ``submitted/``.

From an LMS download to ``submitted/``: the layouts of Canvas, Moodle and GitHub Classroom
(:mod:`.layouts`), the roster (:mod:`.roster`), collection (:mod:`.collect`), attempt stamps
(:mod:`.stamps`) and deadlines (:mod:`.lateness`).
"""
