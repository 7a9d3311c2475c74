"""The root side of each jail.

The executor: a root zygote forks one per submission, which joins its cgroups, makes
its namespaces, drops to a uid of its own and runs the two phases (:mod:`.run`, with the
kernel I/O of :mod:`.io`).
"""
