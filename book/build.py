"""Build the course book: ``python book/build.py [--clean]``.

jupyter-cache re-executes a chapter only when the chapter's own code cells change,
and Sphinx re-reads a chapter only when its file changes. The chapters also depend on
the reference library, so this script keeps a hash of every ``.py`` file under
``lib/projective_camera`` (subpackages such as ``derivations/`` included) in
``_build/.lib-hash``; when the library changed since the last build it clears the
execution cache ``_build/.jupyter_cache`` *and* Sphinx's saved environment
``_build/.doctrees`` (without the latter Sphinx would not re-read, hence not
re-execute, the unchanged chapters).
It then builds the book as ``jupyter-book build <repo> -W -n --keep-going`` does (warnings
are errors, nitpicky cross-references), but with Sphinx's parallel reading and writing over
the machine's cores: MyST-NB executes each chapter while Sphinx reads it, so the chapters
execute side by side (``jupyter-book build`` has no option for Sphinx's ``-j``, so this
script calls ``jupyter_book.sphinx.build_sphinx``, the function that command calls). It exits
with the build's return code.

Options
-------
--clean
    Remove ``_build`` first (a build from scratch).
--jobs N
    Sphinx processes (default: the cores this process may use).
--no-execute-cache-check
    Skip the library hash check (for debugging only).
"""

from __future__ import annotations

import argparse
import hashlib
import os
import shutil
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BUILD = ROOT / "_build"
CACHE = BUILD / ".jupyter_cache"
DOCTREES = BUILD / ".doctrees"
HASH_FILE = BUILD / ".lib-hash"
LIB = ROOT / "lib" / "projective_camera"


def library_hash() -> str:
    """Return a SHA-256 over the paths and contents of lib/projective_camera/**/*.py."""
    digest = hashlib.sha256()
    for path in sorted(LIB.rglob("*.py")):
        digest.update(path.relative_to(LIB).as_posix().encode())
        digest.update(b"\0")
        digest.update(path.read_bytes())
        digest.update(b"\0")
    return digest.hexdigest()


def refresh_cache() -> None:
    """Clear the execution cache and environment if the library changed since the last build."""
    current = library_hash()
    previous = HASH_FILE.read_text().strip() if HASH_FILE.is_file() else None
    if previous != current:
        for path in (CACHE, DOCTREES):
            if path.exists():
                print(f"build.py: library changed, clearing {path.relative_to(ROOT)}", flush=True)
                shutil.rmtree(path)
    BUILD.mkdir(exist_ok=True)
    HASH_FILE.write_text(current + "\n")


def build(jobs: int) -> int:
    """Build the HTML book into ``_build/html`` with ``jobs`` Sphinx processes.

    The arguments are those ``jupyter-book build <repo> -W -n --keep-going`` passes to
    ``build_sphinx`` (jupyter-book 1.x, ``cli/main.py``), plus ``jobs``.
    """
    from jupyter_book.sphinx import build_sphinx
    from jupyter_cache import get_cache

    # The execution cache's database is made here, once: each Sphinx process would otherwise
    # find it missing on a clean build and create its tables, and all but the first fail
    # ("table nbproject already exists").
    get_cache(CACHE).db  # noqa: B018 (the property creates the database)
    result = build_sphinx(
        ROOT,
        BUILD / "html",
        use_external_toc=True,
        noconfig=True,
        path_config=str(ROOT / "_config.yml"),
        confoverrides={"external_toc_path": (ROOT / "_toc.yml").as_posix(),
                       "latex_individualpages": False, "nitpicky": True},
        builder="html",
        warningiserror=True,
        keep_going=True,
        jobs=jobs,
    )
    # build_sphinx returns Sphinx's status code, or the exception it caught (and printed)
    return result if isinstance(result, int) else 1


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clean", action="store_true", help="remove _build first")
    parser.add_argument("--jobs", type=int, default=len(os.sched_getaffinity(0)),
                        help="Sphinx processes (default: the cores this process may use)")
    parser.add_argument("--no-execute-cache-check", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.jobs < 1:
        parser.error(f"--jobs must be at least 1, got {args.jobs}")
    os.chdir(ROOT)  # _config.yml's paths (the execution cache's) are relative to the root
    if args.clean and BUILD.exists():
        shutil.rmtree(BUILD)
    if not args.no_execute_cache_check:
        refresh_cache()
    print(f"build.py: the book, -W -n --keep-going, {args.jobs} Sphinx process(es)", flush=True)
    start = time.perf_counter()
    code = build(args.jobs)
    print(f"build.py: finished in {time.perf_counter() - start:.1f} s with exit code {code}",
          flush=True)
    return code


if __name__ == "__main__":
    sys.exit(main())
