"""The public self-check cases of every part, and the data file that ships with a release.

The public cases of a part are the edge cases its chapter stresses (written here by hand:
points at infinity, negative and tiny scales, the zero vector, reflections, det < 0, ...)
followed by cases drawn like the hidden ones from a fixed public seed, which no student's
hidden seed (an HMAC keyed by the course secret) reproduces. :func:`selfcheck_data` computes,
in the trusted process, their expected outputs and the outputs of each catalogued mistake where
it differs; ``build_source.py`` writes that as ``source/<assignment>/selfcheck.json`` next to
``selfcheck.py`` (a copy of :mod:`coursecheck.selfcheck`), and nbgrader copies both into the
release. The reference library and the hidden cases never ship.

Every number shipped (the cases' arguments, the expected and mistake outputs) is rounded to 12
significant digits (:func:`coursecheck.generators.portable`), so that the data is the same on
every CPU. Book links start with the book's address, :func:`book_url`: ``c.Course.book_url`` in
``exercises/nbgrader_config.py``, set once for the course.
"""

from __future__ import annotations

import hashlib
import json
import os
import urllib.parse
from pathlib import Path

import numpy as np

from .compare import Allclose, Symbolic
from .generators import portable
from .kernel import evaluate
from .mistakes import mistake_description
from .parts import PARTS, parts_of
from .properties import accepts, public_bound
from .seeding import rng_for

__all__ = ["CHAPTERS", "COURSE_CONFIG", "EDGE_CASES", "book_section", "book_url",
           "public_cases", "selfcheck_data"]

#: The course's nbgrader configuration, which holds the book's address (``c.Course.book_url``).
COURSE_CONFIG = Path(__file__).resolve().parents[1] / "nbgrader_config.py"

#: Where the chapters' pages are under the book's address: ``_toc.yml`` names them
#: ``book/<chapter>`` and Sphinx writes a page ``<docname>.html``.
CHAPTERS = "book/"


def book_url() -> str:
    """Return the address the book is served at, which every book link starts with.

    It is ``c.Course.book_url`` in ``exercises/nbgrader_config.py`` (``make site`` serves the
    book at its default), or ``$COURSE_BOOK_URL`` for one release (``make site PORT=N`` sets it).

    Returns
    -------
    url : str
        An ``http`` or ``https`` URL ending with ``/``.

    Raises
    ------
    ValueError
        If the configuration sets no address, or not an http(s) URL of a folder.
    """
    url = os.environ.get("COURSE_BOOK_URL")
    where = "$COURSE_BOOK_URL"
    if not url:
        from traitlets.config.loader import PyFileConfigLoader

        config = PyFileConfigLoader(COURSE_CONFIG.name, path=str(COURSE_CONFIG.parent))
        url = config.load_config().get("Course", {}).get("book_url")
        where = f"c.Course.book_url in {COURSE_CONFIG}"
        if url is None:
            raise ValueError(f"{COURSE_CONFIG} sets no c.Course.book_url: expected the book's "
                             "address, for example c.Course.book_url = "
                             '"http://127.0.0.1:8000/"')
    parts = urllib.parse.urlsplit(str(url))
    if parts.scheme not in ("http", "https") or not parts.netloc or not str(url).endswith("/"):
        raise ValueError(f"{where} must be an http(s) URL of the site's folder, ending with "
                         f"'/' (for example http://127.0.0.1:8000/), got {url!r}")
    return str(url)


def book_section(part_id: str) -> str:
    """Return the book page and anchor of a part, relative to :func:`book_url`.

    Each part names its section where it is registered (``book=`` in
    ``coursecheck/parts/<assignment>.py``).
    """
    try:
        return CHAPTERS + PARTS[part_id].book
    except KeyError:
        raise KeyError(f"no part {part_id!r}: expected one of the registered parts, e.g. "
                       f"{next(iter(PARTS))!r}") from None


_RZ90 = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
_SHEAR = [[1.0, 0.5, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
_P0 = [[3.0, 1.0, 2.0, 1.0], [0.5, 4.0, 1.0, -2.0], [0.1, 0.2, 1.0, 3.0]]


def _args(*args) -> dict:
    return {"args": list(args)}


#: Part id -> hand-written public cases: the edge cases each chapter stresses.
EDGE_CASES: dict[str, list] = {
    "ps1_to_homogeneous": [_args([[0.0, 0.0], [-2.5, 1e-9]])],
    "ps1_from_homogeneous": [_args([[4.0, 6.0, 2.0], [2.0, 4.0, -2.0], [1e-6, 3e-6, 1e-6]])],
    "ps1_projectively_equal": [
        _args([1.0, 2.0, 3.0], [-0.5, -1.0, -1.5]),        # a negative scale
        _args([1.0, 2.0, 0.0], [-3.0, -6.0, 0.0]),         # points at infinity
        _args([1.0, 2.0, 0.0], [1.0, 2.0, 1.0]),           # at infinity vs finite
        _args([0.1, 0.2, 0.3], [0.3, 0.6, 0.9]),           # equal, but not in exact floats
        _args([1e-8, 2e-8, 3e-8], [1.0, 2.0, 3.0]),        # a tiny scale
        _args([1.0, 2.0, 3.0], [1.0, 2.0, 4.0]),
    ],
    "ps1_is_at_infinity": [_args([[1.0, 2.0, 0.0], [1.0, 2.0, -1.0], [0.0, 1.0, 0.0],
                                  [3.0, 4.0, 0.25]])],
    "ps1_euclidean_distance": [_args([[2.0, 0.0, 2.0], [3.0, 3.0, -3.0]],
                                     [[-4.0, -4.0, -2.0], [1.0, 1.0, 1.0]])],
    "ps2_rotation_center": [_args([[-2.0, 0.0, 4.0], [0.0, -2.0, 0.0], [0.0, 0.0, 2.0]])],
    "ps2_is_similarity": [
        _args([[0.0, 2.0, 1.0], [2.0, 0.0, 1.0], [0.0, 0.0, 1.0]]),       # s times a reflection
        _args([[0.0, -2.0, 1.0], [2.0, 0.0, 1.0], [0.0, 0.0, -1.0]]),     # a similarity times -1
        _args([[0.0, -2.0, 1.0], [2.0, 0.0, 1.0], [0.1, 0.0, 1.0]]),      # a last row (a, b, 1)
    ],
    "ps2_rotate_about_point": [_args(float(np.pi / 2), [1.0, 0.0])],
    "ps3_rotation_z": [_args(float(np.pi / 2))],
    "ps3_is_rotation": [
        _args(_RZ90), _args(np.diag([1.0, 1.0, -1.0]).tolist()),       # a reflection
        _args((-np.eye(3)).tolist()), _args(_SHEAR), _args(np.eye(3).tolist()),
        _args((2 * np.eye(3)).tolist()),
    ],
    "ps3_world_to_camera": [_args(_RZ90, [1.0, 2.0, 3.0])],
    "ps3_camera_to_world": [_args(_RZ90, [1.0, 2.0, 3.0])],
    "ps4_point_depth": [_args((-3.0 * np.asarray(_P0)).tolist(),           # det M < 0
                              [[0.0, 0.0, 2.0], [1.0, -1.0, -5.0], [2.0, 1.0, 0.5]])],
    "ps4_vanishing_point": [_args(_P0, [1.0, 0.0, 0.0])],
    "ps4_principal_point": [_args((-3.0 * np.asarray(_P0)).tolist())],   # det M < 0
    "ps4_null_vector": [_args([[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0],
                               [0.0, 0.0, 0.0, 1.0]])],               # affine: centre at inf.
    "ps1_direction_angle": [_args([[1.0, 1.0, 0.0], [-1.0, -1.0, 0.0], [2.0, -1.0, 0.0],
                                   [-2.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, -3.0, 0.0]])],
    "ps2_transform_lines": [
        _args(np.diag([2.0, 1.0, 1.0]).tolist(), [[1.0, 0.0, -1.0]]),   # x = 1 -> x = 2
        _args([[1.0, 0.0, 2.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], [[1.0, 0.0, -1.0],
                                                                     [0.0, 0.0, 1.0]]),
    ],
    "ps3_rotation_about_axis": [_args([0.0, 0.0, 2.0], float(np.pi / 2)),   # not a unit axis
                                _args([1.0, 1.0, 1.0], float(2 * np.pi / 3))],
    "ps3_opengl_view": [_args(_RZ90, [1.0, 2.0, 3.0])],
    "ps4_vanishing_line": [_args(_P0, [0.0, 1.0, 0.0]),
                           _args((-3.0 * np.asarray(_P0)).tolist(), [0.0, 0.0, 1.0])],
    "ps4_is_degenerate": [
        _args([[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]]),  # affine
        _args([[1.0, 0.0, 0.0, 2.0], [0.0, 1.0, 0.0, 1.0], [1.0, 1.0, 0.0, 3.0]]),  # rank 2
        _args(_P0),
    ],
    "ps5_behind_camera": [
        _args((-1.0 * np.hstack([np.eye(3), np.zeros((3, 1))])).tolist(),       # -[I | 0]
              [[0.0, 0.0, 5.0], [0.0, 0.0, -5.0], [1.0, 2.0, 0.5]]),
    ],
    # non-square pixels on a 4:3 sensor: every units and centre convention gives another K
    "ps5_sensor_calibration": [_args(4.0, 2.0, 2.5, 640, 480)],
    # a crop, then a different upscale on each axis, of a skewed camera
    "ps5_resized_calibration": [_args([[800.0, 1.5, 330.0], [0.0, 810.0, 250.0],
                                       [0.0, 0.0, 1.0]], 100, 60, 400, 300, 600, 360)],
    # the principal point 80 and 60 px off the centre, non-square pixels
    "ps5_field_of_view": [_args([[800.0, 0.0, 399.5], [0.0, 820.0, 299.5], [0.0, 0.0, 1.0]],
                                640, 480)],
    "ps5_decompose_K": [_args((-3.0 * np.asarray(_P0)).tolist())],     # det M < 0
    "ps5_decompose_R": [_args((-3.0 * np.asarray(_P0)).tolist())],
    "ps5_decompose_C": [_args((-3.0 * np.asarray(_P0)).tolist())],
}


def public_seed(part_id: str) -> int:
    """The fixed public seed of a part's drawn public cases (not secret, not a student's)."""
    digest = hashlib.sha256(f"public\x1f{part_id}".encode()).digest()
    return int.from_bytes(digest[:8], "big")


def public_cases(part_id: str) -> list:
    """Return the public cases of a part: its edge cases, then cases drawn from the public seed.

    Parameters
    ----------
    part_id : str
        A key of ``coursecheck.parts.PARTS``.

    Returns
    -------
    cases : list of dict
        JSON-able cases, the same on every call.
    """
    part = PARTS[part_id]
    drawn = (part.public_make_cases or part.make_cases)(rng_for(public_seed(part_id)))
    cases = EDGE_CASES.get(part_id, []) + list(drawn)
    return portable(json.loads(json.dumps(cases, allow_nan=False)))


def _compare_spec(compare) -> dict:
    if isinstance(compare, Allclose):
        return {"type": "allclose", "rtol": compare.rtol, "atol": compare.atol}
    return {"type": "projective", "axis": compare.axis, "rtol": compare.rtol,
            "atol": compare.atol}


def _is_boolean(part, case) -> bool:
    """Whether the reference answers yes/no (shown as True/False)."""
    if part.kind != "function":
        return False
    value = part.reference(*[np.array(a, dtype=float) for a in case["args"]])
    return np.asarray(value).dtype == bool


def part_data(part_id: str) -> dict:
    """The public data of one part: its cases with expected and mistake outputs (a part graded
    by symbolic equivalence is checked here by its values at public points; a noisy scene of a
    part graded by a property carries the bound that judges it, :func:`public_bound`)."""
    part = PARTS[part_id]
    compare = Allclose(rtol=1e-7) if isinstance(part.compare, Symbolic) else part.compare
    cases = public_cases(part_id)
    expected = evaluate(part.reference, cases)
    out = []
    for i, (case, exp) in enumerate(zip(cases, expected, strict=True)):
        if "value" not in exp:
            raise RuntimeError(f"reference of {part_id} failed on public case {i}: "
                               f"{exp['error']}")
        # a noisy scene is judged by its bound, like the hidden tests: a mistake is listed
        # where the hidden tests would reject its value
        bound = public_bound(part.compare, case)
        wrong = {}
        for name, variant in part.mistakes.items():
            (res,) = evaluate(variant, [case])
            if "value" not in res:
                continue
            if (not accepts(part.compare, res["value"], exp["value"], case) if bound
                    else not compare(res["value"], exp["value"])):
                wrong[name] = res["value"]
        out.append({**case, **({"bound": bound} if bound else {}),
                    "expected": portable(exp["value"]), "mistakes": portable(wrong)})
    return {"call": part.call, "kind": part.kind, "arg_names": list(part.arg_names),
            "compare": _compare_spec(compare), "boolean": _is_boolean(part, cases[0]),
            "book": book_section(part_id), "cases": out}


def selfcheck_data(assignment: str, book_base: str | None = None) -> dict:
    """The content of an assignment's ``selfcheck.json``.

    Parameters
    ----------
    assignment : str
        The assignment id.
    book_base : str, optional
        The URL the book links start with (default: :func:`book_url`).

    Returns
    -------
    data : dict
        ``{"assignment", "book_base", "parts": {part id: ...}, "mistakes": {name: sentence}}``.
    """
    base = book_base or book_url()
    parts = {pid: part_data(pid) for pid in parts_of(assignment)}
    names = sorted({n for p in parts.values() for c in p["cases"] for n in c["mistakes"]})
    return {"assignment": assignment, "book_base": base, "parts": parts,
            "mistakes": {n: mistake_description(n).rstrip(".") for n in names}}
