"""Note 1, second half: rotations, extrinsics, projection, intrinsics and P = K R [I | -C].

The rotation identities carry note 2's names where note 2 states them ((2): R^T R = I).
"""

from __future__ import annotations

import sympy as sp

from .common import (
    I3,
    N1_EXT,
    N1_INT,
    N1_PROJ,
    N1_ROT,
    N2_PROJ,
    PI,
    ZERO3,
    C_w,
    X,
    Xw,
    Y,
    alpha_x,
    alpha_y,
    block,
    embed,
    f,
    focal_projection,
    m_x,
    m_y,
    p_x,
    p_y,
    q_a,
    q_b,
    q_c,
    q_d,
    skew,
)
from .core import Identity, e, general_matrix, h, product, rotation_from_quaternion, vector


def _rows_uvn():
    u = vector(*sp.symbols("u_x u_y u_z"))
    v = vector(*sp.symbols("v_x v_y v_z"))
    n = vector(*sp.symbols("n_x n_y n_z"))
    return u, v, n


def rotation_rows() -> tuple[Identity, ...]:
    """R with rows u, v, n maps u, v, n to the standard basis; the 4x4 form maps directions."""
    R = rotation_from_quaternion(q_a, q_b, q_c, q_d)
    u, v, n = (R.row(i).T for i in range(3))
    R4 = embed(R)
    R4_tex = r"\begin{bmatrix} R & \mathbf{0} \\ \mathbf{0}^T & 1 \end{bmatrix}"
    out = []
    for vec, k, label in ((u, 0, "u"), (v, 1, "v"), (n, 2, "n")):
        basis = sp.zeros(3, 1)
        basis[k] = 1
        basis_tex = ", ".join("1" if i == k else "0" for i in range(3))
        out.append(
            Identity(
                f"n1_rotation_maps_{label}",
                R * vec,
                basis,
                f"{N1_ROT}: R maps its row {label} to the basis vector e_{k + 1}",
                statement=rf"R\mathbf{{{label}}} = [{basis_tex}]^T",
            )
        )
        out.append(
            Identity(
                f"n1_rotation4_maps_{label}",
                R4 * vec.col_join(sp.Matrix([0])),
                basis.col_join(sp.Matrix([0])),
                f"{N1_ROT}: the 4x4 form maps the direction ({label}, 0) to (e_{k + 1}, 0)",
                statement=(
                    R4_tex + rf"\begin{{bmatrix}} \mathbf{{{label}}} \\ 0 \end{{bmatrix}}"
                    rf" = [{basis_tex}, 0]^T"
                ),
            )
        )
    return tuple(out)


def rotation_orthogonality() -> tuple[Identity, ...]:
    """R^T R = R R^T = I and det R = 1 for every rotation (note 2, (2); note 1's rows u, v, n)."""
    R = rotation_from_quaternion(q_a, q_b, q_c, q_d)
    return (
        Identity(
            "n2_rotation_RtR",
            R.T * R,
            I3,
            f"{N2_PROJ}, (2): R^T R = I_3",
            statement=(r"R^T R = I_3"),
        ),
        Identity(
            "n2_rotation_RRt",
            R * R.T,
            I3,
            f"{N2_PROJ}, (2): R R^T = I_3",
            statement=(r"R R^T = I_3"),
        ),
        Identity(
            "n2_rotation_det",
            R.det(),
            1,
            f"{N2_PROJ}, (2): det R = 1",
            statement=(r"\det R = 1"),
        ),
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
            statement=(r"\mathbf{n} = \mathbf{u} \times \mathbf{v}"),
        ),
        Identity(
            "n1_reflection_orthogonal",
            F.T * F,
            I3,
            f"{N1_ROT}: flipping n gives orthonormal rows too ...",
            statement=(
                r"F = \begin{bmatrix} \mathbf{u}^T \\ \mathbf{v}^T \\ "
                r"-\mathbf{n}^T \end{bmatrix}: \quad F^T F = I_3"
            ),
        ),
        Identity(
            "n1_reflection_det",
            F.det(),
            -1,
            f"{N1_ROT}: ... but det = -1: a reflection, not a rotation",
            statement=(r"\det F = -1"),
        ),
    )


def n1_reflection_det_as_rotation() -> Identity:
    """Return the false claim that rows u, v, -u x v make a rotation (used by an erratum)."""
    R = rotation_from_quaternion(q_a, q_b, q_c, q_d)
    F = sp.Matrix.vstack(R.row(0), R.row(1), -R.row(2))
    return Identity(
        "n1_reflection_det_as_rotation",
        F.det(),
        1,
        f"{N1_ROT}: orthonormal rows u, v, -u x v taken for a rotation (det would be 1)",
    )


def camera_axes_handedness() -> tuple[Identity, ...]:
    """X1 right, X3 forward in a right-handed frame force X2 to point down (note 2).

    A proof for every orientation: the viewer's right-handed frame (right, up, back) is
    the rows of an arbitrary rotation V; the camera's X1 is right and X3 is forward =
    -back; in a right-handed frame X2 = X3 x X1, and that is -up.
    """
    V = rotation_from_quaternion(q_a, q_b, q_c, q_d)
    right, up, back = (V.row(i).T for i in range(3))
    x1_axis, x3_axis = right, -back
    return (
        Identity(
            "n2_x2_axis_points_down",
            x3_axis.cross(x1_axis),
            -up,
            f"{N2_PROJ}: right-handed, X1 right and X3 forward imply X2 = X3 x X1 = down",
            assumptions="(right, up, back) the rows of any rotation (a right-handed frame)",
            statement=(
                r"X_2 = X_3 \times X_1 = (-\text{back}) \times \text{right} = "
                r"-\,\text{up}"
            ),
        ),
    )


def extrinsics() -> tuple[Identity, ...]:
    """X_c = R(X_w - C) = R X_w - R C and the 4x4 world-to-camera matrix and its factors."""
    A = general_matrix("r", 3, 3)
    E = block(A, -A * C_w)
    Rot4 = embed(A)
    Tr4 = block(I3, -C_w)
    return (
        Identity(
            "n1_extrinsic_expand",
            A * (Xw - C_w),
            A * Xw - A * C_w,
            f"{N1_EXT}: X_c = R(X_w - C) = R X_w - R C",
            statement=(r"R(\mathbf{X}_w - \mathbf{C}) = R\mathbf{X}_w - R\mathbf{C}"),
        ),
        Identity(
            "n1_extrinsic_homogeneous",
            E * h(Xw),
            h(A * (Xw - C_w)),
            f"{N1_EXT}: [R -RC; 0 1] h(X_w) = h(X_c)",
            statement=(
                r"\begin{bmatrix} R & -R\mathbf{C} \\ \mathbf{0}^T & 1 "
                r"\end{bmatrix} h(\mathbf{X}_w) = h(R(\mathbf{X}_w - \mathbf{C}))"
            ),
        ),
        Identity(
            "n1_extrinsic_factorization",
            E,
            product(Rot4, Tr4),
            f"{N1_EXT}: [R -RC; 0 1] = [R 0; 0 1][I -C; 0 1] (translate first, then rotate)",
            statement=(
                r"\begin{bmatrix} R & -R\mathbf{C} \\ \mathbf{0}^T & 1 "
                r"\end{bmatrix} = \begin{bmatrix} R & \mathbf{0} \\ \mathbf{0}^T & 1 \end{bmatrix}"
                r"\begin{bmatrix} I & -\mathbf{C} \\ \mathbf{0}^T & 1 \end{bmatrix}"
            ),
        ),
        Identity(
            "n1_extrinsic_centre_to_origin",
            E * h(C_w),
            h(ZERO3),
            f"{N1_EXT}: the camera centre C goes to the camera-frame origin",
            statement=(
                r"\begin{bmatrix} R & -R\mathbf{C} \\ \mathbf{0}^T & 1 "
                r"\end{bmatrix} h(\mathbf{C}) = h(\mathbf{0})"
            ),
        ),
    )


def perspective_projection() -> tuple[Identity, ...]:
    """(x, y) = (fX/Z, fY/Z), its homogeneous form, and the 3x4 matrix (note 1)."""
    Zn = sp.Symbol("Z", nonzero=True)
    P = vector(X, Y, Zn)
    Pf = focal_projection(f)
    xy = vector(f * X / Zn, f * Y / Zn)
    return (
        Identity(
            "n1_projection_euclidean",
            e(Pf * h(P)),
            xy,
            f"{N1_PROJ}: (x, y) = (f X/Z, f Y/Z), here obtained as e of the matrix product",
            assumptions="Z != 0",
            statement=(
                r"e\big(P_f\, h(X, Y, Z)\big)"
                r" = \left(f\frac{X}{Z}, f\frac{Y}{Z}\right)^T"
            ),
        ),
        Identity(
            "n1_projection_homogeneous_lift",
            h(xy),
            vector(f * X / Zn, f * Y / Zn, 1),
            f"{N1_PROJ}: (x, y, 1) = (f X/Z, f Y/Z, 1)",
            statement=(
                r"h\left(f\frac{X}{Z}, f\frac{Y}{Z}\right) = "
                r"\left(f\frac{X}{Z}, f\frac{Y}{Z}, 1\right)^T"
            ),
            kind="definition",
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
    Pf = focal_projection(f)
    null = Pf.nullspace()
    return (
        Identity(
            "n1_projection_rank",
            Pf.rank(),
            3,
            f"{N1_PROJ}: the projection matrix has rank 3",
            assumptions="f != 0 (for f = 0 the rank is 1: erratum n1_rank_needs_focal_length)",
            statement=(
                r"\operatorname{rank} \begin{bmatrix} f & 0 & 0 & 0 \\ 0 & f & 0 & 0 "
                r"\\ 0 & 0 & 1 & 0 \end{bmatrix} = 3"
            ),
        ),
        Identity(
            "n1_projection_nullity",
            len(null),
            1,
            f"{N1_PROJ}: so its null space (4 - 3) is one-dimensional",
            statement=(r"\dim \ker P_f = 4 - 3 = 1"),
        ),
        Identity(
            "n1_projection_nullspace",
            null[0],
            vector(0, 0, 0, 1),
            f"{N1_PROJ}: the null space is spanned by the centre of projection (0, 0, 0, 1)",
            relation="~",
            statement=(r"\ker P_f = \operatorname{span}\{(0, 0, 0, 1)^T\}"),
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
    Pf = focal_projection(f)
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
            statement=(
                r"\begin{bmatrix} f m_x & s & p_x & 0 \\ 0 & f m_y & p_y & 0 \\ 0 & 0 & 1 & 0 "
                r"\end{bmatrix} = [\, K \mid \mathbf{0} \,]"
            ),
            kind="definition",
        ),
        Identity(
            "n1_K_definition",
            product(K, PI),
            with_skew,
            f"{N1_INT}: K [I | 0] is the 3x4 projection with skew",
            kind="definition",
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
            statement=(
                r"K = \begin{bmatrix} \alpha_x & s & p_x \\ 0 & \alpha_y & p_y \\ 0 & 0 & 1 "
                r"\end{bmatrix}, \quad \alpha_x = f m_x,\ \alpha_y = f m_y"
            ),
            kind="definition",
        ),
    )


def finite_projective_camera() -> tuple[Identity, ...]:
    """P = K R [I | -C]: the chain world -> camera -> image, rank 3, null space C.

    Proved for symbolic K, every rotation R (a symbolic quaternion) and symbolic C:
    the left 3x3 block M = K R has det M = alpha_x alpha_y (nonzero for a camera), so
    M is invertible, P has rank 3 and ker P = ker [I | -C], which is spanned by h(C).
    """
    K = sp.Matrix([[alpha_x, skew, p_x], [0, alpha_y, p_y], [0, 0, 1]])
    R = rotation_from_quaternion(q_a, q_b, q_c, q_d)
    I_minus_C = I3.row_join(-C_w)
    P = K * R * I_minus_C
    E = block(R, -R * C_w)
    Xwh = vector(*sp.symbols("X_1 X_2 X_3 X_4"))
    return (
        Identity(
            "n1_finite_camera_chain",
            P,
            K * PI * E,
            f"{N1_INT}: P = K R [I | -C] = K [I | 0] [R -RC; 0 1]",
            statement=(
                r"K R\,[\,I \mid -\mathbf{C}\,] = K\,[\,I \mid \mathbf{0}\,]"
                r"\begin{bmatrix} R & -R\mathbf{C} \\ \mathbf{0}^T & 1 \end{bmatrix}"
            ),
        ),
        Identity(
            "n1_finite_camera_centre",
            P * h(C_w),
            sp.zeros(3, 1),
            f"{N1_INT}: P h(C) = 0: the centre spans the null space",
            statement=(r"K R\,[\,I \mid -\mathbf{C}\,]\, h(\mathbf{C}) = \mathbf{0}"),
        ),
        Identity(
            "n1_finite_camera_rank",
            P[:, :3].det(),
            alpha_x * alpha_y,
            f"{N1_INT}: P has rank 3: its left 3x3 block M = K R has det M = alpha_x alpha_y "
            "!= 0 (every K, every rotation R)",
            assumptions="alpha_x alpha_y != 0",
            statement=(
                r"\det M = \det (K R) = \alpha_x \alpha_y \neq 0 \implies "
                r"\operatorname{rank} P = 3"
            ),
        ),
        Identity(
            "n1_finite_camera_nullspace",
            I_minus_C.nullspace()[0],
            h(C_w),
            f"{N1_INT}: and its null space is exactly the centre: M is invertible, so "
            "ker P = ker [I | -C] = span h(C) (every C)",
            relation="~",
            statement=(
                r"\ker P = \ker\,[\,I \mid -\mathbf{C}\,] = "
                r"\operatorname{span}\{h(\mathbf{C})\}"
            ),
        ),
        Identity(
            "n1_finite_camera_pixel",
            P * Xwh,
            K * (R * (sp.Matrix(Xwh[:3]) - Xwh[3] * C_w)),
            f"{N1_INT}: P X = K R (X_{{1:3}} - X_4 C), pixel position (w x, w y, w)",
            statement=(r"P\mathbf{X} = K R\,([X_1, X_2, X_3]^T - X_4 \mathbf{C})"),
        ),
    )
