"""What people read.

What people read: feedback pages (:mod:`.feedback`), CSV and LMS exports (:mod:`.export`),
the class report (:mod:`.class_report`), hand-back bundles (:mod:`.handback`) and the
formgrader (:mod:`.formgrader`).
"""
