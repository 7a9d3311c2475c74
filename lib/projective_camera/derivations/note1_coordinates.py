"""Note 1, first half: homogeneous coordinates, transformations, points at infinity (3D, 2D).

Each function returns the identities of one displayed equation (or claim) of the note,
each with its statement as the note writes it where the computed sides are long.
"""

from __future__ import annotations

import sympy as sp

from .common import (
    N1_2D,
    N1_HOMOG,
    N1_INF,
    X1,
    X2,
    X3,
    X4,
    X,
    Y,
    Z,
    embed,
    eps,
    rotation_2d,
    s_shear,
    sigma_X,
    sigma_x,
    sigma_Y,
    sigma_y,
    sigma_Z,
    t_x,
    t_y,
    t_z,
    theta,
    translation_block,
    w,
    x,
    y,
)
from .core import Identity, e, general_matrix, h, product, vector


def translation_3d() -> tuple[Identity, ...]:
    """Return the translation of a 3D point as a 4x4 matrix product (note 1, first display)."""
    P = vector(X, Y, Z)
    t = vector(t_x, t_y, t_z)
    T = translation_block(t)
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
            product(embed(A), h(P)),
            h(A * P),
            f"{N1_HOMOG}: [R 0; 0 1] h(X) = h(R X); nothing happens in the 4th row/column",
        ),
    )


def scaling_3d() -> tuple[Identity, ...]:
    """Scaling of the three coordinates (note 1)."""
    P = vector(X, Y, Z)
    S = embed(sp.diag(sigma_X, sigma_Y, sigma_Z))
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
            statement=(r"(wX, wY, wZ, w)^T = w\,(X, Y, Z, 1)^T"),
            kind="definition",
        ),
        Identity(
            "n1_homogeneous_line_same_point",
            e(scaled),
            P,
            f"{N1_HOMOG}: every point of the line represents the same 3D point",
            assumptions="w != 0",
            statement=(
                r"e\big((wX, wY, wZ, w)^T\big) = (X, Y, Z)^T"
                r" \quad (w \neq 0)"
            ),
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
            statement=(r"w(M\mathbf{X}) = M(w\mathbf{X}) \quad (M \text{ any } 4\times 4)"),
        ),
        Identity(
            "n1_scale_commutes_projectively",
            M * (w * Xh),
            M * Xh,
            f"{N1_HOMOG}: hence M(wX) ~ MX: the transformed point does not depend on w",
            relation="~",
            assumptions="w != 0, MX != 0",
            statement=(r"M(w\mathbf{X}) \sim M\mathbf{X}"),
        ),
    )


def unit(v: sp.Matrix) -> sp.Matrix:
    """Return ``v / |v|`` for a real column vector (the direction of ``v``)."""
    return v / sp.sqrt(sum(c**2 for c in v))


def approach_infinity() -> tuple[Identity, ...]:
    """(X, Y, Z, eps) ~ (X/eps, Y/eps, Z/eps, 1), on the ray through (X, Y, Z)."""
    near = vector(X, Y, Z, eps)
    P = vector(X, Y, Z)
    # The note takes eps > 0; the direction claim is false for eps < 0, so it is
    # proved with real coordinates and a positive eps (the unit vectors need both).
    P_real = vector(*sp.symbols("X Y Z", real=True))
    near_real = P_real.col_join(sp.Matrix([sp.Symbol("epsilon", positive=True)]))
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
            unit(e(near_real)),
            unit(P_real),
            f"{N1_INF}: for eps > 0, e(X, Y, Z, eps) = (X, Y, Z)/eps points the same way as "
            "(X, Y, Z): it stays on the ray (half-line) through (X, Y, Z)",
            assumptions="eps > 0 (a positive sympy symbol; for eps < 0 it is the opposite ray)",
            statement=(
                r"\frac{e\big((X, Y, Z, \epsilon)^T\big)}"
                r"{\lVert e\big((X, Y, Z, \epsilon)^T\big) \rVert}"
                r" = \frac{(X, Y, Z)^T}{\lVert (X, Y, Z)^T \rVert} \quad (\epsilon > 0)"
            ),
        ),
        Identity(
            "n1_approach_infinity_limit_point",
            sp.Matrix([sp.limit(v, eps, 0) for v in near]),
            vector(X, Y, Z, 0),
            f"{N1_INF}: the limit of (X, Y, Z, eps) as eps -> 0 is (X, Y, Z, 0)",
            statement=(
                r"\lim_{\epsilon \to 0}\, (X, Y, Z, \epsilon)^T"
                r" = (X, Y, Z, 0)^T"
            ),
            kind="definition",
        ),
    )


def transformations_at_infinity() -> tuple[Identity, ...]:
    """Return: translation fixes points at infinity, rotation and scaling act as on points."""
    d = vector(X, Y, Z)
    inf = d.col_join(sp.Matrix([0]))
    T = translation_block(vector(t_x, t_y, t_z))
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
            product(embed(A), h(d)),
            h(A * d),
            f"{N1_INF}: (X, Y, Z, 1) rotates to (X', Y', Z', 1) with (X', Y', Z') = R (X, Y, Z)",
        ),
        Identity(
            "n1_rotation_at_infinity",
            product(embed(A), inf),
            (A * d).col_join(sp.Matrix([0])),
            f"{N1_INF}: ... if and only if (X, Y, Z, 0) rotates to (X', Y', Z', 0)",
        ),
        Identity(
            "n1_scaling_at_infinity_finite",
            product(embed(S), h(d)),
            vector(sigma_X * X, sigma_Y * Y, sigma_Z * Z, 1),
            f"{N1_INF}: (X, Y, Z, 1) scales to (sigma_X X, sigma_Y Y, sigma_Z Z, 1)",
        ),
        Identity(
            "n1_scaling_at_infinity",
            product(embed(S), inf),
            vector(sigma_X * X, sigma_Y * Y, sigma_Z * Z, 0),
            f"{N1_INF}: ... if and only if (X, Y, Z, 0) scales to (sigma_X X, ..., 0)",
        ),
        Identity(
            "n1_bottom_row_keeps_infinity",
            (general_matrix("a", 3, 4).col_join(sp.Matrix([[0, 0, 0, 1]])) * inf)[3],
            0,
            f"{N1_INF}: any matrix with bottom row (0, 0, 0, 1) maps w = 0 to w = 0",
            statement=(
                r"\left(\begin{bmatrix} A \\ 0\;0\;0\;1 \end{bmatrix}"
                r"\begin{bmatrix} X \\ Y \\ Z \\ 0 \end{bmatrix}\right)_4 = 0"
                r" \quad (A \text{ any } 3 \times 4)"
            ),
        ),
    )


def transformations_2d() -> tuple[Identity, ...]:
    """2D translation, rotation, scaling and shear as 3x3 matrices (note 1)."""
    p = vector(x, y)
    T = translation_block(vector(t_x, t_y))
    Rh = embed(rotation_2d(theta))
    S = embed(sp.diag(sigma_x, sigma_y))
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
            statement=(r"A\,\mathbf{0} = \mathbf{0} \quad (A \text{ any } 2 \times 2)"),
        ),
        Identity(
            "n1_translation_moves_origin",
            e(T * h(sp.zeros(2, 1))),
            vector(t_x, t_y),
            f"{N1_2D}: while the 3x3 translation moves the origin to t",
            statement=(r"e\big(T(t_x, t_y)\, h(\mathbf{0})\big) = (t_x, t_y)^T"),
        ),
        Identity(
            "n1_rotation_2d",
            product(Rh, h(p)),
            h(rotation_2d(theta) * p),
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
            statement=(r"\lim_{\epsilon \to 0}\, (x, y, \epsilon)^T = (x, y, 0)^T"),
            kind="definition",
        ),
    )
