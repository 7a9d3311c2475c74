"""What a jail shows: the jail image, the per-run boot folder and the bwrap command line.

A jail is a bubblewrap (``bwrap``) sandbox started by an *unprivileged* process (the
executor, after it dropped from root to a uid of its own; see
:mod:`autograder.jail.executor.run`), so
bwrap builds an unprivileged user namespace: the kernel's uid 1000 inside is that uid outside,
with no capability in any namespace that matters. Inside, the root is a fresh tmpfs
(pivot_root, not chroot) holding only read-only binds of:

* the parts of ``/usr`` a kernel needs (shared libraries, the loader, ``/usr/bin``, time
  zones) with the usual ``/bin``, ``/lib`` symlinks;
* ``/opt/python``: the base interpreter's stdlib (no global site-packages), and
  ``/opt/venv``: the virtualenv's site-packages without this project's own install files;
  both are hard links in the *jail image*, built once per environment under
  ``/var/lib/autograder/images/<digest>/`` (root-only folders), so no bind source and no file
  names the checkout;
* ``/etc``: only a generated ``passwd``, ``group``, ``hosts``, ``nsswitch.conf`` and the
  host's ``ld.so.cache`` and ``localtime``;
* ``/opt/boot``: the course's kernel files, ``autograder/protocol.py`` and the jail's boot
  scripts (the per-run *boot folder*);

plus a fresh ``/proc`` (of the jail's own pid namespace), a minimal ``/dev``, tmpfs ``/tmp``,
``/dev/shm`` and home, and the work folder. Writable: only the work folder and the tmpfs's.
"""

from __future__ import annotations

import csv
import errno
import hashlib
import os
import platform
import re
import shutil
import stat
import sys
import sysconfig
import time
import uuid
from importlib import metadata
from pathlib import Path

from packaging.requirements import InvalidRequirement, Requirement

from autograder.jail import seccomp as _seccomp

BWRAP = "/usr/bin/bwrap"
STATE = Path("/var/lib/autograder")  # root-only: 0700, owned by root
IMAGES = STATE / "images"
RUNS = STATE / "runs"
LAYOUT = "jail-image-1"  # bump when the image's layout changes

#: Paths inside the jail.
PY = "/opt/python"
VENV = "/opt/venv"
BOOT = "/opt/boot"
HOME = "/home/student"
WORK = "/home/student/work"
UID = 1000

#: Debian's library folder for this machine (x86_64-linux-gnu, aarch64-linux-gnu...).
_MULTIARCH = sysconfig.get_config_var("MULTIARCH") or f"{platform.machine()}-linux-gnu"

#: The parts of /usr a kernel needs: shared libraries, the dynamic loader, a shell and
#: coreutils (subprocess users), time zones, the C.UTF-8 locale. Not /usr/lib/python3*
#: (Debian's own Python and its dist-packages) nor /usr/local.
USR_BINDS = (f"/usr/lib/{_MULTIARCH}",
             "/usr/lib64", "/usr/bin", "/usr/share/zoneinfo", "/usr/lib/locale")

#: Stdlib folders the kernel never needs (and that hold many files); the last is the build
#: configuration (config-3.11-x86_64-linux-gnu here: static library and makefiles).
_STDLIB_SKIP = {"site-packages", "test", "idlelib", "tkinter", "turtledemo", "ensurepip",
                "__phello__", os.path.basename(sysconfig.get_config_var("LIBPL") or "")} - {""}

#: The instructor's packages: the grader's own stack (gradebook, databases, the cluster,
#: notebook running, conversion and sanitizing, formgrader, the book). No kernel needs them
#: and student code has no business with them: they stay out of the image, and the run's
#: self-test proves that none imports in a jail.
INSTRUCTOR_ONLY = ("nbgrader", "sqlalchemy", "alembic", "psycopg2", "dask", "distributed",
                   "nbclient", "nbconvert", "jupyter_server", "jupyterlab", "jupyterlab_server",
                   "notebook", "jupyter_book", "nh3")

#: Packages of the environment no jail needs. debugpy is ipykernel's debugger: importing it
#: costs a kernel about 0.3 s of CPU at every start; without it ipykernel has no debugger.
#: psycopg2_binary is psycopg2's distribution (and its bundled libraries). pyseccomp builds
#: the jail's filter on the trusted side only.
_NOT_IN_JAIL = {"debugpy", "psycopg2_binary", "pyseccomp", *INSTRUCTOR_ONLY}

PASSWD = ("root:x:0:0:root:/:/usr/sbin/nologin\n"
          f"student:x:{UID}:{UID}:student:{HOME}:/bin/sh\n"
          "nobody:x:65534:65534:nobody:/:/usr/sbin/nologin\n")
GROUP = f"root:x:0:\nstudent:x:{UID}:\nnogroup:x:65534:\n"
HOSTS = "127.0.0.1 localhost jail\n::1 localhost\n"
NSSWITCH = "passwd: files\ngroup: files\nhosts: files\n"


class ImageError(RuntimeError):
    """The jail image or boot folder could not be built safely."""


def _normal(name: str) -> str:
    """Return a distribution's name as the packaging standards compare them (PEP 503)."""
    return re.sub(r"[-_.]+", "-", name).lower()


def runtime_distributions(roots) -> dict:
    """Return the installed distributions a jail needs: ``roots`` and all they require.

    Parameters
    ----------
    roots : iterable of str
        Distribution names (``ipykernel``, ``numpy``...) or, where no distribution has the
        name, import names, mapped to their distribution (``yaml`` -> ``PyYAML``).

    Returns
    -------
    dict
        Normalised name -> :class:`importlib.metadata.Distribution`, the requirement closure
        (markers evaluated for this interpreter; requirements of extras left out).

    Raises
    ------
    ImageError
        If a root is installed under neither name.

    """
    by_import = None  # import name -> distributions: reads every RECORD, so only if needed
    found, todo = {}, []
    for root in roots:
        try:
            todo.append(metadata.distribution(root))
        except metadata.PackageNotFoundError:
            if by_import is None:
                by_import = metadata.packages_distributions()
            names = by_import.get(root.split(".")[0])
            if not names:
                raise ImageError(f"{root!r} is to be in the jail but is not installed "
                                 "(neither as a distribution nor as an import name)") from None
            todo.extend(metadata.distribution(n) for n in names)
    while todo:
        dist = todo.pop()
        key = _normal(dist.metadata["Name"])
        if key in found:
            continue
        found[key] = dist
        for text in dist.requires or []:
            try:
                requirement = Requirement(text)
            except InvalidRequirement:
                continue
            if requirement.marker and not requirement.marker.evaluate({"extra": ""}):
                continue
            try:
                todo.append(metadata.distribution(requirement.name))
            except metadata.PackageNotFoundError:
                continue  # an optional dependency that is not installed: nothing to copy
    return found


def runtime_entries(roots) -> set:
    """Return the top-level names in site-packages of :func:`runtime_distributions`.

    Each distribution's RECORD says what it installed: its import packages and modules,
    compiled extensions, bundled libraries (``numpy.libs``) and its own ``.dist-info``.
    """
    entries = set()
    for dist in runtime_distributions(roots).values():
        record = dist.read_text("RECORD")
        # RECORD's first column, read as text: dist.files makes a path object of each of
        # its ~40,000 lines, which took most of a second at the start of every grading run
        paths = ([row[0] for row in csv.reader(record.splitlines()) if row]
                 if record is not None else [str(path) for path in dist.files or []])
        for path in paths:
            # the first part as PurePosixPath(path).parts[0] is: "." and empty parts dropped,
            # ".." kept (normpath would fold "pkg/../other" into "other")
            parts = [part for part in path.split("/") if part not in ("", ".")]
            if parts and not path.startswith("/") and parts[0] != "..":
                entries.add(parts[0])
    return entries


def _secure_dir(path: Path, mode=0o700):
    """Create ``path`` (root-owned, ``mode``) or check an existing one is exactly that."""
    try:
        os.mkdir(path, mode)
    except FileExistsError:
        pass
    info = os.lstat(path)
    if not stat.S_ISDIR(info.st_mode) or info.st_uid != 0:
        raise ImageError(f"{path} is not a directory owned by root")
    if stat.S_IMODE(info.st_mode) != mode:
        os.chmod(path, mode)


def _state_dirs():
    os.makedirs(STATE.parent, exist_ok=True)
    for path in (STATE, IMAGES, RUNS):
        _secure_dir(path)


def hidden_roots(extra=()) -> list[str]:
    """Paths no jail may name: the checkout (this package's parent) and ``extra``."""
    here = Path(__file__).resolve().parents[2]
    roots = {str(here), str(Path(sys.prefix).resolve()), os.path.abspath(sys.prefix)}
    roots.update(str(Path(p).resolve()) for p in extra)
    return sorted(roots)


def _sources():
    base = Path(sys.base_prefix).resolve()
    version = f"python{sys.version_info.major}.{sys.version_info.minor}"
    stdlib = base / "lib" / version
    executable = base / "bin" / version
    if not executable.exists():
        executable = Path(os.path.realpath(sys.executable))
    libs = sorted((base / "lib").glob("libpython*.so*"))
    site = Path(sysconfig.get_paths()["purelib"]).resolve()
    return version, stdlib, executable, libs, site


def _skip_site_entry(entry: Path, hidden: list[str], forbidden_tops: set,
                     allowed: set | None = None) -> bool:
    """Whether a top-level entry of site-packages stays out of the image.

    ``allowed`` (from :func:`runtime_entries`): only these entries may go in; the rules
    below then still apply to them.
    """
    name = entry.name
    if allowed is not None and name not in allowed:
        return True
    if name.startswith("__editable__") or name.endswith(".egg-link"):
        return True
    top = name.split(".")[0].split("-")[0]
    if top in forbidden_tops or name in forbidden_tops:
        return True
    if name.endswith(".pth") or name.endswith(".dist-info"):
        texts = []
        if name.endswith(".pth"):
            texts.append(entry)
        else:
            texts += [entry / "direct_url.json", entry / "RECORD"]
        for path in texts:
            try:
                text = path.read_text(encoding="utf-8", errors="replace")
            except OSError:
                continue
            if any(root in text for root in hidden) or "__editable__" in text:
                return True
    return False


def _walk(root: Path, skip_top=None):
    """Yield (relative path, lstat) of everything under ``root``, sorted, no symlink follow."""
    for dirpath, dirnames, filenames in os.walk(root):
        rel = os.path.relpath(dirpath, root)
        if rel == "." and skip_top is not None:
            dirnames[:] = [d for d in dirnames if not skip_top(Path(dirpath, d))]
            filenames = [f for f in filenames if not skip_top(Path(dirpath, f))]
        dirnames.sort()
        for name in sorted(filenames) + dirnames:
            path = os.path.join(dirpath, name)
            yield os.path.normpath(os.path.join(rel, name)), os.lstat(path)


def _place(source: str, target: str, info):
    """Hard-link (or copy) one file or symlink into the image."""
    if stat.S_ISLNK(info.st_mode):
        os.symlink(os.readlink(source), target)
    elif stat.S_ISDIR(info.st_mode):
        os.mkdir(target, 0o755)
    elif stat.S_ISREG(info.st_mode):
        try:
            os.link(source, target, follow_symlinks=False)
        except OSError:
            shutil.copy2(source, target)
            os.chmod(target, stat.S_IMODE(info.st_mode) & 0o755 | 0o444)


def build_image(forbidden_modules=(), hidden=(), packages=None) -> Path:
    """Return the jail image for this environment, building it if needed.

    Parameters
    ----------
    forbidden_modules : iterable of str
        Modules the jail must not import; their top-level packages are left out of the
        virtualenv's site-packages (the run's self-test proves none imports).
    hidden : iterable of str
        Extra paths no file of the image may name (besides the checkout).
    packages : iterable of str, optional
        The distributions student code may import (with everything they require): nothing
        else of site-packages goes in. ``None``: all of it but the forbidden and the
        instructor's packages.

    """
    _state_dirs()
    version, stdlib, executable, libs, site = _sources()
    hidden = hidden_roots(hidden)
    allowed = None if packages is None else runtime_entries(packages)
    tops = {m.split(".")[0] for m in forbidden_modules} | {"autograder"} | _NOT_IN_JAIL
    # A course module that is *only* forbidden in part (a course's scoring module) still has its
    # top level in kernel_files; leaving the installed one out keeps the rest out too.
    digest = hashlib.sha256(f"{LAYOUT}\0{version}\0{sorted(tops)}\0{hidden}\0"
                            f"{sorted(allowed) if allowed is not None else None}".encode())
    listings = _list_sources(digest, stdlib, site, hidden, tops, allowed)
    for path in [executable, *libs]:
        info = os.stat(path)
        digest.update(f"{path}\0{info.st_size}\0{info.st_mtime_ns}\n".encode())
    image = IMAGES / digest.hexdigest()[:32]
    _forget_old_images(keep=image)
    if image.is_dir():
        os.utime(image)  # in use: the clean-up above goes by this time
        return image
    tmp = IMAGES / f".build-{os.getpid()}-{uuid.uuid4().hex[:8]}"
    os.mkdir(tmp, 0o755)
    try:
        _place_python(tmp / "python", version, executable, libs, stdlib, listings["stdlib"])
        _place_venv(tmp / "venv", version, site, listings["site"])
        _write_etc(tmp / "etc")
        os.rename(tmp, image)
    except OSError as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        # rename(2) onto the folder another run (or worker) built meanwhile fails with
        # ENOTEMPTY or EEXIST; that image is the same digest, so it is as good as ours.
        if exc.errno not in (errno.ENOTEMPTY, errno.EEXIST) or not image.is_dir():
            raise
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return image


def _list_sources(digest, stdlib: Path, site: Path, hidden, tops: set, allowed) -> dict:
    """List the standard library's and site-packages' entries that go in, into the digest.

    Parameters
    ----------
    digest : hashlib._Hash
        The image's digest; each entry's path, mode, size, time and inode are added.
    stdlib, site : Path
        The standard library's and the virtualenv's site-packages folders.
    hidden, tops, allowed
        What :func:`_skip_site_entry` leaves out of site-packages.

    Returns
    -------
    listings : dict
        ``{"stdlib": [(rel, stat)], "site": [(rel, stat)]}``.

    """
    listings = {}

    def skip_stdlib(path):
        return path.name in _STDLIB_SKIP

    def skip_site(path):
        return _skip_site_entry(path, hidden, tops, allowed)

    for key, root, skip in (("stdlib", stdlib, skip_stdlib), ("site", site, skip_site)):
        entries = list(_walk(root, skip))
        listings[key] = entries
        for rel, info in entries:
            digest.update(f"{key}\0{rel}\0{info.st_mode}\0{info.st_size}\0"
                          f"{info.st_mtime_ns}\0{info.st_ino}\n".encode())
    return listings


def _place_python(py: Path, version: str, executable, libs, stdlib: Path, entries) -> None:
    """Put the interpreter, its shared libraries and the standard library under ``py``.

    Parameters
    ----------
    py : Path
        The image's ``python`` folder (``/opt/python`` in the jail).
    version : str
        ``pythonX.Y``.
    executable, libs
        The interpreter and the shared libraries it needs.
    stdlib : Path
        The standard library's folder.
    entries : list of (str, os.stat_result)
        The standard library's entries that go in.

    """
    os.makedirs(py / "bin", 0o755, exist_ok=True)
    os.makedirs(py / "lib" / version, 0o755, exist_ok=True)
    _place(str(executable), str(py / "bin" / version), os.stat(executable))
    os.symlink(version, py / "bin" / "python3")
    os.symlink(version, py / "bin" / "python")
    for lib in libs:
        _place(str(lib), str(py / "lib" / lib.name), os.lstat(lib))
    for rel, info in entries:
        _place(str(stdlib / rel), str(py / "lib" / version / rel), info)


def _place_venv(venv: Path, version: str, site: Path, entries) -> None:
    """Make the image's virtualenv: its interpreter links, pyvenv.cfg and site-packages.

    Parameters
    ----------
    venv : Path
        The image's ``venv`` folder.
    version : str
        ``pythonX.Y``.
    site : Path
        The grader's site-packages.
    entries : list of (str, os.stat_result)
        Its entries that go in.

    """
    target = venv / "lib" / version / "site-packages"
    os.makedirs(target, 0o755)
    os.makedirs(venv / "bin", 0o755)
    os.symlink(f"{PY}/bin/{version}", venv / "bin" / "python")
    os.symlink(f"{PY}/bin/{version}", venv / "bin" / "python3")
    (venv / "pyvenv.cfg").write_text(
        f"home = {PY}/bin\ninclude-system-site-packages = false\n"
        f"version = {sys.version.split()[0]}\n")
    for rel, info in entries:
        if rel.endswith("direct_url.json"):
            continue  # names where a package was installed from
        _place(str(site / rel), str(target / rel), info)


def _write_etc(etc: Path) -> None:
    """Write the image's ``/etc``: its own passwd, group, hosts, nsswitch; the host's ld cache.

    Parameters
    ----------
    etc : Path
        The image's ``etc`` folder (made here).

    """
    os.mkdir(etc, 0o755)
    for name, text in (("passwd", PASSWD), ("group", GROUP), ("hosts", HOSTS),
                       ("nsswitch.conf", NSSWITCH)):
        (etc / name).write_text(text)
    for name in ("ld.so.cache", "localtime"):
        source = Path("/etc") / name
        if source.exists():
            (etc / name).write_bytes(source.read_bytes())
    for path in (etc, *etc.iterdir()):
        os.chmod(path, 0o755 if path.is_dir() else 0o644)


def _forget_old_images(keep: Path, days: float = 7.0):
    """Remove jail images no run has used for ``days`` (each environment change makes one)."""
    cutoff = time.time() - days * 86400
    for path in IMAGES.iterdir():
        if path != keep and not path.name.startswith(".") and path.stat().st_mtime < cutoff:
            shutil.rmtree(path, ignore_errors=True)


def make_boot(files: dict) -> Path:
    """Write a per-run boot folder (root-owned, world-readable inside a 0700 parent).

    ``files`` maps a path relative to ``/opt/boot`` to its text.
    """
    _state_dirs()
    root = RUNS / f"{os.getpid()}-{uuid.uuid4().hex[:12]}"
    os.mkdir(root, 0o700)
    boot = root / "boot"
    os.mkdir(boot, 0o755)
    for rel, text in files.items():
        path = boot / rel
        if ".." in Path(rel).parts or Path(rel).is_absolute():
            raise ImageError(f"boot file outside the boot folder: {rel}")
        for parent in reversed(path.relative_to(boot).parents):
            folder = boot / parent
            if not folder.exists():
                os.mkdir(folder, 0o755)
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o644)
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            handle.write(text)
    return root


def remove_stale_runs():
    """Remove the boot folders of runs whose process is gone."""
    if not RUNS.is_dir():
        return
    for path in RUNS.iterdir():
        pid = path.name.split("-")[0]
        if pid.isdigit() and not Path(f"/proc/{pid}").exists():
            shutil.rmtree(path, ignore_errors=True)


def bwrap_args(view: str, work: str, share_net: bool, env: dict, seccomp_fd: int,
               extra=()) -> list[str]:
    """Return the bwrap command line of one jail (before the command to run in it).

    Parameters
    ----------
    view : str
        The executor's view folder holding ``python/`` and ``venv/`` (read-only overlays of
        the image), ``boot/`` and ``etc/`` (copies in the executor's tmpfs; see the
        executor).
    work : str
        The executor's folder bound read-write as the jail's work folder.
    share_net : bool
        Keep the executor's network namespace (empty: the kernel's ZMQ channels are
        abstract AF_UNIX sockets, which live in it).
    env : dict
        The jail's whole environment.
    seccomp_fd : int
        Descriptor of the seccomp program (see :mod:`autograder.jail.seccomp`).
    extra : iterable of str
        More bwrap arguments (binds of connection files).

    """
    args = [BWRAP, "--unshare-all", "--unshare-user", "--disable-userns",
            "--uid", str(UID), "--gid", str(UID), "--hostname", "jail",
            "--die-with-parent", "--new-session", "--cap-drop", "ALL", "--clearenv"]
    if share_net:
        args.append("--share-net")
    for path in USR_BINDS:
        if os.path.isdir(path):
            args += ["--ro-bind", path, path]
    for top in ("bin", "lib", "lib32", "lib64", "libx32", "sbin"):
        if os.path.islink("/" + top):
            args += ["--symlink", os.readlink("/" + top), "/" + top]
    args += ["--ro-bind", f"{view}/python", PY, "--ro-bind", f"{view}/venv", VENV,
             "--ro-bind", f"{view}/boot", BOOT]
    for name in sorted(os.listdir(f"{view}/etc")):
        args += ["--ro-bind", f"{view}/etc/{name}", f"/etc/{name}"]
    args += ["--proc", "/proc", "--dev", "/dev",
             "--size", str(64 * 1024**2), "--tmpfs", "/dev/shm",
             "--size", str(256 * 1024**2), "--tmpfs", "/tmp",
             "--size", str(64 * 1024**2), "--tmpfs", HOME,
             "--bind", work, WORK, "--chdir", WORK, *extra,
             # Last: the root and /dev tmpfs's become read-only (the scratch ones stay rw).
             "--remount-ro", "/dev", "--remount-ro", "/"]
    for key, value in env.items():
        args += ["--setenv", key, str(value)]
    args += ["--seccomp", str(seccomp_fd)]
    return args


def jail_env(extra=None) -> dict:
    """Return the environment of every process in a jail (nothing inherited)."""
    env = {
        "PATH": f"{VENV}/bin:{PY}/bin:/usr/bin:/bin",
        "HOME": HOME,
        "USER": "student",
        "LOGNAME": "student",
        "LD_LIBRARY_PATH": f"{PY}/lib",
        "PYTHONPATH": f"{BOOT}/lib",
        "PYTHONNOUSERSITE": "1",
        "PYTHONHASHSEED": "0",
        "PYTHONDONTWRITEBYTECODE": "1",
        "IPYTHONDIR": f"{HOME}/.ipython",
        "JUPYTER_CONFIG_DIR": f"{HOME}/.jupyter",
        "JUPYTER_DATA_DIR": f"{HOME}/.local/share/jupyter",
        "JUPYTER_RUNTIME_DIR": f"{HOME}/.runtime",
        "MPLCONFIGDIR": f"{HOME}/.matplotlib",
        "MPLBACKEND": "module://matplotlib_inline.backend_inline",
        "OPENBLAS_NUM_THREADS": "1",
        "OMP_NUM_THREADS": "1",
        "MKL_NUM_THREADS": "1",
        "TMPDIR": "/tmp",
        "LANG": "C.UTF-8",
    }
    env.update(extra or {})
    return env


def seccomp_program() -> bytes:
    """Return the jail's seccomp program, built by libseccomp (:mod:`autograder.jail.seccomp`)."""
    return _seccomp.build_filter()
