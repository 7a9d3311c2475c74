"""The trust boundary.

The trust boundary: the pool of executors (:mod:`.pool`), the jail image and bubblewrap's
command line (:mod:`.image`), the seccomp filter (:mod:`.seccomp`), the root side of each
jail (:mod:`.executor`) and the only files copied into one (:mod:`.inside`).
"""
