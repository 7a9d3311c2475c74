"""The ``autograder`` command: release, roster, collect, grade, status, feedback, export."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from autograder.config import add_arguments, add_text_arguments
from autograder.course.directory import Course, CourseError
from autograder.course.release import release
from autograder.tables import Column, format_rows


def _default_course() -> str:
    here = Path.cwd()
    if (here / "source").is_dir():
        return str(here)
    return "exercises"


def build_parser() -> argparse.ArgumentParser:
    """Build the argument parser, one sub-command per step of a grading run."""
    parser = argparse.ArgumentParser(
        prog="autograder",
        description="Hardened, parallel, resumable grading of an nbgrader course: student "
                    "code runs sandboxed, scoring happens outside the kernel.",
    )
    parser.add_argument("--course", default=None, metavar="DIR",
                        help="the nbgrader course directory (default: exercises/, or the "
                             "current directory if it holds source/)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")
    db_help = ("the gradebook's URL for this command: sqlite:///FILE or "
               "postgresql+psycopg2://USER@HOST:PORT/DATABASE (default: c.Autograder.db_url, "
               "else nbgrader's c.CourseDirectory.db_url, else COURSE/gradebook.db)")
    parser.add_argument("--db", default=None, metavar="URL", help=db_help)
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    # --course is accepted after the command too (``autograder grade ps1 --course DIR``).
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--course", default=argparse.SUPPRESS, metavar="DIR",
                        help="the nbgrader course directory")
    common.add_argument("--db", default=argparse.SUPPRESS, metavar="URL", help=db_help)
    original = sub.add_parser

    def add_parser(name, **kwargs):
        return original(name, parents=[common, *kwargs.pop("parents", [])], **kwargs)

    sub.add_parser = add_parser

    p = sub.add_parser("release", help="generate the student version and a zip to hand out",
                       description="Run nbgrader generate_assignment and zip the release "
                                   "into handout/ASSIGNMENT.zip.")
    p.add_argument("assignment")
    p.add_argument("--output", type=Path, help="where to write the zip")

    p = sub.add_parser("collect", help="import submissions into submitted/",
                       description="Import submissions from a folder or a zip: nbgrader's "
                                   "STUDENT_ID/ASSIGNMENT/*.ipynb (also under one wrapping "
                                   "folder), Canvas, Moodle, GitHub Classroom or flat "
                                   "STUDENT_ID.ipynb (LMS ids mapped by the roster). Exit "
                                   "status 0 only if nothing was rejected and something was "
                                   "imported.")
    p.add_argument("assignment")
    p.add_argument("path", type=Path)

    p = sub.add_parser("roster", help="import the class list (maps LMS ids to student ids)",
                       description="Import a roster CSV (columns id, first name, last name, "
                                   "email; optional canvas id, moodle id, github) into "
                                   "nbgrader's students; collect maps LMS downloads with it. "
                                   "A roster with a problem is refused whole.")
    p.add_argument("action", choices=["import"])
    p.add_argument("path", type=Path)

    p = sub.add_parser("grade", help="grade every submission in sandboxes, in parallel",
                       description="Grade every submission not graded yet into nbgrader's "
                                   "gradebook, each in a fresh sandboxed kernel, and print a "
                                   "table of scores. A killed run can simply be started again.")
    p.add_argument("assignment")
    p.add_argument("--force", action="store_true", help="regrade submissions already graded")
    p.add_argument("--student", action="append", help="grade only this student (repeatable)")
    p.add_argument("--json", type=Path, help="also write the table as JSON to this file")
    p.add_argument("--verbose", action="store_true",
                   help="print each submission's details in full (cut at 300 characters)")
    add_text_arguments(p)
    limits = p.add_argument_group(
        "limits and timeouts", "Each is a traitlets option of the course's nbgrader_config.py "
        "(c.Autograder.NAME); a flag given here overrides it for this run.")
    add_arguments(limits)

    p = sub.add_parser("status", help="per student: autograded, written parts waiting, "
                                      "manually graded, feedback",
                       description="List every student of the assignment: submitted, "
                                   "autograded (which attempt), how many grades a person "
                                   "gave, feedback generated, and the written parts that "
                                   "wait for a person in formgrader.")
    p.add_argument("assignment")

    p = sub.add_parser("formgrader", help="JupyterLab on the course for manual grading",
                       description="Start JupyterLab in the course directory with formgrader's "
                                   "math typeset by a local MathJax; then open the menu "
                                   "Nbgrader > Formgrader. Arguments after -- go to Jupyter "
                                   "(e.g. -- --no-browser --port 8890).")
    p.add_argument("jupyter_args", nargs=argparse.REMAINDER, help=argparse.SUPPRESS)

    p = sub.add_parser("mark", help="grade written answers with their rubric (local page)",
                       description="Open a local page (127.0.0.1, a token in its URL) that "
                                   "shows one written answer at a time with its rubric items "
                                   "and comment bank, and saves the score and comment into "
                                   "nbgrader's gradebook. With --student and --part, mark "
                                   "one answer without the page (--apply ITEMS, --comment, "
                                   "--score).")
    p.add_argument("assignment")
    p.add_argument("--part", help="only this written part (its grade_id)")
    p.add_argument("--port", type=int, default=0, help="the page's port (default: a free one)")
    p.add_argument("--student", help="mark this student's answer without the page")
    p.add_argument("--apply", default=None, metavar="ID,ID",
                   help="the rubric items earned, comma-separated ('' for none)")
    p.add_argument("--comment", default="", help="the comment to the student")
    p.add_argument("--score", type=float, default=None,
                   help="an explicit score (default: the sum of the items applied)")

    final = argparse.ArgumentParser(add_help=False)
    final.add_argument("--final", action="store_true",
                       help="count written answers nobody graded yet as 0 (by default they "
                            "are shown as not graded yet, not as 0)")
    p = sub.add_parser("feedback", help="per-student HTML feedback", parents=[final],
                       description="Generate feedback/STUDENT/ASSIGNMENT/*.html with nbgrader; "
                                   "hidden tests are not shown, each check's message is; math "
                                   "is typeset offline (feedback/_static).")
    p.add_argument("assignment")

    p = sub.add_parser("export", help="grades CSV (nbgrader, Canvas, Moodle) and class report",
                       parents=[final],
                       description="Write the grades CSV (nbgrader's columns plus one per "
                                   "part, or Canvas's or Moodle's grade import) and the class "
                                   "report (pass rates, named mistakes, histogram, links to "
                                   "the feedback), one offline HTML page.")
    p.add_argument("assignment")
    p.add_argument("--format", choices=["nbgrader", "canvas", "moodle"], default="nbgrader",
                   dest="fmt", help="CSV format (default: nbgrader's)")
    p.add_argument("--output", type=Path,
                   help="CSV path (default: COURSE/grades-ASSIGNMENT[-FORMAT].csv)")
    p.add_argument("--report-dir", type=Path,
                   help="report folder (default: COURSE/reports/ASSIGNMENT)")

    p = sub.add_parser("report", help="the class report alone (per part, per student, plots)",
                       parents=[final],
                       description="Write COURSE/reports/ASSIGNMENT/index.html (per part: pass "
                                   "rate, difficulty, discrimination, named mistakes, why "
                                   "parts got 0; per student: score, lateness, attempts, a "
                                   "page of their own) without the CSV; `export` writes it "
                                   "too.")
    p.add_argument("assignment")
    p.add_argument("--out", type=Path, dest="report_dir",
                   help="report folder (default: COURSE/reports/ASSIGNMENT)")

    p = sub.add_parser("similarity", help="pairs of submissions with similar code (an aid, "
                       "not a verdict)",
                       description="Compare every pair of submissions' answer code with "
                                   "copydetect, the release's starter code excluded, and "
                                   "write the most similar pairs side by side, shared spans "
                                   "marked, to COURSE/reports/ASSIGNMENT/similarity.html. "
                                   "Nothing is graded or penalised.")
    p.add_argument("assignment")
    p.add_argument("--top", type=int, default=20, help="pairs shown (default: 20)")
    p.add_argument("--out", type=Path, help="folder (default: COURSE/reports/ASSIGNMENT)")

    p = sub.add_parser("handback", help="feedback back to students: per-student zips and the "
                       "LMS's upload bundle", parents=[final],
                       description="Zip each student's grade, lateness and feedback pages "
                                   "into handback/ASSIGNMENT/students/STUDENT.zip and, with "
                                   "--lms canvas or moodle, the LMS's bundle (Canvas's "
                                   "Re-Upload Submissions naming, Moodle's feedback-files "
                                   "folders). Run `autograder feedback` first.")
    p.add_argument("assignment")
    p.add_argument("--lms", choices=["zip", "canvas", "moodle"], default="zip",
                   help="which bundle besides the per-student zips (default: zip, none)")
    p.add_argument("--from", type=Path, dest="download", metavar="DOWNLOAD",
                   help="Canvas: the download collected (its file names hold the ids Canvas "
                        "matches a re-uploaded file on)")
    p.add_argument("--output", type=Path, help="folder (default: COURSE/handback/ASSIGNMENT)")
    p.add_argument("--dry-run", action="store_true",
                   help="say what would go to whom; write nothing")

    p = sub.add_parser("db", help="move a gradebook to another database (PostgreSQL)",
                       description="Copy every row of a gradebook (nbgrader's tables, the "
                                   "journal, the attempts) into another database, in one "
                                   "transaction, and check it row for row (count and content "
                                   "per table). A target that already holds rows is refused "
                                   "unless --replace. Then set c.CourseDirectory.db_url to the "
                                   "target in nbgrader_config.py.")
    p.add_argument("action", choices=["copy"])
    p.add_argument("source", help="a SQLite gradebook file (or any gradebook URL)")
    p.add_argument("target", help="the target URL, e.g. postgresql+psycopg2://USER@HOST/DB")
    p.add_argument("--replace", action="store_true",
                   help="empty the target's gradebook tables first")
    return parser


def _release(course, args, progress) -> int:
    """``autograder release``: check the rubric, then write the student version."""
    from autograder.gradebook.rubric import written_parts

    written_parts(course, args.assignment)  # a malformed rubric stops the release
    print(f"released {args.assignment}: {release(course, args.assignment, args.output)}")
    return 0


def _collect(course, args, progress) -> int:
    """``autograder collect``: import an LMS download; 1 if a file was rejected."""
    from autograder.intake.collect import collect

    report = collect(course, args.assignment, args.path, progress=progress)
    print(report.table())
    print(f"\n{len(report.accepted)} submission(s) imported, "
          f"{len(report.rejected)} file(s) rejected")
    if not report.accepted:
        print("autograder: error: nothing was imported", file=sys.stderr)
    return 0 if report.ok else 1


def _roster(course, args, progress) -> int:
    """``autograder roster``: import the class list into the gradebook."""
    from autograder.intake.roster import import_roster

    count = import_roster(course, args.path)
    print(f"roster: {count} student(s) imported into the gradebook")
    return 0


def _formgrader(course, args, progress) -> int:
    """``autograder formgrader``: nbgrader's formgrader on this course."""
    from autograder.reports.formgrader import run

    return run(course, [a for a in args.jupyter_args if a != "--"])


def _status(course, args, progress) -> int:
    """``autograder status``: who is collected, graded, late, waiting for a person."""
    from autograder.gradebook.manual import format_status, formgrader_hint, status_rows

    rows = status_rows(course, args.assignment)
    print(format_status(rows))
    _say_lateness_and_earlier(course, args.assignment)
    hint = formgrader_hint(course, sum(1 for r in rows if r["waiting"]))
    if hint:
        print(hint)
    return 0


def _feedback(course, args, progress) -> int:
    """``autograder feedback``: one HTML page per student."""
    from autograder.reports.feedback import feedback

    pages = feedback(course, args.assignment, progress=progress, final=args.final)
    print(f"{len(pages)} feedback page(s) in {course.root / 'feedback'}")
    _say_waiting(course, args.assignment, args.final,
                 "feedback says 'not graded yet' for them")
    return 0


def _handback(course, args, progress) -> int:
    """``autograder handback``: feedback and grades in the LMS's upload format."""
    from autograder.reports.handback import handback

    plan, written = handback(course, args.assignment, args.lms, args.download,
                             args.output, args.dry_run, args.final)
    print(plan)
    print("dry run: nothing written" if args.dry_run else
          "\n".join(f"written: {path}" for path in written))
    return 0


def _export(course, args, progress) -> int:
    """``autograder export``: the grades CSV and the class report."""
    from autograder.reports.class_report import class_report
    from autograder.reports.export import export_csv

    path, _ = export_csv(course, args.assignment, args.output, args.fmt, args.final)
    print(f"grades: {path}")
    print(f"report: {class_report(course, args.assignment, args.report_dir, args.final)}")
    _say_waiting(course, args.assignment, args.final,
                 "their cells are empty in the CSV and left out of the report's pass rates")
    return 0


def _report(course, args, progress) -> int:
    """``autograder report``: the class report alone."""
    from autograder.reports.class_report import class_report

    print(f"report: {class_report(course, args.assignment, args.report_dir, args.final)}")
    return 0


def main(argv=None) -> int:
    """Run the command line; return the exit status."""
    args = build_parser().parse_args(argv)
    progress = not args.no_progress and sys.stderr.isatty()
    # Each command's modules are imported by its own function: --help and a mistyped command
    # do not pay for nbgrader (about 2 s to import), nor `autograder status` for the jail's.
    commands = {"release": _release, "collect": _collect, "roster": _roster,
                "grade": _grade, "formgrader": _formgrader,
                "mark": _mark,
                "status": _status, "feedback": _feedback, "handback": _handback,
                "export": _export, "report": _report,
                "similarity": _similarity}
    try:
        if args.command == "db":
            return _db(args)
        course = Course(args.course or _default_course(), db_url=args.db)
        return commands[args.command](course, args, progress)
    except CourseError as exc:
        print(f"autograder: error: {exc}", file=sys.stderr)
        return 2


def _similarity(course, args, progress) -> int:
    """``autograder similarity``: write the page, list the pairs it shows."""
    from autograder.reports.similarity import similarity_report

    path, pairs = similarity_report(course, args.assignment, args.top, args.out)
    for rank, pair in enumerate(pairs[:args.top], start=1):
        print(f"{rank:3d}. {pair.similarity:4.0%}  {pair.first.student}  {pair.second.student}")
    print(f"similarity: {path} ({len(pairs)} pair(s) share code beyond the starter code; an "
          "aid for reading, not a verdict)")
    return 0


def _mark(course, args, progress) -> int:
    """``autograder mark``: the marking page, or one answer marked from the command line."""
    from autograder.gradebook.writer import SchemaError, check_schema

    try:  # a person's marks go only into a gradebook as nbgrader makes it
        check_schema(course.db_url, when="before marking")
    except SchemaError as exc:
        raise CourseError(str(exc)) from None
    if args.student is None:
        if args.apply is not None or args.comment or args.score is not None:
            raise CourseError("--apply, --comment and --score mark one answer: give "
                              "--student and --part too")
        from autograder.reports.marking import serve

        return serve(course, args.assignment, args.part, args.port)
    if args.part is None:
        raise CourseError("--student marks one answer: give its written part with --part")
    from autograder.gradebook.rubric import mark

    items = [i.strip() for i in (args.apply or "").split(",") if i.strip()]
    saved = mark(course, args.assignment, args.student, args.part, items, args.comment,
                 args.score)
    print(f"{args.student} {args.part}: {saved['score']:g} / {saved['points']:g}"
          + (f" (items {', '.join(saved['applied'])})" if saved["applied"] else ""))
    return 0


def _say_lateness_and_earlier(course, assignment):
    """Print each collected student's lateness, and the earlier submissions collect kept.

    Lines read ``student: ...``, so that the status table's own lines, which start with the
    student id alone, stay the only ones that do. Without any deadline nothing is printed.
    """
    from autograder.intake.collect import superseded
    from autograder.intake.lateness import describe_lateness

    lateness = {s: text for s, text in describe_lateness(course, assignment).items()
                if text != "no due date"}
    if lateness:
        print("\nlateness (from the LMS's record or the time of collection):")
        print("\n".join(f"{s}: {text}" for s, text in lateness.items()))
    earlier = superseded(course, assignment)
    if earlier:
        print("\nearlier submissions, superseded by a later one of the same download:")
        for student, items in earlier.items():
            for item in items:
                when = f", LMS time {item['lms_time']}" if item["lms_time"] else ""
                print(f"{student}: {item['from']}{when}: kept in {item['kept']}")


def _say_waiting(course, assignment, final, what):
    """Print how many submissions have written answers waiting (unless ``--final``)."""
    if final:
        return
    from nbgrader import api

    from autograder.gradebook.manual import formgrader_hint, waiting
    from autograder.gradebook.writer import course_id_of

    with api.Gradebook(course.db_url, course_id=course_id_of(course)) as gb:
        count = len(waiting(gb, assignment))
    if count:
        print(f"{count} submission(s) have written answers not graded yet: {what}; "
              "--final counts them as 0.")
        print(formgrader_hint(course, count))


def _db(args) -> int:
    """``autograder db copy SOURCE TARGET``: copy a gradebook, checked row for row."""
    from autograder.gradebook.database import check_url, copy_gradebook, describe
    from autograder.gradebook.writer import SchemaError, check_schema, own_ddl

    source = args.source
    if "://" not in source:
        path = Path(source).resolve()
        if not path.is_file():
            raise CourseError(f"no gradebook file {path}")
        source = f"sqlite:///{path}"
    source, target = check_url(source), check_url(args.target)
    try:
        check_schema(source, when="before the copy")
    except SchemaError as exc:
        raise CourseError(str(exc)) from None
    copied = copy_gradebook(source, target, replace=args.replace, own_ddl=own_ddl)
    print(format_rows([Column(), Column()], [(name, f"{count:>7} rows  same count and content")
                                             for name, count in copied.items()], header=False))
    print(f"copied {sum(copied.values())} rows from {describe(source)} to {describe(target)}; "
          "set c.CourseDirectory.db_url to the target in nbgrader_config.py")
    return 0


def _say_limits(settings, options):
    """Print the limits the run's jails get (stdout, first); refuse without their cgroups.

    Returns
    -------
    str or None
        Why the cgroups are missing, if the run opted out of them (else None).

    Raises
    ------
    CourseError
        The cgroups cannot be made and the run did not opt out (nothing is graded).

    """
    # The jail's modules are for grade alone (see main): not loaded by status, export...
    from autograder.jail.pool import (
        cgroup_problem,
        cgroup_refusal,
        cgroups_on_workers,
        describe_limits,
        sandbox_available,
    )

    if options.cluster:  # each worker checks its own before it builds a jail
        problem, cgroups = None, cgroups_on_workers(settings)
    elif sandbox_available():
        return None  # the run itself says why no jail can be built here
    else:
        problem = cgroup_problem(settings.limits)
        cgroups = "enforced" if problem is None else "NOT ENFORCED"
    if problem and settings.require_cgroups:
        raise CourseError(cgroup_refusal(problem))
    print(f"autograder: {describe_limits(settings, cgroups)}", flush=True)
    if problem:
        print(f"autograder: WARNING: grading WITHOUT the jails' cgroup limits, as "
              f"allow_missing_cgroups asks: {problem}", file=sys.stderr)
    return problem


def _grade(course, args, progress) -> int:
    # nbgrader (about 2 s) and the jail's modules: not for --help nor status (see main).
    from autograder.gradebook.manual import formgrader_hint, status_rows
    from autograder.grading.grade import Grader, Interrupted, format_table, rows_json
    from autograder.intake.lateness import describe_lateness
    from autograder.jail.pool import CgroupError

    options = course.options(args)
    grader = Grader(course, args.assignment, options)
    unlimited = _say_limits(grader.settings, options)
    try:
        rows = grader.run(jobs=options.jobs or None, force=args.force, students=args.student,
                          progress=progress)
    except CgroupError as exc:  # the pool's own check, if cgroups went away since ours
        raise CourseError(str(exc)) from None
    except Interrupted as exc:
        print(f"autograder: stopped by {exc}: every jail was killed; what was recorded is "
              "complete, the rest is graded by the next run", file=sys.stderr)
        sys.stdout.flush()
        sys.stderr.flush()
        # Worker threads may still be returning from killed jails; none of them writes.
        os._exit(130)
    # Read after the run, which has checked the gradebook (its URL, its schema) and recorded
    # every grade: a bad lateness setting then costs the table its lateness, never a grade.
    try:
        lateness = describe_lateness(course, args.assignment)
    except CourseError as exc:
        lateness = {}
        print(f"autograder: WARNING: lateness not shown in the table ({exc}); the grades are "
              "recorded, fix the setting before `autograder export`", file=sys.stderr)
    for row in rows:  # the grade table's details say how late each late submission is
        if lateness.get(row["student"], "").startswith("late"):
            row["status"] = f"{row['status']}; {lateness[row['student']]}"
    print(format_table(rows, args.verbose))
    graded = sum(r["result"] == "graded" for r in rows)
    failed = sum(r["result"] == "failed" for r in rows)
    skipped = sum(r["result"] == "skipped" for r in rows)
    print(f"\n{graded} graded, {skipped} already graded, {failed} failed (rerun to retry)")
    if unlimited:
        print(f"WARNING: graded WITHOUT the jails' cgroup limits ({unlimited})")
    if args.json:
        args.json.write_text(rows_json(rows), encoding="utf-8")
    hint = formgrader_hint(course, sum(1 for r in status_rows(course, args.assignment)
                                       if r["waiting"]))
    if hint:
        print(hint)
    return 1 if failed else 0
