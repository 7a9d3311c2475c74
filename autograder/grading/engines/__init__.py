"""Where the submissions of a run are graded.

Where the submissions of a run are graded: this machine's pool, or a Dask cluster
(:mod:`.cluster`, and :mod:`.dask_worker` on each worker).
"""
