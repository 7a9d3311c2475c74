"""Build the course book: ``python book/build.py [--clean]``.

jupyter-cache re-executes a chapter only when the chapter's own code cells change,
and Sphinx re-reads a chapter only when its file changes. The chapters also depend on
the reference library, so this script keeps a hash of every ``.py`` file under
``lib/projective_camera`` (subpackages such as ``derivations/`` included) in
``_build/.lib-hash``; when the library changed since the last build it clears the
execution cache ``_build/.jupyter_cache`` *and* Sphinx's saved environment
``_build/.doctrees`` (without the latter Sphinx would not re-read, hence not
re-execute, the unchanged chapters).
It then runs ``jupyter-book build <repo> -W -n --keep-going`` (warnings are errors,
nitpicky cross-references) and exits with its return code.

Options
-------
--clean
    Remove ``_build`` first (a build from scratch).
--no-execute-cache-check
    Skip the library hash check (for debugging only).
"""

from __future__ import annotations

import argparse
import hashlib
import shutil
import subprocess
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


def jupyter_book() -> str:
    """Return the jupyter-book executable next to this Python, else the one on PATH."""
    local = Path(sys.executable).parent / "jupyter-book"
    return str(local) if local.exists() else "jupyter-book"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clean", action="store_true", help="remove _build first")
    parser.add_argument("--no-execute-cache-check", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.clean and BUILD.exists():
        shutil.rmtree(BUILD)
    if not args.no_execute_cache_check:
        refresh_cache()
    cmd = [jupyter_book(), "build", str(ROOT), "-W", "-n", "--keep-going"]
    print("build.py:", " ".join(cmd), flush=True)
    start = time.perf_counter()
    result = subprocess.run(cmd, cwd=ROOT)
    print(
        f"build.py: jupyter-book finished in {time.perf_counter() - start:.1f} s "
        f"with exit code {result.returncode}",
        flush=True,
    )
    return result.returncode


if __name__ == "__main__":
    sys.exit(main())
