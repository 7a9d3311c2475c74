"""The only code besides the student's that runs inside a jail.

The boot (:mod:`.boot`) and the harness of phase 2 (:mod:`.harness`). They
import only the standard library and
:mod:`autograder.protocol`; they are copied into the jail as files, never imported here.
"""
