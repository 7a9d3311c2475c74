"""Symbolic derivations of every displayed equation of the two lecture notes.

The course follows two lecture notes: *note 1* ("Homogeneous coordinates", the
course's first note, on homogeneous coordinates, transformations, points at
infinity, rotations, extrinsics, the projection matrix and the intrinsic
parameters) and *note 2* (Carlo Tomasi, "Perspective Projection in Homogeneous
Coordinates", on two cameras, the rigid transformation G, the canonical
projection and the canonical camera).

Every function of this module returns a tuple of :class:`Identity` objects, one
per displayed equation (or per claim of the surrounding prose), with the two
sides built in sympy.  ``Identity.holds()`` decides the identity symbolically;
``tests/test_derivations.py`` asserts it for every identity, and the book
displays the same objects, so a wrong formula fails a test and the build rather
than a reader.  :func:`errata` collects the places where the notes are wrong or
ambiguous, each with the statement as printed (where it can be written as an
identity, its ``holds()`` is ``False``) and the corrected statement (whose
``holds()`` is ``True``).

The module builds its symbolic matrices itself, in the same conventions as the
numerical library: points are column vectors here (sympy's natural layout),
``h`` appends a 1, ``e`` divides by the last coordinate.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from functools import wraps

import sympy as sp

__all__ = [
    "Identity",
    "Erratum",
    "h",
    "e",
    "vector",
    "projectively_equal",
    "general_matrix",
    "rotation_from_quaternion",
    "DERIVATIONS",
    "all_identities",
    "identities_by_name",
    "find_identity",
    "errata",
    "NOTE_EQUATIONS",
    "STATEMENTS",
    "display_latex",
    "product",
    "show",
]


# ---------------------------------------------------------------------------
# Building blocks
# ---------------------------------------------------------------------------


def vector(*entries) -> sp.Matrix:
    """Return a sympy column vector.

    Parameters
    ----------
    *entries : sympy expressions or str
        The entries; strings are turned into symbols.

    Returns
    -------
    v : sympy.Matrix, shape (len(entries), 1)

    Examples
    --------
    >>> vector("X", "Y", 1).T
    Matrix([[X, Y, 1]])

    """
    return sp.Matrix([sp.Symbol(x) if isinstance(x, str) else sp.sympify(x) for x in entries])


def h(v: sp.Matrix) -> sp.Matrix:
    """Return homogeneous coordinates of a Euclidean column vector (the notes' h).

    Parameters
    ----------
    v : sympy.Matrix, shape (n, 1)
        Euclidean coordinates.

    Returns
    -------
    hv : sympy.Matrix, shape (n + 1, 1)
        ``v`` with a 1 appended.

    Examples
    --------
    >>> h(vector("x", "y")).T
    Matrix([[x, y, 1]])

    """
    v = sp.Matrix(v)
    if v.shape[1] != 1:
        raise ValueError(f"h expects a column vector, got shape {v.shape}")
    return v.col_join(sp.Matrix([1]))


def e(v: sp.Matrix) -> sp.Matrix:
    """Return Euclidean coordinates of a homogeneous column vector (the notes' e).

    Parameters
    ----------
    v : sympy.Matrix, shape (n + 1, 1)
        Homogeneous coordinates whose last entry is not identically zero.

    Returns
    -------
    ev : sympy.Matrix, shape (n, 1)
        The first n entries divided by the last.

    Raises
    ------
    ValueError
        If the last entry is identically zero (a point at infinity has no
        Euclidean coordinates).

    Examples
    --------
    >>> e(vector("a", "b", "c")).T
    Matrix([[a/c, b/c]])

    """
    v = sp.Matrix(v)
    if v.shape[1] != 1 or v.shape[0] < 2:
        raise ValueError(f"e expects a column vector of length >= 2, got shape {v.shape}")
    last = v[-1]
    if sp.simplify(last) == 0:
        raise ValueError("e is undefined for a point at infinity (last coordinate 0)")
    return sp.Matrix([sp.cancel(x / last) for x in v[:-1]])


def general_matrix(name: str, rows: int, cols: int) -> sp.Matrix:
    """Return a matrix of independent symbols ``name_ij`` (1-based indices).

    Examples
    --------
    >>> general_matrix("m", 2, 2)
    Matrix([
    [m_11, m_12],
    [m_21, m_22]])

    """
    return sp.Matrix(rows, cols, lambda i, j: sp.Symbol(f"{name}_{i + 1}{j + 1}"))


def rotation_from_quaternion(a, b, c, d) -> sp.Matrix:
    """Return the rotation matrix of the (not necessarily unit) quaternion a + bi + cj + dk.

    Every rotation of 3D space arises this way, so an identity proved for this
    matrix with symbolic ``a, b, c, d`` holds for every rotation.  Dividing by
    ``a**2 + b**2 + c**2 + d**2`` makes the matrix orthonormal for every
    nonzero quaternion, which keeps the algebra rational (no trigonometry).

    Returns
    -------
    R : sympy.Matrix, shape (3, 3)

    Examples
    --------
    >>> rotation_from_quaternion(1, 0, 0, 0)
    Matrix([
    [1, 0, 0],
    [0, 1, 0],
    [0, 0, 1]])

    """
    q2 = a**2 + b**2 + c**2 + d**2
    m = sp.Matrix(
        [
            [a**2 + b**2 - c**2 - d**2, 2 * (b * c - a * d), 2 * (b * d + a * c)],
            [2 * (b * c + a * d), a**2 - b**2 + c**2 - d**2, 2 * (c * d - a * b)],
            [2 * (b * d - a * c), 2 * (c * d + a * b), a**2 - b**2 - c**2 + d**2],
        ]
    )
    return m / q2


def product(*factors) -> sp.MatMul:
    """Return the unevaluated matrix product of ``factors`` (displayed as the notes write it).

    :meth:`Identity.holds` evaluates it with ``doit()``.

    Examples
    --------
    >>> product(sp.eye(2), vector("x", "y")).doit()
    Matrix([
    [x],
    [y]])

    """
    return sp.MatMul(
        *[sp.ImmutableMatrix(f) if isinstance(f, sp.MatrixBase) else f for f in factors],
        evaluate=False,
    )


def _evaluate(side):
    if isinstance(side, sp.MatrixExpr):
        return sp.Matrix(side.doit())
    return side


def _is_zero(expr) -> bool:
    expr = sp.sympify(expr)
    if expr == 0:
        return True
    if sp.cancel(sp.together(sp.expand(expr))) == 0:
        return True
    return sp.simplify(expr) == 0


def projectively_equal(a: sp.Matrix, b: sp.Matrix) -> bool:
    """Decide ``a ~ b``: both nonzero and ``a = alpha b`` for some ``alpha != 0``.

    Two column vectors are proportional exactly when every 2x2 minor of the
    matrix ``[a | b]`` vanishes; neither may be the zero vector.

    Examples
    --------
    >>> x, y = sp.symbols("x y")
    >>> projectively_equal(vector(x, y, 1), vector(2 * x, 2 * y, 2))
    True
    >>> projectively_equal(vector(1, 0, 0), vector(0, 1, 0))
    False

    """
    a, b = sp.Matrix(a), sp.Matrix(b)
    if a.shape != b.shape or a.shape[1] != 1:
        return False
    if all(_is_zero(x) for x in a) or all(_is_zero(x) for x in b):
        return False
    n = a.shape[0]
    return all(_is_zero(a[i] * b[j] - a[j] * b[i]) for i in range(n) for j in range(i + 1, n))


def _latex(x) -> str:
    if isinstance(x, str):
        return x
    if isinstance(x, tuple):
        return r",\ ".join(_latex(v) for v in x)
    if isinstance(x, sp.MatMul):
        return " ".join(_latex(f) for f in x.args)
    return sp.latex(x, mat_delim="", mat_str="bmatrix")


@dataclass(frozen=True)
class Identity:
    """One displayed equation (or claim) of a note, both sides in sympy.

    Parameters
    ----------
    name : str
        Unique identifier, ``n1_...`` for note 1 and ``n2_...`` for note 2.
    lhs, rhs : sympy expression, sympy.Matrix or sympy.Tuple
        The two sides.
    note : str
        Where the equation comes from and what it says.
    relation : {"=", "~"}, optional (default: "=")
        ``"="`` asks for equality (entrywise for matrices); ``"~"`` for
        projective equality of two column vectors (see
        :func:`projectively_equal`).
    assumptions : str, optional (default: "")
        Conditions under which the identity is claimed, for the reader.
    statement : str, optional (default: "")
        The identity as the note writes it, in LaTeX, shown by :func:`show` when the
        two computed sides are too long to be read (the sides are still what
        ``holds()`` compares).

    """

    name: str
    lhs: object
    rhs: object
    note: str
    relation: str = "="
    assumptions: str = field(default="")
    statement: str = field(default="")

    def holds(self) -> bool:
        """Return True when the identity holds symbolically.

        Examples
        --------
        >>> x = sp.Symbol("x")
        >>> Identity("square", (x + 1) ** 2, x**2 + 2 * x + 1, "binomial").holds()
        True

        """
        lhs, rhs = _evaluate(self.lhs), _evaluate(self.rhs)
        if self.relation == "~":
            return projectively_equal(lhs, rhs)
        if self.relation != "=":
            raise ValueError(f"relation must be '=' or '~', got {self.relation!r}")
        if isinstance(lhs, sp.MatrixBase) or isinstance(rhs, sp.MatrixBase):
            if not (isinstance(lhs, sp.MatrixBase) and isinstance(rhs, sp.MatrixBase)):
                return False
            if lhs.shape != rhs.shape:
                return False
            return all(_is_zero(x) for x in (lhs - rhs))
        if isinstance(lhs, sp.Tuple) or isinstance(rhs, sp.Tuple):
            return sp.Tuple(*lhs) == sp.Tuple(*rhs)
        return _is_zero(sp.sympify(lhs) - sp.sympify(rhs))

    def latex(self) -> str:
        r"""Return LaTeX for ``lhs relation rhs``.

        Examples
        --------
        >>> x = sp.Symbol("x")
        >>> Identity("t", x, x, "trivial").latex()
        'x = x'

        """
        rel = r"\sim" if self.relation == "~" else "="
        return f"{_latex(self.lhs)} {rel} {_latex(self.rhs)}"

    def _repr_latex_(self) -> str:
        return f"$\\displaystyle {self.latex()}$"


@dataclass(frozen=True)
class Erratum:
    """A place where a note is wrong, inconsistent or ambiguous.

    Parameters
    ----------
    name : str
        Unique identifier.
    where : str
        Note and section.
    stated : str
        What the note says (LaTeX allowed between ``$``).
    correction : str
        What is true.
    right : Identity
        The corrected statement; ``right.holds()`` is True.
    wrong : Identity or None, optional (default: None)
        The statement as printed, where it can be written as an identity;
        ``wrong.holds()`` is False.

    """

    name: str
    where: str
    stated: str
    correction: str
    right: Identity
    wrong: Identity | None = None


#: Computed sides longer than this (characters of LaTeX) are not displayed by show().
DISPLAY_LIMIT = 700


def display_latex(ident: Identity) -> str:
    r"""Return the LaTeX that :func:`show` displays for one identity.

    The two computed sides when there is no ``statement``; otherwise the note's
    form (``statement``) followed by the computed sides when they are short, or
    by a remark that SymPy compared the expanded sides.

    Examples
    --------
    >>> x = sp.Symbol("x")
    >>> display_latex(Identity("t", x, x, "trivial", statement="x = x"))
    'x = x \\\\ \\text{SymPy: }\\ x = x'

    """
    computed = ident.latex()
    if not ident.statement:
        return computed
    if len(computed) <= DISPLAY_LIMIT:
        return ident.statement + r" \\ \text{SymPy: }\ " + computed
    return ident.statement + r" \\ \small\text{(both sides expanded and compared by SymPy)}"


def show(*identities: Identity):
    """Assert that every identity holds and return them for display in a notebook.

    Returns an IPython ``Math`` object (imported lazily, so this module does
    not depend on IPython) showing the identities one per line, as given by
    :func:`display_latex`.

    Raises
    ------
    AssertionError
        If an identity does not hold; the message names it.

    """
    from IPython.display import Math

    for ident in identities:
        assert ident.holds(), f"identity {ident.name!r} does not hold: {ident.latex()}"
    lines = r" \\[8pt] ".join(display_latex(i) for i in identities)
    return Math(r"\begin{gathered} " + lines + r" \end{gathered}")


# Frequently used symbols -----------------------------------------------------

X, Y, Z = sp.symbols("X Y Z")
x, y = sp.symbols("x y")
t_x, t_y, t_z = sp.symbols("t_x t_y t_z")
w, eps, f = sp.symbols("w epsilon f", nonzero=True)
sigma_X, sigma_Y, sigma_Z = sp.symbols("sigma_X sigma_Y sigma_Z")
q_a, q_b, q_c, q_d = sp.symbols("a b c d", real=True)
X1, X2, X3, X4 = sp.symbols("X_1 X_2 X_3 X_4")
I3 = sp.eye(3)
ZERO3 = sp.zeros(3, 1)


def _block(A: sp.Matrix, b: sp.Matrix) -> sp.Matrix:
    """Return the 4x4 (or (n+1)x(n+1)) matrix ``[A b; 0 1]``."""
    n = A.shape[0]
    top = A.row_join(b)
    return top.col_join(sp.zeros(1, n).row_join(sp.Matrix([1])))


def _embed(A: sp.Matrix) -> sp.Matrix:
    """Return ``[A 0; 0 1]``."""
    return _block(A, sp.zeros(A.shape[0], 1))


def _translation(t: sp.Matrix) -> sp.Matrix:
    return _block(sp.eye(t.shape[0]), t)


def _rotation_2d(theta) -> sp.Matrix:
    return sp.Matrix([[sp.cos(theta), -sp.sin(theta)], [sp.sin(theta), sp.cos(theta)]])


def _focal_projection(f_) -> sp.Matrix:
    return sp.Matrix([[f_, 0, 0, 0], [0, f_, 0, 0], [0, 0, 1, 0]])


PI = sp.eye(3).row_join(sp.zeros(3, 1))
"""The canonical projection matrix ``[I | 0]`` (3x4)."""


# ---------------------------------------------------------------------------
# Note 1: homogeneous coordinates and 3D transformations
# ---------------------------------------------------------------------------

N1_HOMOG = "Note 1, Introduction to homogeneous coordinates"
N1_INF = "Note 1, Points at infinity"
N1_2D = "Note 1, Homogeneous coordinates in 2D"
N1_ROT = "Note 1, Rotation matrices"
N1_EXT = "Note 1, Camera extrinsic parameters"
N1_PROJ = "Note 1, Projection matrix (3D to 2D)"
N1_INT = "Note 1, Camera intrinsic parameters"
N2_INTRO = "Note 2, Introduction"
N2_HOMOG = "Note 2, Homogeneous coordinates"
N2_PROJ = "Note 2, Projection equations in homogeneous coordinates"
N2_CANON = "Note 2, The canonical camera"


def translation_3d() -> tuple[Identity, ...]:
    """Return the translation of a 3D point as a 4x4 matrix product (note 1, first display)."""
    P = vector(X, Y, Z)
    t = vector(t_x, t_y, t_z)
    T = _translation(t)
    return (
        Identity("n1_translation_3d", h(P + t), product(T, h(P)), f"{N1_HOMOG}: translation by t"),
    )


def rotation_block_3d() -> tuple[Identity, ...]:
    """Return: a 3x3 matrix in the upper-left corner of a 4x4 matrix acts as on 3D points."""
    A = general_matrix("r", 3, 3)
    P = vector(X, Y, Z)
    return (
        Identity(
            "n1_rotation_block_3d",
            product(_embed(A), h(P)),
            h(A * P),
            f"{N1_HOMOG}: [R 0; 0 1] h(X) = h(R X); nothing happens in the 4th row/column",
        ),
    )


def scaling_3d() -> tuple[Identity, ...]:
    """Scaling of the three coordinates (note 1)."""
    P = vector(X, Y, Z)
    S = _embed(sp.diag(sigma_X, sigma_Y, sigma_Z))
    return (
        Identity(
            "n1_scaling_3d",
            vector(sigma_X * X, sigma_Y * Y, sigma_Z * Z, 1),
            product(S, h(P)),
            f"{N1_HOMOG}: scaling by sigma_X, sigma_Y, sigma_Z",
        ),
    )


def homogeneous_line() -> tuple[Identity, ...]:
    """Return: {(wX, wY, wZ, w)} is the line through 0 and (X, Y, Z, 1), one 3D point."""
    P = vector(X, Y, Z)
    scaled = vector(w * X, w * Y, w * Z, w)
    return (
        Identity(
            "n1_homogeneous_line",
            scaled,
            w * h(P),
            f"{N1_HOMOG}: (wX, wY, wZ, w) = w (X, Y, Z, 1), a line through the origin of R^4",
            assumptions="w != 0",
        ),
        Identity(
            "n1_homogeneous_line_same_point",
            e(scaled),
            P,
            f"{N1_HOMOG}: every point of the line represents the same 3D point",
            assumptions="w != 0",
        ),
    )


def scale_commutes_with_matrix() -> tuple[Identity, ...]:
    """w(MX) = M(wX) for a general 4x4 M: homogeneous scale is invisible to a matrix."""
    M = general_matrix("m", 4, 4)
    Xh = vector(X1, X2, X3, X4)
    return (
        Identity(
            "n1_scale_commutes",
            w * (M * Xh),
            M * (w * Xh),
            f"{N1_HOMOG}: w(MX) = M(wX) for every 4x4 matrix M and every 4-vector X",
        ),
        Identity(
            "n1_scale_commutes_projectively",
            M * (w * Xh),
            M * Xh,
            f"{N1_HOMOG}: hence M(wX) ~ MX: the transformed point does not depend on w",
            relation="~",
            assumptions="w != 0, MX != 0",
        ),
    )


def approach_infinity() -> tuple[Identity, ...]:
    """(X, Y, Z, eps) ~ (X/eps, Y/eps, Z/eps, 1), on the ray through (X, Y, Z)."""
    near = vector(X, Y, Z, eps)
    P = vector(X, Y, Z)
    return (
        Identity(
            "n1_approach_infinity",
            near,
            h(P / eps),
            f"{N1_INF}: (X, Y, Z, eps) ~ (X/eps, Y/eps, Z/eps, 1)",
            relation="~",
            assumptions="eps != 0",
        ),
        Identity(
            "n1_approach_infinity_direction",
            eps * e(near),
            P,
            f"{N1_INF}: e(X, Y, Z, eps) = (X, Y, Z)/eps stays on the ray through (X, Y, Z)",
            assumptions="eps > 0",
        ),
        Identity(
            "n1_approach_infinity_limit_point",
            sp.Matrix([sp.limit(v, eps, 0) for v in near]),
            vector(X, Y, Z, 0),
            f"{N1_INF}: the limit of (X, Y, Z, eps) as eps -> 0 is (X, Y, Z, 0)",
        ),
    )


def transformations_at_infinity() -> tuple[Identity, ...]:
    """Return: translation fixes points at infinity, rotation and scaling act as on points."""
    d = vector(X, Y, Z)
    inf = d.col_join(sp.Matrix([0]))
    T = _translation(vector(t_x, t_y, t_z))
    A = general_matrix("r", 3, 3)
    S = sp.diag(sigma_X, sigma_Y, sigma_Z)
    return (
        Identity(
            "n1_translation_fixes_infinity",
            product(T, inf),
            inf,
            f"{N1_INF}: a translation does not affect a point at infinity",
        ),
        Identity(
            "n1_rotation_at_infinity_finite",
            product(_embed(A), h(d)),
            h(A * d),
            f"{N1_INF}: (X, Y, Z, 1) rotates to (X', Y', Z', 1) with (X', Y', Z') = R (X, Y, Z)",
        ),
        Identity(
            "n1_rotation_at_infinity",
            product(_embed(A), inf),
            (A * d).col_join(sp.Matrix([0])),
            f"{N1_INF}: ... if and only if (X, Y, Z, 0) rotates to (X', Y', Z', 0)",
        ),
        Identity(
            "n1_scaling_at_infinity_finite",
            product(_embed(S), h(d)),
            vector(sigma_X * X, sigma_Y * Y, sigma_Z * Z, 1),
            f"{N1_INF}: (X, Y, Z, 1) scales to (sigma_X X, sigma_Y Y, sigma_Z Z, 1)",
        ),
        Identity(
            "n1_scaling_at_infinity",
            product(_embed(S), inf),
            vector(sigma_X * X, sigma_Y * Y, sigma_Z * Z, 0),
            f"{N1_INF}: ... if and only if (X, Y, Z, 0) scales to (sigma_X X, ..., 0)",
        ),
        Identity(
            "n1_bottom_row_keeps_infinity",
            (general_matrix("a", 3, 4).col_join(sp.Matrix([[0, 0, 0, 1]])) * inf)[3],
            0,
            f"{N1_INF}: any matrix with bottom row (0, 0, 0, 1) maps w = 0 to w = 0",
        ),
    )


# ---------------------------------------------------------------------------
# Note 1: 2D
# ---------------------------------------------------------------------------

theta = sp.Symbol("theta", real=True)
s_shear = sp.Symbol("s")
sigma_x, sigma_y = sp.symbols("sigma_x sigma_y")


def transformations_2d() -> tuple[Identity, ...]:
    """2D translation, rotation, scaling and shear as 3x3 matrices (note 1)."""
    p = vector(x, y)
    T = _translation(vector(t_x, t_y))
    Rh = _embed(_rotation_2d(theta))
    S = _embed(sp.diag(sigma_x, sigma_y))
    H = sp.Matrix([[1, s_shear, 0], [0, 1, 0], [0, 0, 1]])
    return (
        Identity(
            "n1_translation_2d",
            vector(x + t_x, y + t_y, 1),
            product(T, h(p)),
            f"{N1_2D}: translation",
        ),
        Identity(
            "n1_linear_fixes_origin",
            general_matrix("a", 2, 2) * sp.zeros(2, 1),
            sp.zeros(2, 1),
            f"{N1_2D}: a 2x2 matrix maps the origin to itself, so it cannot translate",
        ),
        Identity(
            "n1_translation_moves_origin",
            e(T * h(sp.zeros(2, 1))),
            vector(t_x, t_y),
            f"{N1_2D}: while the 3x3 translation moves the origin to t",
        ),
        Identity(
            "n1_rotation_2d",
            product(Rh, h(p)),
            h(_rotation_2d(theta) * p),
            f"{N1_2D}: the 2D rotation goes into the upper-left 2x2 corner",
        ),
        Identity(
            "n1_scaling_2d",
            vector(sigma_x * x, sigma_y * y, 1),
            product(S, h(p)),
            f"{N1_2D}: scaling (with the symbols of the vector, sigma_x and sigma_y; "
            "the note writes sigma_X, sigma_Y in the matrix)",
        ),
        Identity("n1_shear_2d", vector(x + s_shear * y, y, 1), product(H, h(p)), f"{N1_2D}: shear"),
    )


def infinity_2d() -> tuple[Identity, ...]:
    """(x, y, eps) ~ (x/eps, y/eps, 1); (x, y, 0) is the point at infinity in direction (x, y)."""
    near = vector(x, y, eps)
    return (
        Identity(
            "n1_approach_infinity_2d",
            near,
            h(vector(x, y) / eps),
            f"{N1_2D}: (x, y, eps) ~ (x/eps, y/eps, 1)",
            relation="~",
            assumptions="eps != 0",
        ),
        Identity(
            "n1_approach_infinity_2d_limit",
            sp.Matrix([sp.limit(v, eps, 0) for v in near]),
            vector(x, y, 0),
            f"{N1_2D}: the limit is the point at infinity (x, y, 0)",
        ),
    )


# ---------------------------------------------------------------------------
# Note 1: rotations and extrinsics
# ---------------------------------------------------------------------------


def _rows_uvn():
    u = vector(*sp.symbols("u_x u_y u_z"))
    v = vector(*sp.symbols("v_x v_y v_z"))
    n = vector(*sp.symbols("n_x n_y n_z"))
    return u, v, n


def rotation_rows() -> tuple[Identity, ...]:
    """R with rows u, v, n maps u, v, n to the standard basis; the 4x4 form maps directions."""
    R = rotation_from_quaternion(q_a, q_b, q_c, q_d)
    u, v, n = (R.row(i).T for i in range(3))
    R4 = _embed(R)
    out = []
    for vec, k, label in ((u, 0, "u"), (v, 1, "v"), (n, 2, "n")):
        basis = sp.zeros(3, 1)
        basis[k] = 1
        out.append(
            Identity(
                f"n1_rotation_maps_{label}",
                R * vec,
                basis,
                f"{N1_ROT}: R maps its row {label} to the basis vector e_{k + 1}",
            )
        )
        out.append(
            Identity(
                f"n1_rotation4_maps_{label}",
                R4 * vec.col_join(sp.Matrix([0])),
                basis.col_join(sp.Matrix([0])),
                f"{N1_ROT}: the 4x4 form maps the direction ({label}, 0) to (e_{k + 1}, 0)",
            )
        )
    return tuple(out)


def rotation_orthogonality() -> tuple[Identity, ...]:
    """R^T R = R R^T = I and det R = 1 for every rotation (note 2, (2); note 1's rows u, v, n)."""
    R = rotation_from_quaternion(q_a, q_b, q_c, q_d)
    return (
        Identity("n2_rotation_RtR", R.T * R, I3, f"{N2_PROJ}, (2): R^T R = I_3"),
        Identity("n2_rotation_RRt", R * R.T, I3, f"{N2_PROJ}, (2): R R^T = I_3"),
        Identity("n2_rotation_det", R.det(), 1, f"{N2_PROJ}, (2): det R = 1"),
    )


def rotation_handedness() -> tuple[Identity, ...]:
    """Det of a matrix with rows u, v, n is n . (u x v): a rotation needs n = u x v, not -u x v."""
    u, v, n = _rows_uvn()
    M = sp.Matrix.vstack(u.T, v.T, n.T)
    R = rotation_from_quaternion(q_a, q_b, q_c, q_d)
    ru, rv, rn = (R.row(i).T for i in range(3))
    F = sp.Matrix.vstack(ru.T, rv.T, -rn.T)
    return (
        Identity(
            "n1_det_is_triple_product",
            M.det(),
            n.dot(u.cross(v)),
            f"{N1_ROT}: det [u; v; n] = n . (u x v)",
        ),
        Identity(
            "n1_rotation_third_row_is_cross",
            rn,
            ru.cross(rv),
            f"{N1_ROT}: in a rotation the third row is n = u x v (right-handed)",
        ),
        Identity(
            "n1_reflection_orthogonal",
            F.T * F,
            I3,
            f"{N1_ROT}: flipping n gives orthonormal rows too ...",
        ),
        Identity(
            "n1_reflection_det",
            F.det(),
            -1,
            f"{N1_ROT}: ... but det = -1: a reflection, not a rotation",
        ),
    )


def camera_axes_handedness() -> tuple[Identity, ...]:
    """X1 right, X3 forward in a right-handed frame force X2 to point down (note 2)."""
    right = vector(1, 0, 0)
    up = vector(0, 1, 0)
    forward = vector(0, 0, -1)  # a right-handed viewer frame: right x up = backward
    x1_axis, x3_axis = right, forward
    return (
        Identity(
            "n2_x2_axis_points_down",
            x3_axis.cross(x1_axis),
            -up,
            f"{N2_PROJ}: right-handed, X1 right and X3 forward imply X2 = X3 x X1 = down",
        ),
    )


C_w = vector(*sp.symbols("C_x C_y C_z"))
Xw = vector(*sp.symbols("X_w Y_w Z_w"))


def extrinsics() -> tuple[Identity, ...]:
    """X_c = R(X_w - C) = R X_w - R C and the 4x4 world-to-camera matrix and its factors."""
    A = general_matrix("r", 3, 3)
    E = _block(A, -A * C_w)
    Rot4 = _embed(A)
    Tr4 = _block(I3, -C_w)
    return (
        Identity(
            "n1_extrinsic_expand",
            A * (Xw - C_w),
            A * Xw - A * C_w,
            f"{N1_EXT}: X_c = R(X_w - C) = R X_w - R C",
        ),
        Identity(
            "n1_extrinsic_homogeneous",
            E * h(Xw),
            h(A * (Xw - C_w)),
            f"{N1_EXT}: [R -RC; 0 1] h(X_w) = h(X_c)",
        ),
        Identity(
            "n1_extrinsic_factorization",
            E,
            product(Rot4, Tr4),
            f"{N1_EXT}: [R -RC; 0 1] = [R 0; 0 1][I -C; 0 1] (translate first, then rotate)",
        ),
        Identity(
            "n1_extrinsic_centre_to_origin",
            E * h(C_w),
            h(ZERO3),
            f"{N1_EXT}: the camera centre C goes to the camera-frame origin",
        ),
    )


# ---------------------------------------------------------------------------
# Note 1: projection and intrinsics
# ---------------------------------------------------------------------------

m_x, m_y, p_x, p_y = sp.symbols("m_x m_y p_x p_y")
skew = sp.Symbol("s")
alpha_x, alpha_y = sp.symbols("alpha_x alpha_y")


def perspective_projection() -> tuple[Identity, ...]:
    """(x, y) = (fX/Z, fY/Z), its homogeneous form, and the 3x4 matrix (note 1)."""
    Zn = sp.Symbol("Z", nonzero=True)
    P = vector(X, Y, Zn)
    Pf = _focal_projection(f)
    xy = vector(f * X / Zn, f * Y / Zn)
    return (
        Identity(
            "n1_projection_euclidean",
            e(Pf * h(P)),
            xy,
            f"{N1_PROJ}: (x, y) = (f X/Z, f Y/Z), here obtained as e of the matrix product",
            assumptions="Z != 0",
        ),
        Identity(
            "n1_projection_homogeneous_lift",
            h(xy),
            vector(f * X / Zn, f * Y / Zn, 1),
            f"{N1_PROJ}: (x, y, 1) = (f X/Z, f Y/Z, 1)",
        ),
        Identity(
            "n1_projection_equivalence",
            vector(f * X / Zn, f * Y / Zn, 1),
            vector(f * X, f * Y, Zn),
            f"{N1_PROJ}: (f X/Z, f Y/Z, 1) ~ (f X, f Y, Z) for Z != 0",
            relation="~",
            assumptions="Z != 0",
        ),
        Identity(
            "n1_projection_matrix",
            vector(f * X, f * Y, Zn),
            product(Pf, h(P)),
            f"{N1_PROJ}: (f X, f Y, Z) = [f 0 0 0; 0 f 0 0; 0 0 1 0] (X, Y, Z, 1)",
        ),
    )


def projection_rank_nullspace() -> tuple[Identity, ...]:
    """Return: the focal projection has rank 3, its null space is the centre (0, 0, 0, 1)."""
    Pf = _focal_projection(f)
    null = Pf.nullspace()
    return (
        Identity(
            "n1_projection_rank", Pf.rank(), 3, f"{N1_PROJ}: the projection matrix has rank 3"
        ),
        Identity(
            "n1_projection_nullity",
            len(null),
            1,
            f"{N1_PROJ}: so its null space (4 - 3) is one-dimensional",
        ),
        Identity(
            "n1_projection_nullspace",
            null[0],
            vector(0, 0, 0, 1),
            f"{N1_PROJ}: the null space is spanned by the centre of projection (0, 0, 0, 1)",
            relation="~",
        ),
        Identity(
            "n1_projection_centre_maps_to_zero",
            product(Pf, vector(0, 0, 0, 1)),
            sp.zeros(3, 1),
            f"{N1_PROJ}: the centre maps to (0, 0, 0), which is no point of P^2",
        ),
    )


def intrinsics() -> tuple[Identity, ...]:
    """Factorizations of the intrinsic part of the camera (note 1)."""
    Pf = _focal_projection(f)
    Mpix = sp.diag(m_x, m_y, 1)
    Tpp = sp.Matrix([[1, 0, p_x], [0, 1, p_y], [0, 0, 1]])
    scaled = sp.Matrix([[f * m_x, 0, 0, 0], [0, f * m_y, 0, 0], [0, 0, 1, 0]])
    with_pp = sp.Matrix([[f * m_x, 0, p_x, 0], [0, f * m_y, p_y, 0], [0, 0, 1, 0]])
    with_skew = sp.Matrix([[f * m_x, skew, p_x, 0], [0, f * m_y, p_y, 0], [0, 0, 1, 0]])
    K = sp.Matrix([[f * m_x, skew, p_x], [0, f * m_y, p_y], [0, 0, 1]])
    K_alpha = sp.Matrix([[alpha_x, skew, p_x], [0, alpha_y, p_y], [0, 0, 1]])
    my_nz = sp.Symbol("m_y", nonzero=True)
    K_nz = K.subs(m_y, my_nz)
    K_shear = sp.Matrix([[1, skew / (f * my_nz), 0], [0, 1, 0], [0, 0, 1]])
    K_scale = sp.diag(f * m_x, f * my_nz, 1)
    return (
        Identity(
            "n1_pixel_scaling",
            scaled,
            product(Mpix, Pf),
            f"{N1_INT}: [f m_x 0 0 0; 0 f m_y 0 0; 0 0 1 0] = diag(m_x, m_y, 1) [f 0 0 0; ...]",
        ),
        Identity(
            "n1_principal_point",
            with_pp,
            product(Tpp, scaled),
            f"{N1_INT}: adding the principal point is a 2D translation applied after scaling",
        ),
        Identity(
            "n1_skew_form",
            with_skew,
            K.row_join(sp.zeros(3, 1)),
            f"{N1_INT}: the general form with skew s is [K | 0]",
        ),
        Identity(
            "n1_K_definition",
            product(K, PI),
            with_skew,
            f"{N1_INT}: K [I | 0] is the 3x4 projection with skew",
        ),
        Identity(
            "n1_K_factorization",
            product(Tpp, Mpix, sp.diag(f, f, 1)),
            K.subs(skew, 0),
            f"{N1_INT}: without skew K = (principal point) (pixels per mm) (focal length)",
        ),
        Identity(
            "n1_K_skew_is_shear",
            product(Tpp, K_shear, K_scale),
            K_nz,
            f"{N1_INT}: the skew s is a 2D shear of the pixel grid with factor s/(f m_y)",
        ),
        Identity(
            "n1_K_alpha_form",
            K,
            K_alpha.subs({alpha_x: f * m_x, alpha_y: f * m_y}),
            f"{N1_INT}: alpha_x = f m_x, alpha_y = f m_y (focal length in pixels)",
        ),
    )


def finite_projective_camera() -> tuple[Identity, ...]:
    """P = K R [I | -C]: the chain world -> camera -> image, rank 3, null space C."""
    K = sp.Matrix([[alpha_x, skew, p_x], [0, alpha_y, p_y], [0, 0, 1]])
    R = rotation_from_quaternion(q_a, q_b, q_c, q_d)
    P = K * R * I3.row_join(-C_w)
    E = _block(R, -R * C_w)
    Xwh = vector(*sp.symbols("X_1 X_2 X_3 X_4"))
    Ksimple = sp.Matrix([[2, 1, 3], [0, 5, 7], [0, 0, 1]])
    Rnum = rotation_from_quaternion(1, 2, 3, 4)
    Cnum = vector(1, -2, 5)
    Pnum = Ksimple * Rnum * I3.row_join(-Cnum)
    return (
        Identity(
            "n1_finite_camera_chain",
            P,
            K * PI * E,
            f"{N1_INT}: P = K R [I | -C] = K [I | 0] [R -RC; 0 1]",
        ),
        Identity(
            "n1_finite_camera_centre",
            P * h(C_w),
            sp.zeros(3, 1),
            f"{N1_INT}: P h(C) = 0: the centre spans the null space",
        ),
        Identity(
            "n1_finite_camera_rank",
            Pnum.rank(),
            3,
            f"{N1_INT}: P has rank 3 (K and R invertible; shown for a sample K, R, C)",
        ),
        Identity(
            "n1_finite_camera_nullspace",
            Pnum.nullspace()[0],
            h(Cnum),
            f"{N1_INT}: and its null space is exactly the centre h(C) (sample K, R, C)",
            relation="~",
        ),
        Identity(
            "n1_finite_camera_pixel",
            P * Xwh,
            K * (R * (sp.Matrix(Xwh[:3]) - Xwh[3] * C_w)),
            f"{N1_INT}: P X = K R (X_{{1:3}} - X_4 C), pixel position (w x, w y, w)",
        ),
    )


# ---------------------------------------------------------------------------
# Note 2
# ---------------------------------------------------------------------------

f2 = sp.Symbol("f'", nonzero=True)
s1p, s2p = sp.symbols("s'_1 s'_2")
c01p, c02p = sp.symbols("c'_{01} c'_{02}")
t_vec = vector(*sp.symbols("t_1 t_2 t_3"))
X_vec = vector(X1, X2, X3)


def _rigid():
    R = rotation_from_quaternion(q_a, q_b, q_c, q_d)
    G = _block(R, -R * t_vec)
    return R, G


def note2_intro() -> tuple[Identity, ...]:
    """Return the Cartesian equations of note 2 and the coordinate formulas for eta'."""
    R = general_matrix("r", 3, 3)  # the formulas hold for any 3x3 matrix R
    G = _block(R, -R * t_vec)
    Xp = R * (X_vec - t_vec)
    X3n = sp.Symbol("X_3", nonzero=True)
    Xe = vector(X1, X2, X3n)
    S_p = sp.diag(s1p, s2p)
    c0p = vector(c01p, c02p)
    y_p = vector(*sp.symbols("y'_1 y'_2"))
    i_, j_, k_ = (R.row(r).T for r in range(3))
    d = X_vec - t_vec
    eta1 = s1p * f2 * i_.dot(d) / k_.dot(d) + c01p
    eta2 = s2p * f2 * j_.dot(d) / k_.dot(d) + c02p
    Ks_p = _block(S_p, c0p)
    Kf_p = sp.diag(f2, f2, 1)
    Pp = Ks_p * Kf_p * PI * G
    return (
        Identity(
            "n2_rigid_cartesian",
            e(G * h(X_vec)),
            Xp,
            f"{N2_INTRO}: X' = R(X - t), the Cartesian form of the rigid transformation",
        ),
        Identity(
            "n2_projection_cartesian",
            e(sp.diag(f, f, 1) * PI * h(Xe)),
            vector(f * X1 / X3n, f * X2 / X3n),
            f"{N2_INTRO}: x_1 = f X_1/X_3 and x_2 = f X_2/X_3",
            assumptions="X_3 != 0",
        ),
        Identity(
            "n2_affine_image",
            e(Ks_p * h(y_p)),
            S_p * y_p + c0p,
            f"{N2_INTRO}: eta' = diag(s'_1, s'_2) y' + c'_0 is K'_s acting on h(y')",
        ),
        Identity(
            "n2_eta_formulas",
            e(Pp * h(X_vec)),
            sp.Matrix([eta1, eta2]),
            f"{N2_INTRO}: the expanded formulas for eta'_1, eta'_2 equal e(P' h(X)) with "
            "P' = K'_s K'_f Pi G",
            assumptions="k^T (X - t) != 0",
        ),
    )


def note2_homogeneous() -> tuple[Identity, ...]:
    """e, scale invariance, the scaling factor and points at infinity in P^2 and P^3 (note 2)."""
    x1, x2 = sp.symbols("x_1 x_2")
    x3 = sp.Symbol("x_3", nonzero=True)
    alpha = sp.Symbol("alpha", nonzero=True)
    a, b = sp.symbols("a b")
    c = sp.Symbol("c", nonzero=True)
    xv = vector(x1, x2, x3)
    X4n = sp.Symbol("X_4", nonzero=True)
    Xv = vector(X1, X2, X3, X4n)
    Yv = vector(*sp.symbols("Y_1 Y_2 Y_3 Y_4"))
    return (
        Identity(
            "n2_e_2d", e(xv), vector(x1 / x3, x2 / x3), f"{N2_HOMOG}: e(x) = (x_1/x_3, x_2/x_3)"
        ),
        Identity(
            "n2_scale_invariance",
            e(alpha * xv),
            e(xv),
            f"{N2_HOMOG}: alpha cancels: (alpha x_1, alpha x_2, alpha x_3) represents e(x)",
            assumptions="alpha != 0",
        ),
        Identity(
            "n2_scaling_factor",
            e(vector(a, b, c)),
            vector(a, b) / c,
            f"{N2_HOMOG}: e(x_c) = (a/c, b/c) = (1/c)(a, b): c scales the point along the line "
            "through the origin and (a, b)",
        ),
        Identity(
            "n2_point_at_infinity_unsigned",
            vector(a, b, 0),
            vector(-a, -b, 0),
            f"{N2_HOMOG}: both ends of the line (c -> 0+ and c -> 0-) meet at one point "
            "at infinity",
            relation="~",
            assumptions="(a, b) != (0, 0)",
        ),
        Identity(
            "n2_e_3d",
            e(Xv),
            vector(X1 / X4n, X2 / X4n, X3 / X4n),
            f"{N2_HOMOG}: e(X) = (X_1/X_4, X_2/X_4, X_3/X_4) for X_4 != 0",
        ),
        Identity(
            "n2_projective_equality",
            alpha * Yv,
            Yv,
            f"{N2_PROJ}: X ~ Y <=> X = alpha Y for some alpha != 0",
            relation="~",
        ),
        Identity(
            "n2_e_after_h",
            e(h(vector(x1, x2))),
            vector(x1, x2),
            f"{N2_CANON}: h(x) = (x, 1) and e(h(x)) = x",
        ),
    )


def note2_rigid() -> tuple[Identity, ...]:
    """Return G = [R -Rt; 0 1], the meaning of t and of R's rows, s' = -Rt (note 2, (1), (3))."""
    R, G = _rigid()
    return (
        Identity(
            "n2_G_maps_points",
            G * h(X_vec),
            h(R * (X_vec - t_vec)),
            f"{N2_PROJ}, (1): X' ~ G X with G = [R -Rt; 0^T 1]",
        ),
        Identity(
            "n2_t_is_centre_of_D",
            G * h(t_vec),
            h(ZERO3),
            f"{N2_PROJ}: t, the centre of D in C's frame, goes to the origin of D",
        ),
        Identity(
            "n2_centre_of_C_in_D",
            e(G * h(ZERO3)),
            -R * t_vec,
            f"{N2_PROJ}, (3): the centre of C (origin of C) has coordinates s' = -R t in D",
        ),
        Identity(
            "n2_rows_are_axes_of_D",
            G * h(t_vec + R.row(0).T),
            h(vector(1, 0, 0)),
            f"{N2_PROJ}: the first row of R is the unit X'_1 axis of D written in C's frame "
            "(likewise the other rows)",
        ),
        Identity(
            "n2_G_inverse",
            G * _block(R.T, t_vec),
            sp.eye(4),
            f"{N2_PROJ}: G^-1 = [R^T t; 0 1]",
        ),
    )


def note2_cameras() -> tuple[Identity, ...]:
    """Return the key relationships P = K_s K_f Pi, P' = K'_s K'_f Pi G, K_s K_f = K."""
    R, G = _rigid()
    s1, s2, c01, c02 = sp.symbols("s_1 s_2 c_{01} c_{02}")
    Ks = _block(sp.diag(s1, s2), vector(c01, c02))
    Kf = sp.diag(f, f, 1)
    Ks_p = _block(sp.diag(s1p, s2p), vector(c01p, c02p))
    Kf_p = sp.diag(f2, f2, 1)
    Xh = vector(X1, X2, X3, X4)
    K_note1 = sp.Matrix([[f * m_x, skew, p_x], [0, f * m_y, p_y], [0, 0, 1]])
    return (
        Identity(
            "n2_canonical_projection_C",
            product(PI, Xh),
            vector(X1, X2, X3),
            f"{N2_PROJ}: x ~ Pi X with Pi = [I_3 | 0]",
        ),
        Identity(
            "n2_camera_C",
            Ks * Kf * PI * Xh,
            Ks * Kf * (PI * Xh),
            f"{N2_PROJ}: xi ~ K_s K_f x = (K_s K_f Pi) X = P X",
        ),
        Identity(
            "n2_camera_D",
            Ks_p * Kf_p * PI * G * Xh,
            Ks_p * Kf_p * (PI * (G * Xh)),
            f"{N2_PROJ}: eta' ~ K'_s K'_f y', y' ~ Pi X', X' ~ G X, so eta' ~ P' X with "
            "P' = K'_s K'_f Pi G",
        ),
        Identity(
            "n2_KsKf_is_K",
            product(Ks, Kf),
            K_note1.subs({m_x: s1, m_y: s2, p_x: c01, p_y: c02, skew: 0}),
            f"{N2_PROJ}: K = K_s K_f is note 1's K with m = s, p = c_0 and no skew",
        ),
        Identity(
            "n2_camera_C_is_finite_camera",
            Ks * Kf * PI,
            (Ks * Kf) * sp.eye(3) * I3.row_join(-ZERO3),
            f"{N2_PROJ}: P = K_s K_f Pi is note 1's K R [I | -C] with R = I, C = 0",
        ),
        Identity(
            "n2_camera_D_is_finite_camera",
            Ks_p * Kf_p * PI * G,
            (Ks_p * Kf_p) * R * I3.row_join(-t_vec),
            f"{N2_PROJ}: P' = K'_s K'_f Pi G is note 1's K' R [I | -t]",
        ),
        Identity(
            "n2_shapes_P",
            sp.Tuple(*(Ks * Kf * PI).shape),
            sp.Tuple(3, 4),
            f"{N2_PROJ}: P, P' and Pi are 3x4",
        ),
        Identity(
            "n2_shapes_K",
            sp.Tuple(*(Ks * Kf).shape),
            sp.Tuple(3, 3),
            f"{N2_PROJ}: K = K_s K_f (and K') is 3x3, as are K_s and K_f",
        ),
    )


def canonical_projection() -> tuple[Identity, ...]:
    """Canonical projection drops X_4; e(Pi X) = (X1/X3, X2/X3) for finite and infinite X."""
    X3n = sp.Symbol("X_3", nonzero=True)
    X4n = sp.Symbol("X_4", nonzero=True)
    finite = vector(X1, X2, X3n, X4n)
    infinite = vector(X1, X2, X3n, 0)
    target = vector(X1 / X3n, X2 / X3n)
    return (
        Identity(
            "n2_canonical_drops_X4",
            product(PI, vector(X1, X2, X3, X4)),
            vector(X1, X2, X3),
            f"{N2_CANON}: Pi X = (X_1, X_2, X_3): X_4 is eliminated",
        ),
        Identity(
            "n2_canonical_ray",
            PI * h(w * vector(X1, X2, X3)),
            w * vector(X1, X2, X3),
            f"{N2_CANON}: all points w (X_1, X_2, X_3) of the ray through the centre project "
            "to the same image point",
            relation="=",
        ),
        Identity(
            "n2_canonical_finite",
            e(PI * finite),
            target,
            f"{N2_CANON}: a finite point with Euclidean coordinates e(X) projects to "
            "(X_1/X_3, X_2/X_3)",
            assumptions="X_3 != 0",
        ),
        Identity(
            "n2_canonical_finite_via_e",
            e(PI * h(e(finite))),
            target,
            f"{N2_CANON}: the same from the Euclidean point e(X), whatever X_4 != 0",
        ),
        Identity(
            "n2_canonical_infinite",
            e(PI * infinite),
            target,
            f"{N2_CANON}: the point at infinity (X_1, X_2, X_3, 0) projects there too",
        ),
        Identity(
            "n2_principal_plane_to_infinity",
            product(PI, vector(X1, X2, 0, X4)),
            vector(X1, X2, 0),
            f"{N2_CANON}: X_3 = 0 (plane through the centre parallel to the image plane) "
            "maps to the image point at infinity (X_1, X_2, 0)",
        ),
    )


def canonical_camera() -> tuple[Identity, ...]:
    """K_s = K_f = I gives P = Pi; canonical coordinates are K^-1 xi; the 'coincidence'."""
    s1, s2, c01, c02 = sp.symbols("s_1 s_2 c_{01} c_{02}", nonzero=True)
    Ks = _block(sp.diag(s1, s2), vector(c01, c02))
    Kf = sp.diag(f, f, 1)
    K = Ks * Kf
    xv = vector(*sp.symbols("x_1 x_2 x_3"))
    X3n = sp.Symbol("X_3", nonzero=True)
    X4n = sp.Symbol("X_4", nonzero=True)
    Xf = vector(X1, X2, X3n, X4n)
    xn = PI * Xf / X3n  # canonical image point scaled to x_3 = 1
    return (
        Identity(
            "n2_canonical_camera_is_Pi",
            sp.eye(3) * sp.eye(3) * PI,
            PI,
            f"{N2_CANON}: with K_s = K_f = I_3 the projection matrix P = K_s K_f Pi is Pi",
        ),
        Identity(
            "n2_canonical_focal_one",
            Kf.subs(f, 1),
            sp.eye(3),
            f"{N2_CANON}: K_f = I_3 means focal distance f = 1",
        ),
        Identity(
            "n2_canonical_principal_point",
            Ks.subs({s1: 1, s2: 1, c01: 0, c02: 0}),
            sp.eye(3),
            f"{N2_CANON}: K_s = I_3 means unit pixels and the principal point as origin",
        ),
        Identity(
            "n2_canonical_from_pixels",
            K.inv() * (K * xv),
            xv,
            f"{N2_CANON}: canonical coordinates are recovered from pixels as x = K^-1 xi",
        ),
        Identity(
            "n2_canonical_coincidence",
            (X3n / X4n) * xn,
            e(Xf),
            f"{N2_CANON}: x scaled to x_3 = 1 is the Euclidean vector from the centre to the "
            "image point on the plane X_3 = 1, and e(X) lies on the same ray",
        ),
        Identity(
            "n2_canonical_on_unit_plane",
            xn[2],
            1,
            f"{N2_CANON}: its third Euclidean coordinate is 1, the canonical focal distance",
        ),
    )


def canonical_statement() -> tuple[Identity, ...]:
    """Return the corrected form of note 2's 'x ~ h(e(X))': x ~ e(X) for X_4 != 0."""
    X4n = sp.Symbol("X_4", nonzero=True)
    Xf = vector(X1, X2, X3, X4n)
    return (
        Identity(
            "n2_canonical_x_sim_eX",
            PI * Xf,
            e(Xf),
            f"{N2_CANON}: x ~ Pi X ~ e(X), e(X) read as a 3-vector of homogeneous image "
            "coordinates (X_4 != 0)",
            relation="~",
        ),
        Identity(
            "n2_canonical_Pi_h_e",
            PI * h(e(Xf)),
            e(Xf),
            f"{N2_CANON}: Pi h(e(X)) = e(X): projecting the Euclidean point gives the same",
        ),
    )


# ---------------------------------------------------------------------------
# Registry
# ---------------------------------------------------------------------------

DERIVATIONS: tuple[Callable[[], tuple[Identity, ...]], ...] = (
    translation_3d,
    rotation_block_3d,
    scaling_3d,
    homogeneous_line,
    scale_commutes_with_matrix,
    approach_infinity,
    transformations_at_infinity,
    transformations_2d,
    infinity_2d,
    rotation_rows,
    rotation_orthogonality,
    rotation_handedness,
    camera_axes_handedness,
    extrinsics,
    perspective_projection,
    projection_rank_nullspace,
    intrinsics,
    finite_projective_camera,
    note2_intro,
    note2_homogeneous,
    note2_rigid,
    note2_cameras,
    canonical_projection,
    canonical_camera,
    canonical_statement,
)
"""Every derivation function, in the order of the notes."""


STATEMENTS: dict[str, str] = {
    "n1_scale_commutes": r"w(M\mathbf{X}) = M(w\mathbf{X}) \quad (M \text{ any } 4\times 4)",
    "n1_scale_commutes_projectively": r"M(w\mathbf{X}) \sim M\mathbf{X}",
    "n1_rotation_maps_u": r"R\mathbf{u} = [1, 0, 0]^T",
    "n1_rotation_maps_v": r"R\mathbf{v} = [0, 1, 0]^T",
    "n1_rotation_maps_n": r"R\mathbf{n} = [0, 0, 1]^T",
    "n1_rotation4_maps_u": r"\begin{bmatrix} R & \mathbf{0} \\ \mathbf{0}^T & 1 \end{bmatrix}"
    r"\begin{bmatrix} \mathbf{u} \\ 0 \end{bmatrix} = [1, 0, 0, 0]^T",
    "n1_rotation4_maps_v": r"\begin{bmatrix} R & \mathbf{0} \\ \mathbf{0}^T & 1 \end{bmatrix}"
    r"\begin{bmatrix} \mathbf{v} \\ 0 \end{bmatrix} = [0, 1, 0, 0]^T",
    "n1_rotation4_maps_n": r"\begin{bmatrix} R & \mathbf{0} \\ \mathbf{0}^T & 1 \end{bmatrix}"
    r"\begin{bmatrix} \mathbf{n} \\ 0 \end{bmatrix} = [0, 0, 1, 0]^T",
    "n2_rotation_RtR": r"R^T R = I_3",
    "n2_rotation_RRt": r"R R^T = I_3",
    "n2_rotation_det": r"\det R = 1",
    "n1_rotation_third_row_is_cross": r"\mathbf{n} = \mathbf{u} \times \mathbf{v}",
    "n1_reflection_orthogonal": r"F = \begin{bmatrix} \mathbf{u}^T \\ \mathbf{v}^T \\ "
    r"-\mathbf{n}^T \end{bmatrix}: \quad F^T F = I_3",
    "n1_reflection_det": r"\det F = -1",
    "n1_extrinsic_expand": r"R(\mathbf{X}_w - \mathbf{C}) = R\mathbf{X}_w - R\mathbf{C}",
    "n1_extrinsic_homogeneous": r"\begin{bmatrix} R & -R\mathbf{C} \\ \mathbf{0}^T & 1 "
    r"\end{bmatrix} h(\mathbf{X}_w) = h(R(\mathbf{X}_w - \mathbf{C}))",
    "n1_extrinsic_factorization": r"\begin{bmatrix} R & -R\mathbf{C} \\ \mathbf{0}^T & 1 "
    r"\end{bmatrix} = \begin{bmatrix} R & \mathbf{0} \\ \mathbf{0}^T & 1 \end{bmatrix}"
    r"\begin{bmatrix} I & -\mathbf{C} \\ \mathbf{0}^T & 1 \end{bmatrix}",
    "n1_finite_camera_chain": r"K R\,[\,I \mid -\mathbf{C}\,] = K\,[\,I \mid \mathbf{0}\,]"
    r"\begin{bmatrix} R & -R\mathbf{C} \\ \mathbf{0}^T & 1 \end{bmatrix}",
    "n1_finite_camera_centre": r"K R\,[\,I \mid -\mathbf{C}\,]\, h(\mathbf{C}) = \mathbf{0}",
    "n1_finite_camera_pixel": r"P\mathbf{X} = K R\,([X_1, X_2, X_3]^T - X_4 \mathbf{C})",
    "n2_rigid_cartesian": r"e(G\, h(\mathbf{X})) = R(\mathbf{X} - \mathbf{t})",
    "n2_eta_formulas": r"e(K'_s K'_f \Pi G\, h(\mathbf{X})) = \begin{bmatrix} "
    r"s'_1 f' \frac{\mathbf{i}^T(\mathbf{X}-\mathbf{t})}{\mathbf{k}^T(\mathbf{X}-\mathbf{t})}"
    r" + c'_{01} \\ s'_2 f' \frac{\mathbf{j}^T(\mathbf{X}-\mathbf{t})}"
    r"{\mathbf{k}^T(\mathbf{X}-\mathbf{t})} + c'_{02} \end{bmatrix}",
    "n2_G_maps_points": r"G\, h(\mathbf{X}) = h(R(\mathbf{X} - \mathbf{t})), \quad "
    r"G = \begin{bmatrix} R & -R\mathbf{t} \\ \mathbf{0}^T & 1 \end{bmatrix}",
    "n2_G_inverse": r"G \begin{bmatrix} R^T & \mathbf{t} \\ \mathbf{0}^T & 1 \end{bmatrix}"
    r" = I_4",
    "n2_t_is_centre_of_D": r"G\, h(\mathbf{t}) = h(\mathbf{0})",
    "n2_centre_of_C_in_D": r"\mathbf{s}' = e(G\, h(\mathbf{0})) = -R\mathbf{t}",
    "n2_rows_are_axes_of_D": r"G\, h(\mathbf{t} + \mathbf{i}) = [1, 0, 0, 1]^T",
    "n2_camera_C": r"K_s K_f (\Pi \mathbf{X}) = (K_s K_f \Pi)\mathbf{X} = P\mathbf{X}",
    "n2_camera_D": r"K'_s K'_f (\Pi (G \mathbf{X})) = (K'_s K'_f \Pi G)\mathbf{X} = P'\mathbf{X}",
    "n2_camera_D_is_finite_camera": r"K'_s K'_f \Pi G = (K'_s K'_f)\, R\,[\,I \mid -\mathbf{t}\,]",
    "n2_camera_C_is_finite_camera": r"K_s K_f \Pi = (K_s K_f)\, I\,[\,I \mid -\mathbf{0}\,]",
    "n1_homogeneous_line": r"(wX, wY, wZ, w)^T = w\,(X, Y, Z, 1)^T",
    "n1_homogeneous_line_same_point": r"e\big((wX, wY, wZ, w)^T\big) = (X, Y, Z)^T"
    r" \quad (w \neq 0)",
    "n1_approach_infinity_direction": r"\epsilon\, e\big((X, Y, Z, \epsilon)^T\big) = (X, Y, Z)^T",
    "n1_approach_infinity_limit_point": r"\lim_{\epsilon \to 0}\, (X, Y, Z, \epsilon)^T"
    r" = (X, Y, Z, 0)^T",
    "n1_bottom_row_keeps_infinity": r"\left(\begin{bmatrix} A \\ 0\;0\;0\;1 \end{bmatrix}"
    r"\begin{bmatrix} X \\ Y \\ Z \\ 0 \end{bmatrix}\right)_4 = 0"
    r" \quad (A \text{ any } 3 \times 4)",
    "n1_linear_fixes_origin": r"A\,\mathbf{0} = \mathbf{0} \quad (A \text{ any } 2 \times 2)",
    "n1_translation_moves_origin": r"e\big(T(t_x, t_y)\, h(\mathbf{0})\big) = (t_x, t_y)^T",
    "n1_approach_infinity_2d_limit": r"\lim_{\epsilon \to 0}\, (x, y, \epsilon)^T = (x, y, 0)^T",
    "n2_x2_axis_points_down": r"X_2 = X_3 \times X_1 = \text{forward} \times \text{right} = "
    r"-\,\text{up}",
    "n1_extrinsic_centre_to_origin": r"\begin{bmatrix} R & -R\mathbf{C} \\ \mathbf{0}^T & 1 "
    r"\end{bmatrix} h(\mathbf{C}) = h(\mathbf{0})",
    "n1_projection_euclidean": r"e\big(P_f\, h(X, Y, Z)\big)"
    r" = \left(f\frac{X}{Z}, f\frac{Y}{Z}\right)^T",
    "n1_projection_homogeneous_lift": r"h\left(f\frac{X}{Z}, f\frac{Y}{Z}\right) = "
    r"\left(f\frac{X}{Z}, f\frac{Y}{Z}, 1\right)^T",
    "n1_projection_rank": r"\operatorname{rank} \begin{bmatrix} f & 0 & 0 & 0 \\ 0 & f & 0 & 0 "
    r"\\ 0 & 0 & 1 & 0 \end{bmatrix} = 3",
    "n1_projection_nullity": r"\dim \ker P_f = 4 - 3 = 1",
    "n1_projection_nullspace": r"\ker P_f = \operatorname{span}\{(0, 0, 0, 1)^T\}",
    "n1_skew_form": r"\begin{bmatrix} f m_x & s & p_x & 0 \\ 0 & f m_y & p_y & 0 \\ 0 & 0 & 1 & 0 "
    r"\end{bmatrix} = [\, K \mid \mathbf{0} \,]",
    "n1_K_alpha_form": r"K = \begin{bmatrix} \alpha_x & s & p_x \\ 0 & \alpha_y & p_y \\ 0 & 0 & 1 "
    r"\end{bmatrix}, \quad \alpha_x = f m_x,\ \alpha_y = f m_y",
    "n1_finite_camera_rank": r"\operatorname{rank} P = 3 \quad (\text{sample } K, R, \mathbf{C})",
    "n1_finite_camera_nullspace": r"\ker P = \operatorname{span}\{h(\mathbf{C})\} \quad "
    r"(\text{sample } \mathbf{C} = (1, -2, 5))",
    "n2_projection_cartesian": r"e\big(K_f\, \Pi\, h(\mathbf{X})\big) = "
    r"\left(f\frac{X_1}{X_3}, f\frac{X_2}{X_3}\right)^T",
    "n2_affine_image": r"e\big(K'_s\, h(\mathbf{y}')\big) = S'\mathbf{y}' + \mathbf{c}'_0",
    "n2_e_2d": r"e(\mathbf{x}) = \left(\frac{x_1}{x_3}, \frac{x_2}{x_3}\right)^T",
    "n2_scale_invariance": r"e(\alpha\mathbf{x}) = e(\mathbf{x}) \quad (\alpha \neq 0)",
    "n2_scaling_factor": r"e(\mathbf{x}_c) = e\big((a, b, c)^T\big) = \tfrac{1}{c}\,(a, b)^T",
    "n2_e_3d": r"e(\mathbf{X}) = \left(\frac{X_1}{X_4}, \frac{X_2}{X_4}, \frac{X_3}{X_4}\right)^T",
    "n2_e_after_h": r"e(h(\mathbf{x})) = \mathbf{x}, \quad h(\mathbf{x}) = "
    r"\begin{bmatrix} \mathbf{x} \\ 1 \end{bmatrix}",
    "n2_shapes_P": r"\operatorname{shape}(P) = \operatorname{shape}(K_s K_f \Pi) = (3, 4)",
    "n2_shapes_K": r"\operatorname{shape}(K) = \operatorname{shape}(K_s K_f) = (3, 3)",
    "n2_canonical_ray": r"\Pi\, h\big(w\,(X_1, X_2, X_3)^T\big) = w\,(X_1, X_2, X_3)^T",
    "n2_canonical_finite": r"e(\Pi\mathbf{X}) = \left(\frac{X_1}{X_3}, \frac{X_2}{X_3}\right)^T "
    r"\quad (X_4 \neq 0)",
    "n2_canonical_finite_via_e": r"e\big(\Pi\, h(e(\mathbf{X}))\big) = "
    r"\left(\frac{X_1}{X_3}, \frac{X_2}{X_3}\right)^T",
    "n2_canonical_infinite": r"e\big(\Pi\,(X_1, X_2, X_3, 0)^T\big) = "
    r"\left(\frac{X_1}{X_3}, \frac{X_2}{X_3}\right)^T",
    "n2_canonical_camera_is_Pi": r"K_s = K_f = I_3 \implies P = K_s K_f \Pi = \Pi",
    "n2_canonical_focal_one": r"K_f\big|_{f = 1} = I_3",
    "n2_canonical_principal_point": r"K_s\big|_{s_1 = s_2 = 1,\ \mathbf{c}_0 = \mathbf{0}} = I_3",
    "n2_canonical_coincidence": r"\frac{X_3}{X_4} \begin{bmatrix} X_1/X_3 \\ X_2/X_3 \\ 1 "
    r"\end{bmatrix} = e(\mathbf{X})",
    "n2_canonical_on_unit_plane": r"\left(\frac{\Pi\mathbf{X}}{X_3}\right)_3 = 1",
    "n2_canonical_Pi_h_e": r"\Pi\, h(e(\mathbf{X})) = e(\mathbf{X})",
}
"""The notes' form of identities whose computed sides are long (see :func:`display_latex`)."""


def _with_statement(ident: Identity) -> Identity:
    text = STATEMENTS.get(ident.name)
    if text and not ident.statement:
        return replace(ident, statement=text)
    return ident


def _derivation(fn: Callable[[], tuple[Identity, ...]]) -> Callable[[], tuple[Identity, ...]]:
    @wraps(fn)
    def wrapper() -> tuple[Identity, ...]:
        return tuple(_with_statement(ident) for ident in fn())

    return wrapper


DERIVATIONS = tuple(_derivation(fn) for fn in DERIVATIONS)
for _fn in DERIVATIONS:
    globals()[_fn.__name__] = _fn
del _fn


#: Every displayed equation of the two notes, in order: (note, section, equation as
#: printed, names of the identities that derive or check it).
NOTE_EQUATIONS: tuple[tuple[str, str, str, tuple[str, ...]], ...] = (
    (
        "1",
        "Homogeneous coordinates",
        r"(X+t_x, Y+t_y, Z+t_z, 1)^T = T\,(X, Y, Z, 1)^T",
        ("n1_translation_3d",),
    ),
    (
        "1",
        "Homogeneous coordinates",
        r"\text{rotation in the upper-left } 3\times3 \text{ block}",
        ("n1_rotation_block_3d",),
    ),
    (
        "1",
        "Homogeneous coordinates",
        r"(\sigma_X X, \sigma_Y Y, \sigma_Z Z, 1)^T = S\,(X, Y, Z, 1)^T",
        ("n1_scaling_3d",),
    ),
    (
        "1",
        "Homogeneous coordinates",
        r"\{(wX, wY, wZ, w) : w \neq 0\}",
        ("n1_homogeneous_line", "n1_homogeneous_line_same_point"),
    ),
    (
        "1",
        "Homogeneous coordinates",
        r"w(M\mathbf{X}) \equiv M(w\mathbf{X})",
        ("n1_scale_commutes", "n1_scale_commutes_projectively"),
    ),
    (
        "1",
        "Points at infinity",
        r"(X, Y, Z, \epsilon) \equiv (X/\epsilon, Y/\epsilon, Z/\epsilon, 1)",
        (
            "n1_approach_infinity",
            "n1_approach_infinity_direction",
            "n1_approach_infinity_limit_point",
        ),
    ),
    (
        "1",
        "Points at infinity",
        r"\text{translation / rotation / scaling of } (X, Y, Z, 0)",
        (
            "n1_bottom_row_keeps_infinity",
            "n1_translation_fixes_infinity",
            "n1_rotation_at_infinity_finite",
            "n1_rotation_at_infinity",
            "n1_scaling_at_infinity_finite",
            "n1_scaling_at_infinity",
        ),
    ),
    (
        "1",
        "Homogeneous coordinates in 2D",
        r"(x+t_x, y+t_y, 1)^T = T\,(x, y, 1)^T",
        ("n1_translation_2d", "n1_linear_fixes_origin", "n1_translation_moves_origin"),
    ),
    ("1", "Homogeneous coordinates in 2D", r"\text{2D rotation matrix}", ("n1_rotation_2d",)),
    (
        "1",
        "Homogeneous coordinates in 2D",
        r"(\sigma_x x, \sigma_y y, 1)^T = S\,(x, y, 1)^T",
        ("n1_scaling_2d",),
    ),
    ("1", "Homogeneous coordinates in 2D", r"(x + sy, y, 1)^T = H\,(x, y, 1)^T", ("n1_shear_2d",)),
    (
        "1",
        "Homogeneous coordinates in 2D",
        r"(x, y, \epsilon) \to (x, y, 0)",
        ("n1_approach_infinity_2d", "n1_approach_infinity_2d_limit"),
    ),
    (
        "1",
        "Rotation matrices",
        r"R = [\mathbf{u}; \mathbf{v}; \mathbf{n}]",
        (
            "n1_rotation_maps_u",
            "n1_rotation_maps_v",
            "n1_rotation_maps_n",
            "n1_det_is_triple_product",
            "n1_rotation_third_row_is_cross",
            "n1_reflection_orthogonal",
            "n1_reflection_det",
        ),
    ),
    (
        "1",
        "Rotation matrices",
        r"\text{the } 4\times4 \text{ form of } R",
        ("n1_rotation4_maps_u", "n1_rotation4_maps_v", "n1_rotation4_maps_n"),
    ),
    (
        "1",
        "Camera extrinsic parameters",
        r"\mathbf{X}_w \to R(\mathbf{X}_w - \mathbf{C}) = \mathbf{X}_c",
        ("n1_extrinsic_expand",),
    ),
    ("1", "Camera extrinsic parameters", r"X_c = RX_w - RC", ("n1_extrinsic_expand",)),
    (
        "1",
        "Camera extrinsic parameters",
        r"h(\mathbf{X}_c) = [R\ {-R\mathbf{C}}; 0\ 1]\, h(\mathbf{X}_w)",
        ("n1_extrinsic_homogeneous", "n1_extrinsic_centre_to_origin"),
    ),
    (
        "1",
        "Camera extrinsic parameters",
        r"[R\ {-R\mathbf{C}}; 0\ 1] = [R\ 0; 0\ 1][I\ {-\mathbf{C}}; 0\ 1]",
        ("n1_extrinsic_factorization",),
    ),
    ("1", "Projection matrix", r"(x, y) = (fX/Z, fY/Z)", ("n1_projection_euclidean",)),
    ("1", "Projection matrix", r"(x, y, 1) = (fX/Z, fY/Z, 1)", ("n1_projection_homogeneous_lift",)),
    (
        "1",
        "Projection matrix",
        r"(fX/Z, fY/Z, 1) \equiv (fX, fY, Z)",
        ("n1_projection_equivalence",),
    ),
    (
        "1",
        "Projection matrix",
        r"(fX, fY, Z)^T = P_f\,(X, Y, Z, 1)^T",
        (
            "n1_projection_matrix",
            "n1_projection_rank",
            "n1_projection_nullity",
            "n1_projection_nullspace",
            "n1_projection_centre_maps_to_zero",
        ),
    ),
    (
        "1",
        "Camera intrinsic parameters",
        r"\operatorname{diag}(m_x, m_y, 1)\, P_f",
        ("n1_pixel_scaling",),
    ),
    (
        "1",
        "Camera intrinsic parameters",
        r"\text{principal point translation}",
        ("n1_principal_point",),
    ),
    (
        "1",
        "A few more details",
        r"\text{projection with skew } s",
        ("n1_skew_form", "n1_K_skew_is_shear"),
    ),
    (
        "1",
        "A few more details",
        r"K \equiv [f m_x\ s\ p_x; 0\ f m_y\ p_y; 0\ 0\ 1]",
        ("n1_K_definition", "n1_K_factorization"),
    ),
    (
        "1",
        "A few more details",
        r"K = [\alpha_x\ s\ p_x; 0\ \alpha_y\ p_y; 0\ 0\ 1]",
        ("n1_K_alpha_form",),
    ),
    (
        "1",
        "A few more details",
        r"P = KR[\,I \mid -\mathbf{C}\,]",
        (
            "n1_finite_camera_chain",
            "n1_finite_camera_centre",
            "n1_finite_camera_rank",
            "n1_finite_camera_nullspace",
            "n1_finite_camera_pixel",
        ),
    ),
    ("2", "Introduction", r"\mathbf{X}' = R(\mathbf{X} - \mathbf{t})", ("n2_rigid_cartesian",)),
    ("2", "Introduction", r"x_1 = f X_1/X_3,\ x_2 = f X_2/X_3", ("n2_projection_cartesian",)),
    (
        "2",
        "Introduction",
        r"\boldsymbol{\eta}' = S'\mathbf{y}' + \mathbf{c}'_0",
        ("n2_affine_image",),
    ),
    ("2", "Introduction", r"\eta'_1 = \dots,\ \eta'_2 = \dots", ("n2_eta_formulas",)),
    ("2", "Homogeneous coordinates", r"\mathbf{x} = [x_1, x_2, x_3]^T", ("n2_e_2d",)),
    ("2", "Homogeneous coordinates", r"e(\mathbf{x}) = [x_1/x_3, x_2/x_3]^T", ("n2_e_2d",)),
    (
        "2",
        "Homogeneous coordinates",
        r"[\alpha x_1, \alpha x_2, \alpha x_3]^T",
        ("n2_scale_invariance",),
    ),
    ("2", "Homogeneous coordinates", r"\mathbf{x}_c = [a, b, c]^T", ("n2_scaling_factor",)),
    (
        "2",
        "Homogeneous coordinates",
        r"e(\mathbf{x}_c) = [a/c, b/c]^T",
        ("n2_scaling_factor", "n2_point_at_infinity_unsigned"),
    ),
    (
        "2",
        "Homogeneous coordinates",
        r"\mathbf{X} = [X_1, \dots, X_4]^T \neq \mathbf{0}",
        ("n2_e_3d",),
    ),
    (
        "2",
        "Homogeneous coordinates",
        r"e(\mathbf{X}) = [X_1/X_4, X_2/X_4, X_3/X_4]^T",
        ("n2_e_3d",),
    ),
    (
        "2",
        "Projection equations",
        r"(1)\ \mathbf{X}' \sim G\mathbf{X},\ G \sim [R\ {-R\mathbf{t}}; \mathbf{0}^T\ 1]",
        (
            "n2_G_maps_points",
            "n2_t_is_centre_of_D",
            "n2_rows_are_axes_of_D",
            "n2_G_inverse",
            "n2_x2_axis_points_down",
        ),
    ),
    (
        "2",
        "Projection equations",
        r"(2)\ R^TR = RR^T = I_3,\ \det R = 1",
        ("n2_rotation_RtR", "n2_rotation_RRt", "n2_rotation_det"),
    ),
    ("2", "Projection equations", r"(3)\ \mathbf{s}' = -R\mathbf{t}", ("n2_centre_of_C_in_D",)),
    (
        "2",
        "Projection equations",
        r"\text{key relationships } G, \Pi, K_s, K_f, K'_s, K'_f",
        (
            "n2_G_maps_points",
            "n2_canonical_projection_C",
            "n2_camera_C",
            "n2_camera_D",
            "n2_KsKf_is_K",
        ),
    ),
    (
        "2",
        "Projection equations",
        r"S = \operatorname{diag}(s_1, s_2),\ S' = \operatorname{diag}(s'_1, s'_2)",
        ("n2_KsKf_is_K", "n2_affine_image"),
    ),
    ("2", "Projection equations", r"\mathbf{X} \sim \mathbf{Y}", ("n2_projective_equality",)),
    (
        "2",
        "Projection equations",
        r"\mathbf{X} \sim \mathbf{Y} \Leftrightarrow \mathbf{X} = \alpha\mathbf{Y}",
        ("n2_projective_equality",),
    ),
    (
        "2",
        "Projection equations",
        r"\xi = P\mathbf{X},\ \eta' = P'\mathbf{X},\ P = K_sK_f\Pi,\ P' = K'_sK'_f\Pi G",
        (
            "n2_camera_C",
            "n2_camera_D",
            "n2_camera_C_is_finite_camera",
            "n2_camera_D_is_finite_camera",
            "n2_shapes_P",
            "n2_shapes_K",
        ),
    ),
    (
        "2",
        "The canonical camera",
        r"\mathbf{x} \sim [I_3 \mid \mathbf{0}]\,\mathbf{X}",
        ("n2_canonical_drops_X4", "n2_canonical_ray"),
    ),
    ("2", "The canonical camera", r"e(\mathbf{X}) \in \mathbb{R}^3", ("n2_canonical_finite",)),
    ("2", "The canonical camera", r"[X_1, X_2, X_3, 0]^T", ("n2_canonical_infinite",)),
    (
        "2",
        "The canonical camera",
        r"e(\mathbf{x}) = [X_1/X_3, X_2/X_3]^T",
        ("n2_canonical_finite", "n2_canonical_finite_via_e", "n2_canonical_infinite"),
    ),
    ("2", "The canonical camera", r"[X_1, X_2, 0]^T", ("n2_principal_plane_to_infinity",)),
    ("2", "The canonical camera", r"h(\mathbf{x}) = [\mathbf{x}^T, 1]^T", ("n2_e_after_h",)),
    (
        "2",
        "The canonical camera",
        r"\mathbf{x} \sim h(e(\mathbf{X}))\ \text{(erratum)}",
        ("n2_canonical_x_sim_eX", "n2_canonical_Pi_h_e"),
    ),
    (
        "2",
        "The canonical camera",
        r"\text{canonical camera: } K_s = K_f = I_3",
        (
            "n2_canonical_camera_is_Pi",
            "n2_canonical_focal_one",
            "n2_canonical_principal_point",
            "n2_canonical_from_pixels",
            "n2_canonical_coincidence",
            "n2_canonical_on_unit_plane",
        ),
    ),
)


def all_identities() -> list[Identity]:
    """Return every identity of :data:`DERIVATIONS`, in order.

    Examples
    --------
    >>> len(all_identities()) > 50
    True

    """
    return [ident for fn in DERIVATIONS for ident in fn()]


def identities_by_name() -> dict[str, Identity]:
    """Return a dict name -> Identity of all identities."""
    return {ident.name: ident for ident in all_identities()}


def errata() -> tuple[Erratum, ...]:
    """Return the errata of both notes, each with a corrected identity that holds.

    Examples
    --------
    >>> all(err.right.holds() for err in errata())
    True

    """
    X4n = sp.Symbol("X_4", nonzero=True)
    Xf = vector(X1, X2, X3, X4n)
    s1, s2, c01, c02 = sp.symbols("s_1 s_2 c_{01} c_{02}")
    K = _block(sp.diag(s1, s2), vector(c01, c02)) * sp.diag(f, f, 1)
    p = vector(x, y)
    X3n = sp.Symbol("X_3", nonzero=True)
    a, b = sp.symbols("a b")
    A = general_matrix("r", 3, 3)
    C = C_w
    xi = e(K * PI * h(vector(X1, X2, X3n)))
    return (
        Erratum(
            "n2_x_sim_h_e_X",
            N2_CANON,
            r"$\mathbf{x} \sim h(e(\mathbf{X}))$ (check this!)",
            r"The sides do not even have the same size: $h(e(\mathbf{X}))$ is a 4-vector, "
            r"$\mathbf{x}$ a 3-vector. What is true for $X_4 \neq 0$ is "
            r"$\mathbf{x} \sim \Pi\mathbf{X} \sim e(\mathbf{X})$, with the Euclidean 3-vector "
            r"$e(\mathbf{X})$ read as homogeneous image coordinates; equivalently "
            r"$\Pi\, h(e(\mathbf{X})) = e(\mathbf{X})$. (Also true, and perhaps meant: "
            r"$\mathbf{X} \sim h(e(\mathbf{X}))$.)",
            right=Identity(
                "erratum_x_sim_eX",
                PI * Xf,
                e(Xf),
                f"{N2_CANON}: corrected: x ~ e(X) for X_4 != 0",
                relation="~",
            ),
            wrong=Identity(
                "erratum_x_sim_h_eX_as_printed",
                PI * Xf,
                h(e(Xf)),
                f"{N2_CANON}: as printed: x ~ h(e(X)) (3-vector vs 4-vector)",
                relation="~",
            ),
        ),
        Erratum(
            "n2_shapes",
            N2_PROJ,
            r"The matrices $P, P', \Pi, K, K'$ are all $3 \times 4$.",
            r"$P$, $P'$ and $\Pi$ are $3\times 4$; $K = K_s K_f$ and $K' = K'_s K'_f$ "
            r"(never defined in the note) are $3 \times 3$, like $K_s, K_f, K'_s, K'_f$.",
            right=Identity(
                "erratum_K_is_3x3",
                sp.Tuple(*K.shape),
                sp.Tuple(3, 3),
                f"{N2_PROJ}: K = K_s K_f is 3x3",
            ),
            wrong=Identity(
                "erratum_K_is_3x4_as_printed",
                sp.Tuple(*K.shape),
                sp.Tuple(3, 4),
                f"{N2_PROJ}: as printed: K is 3x4",
            ),
        ),
        Erratum(
            "n2_xi_equals_PX",
            N2_PROJ,
            r"$\xi = P\mathbf{X}$ and $\eta' = P'\mathbf{X}$",
            r"Only projective equality holds: $\xi \sim P\mathbf{X}$, $\eta' \sim P'\mathbf{X}$ "
            r"(the note itself defines $\xi \sim K_s K_f \mathbf{x}$). With $\xi$ normalised "
            r"to third coordinate 1, $P\mathbf{X}$ has third coordinate $X_3$.",
            right=Identity(
                "erratum_xi_sim_PX",
                h(xi),
                K * PI * h(vector(X1, X2, X3n)),
                f"{N2_PROJ}: corrected: xi ~ P X",
                relation="~",
            ),
            wrong=Identity(
                "erratum_xi_equals_PX_as_printed",
                h(xi),
                K * PI * h(vector(X1, X2, X3n)),
                f"{N2_PROJ}: as printed: xi = P X",
            ),
        ),
        Erratum(
            "n1_scaling_2d_symbols",
            N1_2D,
            r"The 2D scaling writes $\sigma_x x, \sigma_y y$ in the vector but "
            r"$\sigma_X, \sigma_Y$ in the matrix.",
            r"One pair of symbols throughout: $(\sigma_x x, \sigma_y y, 1)^T = "
            r"\operatorname{diag}(\sigma_x, \sigma_y, 1)\,(x, y, 1)^T$.",
            right=Identity(
                "erratum_scaling_2d_consistent",
                vector(sigma_x * x, sigma_y * y, 1),
                _embed(sp.diag(sigma_x, sigma_y)) * h(p),
                f"{N1_2D}: corrected",
            ),
            wrong=Identity(
                "erratum_scaling_2d_as_printed",
                vector(sigma_x * x, sigma_y * y, 1),
                _embed(sp.diag(sigma_X, sigma_Y)) * h(p),
                f"{N1_2D}: as printed, with independent symbols sigma_X, sigma_Y",
            ),
        ),
        Erratum(
            "direction_sign",
            f"{N1_INF}; {N2_HOMOG}",
            r"$(X, Y, Z, 0)$ is 'a point in direction $(X, Y, Z)$' (note 1); "
            r"$[a, b, 0]^T$ represents 'the direction of the half-line' through $[a, b]^T$ "
            r"(note 2).",
            r"Projective equality allows negative $\alpha$, so $(a, b, 0) \sim (-a, -b, 0)$: a "
            r"point at infinity is an unoriented direction, shared by both half-lines of a line "
            r"through the origin (note 2 itself says $c \to 0$ from either sign reaches it). "
            r"Keeping a sign requires restricting to $\alpha > 0$ (oriented projective geometry).",
            right=Identity(
                "erratum_direction_unsigned",
                vector(a, b, 0),
                vector(-a, -b, 0),
                f"{N2_HOMOG}: corrected: (a, b, 0) ~ (-a, -b, 0)",
                relation="~",
            ),
            wrong=Identity(
                "erratum_direction_as_vector",
                vector(a, b, 0),
                vector(-a, -b, 0),
                f"{N2_HOMOG}: the vector reading: (a, b, 0) and (-a, -b, 0) differ",
            ),
        ),
        Erratum(
            "n1_extrinsic_order",
            N1_EXT,
            r"'the transformation from world to camera coordinates is the product of a $4\times4$ "
            r"translation matrix and a $4\times4$ rotation matrix'",
            r"The order matters: rotation times translation, "
            r"$[R\ {-RC};\ 0\ 1] = [R\ 0;\ 0\ 1]\,[I\ {-C};\ 0\ 1]$ (translate by $-C$ first, "
            r"then rotate); the other order gives $[R\ {-C};\ 0\ 1]$. Also, $C$ is the camera "
            r"centre, not 'the translation vector': the translation in the matrix is $-RC$.",
            right=Identity(
                "erratum_extrinsic_order_right",
                _block(A, -A * C),
                _embed(A) * _block(I3, -C),
                f"{N1_EXT}: rotation after translation",
            ),
            wrong=Identity(
                "erratum_extrinsic_order_wrong",
                _block(A, -A * C),
                _block(I3, -C) * _embed(A),
                f"{N1_EXT}: translation after rotation (the other order)",
            ),
        ),
        Erratum(
            "n1_equiv_symbol",
            f"{N1_HOMOG}; {N1_INF}; {N1_PROJ}; {N1_INT}",
            r"Note 1 uses $\equiv$ for three things: an identity of vectors "
            r"($w(\mathbf{MX}) \equiv \mathbf{M}(w\mathbf{X})$), projective equality "
            r"($(X,Y,Z,\epsilon) \equiv (X/\epsilon, Y/\epsilon, Z/\epsilon, 1)$), and a "
            r"definition ($\mathbf{K} \equiv \dots$).",
            r"$w(\mathbf{MX}) = \mathbf{M}(w\mathbf{X})$ is an ordinary equality (linearity); "
            r"the other two are $\sim$ and $:=$. The sentence after it should say: scaling "
            r"$\mathbf{X}$ by $w$ does not change the *point* that $\mathbf{MX}$ represents.",
            right=Identity(
                "erratum_equiv_is_equality",
                w * (general_matrix("m", 4, 4) * vector(X1, X2, X3, X4)),
                general_matrix("m", 4, 4) * (w * vector(X1, X2, X3, X4)),
                f"{N1_HOMOG}: an equality of vectors",
            ),
            wrong=Identity(
                "erratum_epsilon_point_not_equal",
                vector(X, Y, Z, eps),
                h(vector(X, Y, Z) / eps),
                f"{N1_INF}: (X, Y, Z, eps) and (X/eps, ..., 1) are not equal as vectors",
            ),
        ),
        Erratum(
            "n1_reflections",
            N1_ROT,
            r"'[Note: change this in 2010 – consider reflections too!]': three orthonormal "
            r"rows $\mathbf{u}, \mathbf{v}, \mathbf{n}$ are said to make a rotation.",
            r"Orthonormal rows make $R$ orthogonal, $\det R = \pm 1$. It is a rotation only if "
            r"$\det R = \mathbf{n}\cdot(\mathbf{u}\times\mathbf{v}) = +1$, i.e. "
            r"$\mathbf{n} = \mathbf{u} \times \mathbf{v}$ (a right-handed camera frame); "
            r"with $\mathbf{n} = -\mathbf{u}\times\mathbf{v}$ it is a reflection.",
            right=find_identity("n1_det_is_triple_product"),
            wrong=find_identity("n1_reflection_det_as_rotation"),
        ),
        Erratum(
            "n1_sensor_centre",
            N1_INT,
            r"'it may indeed be at the center of the image, i.e. at position (*,*)'; "
            r"'a square grid of sensor elements'",
            r"The placeholder is $(1023.5, 767.5)$ (column, row) for the $2048 \times 1536$ "
            r"sensor counted from 0, i.e. $((W-1)/2, (H-1)/2)$. The 'square grid' is a regular "
            r"grid, not a square sensor, and its cells need not be square ($m_x \ne m_y$ "
            r"in general).",
            right=Identity(
                "erratum_sensor_centre",
                sp.Tuple(sp.Rational(2048 - 1, 2), sp.Rational(1536 - 1, 2)),
                sp.Tuple(sp.Rational(2047, 2), sp.Rational(1535, 2)),
                f"{N1_INT}: centre of a 2048 x 1536 grid counted from 0",
            ),
        ),
        Erratum(
            "notation_clashes",
            "Both notes",
            r"Note 1 uses $(u, v)$ for sensor axes and $\mathbf{u}, \mathbf{v}$ for rows of "
            r"$R$, and $s$ for both shear and skew; note 2 writes $e(\mathbf{x}_1)$ for the "
            r"point with $c = 1$ although $x_1$ is a coordinate, and calls the image plane "
            r"$\mathcal{P}$, the name of the world point (it is $\mathcal{P}^2$).",
            r"Harmless once noticed; the book uses distinct names. The skew really is a shear "
            r"of the pixel grid, with factor $s/(f m_y)$.",
            right=find_identity("n1_K_skew_is_shear"),
        ),
    )


def _reflection_as_rotation() -> Identity:
    R = rotation_from_quaternion(q_a, q_b, q_c, q_d)
    F = sp.Matrix.vstack(R.row(0), R.row(1), -R.row(2))
    return Identity(
        "n1_reflection_det_as_rotation",
        F.det(),
        1,
        f"{N1_ROT}: orthonormal rows u, v, -u x v taken for a rotation (det would be 1)",
    )


def find_identity(name: str) -> Identity:
    """Return the identity called ``name``.

    Also knows ``n1_reflection_det_as_rotation``, the (false) statement used by the
    reflection erratum, which is not part of :data:`DERIVATIONS`.

    Raises
    ------
    KeyError
        If there is no identity of that name.

    """
    if name == "n1_reflection_det_as_rotation":
        return _reflection_as_rotation()
    for fn in DERIVATIONS:
        for ident in fn():
            if ident.name == name:
                return ident
    raise KeyError(name)
