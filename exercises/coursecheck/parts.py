"""The registry of autograded parts: what the reference is, how hidden cases are drawn, how
answers are compared and which catalogued mistakes a wrong answer may match.

Every part id equals the ``grade_id`` of the test cell that checks it and starts with the
assignment's prefix (``ps1_`` ... ``ps5_``). References call the reference library
``projective_camera`` (imported lazily, at grading time, in the trusted process); symbolic
references are sympy expressions in the symbols that the notebook defines (matched by name).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import sympy as sp

__all__ = [
    "ASSIGNMENTS",
    "PARTS",
    "Allclose",
    "Part",
    "Projective",
    "mistake_description",
    "parts_of",
]

#: The assignments, in course order.
ASSIGNMENTS = (
    "ps1_homogeneous",
    "ps2_transformations",
    "ps3_rotations_extrinsics",
    "ps4_projection_matrix",
    "ps5_camera",
)


# --------------------------------------------------------------------------------------------
# comparisons
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Allclose:
    """Entry-by-entry comparison: same shape and ``np.allclose(got, expected, rtol, atol)``.

    Parameters
    ----------
    rtol : float, optional (default: 1e-6)
        Relative tolerance.
    atol : float, optional (default: 1e-8)
        Absolute tolerance.

    Examples
    --------
    >>> Allclose()([1.0, 2.0], [1.0, 2.0 + 1e-9])
    True
    >>> Allclose()([1.0, 2.0], [[1.0, 2.0]])
    False
    """

    rtol: float = 1e-6
    atol: float = 1e-8

    @property
    def describe(self) -> str:
        """Say how values are compared, for the feedback."""
        return f"entry by entry with rtol={self.rtol:g}, atol={self.atol:g}"

    def __call__(self, got, expected) -> bool:
        """Return True when ``got`` matches ``expected``."""
        a, b = np.asarray(got, dtype=float), np.asarray(expected, dtype=float)
        return a.shape == b.shape and bool(np.allclose(a, b, rtol=self.rtol, atol=self.atol))


@dataclass(frozen=True)
class Projective:
    """Comparison up to scale with ``projective_camera.projectively_equal``.

    Parameters
    ----------
    axis : None or int, optional (default: None)
        None compares the whole array as one projective object (one scale factor, for a vector
        or a matrix); ``-1`` compares a batch of row points, each with its own scale.
    rtol : float, optional (default: 1e-6)
        Relative tolerance on the unit-normalized entries.
    atol : float, optional (default: 1e-9)
        Absolute tolerance on the unit-normalized entries.

    Examples
    --------
    >>> Projective()([[1.0, 2.0], [3.0, 4.0]], [[-2.0, -4.0], [-6.0, -8.0]])
    True
    >>> Projective(axis=-1)([[1.0, 2.0], [3.0, 4.0]], [[2.0, 4.0], [-3.0, -4.0]])
    True
    >>> Projective()([0.0, 0.0], [1.0, 0.0])
    False
    """

    axis: int | None = None
    rtol: float = 1e-6
    atol: float = 1e-9

    @property
    def describe(self) -> str:
        """Say how values are compared, for the feedback."""
        what = "each row up to its own scale" if self.axis is not None else "up to scale"
        return f"{what}, by projective equality with rtol={self.rtol:g}"

    def __call__(self, got, expected) -> bool:
        """Return True when ``got`` is projectively equal to ``expected``."""
        a, b = np.asarray(got, dtype=float), np.asarray(expected, dtype=float)
        if a.shape != b.shape or a.size == 0:
            return False
        equal = _lib("homogeneous.projectively_equal")
        try:
            return bool(np.all(equal(a, b, rtol=self.rtol, atol=self.atol, axis=self.axis)))
        except ValueError:  # an all-zero vector represents no projective point
            return False


# --------------------------------------------------------------------------------------------
# the Part record
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Part:
    """One autograded part.

    Attributes
    ----------
    reference : callable or sympy expression
        Computes the expected value, with the same calling convention as the student's answer
        (called on float arrays for ``"args"`` cases, substituted for ``"subs"`` cases).
    make_cases : callable
        ``make_cases(rng) -> list of dict``: the hidden cases, JSON-serializable.
    compare : callable
        ``compare(got, expected) -> bool`` (:class:`Allclose` or :class:`Projective`).
    mistakes : dict
        Name in ``projective_camera.mistakes.MISTAKES`` -> the wrong variant's output, computed
        like ``reference`` (a callable with the same arguments, or a sympy expression).
    assignment : str
        The assignment id.
    call : str
        How the answer is shown in feedback (a function name or a variable name).
    arg_names : tuple of str
        Names of the positional arguments, for the feedback.
    uses : tuple of str
        Names of the notebook's functions the part exercises (a wrong variant of one of them
        breaks this part); the first one is the answer itself.
    kind : str
        ``"function"`` or ``"sympy"``.
    """

    reference: Callable | sp.Basic | sp.MatrixBase
    make_cases: Callable[[np.random.Generator], list]
    compare: Callable = field(default_factory=Allclose)
    mistakes: dict = field(default_factory=dict)
    assignment: str = ""
    call: str = ""
    arg_names: tuple = ()
    uses: tuple = ()
    kind: str = "function"


PARTS: dict[str, Part] = {}


def parts_of(assignment_id: str) -> dict[str, Part]:
    """Return the parts of one assignment, in registry (= notebook) order.

    Parameters
    ----------
    assignment_id : str
        For example ``"ps4_projection_matrix"``.

    Returns
    -------
    parts : dict
        Part id -> :class:`Part`.
    """
    return {pid: p for pid, p in PARTS.items() if p.assignment == assignment_id}


def _register(part_id: str, **kwargs) -> None:
    prefix = part_id.split("_", 1)[0]
    (assignment,) = [a for a in ASSIGNMENTS if a.startswith(prefix + "_")]
    kwargs.setdefault("uses", (kwargs.get("call", ""),))
    if part_id in PARTS:
        raise ValueError(f"duplicate part id {part_id}")
    PARTS[part_id] = Part(assignment=assignment, **kwargs)


# --------------------------------------------------------------------------------------------
# the reference library, imported lazily (only the trusted process ever calls these)
# --------------------------------------------------------------------------------------------


def _lib(path: str) -> Callable:
    module, name = path.rsplit(".", 1)
    return getattr(importlib.import_module(f"projective_camera.{module}"), name)


def _mistake(name: str) -> Callable:
    """The catalogued wrong variant itself, for parts whose arguments match its signature."""

    def call(*args, **kwargs):
        return _lib("mistakes.MISTAKES")[name].function(*args, **kwargs)

    call.__name__ = name
    return call


def _ref(path: str) -> Callable:
    def call(*args, **kwargs):
        return _lib(path)(*args, **kwargs)

    call.__name__ = path.rsplit(".", 1)[1]
    return call


_FALLBACK_DESCRIPTIONS = {
    "no_perspective_divide": "forgetting the perspective divide (keeping the first coordinates "
    "of the homogeneous vector instead of dividing by its last one)",
    "plus_RC": "using +RC instead of -RC in the extrinsic matrix",
    "R_instead_of_R_transpose": "using R where its transpose R^T (the inverse rotation) is "
    "needed",
    "row_vs_column": "mixing up row points and column vectors (multiplying by M instead of "
    "M^T, or returning columns instead of rows)",
    "swapped_principal_point": "swapping p_x and p_y in the calibration matrix",
    "skew_wrong_entry": "putting the skew s in the wrong entry of K",
}


def mistake_description(name: str) -> str:
    """Return the catalogue's description of a mistake.

    Parameters
    ----------
    name : str
        A key of ``projective_camera.mistakes.MISTAKES``.

    Returns
    -------
    description : str
        The catalogued ``Mistake.description`` (a short fallback text while the catalogue
        lacks the entry).
    """
    try:
        catalogue = _lib("mistakes.MISTAKES")
        return str(catalogue[name].description)
    except (ImportError, AttributeError, KeyError):
        return _FALLBACK_DESCRIPTIONS.get(name, name.replace("_", " "))


# --------------------------------------------------------------------------------------------
# random inputs
# --------------------------------------------------------------------------------------------


def _r(x, decimals: int = 3):
    """Round for readable feedback and turn into JSON lists."""
    return np.round(np.asarray(x, dtype=float), decimals).tolist()


def _rotation(rng: np.random.Generator) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] = -q[:, 0]
    return q


def _intrinsics(rng: np.random.Generator) -> dict:
    p_x = float(np.round(rng.uniform(250, 450), 1))
    p_y = float(np.round(rng.uniform(150, 240), 1))  # p_x != p_y always
    s = float(np.round(rng.choice([-1, 1]) * rng.uniform(0.5, 3.0), 2))
    return {
        "f": float(np.round(rng.uniform(2.0, 12.0), 2)),
        "m_x": float(np.round(rng.uniform(80.0, 160.0), 1)),
        "m_y": float(np.round(rng.uniform(80.0, 160.0), 1)),
        "p_x": p_x,
        "p_y": p_y,
        "s": s,
    }


def _K(rng: np.random.Generator) -> np.ndarray:
    k = _intrinsics(rng)
    return np.array([[k["f"] * k["m_x"], k["s"], k["p_x"]],
                     [0.0, k["f"] * k["m_y"], k["p_y"]],
                     [0.0, 0.0, 1.0]])


def _center(rng: np.random.Generator) -> np.ndarray:
    return np.round(rng.uniform(-5.0, 5.0, size=3), 2)


def _points_in_front(rng, R, C, n: int) -> np.ndarray:
    """World points with camera depth between 2 and 10."""
    cam = np.column_stack([rng.uniform(-2, 2, n), rng.uniform(-2, 2, n), rng.uniform(2, 10, n)])
    return np.round(cam @ R + C, 3)


def _camera(rng, scale: bool = True) -> tuple[np.ndarray, ...]:
    K, R, C = _K(rng), _rotation(rng), _center(rng)
    P = K @ R @ np.hstack([np.eye(3), -C[:, None]])
    if scale:
        P = P * rng.choice([-1.0, 1.0]) * rng.uniform(0.001, 0.01)
    return K, R, C, P


def _h(X):
    X = np.asarray(X, dtype=float)
    return np.concatenate([X, np.ones(X.shape[:-1] + (1,))], axis=-1)


def _e(X):
    X = np.asarray(X, dtype=float)
    return X[..., :-1] / X[..., -1:]


def _subs_cases(rng, names, n=4, low=0.5, high=2.0):
    return [{"subs": {name: float(np.round(rng.uniform(low, high), 4)) for name in names}}
            for _ in range(n)]


# ============================================================================================
# ps1_homogeneous
# ============================================================================================


def _cases_to_homogeneous(rng):
    return [{"args": [_r(rng.uniform(-10, 10, size=(m, n)))]}
            for m, n in ((3, 2), (4, 3), (1, 2), (5, 3))]


def _cases_from_homogeneous(rng):
    cases = []
    for m, n in ((3, 3), (4, 4), (2, 3), (5, 4)):
        X = rng.uniform(-10, 10, size=(m, n))
        X[:, -1] = rng.choice([-1, 1], size=m) * rng.uniform(0.5, 4.0, size=m)
        cases.append({"args": [_r(X)]})
    return cases


def _cases_projectively_equal(rng):
    cases = []
    for k in range(8):
        n = 3 if k % 2 else 4
        a = np.round(rng.uniform(-5, 5, size=n), 2)
        if k in (6, 7):
            a[-1] = 0.0  # points at infinity
        alpha = float(np.round(rng.choice([-1, 1]) * rng.uniform(0.2, 5.0), 2))
        b = alpha * a
        if k in (1, 3, 7):
            i = int(rng.integers(0, n - 1))
            b[i] += float(np.round(rng.uniform(1.0, 3.0), 2))
        if k == 5:
            b = b.copy()
            b[-1] = 0.0 if a[-1] != 0 else 1.0
        cases.append({"args": [_r(a, 6), _r(b, 6)]})
    return cases


def _cases_is_at_infinity(rng):
    cases = []
    for m, n in ((4, 3), (5, 4), (3, 3)):
        X = np.round(rng.uniform(-5, 5, size=(m, n)), 2)
        X[:, -1] = np.where(rng.random(m) < 0.5, 0.0, np.round(rng.uniform(0.5, 3, m), 2))
        X[0, -1], X[-1, -1] = 0.0, 1.5
        cases.append({"args": [X.tolist()]})
    return cases


def _cases_distance(rng):
    cases = []
    for m in (3, 4, 2):
        pts = []
        for _ in range(2):
            X = rng.uniform(-5, 5, size=(m, 3))
            X[:, -1] = rng.choice([-1, 1], size=m) * rng.uniform(0.5, 3.0, size=m)
            pts.append(_r(X))
        cases.append({"args": pts})
    return cases


_M = sp.Matrix(3, 3, sp.symbols("m1:4(1:4)"))
_x, _y, _w = sp.symbols("x y w")


def _e_sym(v):
    return sp.Matrix([v[i] / v[-1] for i in range(len(v) - 1)])


def _cases_ps1_symbolic(rng):
    cases = []
    for _ in range(4):
        subs = {str(s): float(np.round(rng.uniform(-2, 2), 3)) for s in _M}
        subs.update({"m31": float(np.round(rng.uniform(0.1, 0.5), 3)),
                     "m32": float(np.round(rng.uniform(0.1, 0.5), 3)),
                     "m33": float(np.round(rng.uniform(1.0, 2.0), 3))})
        subs.update({"x": float(np.round(rng.uniform(0, 2), 3)),
                     "y": float(np.round(rng.uniform(0, 2), 3)),
                     "w": float(np.round(rng.choice([-1, 1]) * rng.uniform(0.5, 3), 3))})
        cases.append({"subs": subs})
    return cases


_register(
    "ps1_to_homogeneous", call="to_homogeneous", arg_names=("points",),
    reference=_ref("homogeneous.to_homogeneous"), make_cases=_cases_to_homogeneous,
    compare=Projective(axis=-1),
)
_register(
    "ps1_from_homogeneous", call="from_homogeneous", arg_names=("points",),
    reference=_ref("homogeneous.from_homogeneous"), make_cases=_cases_from_homogeneous,
    compare=Allclose(),
    mistakes={"drop_w_without_dividing": _mistake("drop_w_without_dividing")},
)
_register(
    "ps1_projectively_equal", call="are_projectively_equal", arg_names=("a", "b"),
    reference=lambda a, b: float(_lib("homogeneous.projectively_equal")(a, b, rtol=1e-6)),
    make_cases=_cases_projectively_equal, compare=Allclose(),
)
_register(
    "ps1_is_at_infinity", call="is_at_infinity", arg_names=("points",),
    reference=_ref("homogeneous.is_at_infinity"), make_cases=_cases_is_at_infinity,
    compare=Allclose(),
)
_register(
    "ps1_euclidean_distance", call="euclidean_distance", arg_names=("x", "y"),
    uses=("euclidean_distance", "from_homogeneous"),
    reference=lambda x, y: np.linalg.norm(
        _lib("homogeneous.from_homogeneous")(x) - _lib("homogeneous.from_homogeneous")(y),
        axis=-1),
    make_cases=_cases_distance, compare=Allclose(),
    mistakes={"drop_w_without_dividing": lambda x, y: np.linalg.norm(x[:, :-1] - y[:, :-1],
                                                                     axis=-1)},
)
_register(
    "ps1_scaled_transform", call="e_of_scaled", kind="sympy",
    reference=_e_sym(_M * sp.Matrix([_x, _y, 1])), make_cases=_cases_ps1_symbolic,
    compare=Allclose(rtol=1e-7),
)


# ============================================================================================
# ps2_transformations
# ============================================================================================


def _cases_translation(rng):
    return [{"args": [_r(rng.uniform(-10, 10, size=n), 2)]} for n in (2, 3, 3, 2)]


def _cases_theta(rng, n=4):
    return [{"args": [float(np.round(rng.uniform(-np.pi, np.pi), 4))]} for _ in range(n)]


def _cases_linear(rng):
    return [{"args": [_r(rng.uniform(-3, 3, size=(n, n)), 2)]} for n in (2, 3, 3)]


def _projective_matrix(rng, n):
    M = np.eye(n + 1)
    M[:n, :n] = rng.uniform(-2, 2, size=(n, n)) + 2 * np.eye(n)
    M[:n, n] = rng.uniform(-5, 5, size=n)
    M[n, :n] = rng.uniform(-0.05, 0.05, size=n)
    return np.round(M, 3)


def _cases_apply_transform(rng):
    cases = []
    for n, m in ((2, 4), (3, 5), (2, 2), (3, 4)):
        cases.append({"args": [_projective_matrix(rng, n).tolist(),
                               _r(rng.uniform(-3, 3, size=(m, n)), 2)]})
    return cases


def _cases_rotate_about(rng):
    return [{"args": [float(np.round(rng.uniform(-np.pi, np.pi), 4)),
                      _r(rng.uniform(-5, 5, size=2), 2)]} for _ in range(4)]


_a1, _a2, _d1, _d2 = sp.symbols("a1 a2 d1 d2")


def _cases_ps2_symbolic(rng):
    cases = []
    for _ in range(4):
        subs = {str(s): float(np.round(rng.uniform(-2, 2), 3)) for s in _M}
        subs.update({"m31": float(np.round(rng.uniform(0.2, 1.0), 3)),
                     "m32": float(np.round(rng.uniform(0.2, 1.0), 3))})
        subs.update({"a1": float(np.round(rng.uniform(-3, 3), 3)),
                     "a2": float(np.round(rng.uniform(-3, 3), 3)),
                     "d1": float(np.round(rng.uniform(0.5, 2), 3)),
                     "d2": float(np.round(rng.uniform(0.5, 2), 3))})
        cases.append({"subs": subs})
    return cases


def _rotate_about(theta, c):
    T, Rot = _lib("transforms.translation_matrix"), _lib("transforms.rotation_matrix_2d")
    return _lib("transforms.compose")(T(c), Rot(theta), T(-np.asarray(c)))


_register(
    "ps2_translation_matrix", call="translation_matrix", arg_names=("t",),
    reference=_ref("transforms.translation_matrix"), make_cases=_cases_translation,
    compare=Projective(),
)
_register(
    "ps2_rotation_matrix_2d", call="rotation_matrix_2d", arg_names=("theta",),
    reference=_ref("transforms.rotation_matrix_2d"), make_cases=_cases_theta,
    compare=Projective(),
)
_register(
    "ps2_homogeneous_from_linear", call="homogeneous_from_linear", arg_names=("A",),
    reference=_ref("transforms.homogeneous_from_linear"), make_cases=_cases_linear,
    compare=Projective(),
)
_register(
    "ps2_apply_transform", call="apply_transform", arg_names=("M", "points"),
    reference=_ref("transforms.apply_transform"), make_cases=_cases_apply_transform,
    compare=Allclose(),
    mistakes={
        "row_vs_column": _mistake("row_vs_column"),
        "drop_w_without_dividing": lambda M, X: (_h(X) @ M.T)[:, :-1],
    },
)
_register(
    "ps2_rotate_about_point", call="rotate_about_point", arg_names=("theta", "c"),
    uses=("rotate_about_point", "translation_matrix", "rotation_matrix_2d"),
    reference=_rotate_about, make_cases=_cases_rotate_about, compare=Projective(),
)
_register(
    "ps2_vanishing_limit", call="limit_image", kind="sympy",
    reference=sp.Matrix([(_M[0, 0] * _d1 + _M[0, 1] * _d2) / (_M[2, 0] * _d1 + _M[2, 1] * _d2),
                         (_M[1, 0] * _d1 + _M[1, 1] * _d2) / (_M[2, 0] * _d1 + _M[2, 1] * _d2)]),
    make_cases=_cases_ps2_symbolic, compare=Allclose(rtol=1e-7),
)


# ============================================================================================
# ps3_rotations_extrinsics
# ============================================================================================


def _cases_axes(rng):
    cases = []
    for _ in range(4):
        R = _rotation(rng)
        cases.append({"args": [R[0].tolist(), R[1].tolist(), R[2].tolist()]})
    return cases


def _cases_is_rotation(rng):
    R1, R2, R3, R4 = (_rotation(rng) for _ in range(4))
    reflect = np.diag([1.0, 1.0, -1.0])
    shear = np.eye(3)
    shear[0, 1] = float(np.round(rng.uniform(0.3, 1.0), 2))
    mats = [R1, R2 @ reflect, R3, -R4, 2.0 * R1, R2 @ shear, reflect @ R4]
    return [{"args": [np.asarray(m).tolist()]} for m in mats]


def _cases_RC(rng, n=4):
    return [{"args": [_rotation(rng).tolist(), _center(rng).tolist()]} for _ in range(n)]


def _cases_to_camera(rng):
    cases = []
    for m in (3, 5, 4, 2):
        R, C = _rotation(rng), _center(rng)
        cases.append({"args": [R.tolist(), C.tolist(), _r(rng.uniform(-10, 10, (m, 3)), 2)]})
    return cases


_theta = sp.Symbol("theta")
_t = sp.Matrix(sp.symbols("t1:4"))


def _rz_sym(theta):
    c, s = sp.cos(theta), sp.sin(theta)
    return sp.Matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def _cases_ps3_symbolic(rng):
    return [{"subs": {"theta": float(np.round(rng.uniform(-3, 3), 4)),
                      "t1": float(np.round(rng.uniform(-5, 5), 3)),
                      "t2": float(np.round(rng.uniform(-5, 5), 3)),
                      "t3": float(np.round(rng.uniform(-5, 5), 3))}} for _ in range(4)]


def _camera_to_world(R, C):
    return _lib("extrinsics.invert_rigid_transform")(_lib("extrinsics.world_to_camera")(R, C))


_register(
    "ps3_rotation_z", call="rotation_z", arg_names=("theta",),
    reference=_ref("rotations.rotation_z"), make_cases=_cases_theta, compare=Allclose(),
)
_register(
    "ps3_rotation_from_axes", call="rotation_from_axes", arg_names=("u", "v", "n"),
    reference=_ref("rotations.rotation_from_axes"), make_cases=_cases_axes, compare=Allclose(),
    mistakes={"axes_as_columns": _mistake("axes_as_columns")},
)
_register(
    "ps3_is_rotation", call="is_rotation", arg_names=("R",),
    reference=lambda R: float(_lib("rotations.is_rotation")(R, atol=1e-6)),
    make_cases=_cases_is_rotation, compare=Allclose(),
)
_register(
    "ps3_world_to_camera", call="world_to_camera", arg_names=("R", "C"),
    reference=_ref("extrinsics.world_to_camera"), make_cases=_cases_RC, compare=Projective(),
    mistakes={
        "plus_RC": _mistake("plus_RC"),
        "translate_then_rotate_wrong_order": _mistake("translate_then_rotate_wrong_order"),
    },
)
_register(
    "ps3_camera_to_world", call="camera_to_world", arg_names=("R", "C"),
    reference=_camera_to_world, make_cases=_cases_RC, compare=Projective(),
    mistakes={
        "R_instead_of_R_transpose": lambda R, C: _mistake("R_instead_of_R_transpose")(
            _lib("extrinsics.world_to_camera")(R, C)),
    },
)
_register(
    "ps3_to_camera_coordinates", call="to_camera_coordinates", arg_names=("R", "C", "X"),
    uses=("to_camera_coordinates", "world_to_camera"),
    reference=lambda R, C, X: _lib("transforms.apply_transform")(
        _lib("extrinsics.world_to_camera")(R, C), X),
    make_cases=_cases_to_camera, compare=Allclose(),
    mistakes={
        "plus_RC": lambda R, C, X: (X + C) @ R.T,
        "translate_then_rotate_wrong_order": lambda R, C, X: X @ R.T - C,
        "row_vs_column": lambda R, C, X: _mistake("row_vs_column")(
            _lib("extrinsics.world_to_camera")(R, C), X),
    },
)
_register(
    "ps3_inverse_symbolic", call="G_inverse", kind="sympy",
    reference=sp.Matrix(sp.BlockMatrix([[_rz_sym(_theta).T, _t],
                                        [sp.zeros(1, 3), sp.ones(1, 1)]])),
    make_cases=_cases_ps3_symbolic, compare=Allclose(rtol=1e-7),
)


# ============================================================================================
# ps4_projection_matrix
# ============================================================================================


def _cases_focal(rng):
    return [{"args": [float(np.round(rng.uniform(0.5, 50.0), 2))]} for _ in range(3)]


def _cases_project_homogeneous(rng):
    cases = []
    for m in (4, 5, 2):
        _, R, C, P = _camera(rng)
        X = _h(_points_in_front(rng, R, C, m))
        X = X * np.round(rng.uniform(0.5, 3.0, size=(m, 1)), 2)
        cases.append({"args": [P.tolist(), X.tolist()]})
    return cases


def _cases_project(rng):
    cases = []
    for m in (4, 5, 2, 6):
        _, R, C, P = _camera(rng)
        cases.append({"args": [P.tolist(), _points_in_front(rng, R, C, m).tolist()]})
    return cases


def _cases_P(rng, n=4):
    return [{"args": [_camera(rng)[3].tolist()]} for _ in range(n)]


def _cases_null_vector(rng):
    cases = _cases_P(rng, 3)
    for _ in range(2):  # affine cameras: the centre is a point at infinity
        A = np.zeros((3, 4))
        A[:2] = np.round(rng.uniform(-3, 3, size=(2, 4)), 2)
        A[2, 3] = 1.0
        cases.append({"args": [A.tolist()]})
    return cases


def _cases_vanishing(rng):
    cases = []
    for _ in range(4):
        d = np.round(rng.uniform(-1, 1, size=3), 3)
        cases.append({"args": [_camera(rng)[3].tolist(), d.tolist()]})
    return cases


_f = sp.Symbol("f")
_X = sp.Matrix(sp.symbols("X1:5"))


def _cases_ps4_symbolic(rng):
    return [{"subs": {"f": float(np.round(rng.uniform(0.5, 5), 3)),
                      "X1": float(np.round(rng.uniform(-3, 3), 3)),
                      "X2": float(np.round(rng.uniform(-3, 3), 3)),
                      "X3": float(np.round(rng.uniform(1, 5), 3)),
                      "X4": float(np.round(rng.choice([-1, 1]) * rng.uniform(0.5, 2), 3))}}
            for _ in range(4)]


_register(
    "ps4_perspective_matrix", call="perspective_projection_matrix", arg_names=("f",),
    reference=_ref("intrinsics.perspective_projection_matrix"), make_cases=_cases_focal,
    compare=Projective(),
)
_register(
    "ps4_project_homogeneous", call="project_homogeneous", arg_names=("P", "X"),
    reference=_ref("camera.project_homogeneous"), make_cases=_cases_project_homogeneous,
    compare=Projective(axis=-1),
)
_register(
    "ps4_project", call="project", arg_names=("P", "X"),
    reference=_ref("camera.project"), make_cases=_cases_project, compare=Allclose(),
    mistakes={"no_perspective_divide": _mistake("no_perspective_divide")},
)
_register(
    "ps4_camera_center", call="camera_center", arg_names=("P",),
    reference=_ref("camera.camera_center"), make_cases=_cases_P, compare=Allclose(rtol=1e-5),
)
_register(
    "ps4_null_vector", call="null_vector", arg_names=("P",),
    reference=_ref("camera.camera_center_homogeneous"), make_cases=_cases_null_vector,
    compare=Projective(rtol=1e-5, atol=1e-8),
)
_register(
    "ps4_vanishing_point", call="vanishing_point", arg_names=("P", "d"),
    reference=lambda P, d: _lib("camera.project_homogeneous")(P, np.append(d, 0.0)),
    make_cases=_cases_vanishing,
    compare=Projective(),
)
_register(
    "ps4_canonical_symbolic", call="image_point", kind="sympy",
    reference=sp.Matrix([_f * _X[0] / _X[2], _f * _X[1] / _X[2]]),
    make_cases=_cases_ps4_symbolic, compare=Allclose(rtol=1e-7),
)


# ============================================================================================
# ps5_camera
# ============================================================================================


def _cases_calibration(rng):
    keys = ("f", "m_x", "m_y", "p_x", "p_y", "s")
    return [{"args": [k[name] for name in keys]} for k in (_intrinsics(rng) for _ in range(4))]


def _cases_KRC(rng, n=4):
    return [{"args": [_K(rng).tolist(), _rotation(rng).tolist(), _center(rng).tolist()]}
            for _ in range(n)]


def _P_plus_RC(K, R, C):
    return K @ R @ np.hstack([np.eye(3), C.reshape(3, 1)])


def _cases_pixels(rng):
    cases = []
    for m in (4, 3, 5, 2):
        K, R, C, _ = _camera(rng, scale=False)
        X = _points_in_front(rng, R, C, m)
        cases.append({"args": [K.tolist(), R.tolist(), C.tolist(), X.tolist()]})
    return cases


def _cases_canonical(rng):
    cases = []
    for m in (3, 4, 2, 5):
        pix = np.column_stack([rng.uniform(0, 640, m), rng.uniform(0, 480, m)])
        cases.append({"args": [_K(rng).tolist(), _r(pix, 1)]})
    return cases


def _cases_decompose(rng):
    cases = []
    for sign in (1.0, -1.0, 1.0, -1.0):
        _, _, _, P = _camera(rng, scale=False)
        cases.append({"args": [(sign * float(rng.uniform(0.001, 0.01)) * P).tolist()]})
    return cases


def _decompose(i):
    def part(P):
        return _lib("camera.decompose_projection")(P)[i]

    part.__name__ = f"decompose_projection(P)[{i}]"
    return part


_pix = sp.symbols("f s1 s2 c1 c2")
_X3 = sp.Matrix(sp.symbols("X1:4"))


def _ps5_reference():
    f, s1, s2, c1, c2 = _pix
    Rz = _rz_sym(_theta)
    i, j, k = Rz.row(0), Rz.row(1), Rz.row(2)
    d = _X3 - _t
    den = (k * d)[0]
    return sp.Matrix([s1 * f * (i * d)[0] / den + c1, s2 * f * (j * d)[0] / den + c2])


def _cases_ps5_symbolic(rng):
    cases = []
    for _ in range(4):
        subs = {"f": 0.5 + float(np.round(rng.uniform(0, 5), 3)),
                "s1": float(np.round(rng.uniform(50, 150), 2)),
                "s2": float(np.round(rng.uniform(50, 150), 2)),
                "c1": float(np.round(rng.uniform(200, 400), 1)),
                "c2": float(np.round(rng.uniform(100, 300), 1)),
                "theta": float(np.round(rng.uniform(-3, 3), 4)),
                "t1": float(np.round(rng.uniform(-2, 2), 3)),
                "t2": float(np.round(rng.uniform(-2, 2), 3)),
                "t3": float(np.round(rng.uniform(-2, 0), 3)),
                "X1": float(np.round(rng.uniform(-3, 3), 3)),
                "X2": float(np.round(rng.uniform(-3, 3), 3)),
                "X3": float(np.round(rng.uniform(1, 5), 3))}
        cases.append({"subs": subs})
    return cases


_register(
    "ps5_calibration_matrix", call="calibration_matrix",
    arg_names=("f", "m_x", "m_y", "p_x", "p_y", "s"),
    reference=_ref("intrinsics.calibration_matrix"), make_cases=_cases_calibration,
    compare=Projective(),
    mistakes={name: _mistake(name) for name in (
        "swapped_principal_point", "skew_wrong_entry", "forgot_pixel_scaling")},
)
_register(
    "ps5_projection_matrix", call="projection_matrix", arg_names=("K", "R", "C"),
    reference=_ref("camera.projection_matrix"), make_cases=_cases_KRC, compare=Projective(),
    mistakes={"plus_RC": _P_plus_RC, "minus_C_not_rotated": _mistake("minus_C_not_rotated")},
)
_register(
    "ps5_pixels", call="pixels", arg_names=("K", "R", "C", "X"),
    uses=("pixels", "projection_matrix"),
    reference=lambda K, R, C, X: _lib("camera.project")(
        _lib("camera.projection_matrix")(K, R, C), X),
    make_cases=_cases_pixels, compare=Allclose(),
    mistakes={
        "plus_RC": lambda K, R, C, X: _e(_h(X) @ _P_plus_RC(K, R, C).T),
        "minus_C_not_rotated": lambda K, R, C, X: _e(
            _h(X) @ _mistake("minus_C_not_rotated")(K, R, C).T),
        "no_perspective_divide": lambda K, R, C, X: _mistake("no_perspective_divide")(
            _lib("camera.projection_matrix")(K, R, C), X),
    },
)
_register(
    "ps5_canonical_coordinates", call="canonical_coordinates", arg_names=("K", "pixels"),
    reference=_ref("canonical.canonical_image_coordinates"), make_cases=_cases_canonical,
    compare=Allclose(),
    mistakes={"K_instead_of_K_inverse": _mistake("K_instead_of_K_inverse")},
)
_register(
    "ps5_decompose_K", call="lambda P: decompose_projection(P)[0]", arg_names=("P",),
    uses=("decompose_projection",),
    reference=_decompose(0), make_cases=_cases_decompose, compare=Projective(rtol=1e-5),
)
_register(
    "ps5_decompose_R", call="lambda P: decompose_projection(P)[1]", arg_names=("P",),
    uses=("decompose_projection",),
    reference=_decompose(1), make_cases=_cases_decompose, compare=Allclose(rtol=1e-5,
                                                                            atol=1e-7),
)
_register(
    "ps5_decompose_C", call="lambda P: decompose_projection(P)[2]", arg_names=("P",),
    uses=("decompose_projection",),
    reference=_decompose(2), make_cases=_cases_decompose, compare=Allclose(rtol=1e-5,
                                                                            atol=1e-7),
)
_register(
    "ps5_pixel_formula", call="eta", kind="sympy",
    reference=_ps5_reference(), make_cases=_cases_ps5_symbolic, compare=Allclose(rtol=1e-7),
)
