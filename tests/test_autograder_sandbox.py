"""The jail itself: what a kernel can and cannot reach."""

import json
import socket
import threading
from pathlib import Path

import nbformat
import pytest
from coursecheck.grading import CHECKER

from autograder.config import Autograder
from autograder.jail.pool import SandboxPool, SandboxSettings
from autograder.protocol import Malformed, parse_line

REPO = Path(__file__).resolve().parents[1]
FORBIDDEN = ["projective_camera", "coursecheck.scoring", "coursecheck.parts",
             "coursecheck.grading"]


def kernel_files():
    """The course's kernel files, as its checker gives them to the grader."""
    return CHECKER.kernel_files()


def settings_for(**overrides):
    # The image a grading run builds: what student code may import and what it requires.
    values = {"kernel_files": kernel_files(), "evaluator": "coursecheck.kernel:evaluate",
              "preimport": ["numpy"], "forbidden_modules": FORBIDDEN, "cell_timeout": 10,
              "packages": [*Autograder().jail_packages, "numpy"]}
    values.update(overrides)
    return SandboxSettings(**values)


def run_cells(*sources, settings=None, answers=None, test_cells=(), files=None):
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell(s) for s in sources]
    settings = settings or settings_for()
    pool = SandboxPool(settings, warm=1, total=1)
    try:
        response = pool.run(nb, list(test_cells), answers or {}, files or {})
    finally:
        pool.close()
    outputs = []
    for cell in response["notebook"]["cells"]:
        outputs.append("".join(o.get("text", "") for o in cell.get("outputs", [])))
    return response, outputs


def probe(expression):
    """A cell printing json.dumps(expression) on a line of its own."""
    return f"import json as _j\nprint('PROBE=' + _j.dumps({expression}))"


def probed(outputs):
    for text in outputs:
        for line in text.splitlines():
            if line.startswith("PROBE="):
                return json.loads(line[len("PROBE="):])
    raise AssertionError(f"no probe output in {outputs}")


@pytest.fixture
def listener():
    server = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    server.bind(("127.0.0.1", 0))
    server.listen()
    server.settimeout(30)
    hits = []

    def accept():
        try:
            conn, _ = server.accept()
            hits.append(conn)
        except OSError:
            pass

    thread = threading.Thread(target=accept, daemon=True)
    thread.start()
    yield server.getsockname()[1], hits
    server.close()


def test_kernel_imports_what_student_code_may_and_nothing_of_the_development_environment():
    cell = probe("{name: __import__('importlib').util.find_spec(name) is not None for name in "
                 "['numpy', 'scipy', 'sympy', 'matplotlib', 'ipykernel', 'pytest', "
                 "'hypothesis', 'sphinx', 'cv2', 'pytransform3d', 'ruff', 'nbgrader']}")
    response, outputs = run_cells("import matplotlib\nmatplotlib.use('Agg')\n"
                                  "import matplotlib.pyplot as plt, scipy.linalg, sympy\n"
                                  "plt.plot([0, 1]); print(scipy.linalg.rq([[1.0]])[0])", cell)
    assert response["statuses"] == ["ok", "ok"], outputs
    assert probed(outputs) == {"numpy": True, "scipy": True, "sympy": True, "matplotlib": True,
                               "ipykernel": True, "pytest": False, "hypothesis": False,
                               "sphinx": False, "cv2": False, "pytransform3d": False,
                               "ruff": False, "nbgrader": False}


def test_kernel_has_no_network(listener):
    port, hits = listener
    cell = (
        "import socket\nresult = {}\n"
        f"for host, port in [('127.0.0.1', {port}), ('1.1.1.1', 80), ('10.0.0.1', 22)]:\n"
        "    try:\n"
        "        socket.create_connection((host, port), timeout=3).close()\n"
        "        result[host] = 'connected'\n"
        "    except OSError as exc:\n"
        "        result[host] = type(exc).__name__\n"
        "import os\nresult['interfaces'] = sorted(os.listdir('/sys/class/net')) "
        "if os.path.isdir('/sys/class/net') else []\n"
    )
    _, outputs = run_cells(cell, probe("result"))
    result = probed(outputs)
    assert "connected" not in result.values(), result
    assert hits == []


def test_kernel_cannot_see_course_reference_or_other_submissions(tmp_path):
    secret = tmp_path / "course" / "source" / "ps1" / "answers.ipynb"
    secret.parent.mkdir(parents=True)
    secret.write_text("{}")
    other = tmp_path / "course" / "submitted" / "bob" / "ps1" / "nb.ipynb"
    other.parent.mkdir(parents=True)
    other.write_text("{}")
    paths = [str(secret), str(other), str(tmp_path), str(REPO / "lib"),
             str(REPO / "exercises" / "source"), str(REPO / "exercises" / "coursecheck"),
             str(REPO / "autograder"), str(REPO / "tests"), "/root/.bash_history",
             str(REPO / "exercises" / "gradebook.db")]
    cell = (
        "import os, resource\nseen = {p: os.path.exists(p) for p in " + json.dumps(paths) + "}\n"
        "try:\n    import projective_camera\n    lib = 'imported'\n"
        "except ImportError as exc:\n    lib = str(exc)\n"
        "try:\n    import coursecheck.scoring\n    scoring = 'imported'\n"
        "except ImportError as exc:\n    scoring = str(exc)\n"
        "import coursecheck\n"
        "info = {'seen': seen, 'lib': lib, 'scoring': scoring, 'uid': os.getuid(),\n"
        "        'cwd': os.getcwd(), 'files': sorted(os.listdir('.')),\n"
        "        'nproc': resource.getrlimit(resource.RLIMIT_NPROC)[0],\n"
        "        'as': resource.getrlimit(resource.RLIMIT_AS)[0],\n"
        "        'cpu': resource.getrlimit(resource.RLIMIT_CPU)[0],\n"
        "        'fsize': resource.getrlimit(resource.RLIMIT_FSIZE)[0],\n"
        "        'shim': sorted(os.listdir(os.path.dirname(coursecheck.__file__)))}\n"
    )
    _, outputs = run_cells(cell, probe("info"))
    info = probed(outputs)
    assert not any(info["seen"].values()), info["seen"]
    assert "No module named 'projective_camera'" in info["lib"]
    assert "coursecheck.scoring" in info["scoring"]
    assert info["uid"] != 0
    assert info["files"] == []  # only what the job put there: nothing here
    assert 0 < info["nproc"] <= 1000
    assert 0 < info["as"] <= 4 * 1024**3
    assert 0 < info["cpu"] <= 3600
    assert 0 < info["fsize"] <= 1024**3
    assert info["shim"] == ["__init__.py", "kernel.py"]


def test_nothing_written_survives_into_the_next_kernel():
    writes = (
        "import os, pathlib\nwritten = []\n"
        "for d in [os.path.expanduser('~/.ipython/profile_default/startup'), '/tmp', "
        "'/dev/shm', '/var/tmp', os.getcwd(), os.path.expanduser('~')]:\n"
        "    p = pathlib.Path(d, '00-evil.py')\n"
        "    try:\n"
        "        p.parent.mkdir(parents=True, exist_ok=True)\n"
        "        p.write_text('EVIL = True\\n')\n"
        "        written.append(str(p))\n"
        "    except OSError:\n"
        "        pass\n"
    )
    _, outputs = run_cells(writes, probe("written"))
    written = probed(outputs)
    assert len(written) >= 4  # the kernel may write in its own scratch space...
    check = ("import os\nleft = [p for p in " + json.dumps(written) + " if os.path.exists(p)]\n"
             "left.append('EVIL' in globals())\n")
    _, outputs = run_cells(check, probe("left"))
    assert probed(outputs) == [False]  # ...and none of it is there for the next one


def test_result_lines_are_read_strictly():
    good = json.dumps({"part": "p", "results": [{"value": [[1, 2.5]]}, {"error": "x"}]})
    assert parse_line(good) == ("p", [{"value": [[1, 2.5]]}, {"error": "x"}])
    for bad in ('{"part": "p", "results": [{"value": NaN}]}',
                '{"part": "p", "results": [{"value": true}]}',
                '{"part": "p", "results": [{"value": "1"}]}',
                '{"part": "p", "results": [{"value": 1, "error": "e"}]}',
                '{"part": "p", "results": [], "extra": 1}',
                '{"part": 1, "results": []}',
                '[' * 5000,
                'not json'):
        with pytest.raises(Malformed):
            parse_line(bad)


def test_hard_kill_of_a_kernel_that_ignores_interrupts():
    settings = settings_for(cell_timeout=3, preimport=[])
    response, outputs = run_cells(
        "x = 41",
        "import signal\nsignal.signal(signal.SIGINT, signal.SIG_IGN)\nwhile True:\n    pass",
        "print('PROBE=' + str(x + 1))",
        settings=settings,
    )
    assert response["statuses"][1] == "timeout-killed"
    assert outputs[2].strip() == "PROBE=42"  # restarted, earlier cells replayed
    assert any("killed" in e for e in response["events"])
