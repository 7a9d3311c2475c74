"""The jail image when two runs (or two Dask workers on one machine) build it at once."""

import os

import pytest

from autograder.jail import image as jail


def test_an_image_built_meanwhile_by_another_run_is_used(tmp_path, monkeypatch):
    """The loser of the race meets a non-empty folder (ENOTEMPTY) and takes the winner's."""
    monkeypatch.setattr(jail, "IMAGES", tmp_path / "images")
    real_rename = os.rename
    raced = []

    def rename_after_the_other_run(source, target):
        # The other run finishes first: its image is complete at the same path.
        os.makedirs(target)
        (target / "built-by-the-other-run").write_text("")
        raced.append(source)
        return real_rename(source, target)  # raises ENOTEMPTY, as rename(2) does

    monkeypatch.setattr(jail.os, "rename", rename_after_the_other_run)
    image = jail.build_image()
    assert raced, "the image was not built through rename"
    assert (image / "built-by-the-other-run").exists()
    assert not os.path.exists(raced[0]), "the loser's half-built folder was left behind"
    monkeypatch.setattr(jail.os, "rename", real_rename)
    assert jail.build_image() == image  # and later runs find it


def test_the_self_test_reports_each_kind_of_leak(tmp_path, monkeypatch):
    """Run here on a planted folder: a forbidden module that imports, a hidden root named by
    sys.path, by a file name, by a link and inside a .pth file; nothing reported without them."""
    from autograder.jail.inside import self_test

    hidden = str(tmp_path / "checkout")
    clean = tmp_path / "clean"
    clean.mkdir()
    (clean / "notes.txt").write_text(hidden)  # not a packaging file: not read
    assert self_test.leaks(["no_such_module_here"], [hidden], top=str(clean)) == []

    planted = tmp_path / "planted"
    (planted / "checkout-copy").mkdir(parents=True)
    (planted / "site.pth").write_text(hidden + "/lib\n")
    os.symlink(hidden, planted / "link")
    (planted / "x").mkdir()
    (planted / "x" / "file").write_text("")
    monkeypatch.syspath_prepend(hidden)
    found = self_test.leaks(["json", "no_such_module_here"], [hidden, str(planted / "x")],
                            top=str(planted))
    assert "module json can be imported" in found
    assert not any("no_such_module_here" in f for f in found)
    assert f"sys.path names {hidden}" in found
    assert f"the link {planted / 'link'} names {hidden}" in found
    assert f"{planted / 'site.pth'} names {hidden}" in found
    assert f"the file name {planted / 'x'} names {planted / 'x'}" in found


def test_the_self_test_caps_its_report():
    from autograder.jail.inside import self_test

    many = ["json"] * 60
    found = self_test.leaks(many, [], top="/nonexistent-folder")
    assert len(found) == self_test.MAX_REPORTED + 1
    assert found[-1] == f"... and {60 - self_test.MAX_REPORTED} more"


def test_the_runtime_image_holds_what_student_code_may_import_and_what_it_requires():
    from autograder.config import Autograder

    roots = Autograder().jail_packages
    found = jail.runtime_distributions(roots)
    # Each root, and what it requires (ipykernel -> jupyter_client -> pyzmq...), is in.
    assert {"ipykernel", "numpy", "scipy", "sympy", "matplotlib", "jupyter-client", "pyzmq",
            "traitlets", "mpmath", "pillow"} <= set(found)
    # The development and instructor's environment is not: tests, the book, the grader.
    for absent in ("pytest", "hypothesis", "sphinx", "jupyter-book", "nbgrader", "nbconvert",
                   "sqlalchemy", "dask", "ruff", "opencv-python-headless", "pytransform3d"):
        assert absent not in found, absent
    entries = jail.runtime_entries(roots)
    assert {"numpy", "numpy.libs", "scipy", "zmq", "IPython", "mpl_toolkits"} <= entries
    assert not {"pytest", "_pytest", "hypothesis", "sphinx", "nbgrader", "cv2"} & entries
    # An import name stands for its distribution; an unknown name is a clear error.
    assert "pyzmq" in jail.runtime_distributions(["zmq"])
    with pytest.raises(jail.ImageError, match="'no_such_distribution_here' .* not installed"):
        jail.runtime_distributions(["no_such_distribution_here"])


def test_the_runtime_entries_are_the_top_names_each_record_installs(tmp_path, monkeypatch):
    from importlib import metadata

    info = tmp_path / "pkg-1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: pkg\nVersion: 1.0\n")
    (info / "RECORD").write_text(
        "pkg/__init__.py,sha256=x,1\n"
        "pkg/../beside/x.py,,\n"  # ".." is not folded: the first part is pkg
        "../../bin/pkg-tool,,\n"  # outside site-packages: left out
        "/abs/elsewhere.py,,\n"  # absolute: left out
        "./single.py,,\n"
        '"with,comma/a.py",,\n'  # a quoted CSV field
        "pkg-1.0.dist-info/RECORD,,\n")
    dist = metadata.PathDistribution(info)
    monkeypatch.setattr(jail, "runtime_distributions", lambda roots: {"pkg": dist})
    entries = jail.runtime_entries(["pkg"])
    assert entries == {"pkg", "single.py", "with,comma", "pkg-1.0.dist-info"}
    # the same as the installed files' first path parts, the way dist.files gives them
    from_files = {f.parts[0] for f in dist.files if f.parts and f.parts[0] not in ("..", "/")}
    assert entries == from_files
