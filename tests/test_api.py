"""The public API of projective_camera matches ARCHITECTURE.md and is documented as promised."""

import importlib
import importlib.util
import inspect
import re
import subprocess
import sys
from pathlib import Path

import projective_camera as pc
import pytest

ARCHITECTURE = Path(__file__).resolve().parents[1] / "ARCHITECTURE.md"
MODULES = [
    "homogeneous", "transforms", "rotations", "extrinsics", "intrinsics", "camera", "canonical",
    "epipolar", "homography", "absolute_conic", "zhang", "perspective_n_point", "distortion",
    "opengl",
]


def architecture_table():
    """Module -> function names listed in the ARCHITECTURE.md table."""
    table = {}
    for line in ARCHITECTURE.read_text().splitlines():
        match = re.match(r"\| `(\w+)` \| (.*) \|$", line)
        if match:
            table[match.group(1)] = set(re.findall(r"`(\w+)\(", match.group(2)))
    return table


@pytest.mark.parametrize("module", MODULES)
def test_every_function_of_the_architecture_table_exists(module):
    listed = architecture_table()[module]
    mod = importlib.import_module(f"projective_camera.{module}")
    assert listed, f"no functions listed for {module}"
    assert listed <= set(mod.__all__), listed - set(mod.__all__)
    for name in listed:
        assert getattr(pc, name) is getattr(mod, name)


def test_package_reexports_everything_in_module_all():
    for module in MODULES:
        mod = importlib.import_module(f"projective_camera.{module}")
        for name in mod.__all__:
            assert name in pc.__all__ and getattr(pc, name) is getattr(mod, name)


def public_functions():
    for module in MODULES:
        mod = importlib.import_module(f"projective_camera.{module}")
        for name in mod.__all__:
            obj = getattr(mod, name)
            if inspect.isfunction(obj):
                yield f"{module}.{name}", obj


# Ids from the qualified name alone: a function's repr holds its address, which differs between
# pytest-xdist's workers (and then the workers disagree on what they collected).
@pytest.mark.parametrize("qualname, func",
                         [pytest.param(q, f, id=q) for q, f in public_functions()])
def test_numpydoc_sections_and_note_reference(qualname, func):
    doc = inspect.getdoc(func)
    for section in ("See Also\n--------", "Examples\n--------"):
        assert section in doc, f"{qualname} lacks {section.splitlines()[0]}"
    assert ">>> " in doc
    if inspect.signature(func).parameters:
        assert "Parameters\n----------" in doc
    assert re.search(r"(?i)(first|second) note|Hartley", doc), f"{qualname} names no equation"


def test_the_library_holds_mathematics_only():
    # Course material (the catalogue of mistakes) lives with the course, in coursecheck.
    assert not hasattr(pc, "mistakes") and not hasattr(pc, "MISTAKES")
    assert importlib.util.find_spec("projective_camera.mistakes") is None


def test_importing_the_package_does_not_import_derivations_or_sympy():
    code = (
        "import sys, projective_camera; "
        "print('projective_camera.derivations' in sys.modules, 'sympy' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"]
