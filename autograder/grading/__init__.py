"""A submission through the jail to a verdict per part.

A submission through the jail to a verdict per part: the run over a class (:mod:`.grade`),
the notebook read and rebuilt (:mod:`.notebooks`), the results checked (:mod:`.results`) and
the engines that spread the work (:mod:`.engines`).
"""
