"""The two recipes of ARCHITECTURE.md, done in a temporary copy of the course: adding a
mistake is one definition in one file, adding an assignment is its authoring file and its
parts module; everything else (parts, uses, feedback, the synthetic class, the source
notebooks, the Makefile's list) follows."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

from coursecheck import seeding
from coursecheck.parts import ASSIGNMENTS

TOY_MISTAKE = '''
"""A toy mistake, added by tests/test_exercises_extend.py."""

import numpy as np

from . import Mistake

appends_two = Mistake("appends_two", "appends 2 instead of 1 (h(x) = [x, 1]: the point at "
                      "w = 2 is x / 2)")


@appends_two.replaces("to_homogeneous")
def to_homogeneous_appends_two(points):
    points = np.asarray(points, dtype=float)
    return np.hstack([points, np.full((points.shape[0], 1), 2.0)])
'''

TOY_PARTS = '''
"""ps9_toy: a toy assignment, added by tests/test_exercises_extend.py."""

import numpy as np
import projective_camera as pc

from .. import generators as gen
from ..compare import Projective
from ._notebook import Notebook

NOTEBOOK = Notebook(__name__)


@NOTEBOOK.function
def line_through(x, y):
    return np.cross(pc.to_homogeneous(x), pc.to_homogeneous(y))


def _cases(rng):
    return [{"args": [gen.rounded(rng.uniform(-5, 5, 2)), gen.rounded(rng.uniform(-5, 5, 2))]}
            for _ in range(4)]


NOTEBOOK.part("ps9_line_through", "line_through", _cases, Projective(),
              book="lines_vanishing.html#lines-of-the-projective-plane")
'''

TOY_AUTHORING = """---
jupytext:
  text_representation:
    extension: .md
    format_name: myst
kernelspec:
  display_name: Python 3
  language: python
  name: python3
---

# Problem set 9: a toy

**Your solutions must be your own**: not the course's `projective_camera`.

```{code-cell} ipython3
---
nbgrader:
  grade: false
  grade_id: ps9_setup
  locked: true
  schema_version: 3
  solution: false
  task: false
---
import numpy as np
```

```{code-cell} ipython3
---
nbgrader:
  grade: false
  grade_id: line_through_code
  locked: false
  schema_version: 3
  solution: true
  task: false
---
def line_through(x, y):
    ### BEGIN SOLUTION
    return np.cross(np.append(x, 1.0), np.append(y, 1.0))
    ### END SOLUTION
```

```{code-cell} ipython3
---
nbgrader:
  grade: true
  grade_id: ps9_line_through
  locked: true
  points: 1
  schema_version: 3
  solution: false
  task: false
---
assert np.shape(line_through(np.zeros(2), np.ones(2))) == (3,)
### BEGIN HIDDEN TESTS
from coursecheck import check

check("ps9_line_through", line_through, points=1)
### END HIDDEN TESTS
```
"""

CHECKS = """
import sys
from coursecheck import kernel, scoring, seeding
from coursecheck.mistakes import MISTAKES
from coursecheck.parts import ASSIGNMENTS, PARTS, parts_of
from exercises_class import MISTAKE_VARIANTS

# the toy assignment: listed, its part registered, its reference scores full marks
assert ASSIGNMENTS[-1] == "ps9_toy", ASSIGNMENTS
assert list(parts_of("ps9_toy")) == ["ps9_line_through"]
part = PARTS["ps9_line_through"]
assert part.uses == ("line_through",) and part.arg_names == ("x", "y")
seed = seeding.seed_for("toy-student", "ps9_toy", "ps9_line_through")
cases = scoring.cases_for("ps9_line_through", seed)
assert scoring.score("ps9_line_through", seed, scoring.expected_for("ps9_line_through",
                     cases)).fraction == 1.0

# the toy mistake: catalogued, reaches the part that uses to_homogeneous, named in feedback,
# and a student of the synthetic class makes it
assert "appends_two" in MISTAKES
pid = "ps1_to_homogeneous"
assert "appends_two" in PARTS[pid].mistakes
seed = seeding.seed_for("someone", "ps1_homogeneous", pid)
wrong = MISTAKES["appends_two"].variants["to_homogeneous"]
result = scoring.score(pid, seed, kernel.evaluate(wrong, scoring.cases_for(pid, seed)))
assert result.fraction == 0 and result.mistakes == ["appends_two"], result
assert "the point at w = 2 is x / 2" in scoring.format_feedback(result)
cell = MISTAKE_VARIANTS["ps1_homogeneous"]["appends_two"]["to_homogeneous"]
assert cell.startswith("def to_homogeneous(points):"), cell
print("toy ok")
"""

#: A plugin for the inner pytest (``-p``): it keeps the tests whose subject the two recipes
#: add or change, and leaves out the cases parametrized by an untouched item. The copy differs
#: from the checkout only by the toy files and has its course secret, so an untouched item's
#: case computes there what it computes in the outer suite, which runs it (690 of the two
#: files' 712 tests, most of this test's time). Kept: every test that is not parametrized (the
#: checks over the whole registry), every case of a toy item, and every case of a part that now
#: names the toy mistake, or of that part's assignment.
SELECT = '''
def pytest_collection_modifyitems(config, items):
    from coursecheck.parts import PARTS, parts_of

    changed = {pid for pid, part in PARTS.items() if "appends_two" in part.mistakes}
    subjects = {"appends_two", "ps9_toy", *parts_of("ps9_toy"), *changed,
                *(PARTS[pid].assignment for pid in changed)}
    keep, left = [], []
    for item in items:
        params = getattr(item, "callspec", None)
        ours = params is None or subjects & {str(v) for v in params.params.values()}
        (keep if ours else left).append(item)
    config.hook.pytest_deselected(items=left)
    items[:] = keep
'''


def _copy_course(tmp: Path, root: Path) -> Path:
    exercises = tmp / "exercises"
    ignore = shutil.ignore_patterns("__pycache__", "release", "submitted", "autograded",
                                    "feedback", "gradebook.db")
    shutil.copytree(root / "exercises", exercises, ignore=ignore)
    shutil.copytree(root / "tests", tmp / "tests", ignore=shutil.ignore_patterns(
        "__pycache__", "bench"))
    shutil.copy(root / "Makefile", tmp / "Makefile")
    return exercises


def test_add_a_mistake_and_an_assignment_in_a_copy(tmp_path, tmp_path_factory, repo, tool_env):
    # the inner pytest's plugin lives outside the copy, which must gain only the toy's files
    plugin = tmp_path_factory.mktemp("inner_plugin")
    (plugin / "toy_subjects.py").write_text(SELECT.lstrip())
    env = dict(tool_env, PYTHONPATH=os.pathsep.join(
        str(p) for p in (tmp_path / "exercises", tmp_path / "tests", repo / "lib", repo, plugin)))
    env.pop("PYTEST_ADDOPTS", None)  # the inner pytest's output is read, not the outer's options

    def run(*cmd):
        proc = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True,
                              timeout=300)
        assert proc.returncode == 0, proc.stdout + proc.stderr
        return proc.stdout

    seeding.course_secret()  # the copy takes the checkout's secret: it draws the same cases
    exercises = _copy_course(tmp_path, repo)
    before = {p.relative_to(tmp_path) for p in tmp_path.rglob("*") if p.is_file()}
    # recipe 1: one definition in one file (its test would go to tests/test_mistakes.py)
    (exercises / "coursecheck" / "mistakes" / "toy.py").write_text(TOY_MISTAKE.lstrip())
    # recipe 2: the authoring file and the parts module (and, in the course, its chapter)
    (exercises / "authoring" / "ps9_toy.md").write_text(TOY_AUTHORING)
    (exercises / "coursecheck" / "parts" / "ps9_toy.py").write_text(TOY_PARTS.lstrip())

    build = (sys.executable, str(exercises / "build_source.py"))
    assert "wrote source/ps9_toy/ps9_toy.ipynb" in run(*build)
    run(*build, "--check")
    assert "toy ok" in run(sys.executable, "-c", textwrap.dedent(CHECKS))
    # the registry's own tests take both in, unchanged (the toy mistake's "own test" is theirs):
    # those about the toys and what they change, and those over the whole registry (SELECT)
    out = run(sys.executable, "-m", "pytest", "-v", "-p", "no:cacheprovider",
              "-p", "toy_subjects", "tests/test_mistakes.py", "tests/test_exercises_parts.py")
    assert "[appends_two-to_homogeneous] PASSED" in out, out
    assert "[ps9_line_through] PASSED" in out and "[ps9_toy] PASSED" in out, out
    for kept in ("test_a_mistake_reaches_every_part_that_uses_its_function",  # whole registry
                 "test_one_parts_module_per_authoring_file",
                 "test_trivial_answers_earn_nothing[ps1_to_homogeneous]"):  # names appends_two
        assert f"{kept} PASSED" in out, (kept, out)
    listed = run("make", "-s", "--no-print-directory", "--eval",
                 "show: ; @echo $(ASSIGNMENTS)", "show").split()
    assert listed[-1] == "ps9_toy" and len(listed) == len(ASSIGNMENTS) + 1, listed

    # nothing but the three new files and the generated source folder changed
    after = {p.relative_to(tmp_path) for p in tmp_path.rglob("*") if p.is_file()
             and "__pycache__" not in p.parts}
    added = {str(p) for p in after - before} - {"exercises/.course_secret"}  # git-ignored
    assert added == {"exercises/coursecheck/mistakes/toy.py", "exercises/authoring/ps9_toy.md",
                     "exercises/coursecheck/parts/ps9_toy.py",
                     "exercises/source/ps9_toy/ps9_toy.ipynb",
                     "exercises/source/ps9_toy/selfcheck.py",
                     "exercises/source/ps9_toy/nbgrader_config.py",
                     "exercises/source/ps9_toy/selfcheck.json"}, added
