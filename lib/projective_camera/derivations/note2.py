"""Note 2 (Tomasi): two cameras, the rigid motion G, projective equality, the canonical camera."""

from __future__ import annotations

import sympy as sp

from .common import (
    I3,
    N2_CANON,
    N2_HOMOG,
    N2_INTRO,
    N2_PROJ,
    PI,
    X1,
    X2,
    X3,
    X4,
    ZERO3,
    X_vec,
    block,
    c01p,
    c02p,
    f,
    f2,
    m_x,
    m_y,
    p_x,
    p_y,
    rigid_motion,
    s1p,
    s2p,
    skew,
    t_vec,
    w,
)
from .core import Identity, e, general_matrix, h, product, vector


def note2_intro() -> tuple[Identity, ...]:
    """Return the Cartesian equations of note 2 and the coordinate formulas for eta'."""
    R = general_matrix("r", 3, 3)  # the formulas hold for any 3x3 matrix R
    G = block(R, -R * t_vec)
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
    Ks_p = block(S_p, c0p)
    Kf_p = sp.diag(f2, f2, 1)
    Pp = Ks_p * Kf_p * PI * G
    return (
        Identity(
            "n2_rigid_cartesian",
            e(G * h(X_vec)),
            Xp,
            f"{N2_INTRO}: X' = R(X - t), the Cartesian form of the rigid transformation",
            statement=(r"e(G\, h(\mathbf{X})) = R(\mathbf{X} - \mathbf{t})"),
        ),
        Identity(
            "n2_projection_cartesian",
            e(sp.diag(f, f, 1) * PI * h(Xe)),
            vector(f * X1 / X3n, f * X2 / X3n),
            f"{N2_INTRO}: x_1 = f X_1/X_3 and x_2 = f X_2/X_3",
            assumptions="X_3 != 0",
            statement=(
                r"e\big(K_f\, \Pi\, h(\mathbf{X})\big) = "
                r"\left(f\frac{X_1}{X_3}, f\frac{X_2}{X_3}\right)^T"
            ),
        ),
        Identity(
            "n2_affine_image",
            e(Ks_p * h(y_p)),
            S_p * y_p + c0p,
            f"{N2_INTRO}: eta' = diag(s'_1, s'_2) y' + c'_0 is K'_s acting on h(y')",
            statement=(r"e\big(K'_s\, h(\mathbf{y}')\big) = S'\mathbf{y}' + \mathbf{c}'_0"),
        ),
        Identity(
            "n2_eta_formulas",
            e(Pp * h(X_vec)),
            sp.Matrix([eta1, eta2]),
            f"{N2_INTRO}: the expanded formulas for eta'_1, eta'_2 equal e(P' h(X)) with "
            "P' = K'_s K'_f Pi G",
            assumptions="k^T (X - t) != 0",
            statement=(
                r"e(K'_s K'_f \Pi G\, h(\mathbf{X})) = \begin{bmatrix} "
                r"s'_1 f' \frac{\mathbf{i}^T(\mathbf{X}-\mathbf{t})}"
                r"{\mathbf{k}^T(\mathbf{X}-\mathbf{t})}"
                r" + c'_{01} \\ s'_2 f' \frac{\mathbf{j}^T(\mathbf{X}-\mathbf{t})}"
                r"{\mathbf{k}^T(\mathbf{X}-\mathbf{t})} + c'_{02} \end{bmatrix}"
            ),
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
            "n2_e_2d",
            e(xv),
            vector(x1 / x3, x2 / x3),
            f"{N2_HOMOG}: e(x) = (x_1/x_3, x_2/x_3)",
            statement=(r"e(\mathbf{x}) = \left(\frac{x_1}{x_3}, \frac{x_2}{x_3}\right)^T"),
            kind="definition",
        ),
        Identity(
            "n2_scale_invariance",
            e(alpha * xv),
            e(xv),
            f"{N2_HOMOG}: alpha cancels: (alpha x_1, alpha x_2, alpha x_3) represents e(x)",
            assumptions="alpha != 0",
            statement=(r"e(\alpha\mathbf{x}) = e(\mathbf{x}) \quad (\alpha \neq 0)"),
        ),
        Identity(
            "n2_scaling_factor",
            e(vector(a, b, c)),
            vector(a, b) / c,
            f"{N2_HOMOG}: e(x_c) = (a/c, b/c) = (1/c)(a, b): c scales the point along the line "
            "through the origin and (a, b)",
            statement=(r"e(\mathbf{x}_c) = e\big((a, b, c)^T\big) = \tfrac{1}{c}\,(a, b)^T"),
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
            statement=(
                r"e(\mathbf{X}) = \left(\frac{X_1}{X_4}, \frac{X_2}{X_4}, \frac{X_3}{X_4}\right)^T"
            ),
            kind="definition",
        ),
        Identity(
            "n2_projective_equality",
            alpha * Yv,
            Yv,
            f"{N2_PROJ}: X ~ Y <=> X = alpha Y for some alpha != 0",
            relation="~",
            kind="definition",
        ),
        Identity(
            "n2_e_after_h",
            e(h(vector(x1, x2))),
            vector(x1, x2),
            f"{N2_CANON}: h(x) = (x, 1) and e(h(x)) = x",
            statement=(
                r"e(h(\mathbf{x})) = \mathbf{x}, \quad h(\mathbf{x}) = "
                r"\begin{bmatrix} \mathbf{x} \\ 1 \end{bmatrix}"
            ),
        ),
    )


def note2_rigid() -> tuple[Identity, ...]:
    """Return G = [R -Rt; 0 1], the meaning of t and of R's rows, s' = -Rt (note 2, (1), (3))."""
    R, G = rigid_motion()
    return (
        Identity(
            "n2_G_maps_points",
            G * h(X_vec),
            h(R * (X_vec - t_vec)),
            f"{N2_PROJ}, (1): X' ~ G X with G = [R -Rt; 0^T 1]",
            statement=(
                r"G\, h(\mathbf{X}) = h(R(\mathbf{X} - \mathbf{t})), \quad "
                r"G = \begin{bmatrix} R & -R\mathbf{t} \\ \mathbf{0}^T & 1 \end{bmatrix}"
            ),
        ),
        Identity(
            "n2_t_is_centre_of_D",
            G * h(t_vec),
            h(ZERO3),
            f"{N2_PROJ}: t, the centre of D in C's frame, goes to the origin of D",
            statement=(r"G\, h(\mathbf{t}) = h(\mathbf{0})"),
        ),
        Identity(
            "n2_centre_of_C_in_D",
            e(G * h(ZERO3)),
            -R * t_vec,
            f"{N2_PROJ}, (3): the centre of C (origin of C) has coordinates s' = -R t in D",
            statement=(r"\mathbf{s}' = e(G\, h(\mathbf{0})) = -R\mathbf{t}"),
        ),
        Identity(
            "n2_rows_are_axes_of_D",
            G * h(t_vec + R.row(0).T),
            h(vector(1, 0, 0)),
            f"{N2_PROJ}: the first row of R is the unit X'_1 axis of D written in C's frame "
            "(likewise the other rows)",
            statement=(r"G\, h(\mathbf{t} + \mathbf{i}) = [1, 0, 0, 1]^T"),
        ),
        Identity(
            "n2_G_inverse",
            G * block(R.T, t_vec),
            sp.eye(4),
            f"{N2_PROJ}: G^-1 = [R^T t; 0 1]",
            statement=(
                r"G \begin{bmatrix} R^T & \mathbf{t} \\ \mathbf{0}^T & 1 \end{bmatrix}"
                r" = I_4"
            ),
        ),
    )


def note2_cameras() -> tuple[Identity, ...]:
    """Return the key relationships P = K_s K_f Pi, P' = K'_s K'_f Pi G, K_s K_f = K."""
    R, G = rigid_motion()
    s1, s2, c01, c02 = sp.symbols("s_1 s_2 c_{01} c_{02}")
    Ks = block(sp.diag(s1, s2), vector(c01, c02))
    Kf = sp.diag(f, f, 1)
    Ks_p = block(sp.diag(s1p, s2p), vector(c01p, c02p))
    Kf_p = sp.diag(f2, f2, 1)
    Xh = vector(X1, X2, X3, X4)
    K_note1 = sp.Matrix([[f * m_x, skew, p_x], [0, f * m_y, p_y], [0, 0, 1]])
    return (
        Identity(
            "n2_canonical_projection_C",
            product(PI, Xh),
            vector(X1, X2, X3),
            f"{N2_PROJ}: x ~ Pi X with Pi = [I_3 | 0]",
            kind="definition",
        ),
        Identity(
            "n2_camera_C",
            Ks * Kf * PI * Xh,
            Ks * Kf * (PI * Xh),
            f"{N2_PROJ}: xi ~ K_s K_f x = (K_s K_f Pi) X = P X",
            statement=(r"K_s K_f (\Pi \mathbf{X}) = (K_s K_f \Pi)\mathbf{X} = P\mathbf{X}"),
        ),
        Identity(
            "n2_camera_D",
            Ks_p * Kf_p * PI * G * Xh,
            Ks_p * Kf_p * (PI * (G * Xh)),
            f"{N2_PROJ}: eta' ~ K'_s K'_f y', y' ~ Pi X', X' ~ G X, so eta' ~ P' X with "
            "P' = K'_s K'_f Pi G",
            statement=(
                r"K'_s K'_f (\Pi (G \mathbf{X})) = (K'_s K'_f \Pi G)\mathbf{X} = P'\mathbf{X}"
            ),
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
            statement=(r"K_s K_f \Pi = (K_s K_f)\, I\,[\,I \mid -\mathbf{0}\,]"),
        ),
        Identity(
            "n2_camera_D_is_finite_camera",
            Ks_p * Kf_p * PI * G,
            (Ks_p * Kf_p) * R * I3.row_join(-t_vec),
            f"{N2_PROJ}: P' = K'_s K'_f Pi G is note 1's K' R [I | -t]",
            statement=(r"K'_s K'_f \Pi G = (K'_s K'_f)\, R\,[\,I \mid -\mathbf{t}\,]"),
        ),
        Identity(
            "n2_shapes_P",
            sp.Tuple(*(Ks * Kf * PI).shape),
            sp.Tuple(3, 4),
            f"{N2_PROJ}: P, P' and Pi are 3x4",
            statement=(r"\operatorname{shape}(P) = \operatorname{shape}(K_s K_f \Pi) = (3, 4)"),
            kind="definition",
        ),
        Identity(
            "n2_shapes_K",
            sp.Tuple(*(Ks * Kf).shape),
            sp.Tuple(3, 3),
            f"{N2_PROJ}: K = K_s K_f (and K') is 3x3, as are K_s and K_f",
            statement=(r"\operatorname{shape}(K) = \operatorname{shape}(K_s K_f) = (3, 3)"),
            kind="definition",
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
            kind="definition",
        ),
        Identity(
            "n2_canonical_ray",
            PI * h(w * vector(X1, X2, X3)),
            w * vector(X1, X2, X3),
            f"{N2_CANON}: all points w (X_1, X_2, X_3), w != 0, of the line through the centre "
            "project to the same image point; the centre itself (w = 0) has none",
            relation="=",
            assumptions="w != 0, (X_1, X_2, X_3) != 0",
            statement=(r"\Pi\, h\big(w\,(X_1, X_2, X_3)^T\big) = w\,(X_1, X_2, X_3)^T"),
        ),
        Identity(
            "n2_canonical_finite",
            e(PI * finite),
            target,
            f"{N2_CANON}: a finite point with Euclidean coordinates e(X) projects to "
            "(X_1/X_3, X_2/X_3)",
            assumptions="X_3 != 0",
            statement=(
                r"e(\Pi\mathbf{X}) = \left(\frac{X_1}{X_3}, \frac{X_2}{X_3}\right)^T "
                r"\quad (X_4 \neq 0)"
            ),
        ),
        Identity(
            "n2_canonical_finite_via_e",
            e(PI * h(e(finite))),
            target,
            f"{N2_CANON}: the same from the Euclidean point e(X), whatever X_4 != 0",
            statement=(
                r"e\big(\Pi\, h(e(\mathbf{X}))\big) = "
                r"\left(\frac{X_1}{X_3}, \frac{X_2}{X_3}\right)^T"
            ),
        ),
        Identity(
            "n2_canonical_infinite",
            e(PI * infinite),
            target,
            f"{N2_CANON}: the point at infinity (X_1, X_2, X_3, 0) projects there too",
            statement=(
                r"e\big(\Pi\,(X_1, X_2, X_3, 0)^T\big) = "
                r"\left(\frac{X_1}{X_3}, \frac{X_2}{X_3}\right)^T"
            ),
        ),
        Identity(
            "n2_principal_plane_to_infinity",
            product(PI, vector(X1, X2, 0, X4)),
            vector(X1, X2, 0),
            f"{N2_CANON}: X_3 = 0 (plane through the centre parallel to the image plane) "
            "maps to the image point at infinity (X_1, X_2, 0), except the centre itself",
            assumptions="(X_1, X_2) != (0, 0): the centre (0, 0, 0, X_4) maps to the zero "
            "vector, no point",
        ),
    )


def canonical_camera() -> tuple[Identity, ...]:
    """K_s = K_f = I gives P = Pi; canonical coordinates are K^-1 xi; the 'coincidence'."""
    s1, s2, c01, c02 = sp.symbols("s_1 s_2 c_{01} c_{02}", nonzero=True)
    Ks = block(sp.diag(s1, s2), vector(c01, c02))
    Kf = sp.diag(f, f, 1)
    K = Ks * Kf
    X3n = sp.Symbol("X_3", nonzero=True)
    X4n = sp.Symbol("X_4", nonzero=True)
    Xf = vector(X1, X2, X3n, X4n)
    xn = PI * Xf / X3n  # canonical image point scaled to x_3 = 1
    xi = vector(*sp.symbols("xi_1 xi_2"))
    # where the ray mu e(X) from the centre meets the plane X_3 = 1, mu solved for
    mu = sp.Symbol("mu")
    (mu_on_plane,) = sp.solve(sp.Eq(mu * e(Xf)[2], 1), mu)
    on_plane = mu_on_plane * e(Xf)
    return (
        Identity(
            "n2_canonical_camera_is_Pi",
            sp.eye(3) * sp.eye(3) * PI,
            PI,
            f"{N2_CANON}: with K_s = K_f = I_3 the projection matrix P = K_s K_f Pi is Pi",
            statement=(r"K_s = K_f = I_3 \implies P = K_s K_f \Pi = \Pi"),
            kind="definition",
        ),
        Identity(
            "n2_canonical_focal_one",
            Kf.subs(f, 1),
            sp.eye(3),
            f"{N2_CANON}: K_f = I_3 means focal distance f = 1",
            statement=(r"K_f\big|_{f = 1} = I_3"),
            kind="definition",
        ),
        Identity(
            "n2_canonical_principal_point",
            Ks.subs({s1: 1, s2: 1, c01: 0, c02: 0}),
            sp.eye(3),
            f"{N2_CANON}: K_s = I_3 means unit pixels and the principal point as origin",
            statement=(r"K_s\big|_{s_1 = s_2 = 1,\ \mathbf{c}_0 = \mathbf{0}} = I_3"),
            kind="definition",
        ),
        Identity(
            "n2_canonical_from_pixels",
            K.inv() * h(xi),
            vector((xi[0] - c01) / (s1 * f), (xi[1] - c02) / (s2 * f), 1),
            f"{N2_CANON}: canonical coordinates are recovered from pixels as x = K^-1 h(xi): "
            "subtract the principal point c_0 and divide by the focal length in pixels, "
            "s_i f",
            assumptions="s_1, s_2, f != 0 (K = K_s K_f invertible)",
            statement=r"K^{-1} h(\boldsymbol{\xi}) = \left(\frac{\xi_1 - c_{01}}{s_1 f}, "
            r"\frac{\xi_2 - c_{02}}{s_2 f}, 1\right)^T",
        ),
        Identity(
            "n2_canonical_coincidence",
            (X3n / X4n) * xn,
            e(Xf),
            f"{N2_CANON}: x scaled to x_3 = 1 is the Euclidean vector from the centre to the "
            "image point on the plane X_3 = 1, and e(X) lies on the same ray",
            statement=(
                r"\frac{X_3}{X_4} \begin{bmatrix} X_1/X_3 \\ X_2/X_3 \\ 1 "
                r"\end{bmatrix} = e(\mathbf{X})"
            ),
        ),
        Identity(
            "n2_canonical_on_unit_plane",
            on_plane,
            h(e(PI * Xf)),
            f"{N2_CANON}: the ray from the centre through e(X) meets the canonical image "
            "plane X_3 = 1 (focal distance 1) at the 3D point h(e(Pi X)) = (x_1/x_3, x_2/x_3, "
            "1): the canonical image point, read as a Euclidean 3-vector, is that point",
            assumptions="X_3 != 0 (a ray parallel to the image plane never meets it), "
            "X_4 != 0",
            statement=r"\mu\, e(\mathbf{X}) \text{ with } \mu\, e(\mathbf{X})_3 = 1"
            r" \implies \mu\, e(\mathbf{X}) = h(e(\Pi\mathbf{X}))",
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
            statement=(r"\Pi\, h(e(\mathbf{X})) = e(\mathbf{X})"),
        ),
    )
