"""The autograder's options: traitlets, read from the course's ``nbgrader_config.py``.

A course sets them next to nbgrader's own options::

    c.Autograder.checker = "mycourse.grading:CHECKER"
    c.Autograder.cell_timeout = 30.0

and every option can be overridden on the command line of ``autograder grade``
(``--cell-timeout 10``); :func:`add_arguments` builds those flags from the traits, so the help
strings shown by ``autograder grade --help`` are the ones below.
"""

from __future__ import annotations

import argparse

from traitlets import Bool, Float, Int, List, Unicode
from traitlets.config import Configurable

#: The jails' default limits, written once: the options below and the jail's own settings
#: (:class:`autograder.jail.pool.SandboxSettings` and :class:`~autograder.jail.pool.Limits`,
#: used as they are by tests and the Dask workers) both take them from here.
LIMITS = {
    "cell_timeout": 30.0,
    "notebook_timeout": 180.0,
    "output_limit": 1024**2,
    "max_restarts": 2,
    "memory_limit": 2 * 1024**3,
    "cpu_limit": 120,
    "process_limit": 64,
}


class Autograder(Configurable):
    """Limits, timeouts and the course's checker for a grading run."""

    checker = Unicode(
        "", help="Import string 'module:attribute' of the course's checker (the object that "
                 "lists an assignment's parts, draws their cases, scores the results and names "
                 "the files the kernel may see); see autograder.course.checker.Checker.",
    ).tag(config=True)
    jobs = Int(0, help="Submissions graded at once (0: one per CPU core).").tag(config=True)
    jail_packages = List(
        Unicode(), default_value=["ipykernel", "numpy", "scipy", "sympy", "matplotlib"],
        help="Distributions student code may import in a jail, with everything they require "
             "(ipykernel runs the notebook); nothing else of the environment's site-packages "
             "is in the jail image. The checker's preimport modules are added.",
    ).tag(config=True)
    cell_timeout = Float(LIMITS["cell_timeout"],
                         help="Seconds of wall time one cell may run.").tag(config=True)
    notebook_timeout = Float(LIMITS["notebook_timeout"],
                             help="Seconds of wall time one notebook may run in all.",
                             ).tag(config=True)
    output_limit = Int(LIMITS["output_limit"],
                       help="Bytes of cell output kept per notebook (the rest is cut and the "
                            "cut says so).").tag(config=True)
    max_restarts = Int(LIMITS["max_restarts"],
                       help="Kernel restarts allowed per notebook after it dies.",
                       ).tag(config=True)
    memory_limit = Int(LIMITS["memory_limit"],
                       help="Bytes of memory one kernel may use.").tag(config=True)
    cpu_limit = Int(LIMITS["cpu_limit"],
                    help="Seconds of CPU time one kernel may use.").tag(config=True)
    process_limit = Int(LIMITS["process_limit"],
                        help="Processes one kernel may have at once.").tag(config=True)
    score_timeout = Float(
        20.0, help="Seconds of wall time scoring one part of one submission may take in all "
                   "(every verdict, the named mistakes' included), in a worker process of its "
                   "own; beyond it the part scores 0 with the reason.").tag(config=True)
    score_memory = Int(
        2 * 1024**3, help="Bytes of memory scoring one part of one submission may add to its "
                          "worker process; beyond it the part scores 0 with the reason.").tag(
        config=True)
    allow_missing_cgroups = Bool(
        False, help="Grade even where the jails' cgroups (a memory, pids and CPU cap per "
                    "jail) cannot be created, with per-process rlimits only: forked children "
                    "then add up past the memory limit. Off: such a run refuses to start. "
                    "A run that uses it says so at its start and in its summary.",
    ).tag(config=True)
    cluster = Unicode(
        "", help="Address of a Dask scheduler (tcp://HOST:8786) whose workers run the jails; "
                 "empty: jails on this machine. Workers must run as root with bubblewrap and "
                 "the same checkout and packages as this machine.").tag(config=True)
    db_url = Unicode(
        "", help="The gradebook's SQLAlchemy URL (sqlite:///FILE or "
                 "postgresql+psycopg2://USER@HOST:PORT/DATABASE) for autograder commands; "
                 "empty: nbgrader's c.CourseDirectory.db_url (set that one so that "
                 "formgrader and nbgrader's own commands use the same database).",
    ).tag(config=True)


#: The traits offered as ``autograder grade`` flags (the checker is the course's choice).
CLI_TRAITS = ("jobs", "cell_timeout", "notebook_timeout", "output_limit", "max_restarts",
              "memory_limit", "cpu_limit", "process_limit", "allow_missing_cgroups",
              "score_timeout", "score_memory")

#: Text options of ``autograder grade`` (``--db`` is every command's: see the cli).
TEXT_TRAITS = {"cluster": "tcp://HOST:PORT"}


def _positive(kind, zero_ok=False):
    def parse(text):
        value = kind(text)
        if value < 0 or (value == 0 and not zero_ok):
            raise argparse.ArgumentTypeError(f"must be positive, got {text}")
        return value

    parse.__name__ = kind.__name__
    return parse


def add_arguments(parser: argparse.ArgumentParser):
    """Add one ``--option`` per trait of :data:`CLI_TRAITS`, with the trait's help.

    A Bool trait is a flag without a value (``--allow-missing-cgroups``) that turns it on.
    """
    traits = Autograder.class_traits()
    for name in CLI_TRAITS:
        trait = traits[name]
        flag = "--" + name.replace("_", "-")
        if isinstance(trait, Bool):
            parser.add_argument(flag, dest=name, action="store_const", const=True,
                                default=None,
                                help=f"{trait.help} Default: c.Autograder.{name} in "
                                     f"nbgrader_config.py, else {trait.default_value!r}.")
            continue
        kind = int if isinstance(trait, Int) else float
        aliases = [flag, "-j"] if name == "jobs" else [flag]
        parser.add_argument(*aliases, dest=name, type=_positive(kind, name == "max_restarts"),
                            default=None,
                            metavar=kind.__name__.upper(),
                            help=f"{trait.help} Default: c.Autograder.{name} in "
                                 f"nbgrader_config.py, else {trait.default_value!r}.")


def add_text_arguments(parser: argparse.ArgumentParser):
    """Add one ``--option`` per trait of :data:`TEXT_TRAITS` (``--cluster``), with its help."""
    traits = Autograder.class_traits()
    for name, metavar in TEXT_TRAITS.items():
        trait = traits[name]
        parser.add_argument("--" + name.replace("_", "-"), dest=name, default=None,
                            metavar=metavar,
                            help=f"{trait.help} Default: c.Autograder.{name} in "
                                 "nbgrader_config.py.")


def load(course_config, args=None) -> Autograder:
    """Return the run's options: the course's config, then the command line's overrides.

    Parameters
    ----------
    course_config : traitlets.config.Config
        The whole config loaded from the course's ``nbgrader_config.py``.
    args : argparse.Namespace, optional
        Parsed flags; an option left at None keeps the config's value.

    Returns
    -------
    Autograder

    Examples
    --------
    >>> from traitlets.config import Config
    >>> c = Config()
    >>> c.Autograder.cell_timeout = 5.0
    >>> opts = load(c, argparse.Namespace(cell_timeout=None, jobs=3))
    >>> opts.cell_timeout, opts.jobs
    (5.0, 3)

    """
    options = Autograder(config=course_config)
    for name in (*CLI_TRAITS, *TEXT_TRAITS):
        value = getattr(args, name, None) if args is not None else None
        if value is not None:
            setattr(options, name, value)
    return options
