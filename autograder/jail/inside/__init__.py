"""The only code besides the student's that runs inside a jail.

The boot (:mod:`.boot`) and the harness of phase 2 (:mod:`.harness`) are copied into each
jail as files; the self-test (:mod:`.self_test`) runs in one as a kernel's cell. All three
import only the standard library (and :mod:`autograder.protocol`, copied beside them).
"""
