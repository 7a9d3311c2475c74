"""The errata of both notes: one function per erratum, each with a corrected identity.

Each erratum gives what the note prints and what is true; where the printed claim can be
written as an identity, ``wrong.holds()`` is False, and ``right.holds()`` is always True.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cache

import sympy as sp

from .common import (
    I3,
    N1_2D,
    N1_EXT,
    N1_HOMOG,
    N1_INF,
    N1_INT,
    N1_PROJ,
    N1_ROT,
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
    C_w,
    block,
    c01p,
    c02p,
    embed,
    f,
    f2,
    m_x,
    m_y,
    p_x,
    p_y,
    q_a,
    q_b,
    q_c,
    q_d,
    s1p,
    s2p,
    sigma_X,
    sigma_x,
    sigma_Y,
    sigma_y,
    w,
    x,
    y,
)
from .core import Erratum, Identity, Quote, e, general_matrix, h, rotation_from_quaternion, vector
from .registry import find_identity


def _n2_x_sim_h_e_X() -> Erratum:
    X4n = sp.Symbol("X_4", nonzero=True)
    Xf = vector(X1, X2, X3, X4n)
    return Erratum(
        "n2_x_sim_h_e_X",
        N2_CANON,
        (
            Quote(2, 141, r"then the equation $\mathbf{x} \sim \Pi\mathbf{X}$ can also be "
                  r"written as follows for Euclidean points:"),
            Quote(2, 143, r"$\mathbf{x} \sim h(e(\mathbf{X}))$"),
            Quote(2, 145, "(check this!), but not for points at infinity."),
        ),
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
    )


def _n2_shapes() -> Erratum:
    s1, s2, c01, c02 = sp.symbols("s_1 s_2 c_{01} c_{02}")
    K = block(sp.diag(s1, s2), vector(c01, c02)) * sp.diag(f, f, 1)
    return Erratum(
        "n2_shapes",
        N2_PROJ,
        (Quote(2, 113, "The matrices P, P', Π, K, K' are all 3×4 ."),),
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
    )


def _n2_xi_equals_PX() -> Erratum:
    s1, s2, c01, c02 = sp.symbols("s_1 s_2 c_{01} c_{02}")
    K = block(sp.diag(s1, s2), vector(c01, c02)) * sp.diag(f, f, 1)
    Xg = vector(X1, X2, X3, X4)
    # The note defines its image points only up to scale: x ~ Pi X (line 89), so
    # x = beta Pi X, and xi ~ K_s K_f x (line 89), so xi = alpha K_s K_f x, for some
    # nonzero alpha, beta. The claim xi = P X is about that xi, for every representative.
    alpha, beta = sp.symbols("alpha beta", nonzero=True)
    xi = alpha * (K * (beta * (PI * Xg)))
    P = K * PI
    return Erratum(
        "n2_xi_equals_PX",
        N2_PROJ,
        (
            Quote(2, 89, r"$\mathbf{x} \sim \Pi\mathbf{X}$ [...] $\boldsymbol{\xi} \sim "
                  r"K_s K_f \mathbf{x}$"),
            Quote(2, 109, r"With these definitions, the relationships between world point "
                  r"$\mathcal{P}$ and its image points ξ and η' can be expressed "
                  "concisely in matrix form as follows:"),
            Quote(2, 111, r"$\xi = P\mathbf{X} \quad \text{and} \quad \eta' = P'\mathbf{X} "
                  r"\quad \text{where} \quad P = K_s K_f \Pi \quad \text{and} \quad "
                  r"P' = K'_s K'_f \Pi G.$"),
        ),
        r"With the note's own definitions, $\mathbf{x} = \beta\,\Pi\mathbf{X}$ and "
        r"$\boldsymbol{\xi} = \alpha K_s K_f \mathbf{x}$ for some $\alpha, \beta \neq 0$, "
        r"so $\boldsymbol{\xi} = \alpha\beta\, P\mathbf{X}$: only projective equality "
        r"holds, $\boldsymbol{\xi} \sim P\mathbf{X}$ and $\boldsymbol{\eta}' \sim "
        r"P'\mathbf{X}$. The $=$ is true for one representative of $\boldsymbol{\xi}$ "
        r"only ($\alpha\beta = 1$), not for the image point.",
        right=Identity(
            "erratum_xi_sim_PX",
            xi,
            P * Xg,
            f"{N2_PROJ}: corrected: xi ~ P X for every representative xi of the image point",
            relation="~",
            assumptions="alpha != 0, beta != 0 (xi ~ K_s K_f x and x ~ Pi X, as the note "
            "defines them)",
        ),
        wrong=Identity(
            "erratum_xi_equals_PX_as_printed",
            xi,
            P * Xg,
            f"{N2_PROJ}: as printed: xi = P X, for xi as the note defines it (up to scale)",
            assumptions="alpha != 0, beta != 0",
        ),
    )


def _n1_scaling_2d_symbols() -> Erratum:
    p = vector(x, y)
    return Erratum(
        "n1_scaling_2d_symbols",
        N1_2D,
        (
            Quote(1, 61, "and we can also scale the two coordinates:"),
            Quote(1, 63, r"$\begin{bmatrix} \sigma_x x \\ \sigma_y y \\ 1 \end{bmatrix} = "
                  r"\begin{bmatrix} \sigma_X & 0 & 0 \\ 0 & \sigma_Y & 0 \\ 0 & 0 & 1 "
                  r"\end{bmatrix} \begin{bmatrix} x \\ y \\ 1 \end{bmatrix}.$"),
        ),
        r"The vector on the left is scaled by $\sigma_x, \sigma_y$, the matrix by "
        r"$\sigma_X, \sigma_Y$ (the names of the 3D scaling, line 19). "
        r"One pair of symbols throughout: $(\sigma_x x, \sigma_y y, 1)^T = "
        r"\operatorname{diag}(\sigma_x, \sigma_y, 1)\,(x, y, 1)^T$.",
        right=Identity(
            "erratum_scaling_2d_consistent",
            vector(sigma_x * x, sigma_y * y, 1),
            embed(sp.diag(sigma_x, sigma_y)) * h(p),
            f"{N1_2D}: corrected",
        ),
        wrong=Identity(
            "erratum_scaling_2d_as_printed",
            vector(sigma_x * x, sigma_y * y, 1),
            embed(sp.diag(sigma_X, sigma_Y)) * h(p),
            f"{N1_2D}: as printed, with independent symbols sigma_X, sigma_Y",
        ),
    )


def _direction_sign() -> Erratum:
    a, b = sp.symbols("a b")
    return Erratum(
        "direction_sign",
        f"{N1_INF}; {N2_HOMOG}",
        (
            Quote(1, 41, r"We thus identify the limit (X, Y, Z, 0) as $\epsilon \to 0$ with a "
                  "3D point at infinity, namely a point in direction (X, Y, Z)."),
            Quote(2, 59, r"A projective point at infinity, $[a, b, 0]^T$ with $(a, b) \neq "
                  r"(0, 0)$, can be usefully used to represent the *direction* of the "
                  r"half-line through the origin and Euclidean point $[a, b]^T$."),
        ),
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
        # No `wrong`: neither note writes an identity that could be checked false; the
        # slip is in the words 'direction' and 'half-line'.
    )


def _n1_extrinsic_order() -> Erratum:
    A = general_matrix("r", 3, 3)
    C = C_w
    return Erratum(
        "n1_extrinsic_order",
        N1_EXT,
        (
            Quote(1, 107, r"so the transformation from world to camera coordinates is the "
                  r"product of a $4 \times 4$ translation matrix and a $4 \times 4$ rotation "
                  "matrix."),
            Quote(1, 109, r"$\left[\begin{array}{cc} \mathbf{R} & -\mathbf{RC} \\ 0 & 1 "
                  r"\end{array}\right] = \left[\begin{array}{cc} \mathbf{R} & \mathbf{0} \\ "
                  r"0 & 1 \end{array}\right] \left[\begin{array}{cc} \mathbf{I} & "
                  r"-\mathbf{C} \\ 0 & 1 \end{array}\right]$"),
        ),
        r"Not an error: the displayed product is in the right order, rotation times "
        r"translation, so that the translation by $-C$ acts first. The sentence names the "
        r"factors in the order in which they act, which is the reverse of the order in "
        r"which they are written; multiplying them in the sentence's order would give "
        r"$[R\ {-C};\ 0\ 1]$, a different matrix.",
        right=Identity(
            "erratum_extrinsic_order_right",
            block(A, -A * C),
            embed(A) * block(I3, -C),
            f"{N1_EXT}: rotation after translation",
        ),
        kind="remark",
    )


def _n1_extrinsic_words() -> Erratum:
    R = rotation_from_quaternion(q_a, q_b, q_c, q_d)
    t = -R * C_w
    return Erratum(
        "n1_extrinsic_words",
        N1_EXT,
        (
            Quote(1, 113, r"The rotation matrix $\mathbf{R}$ and the translation vector "
                  r"$\mathbf{C}$ define the camera's extrinsic coordinates, namely its "
                  "orientation and position, respectively, in world coordinates."),
        ),
        r"$\mathbf{C}$ is the camera's *position* (its centre), not the translation of the "
        r"world-to-camera map: written as $[R\ \mathbf{t};\ \mathbf{0}^T\ 1]$ that map "
        r"translates by $\mathbf{t} = -R\mathbf{C}$, and the centre is recovered as "
        r"$\mathbf{C} = -R^T\mathbf{t}$. This $\mathbf{t}$ is what OpenCV calls `tvec`. "
        r"And $R$, $\mathbf{C}$ are the extrinsic *parameters*, not coordinates.",
        right=Identity(
            "erratum_centre_from_translation",
            -R.T * t,
            C_w,
            f"{N1_EXT}: with t = -R C, the centre is C = -R^T t (R any rotation)",
            statement=r"\mathbf{t} = -R\mathbf{C} \implies -R^T\mathbf{t} = \mathbf{C}",
        ),
    )


def _n1_grid_origin() -> Erratum:
    # x: millimetres from the principal point (what the projection f X / Z gives);
    # d: the principal point's offset from the grid centre, in millimetres;
    # g: the grid centre's pixel position; p: the principal point's pixel position.
    xv = vector(x, y)
    d_ = vector(*sp.symbols("d_x d_y"))
    g = vector(*sp.symbols("g_x g_y"))
    p = vector(p_x, p_y)
    M = sp.diag(m_x, m_y)
    pixel = M * xv + p
    return Erratum(
        "n1_grid_origin",
        N1_INT,
        (
            Quote(1, 143, "We define the coordinate system such that the origin is at center "
                  "of the grid and the (u, v) axes are parallel to the camera's x, y axes, "
                  "respectively."),
            Quote(1, 153, "Then, to get the position of a projected point (x, y) in pixel "
                  "coordinates, we need to add a translation component which is the pixel "
                  "position of the principal point:"),
        ),
        r"The projection $(fX/Z, fY/Z)$ is measured from the *principal point*, where the "
        r"optical axis meets the sensor, so that is where the millimetre origin must be for "
        r"$\xi = \operatorname{diag}(m_x, m_y)\,\mathbf{x} + (p_x, p_y)$ to hold. With the "
        r"origin at the grid centre, a point at $\mathbf{x} + \mathbf{d}$ ($\mathbf{d}$ the "
        r"principal point's offset from the centre) would have to be shifted by the grid "
        r"centre's pixel position $\mathbf{g}$, and then $\mathbf{p} = \mathbf{g} + "
        r"\operatorname{diag}(m_x, m_y)\,\mathbf{d}$. The two origins agree only when the "
        r"principal point is the grid centre, which the note itself says need not be so.",
        right=Identity(
            "erratum_grid_origin_right",
            M * (xv + d_) + g,
            pixel.subs({p_x: g[0] + m_x * d_[0], p_y: g[1] + m_y * d_[1]}),
            f"{N1_INT}: grid-centre coordinates need the grid centre's pixel position",
        ),
        wrong=Identity(
            "erratum_grid_origin_as_printed",
            M * (xv + d_) + p,
            pixel,
            f"{N1_INT}: as printed: grid-centre millimetres plus the principal point's pixels",
        ),
    )


def _n1_equiv_symbol() -> Erratum:
    return Erratum(
        "n1_equiv_symbol",
        f"{N1_HOMOG}; {N1_INF}; {N1_PROJ}; {N1_INT}",
        (
            Quote(1, 31, r"$w(\mathbf{MX}) \equiv \mathbf{M}(w\mathbf{X}),$"),
            Quote(1, 33, r"But multiplying each component of a 4D vector $\mathbf{X}$ by w "
                  "doesn't change how that vector is transformed."),
            Quote(1, 39, r"$(X, Y, Z, \epsilon) \equiv (\frac{X}{\epsilon}, "
                  r"\frac{Y}{\epsilon}, \frac{Z}{\epsilon}, 1).$"),
            Quote(1, 127, r"$(f\frac{X}{Z}, f\frac{Y}{Z}, 1) \equiv (fX, fY, Z)$"),
            Quote(1, 165, r"$\mathbf{K} \equiv \left[ \begin{array}{ccc} fm_x & s & p_x \\ "
                  r"0 & fm_y & p_y \\ 0 & 0 & 1 \end{array} \right]$"),
        ),
        r"Note 1 uses $\equiv$ for three things: an identity of vectors (line 31), "
        r"projective equality (lines 39 and 127) and a definition (line 165). "
        r"$w(\mathbf{MX}) = \mathbf{M}(w\mathbf{X})$ is an ordinary equality (linearity); "
        r"the others are $\sim$ and $:=$. The sentence after it should say: scaling "
        r"$\mathbf{X}$ by $w$ does not change the *point* that $\mathbf{MX}$ represents.",
        right=Identity(
            "erratum_equiv_is_equality",
            w * (general_matrix("m", 4, 4) * vector(X1, X2, X3, X4)),
            general_matrix("m", 4, 4) * (w * vector(X1, X2, X3, X4)),
            f"{N1_HOMOG}: an equality of vectors",
        ),
        kind="remark",
    )


def _n1_reflections() -> Erratum:
    return Erratum(
        "n1_reflections",
        N1_ROT,
        (
            Quote(1, 77, "Rotation matrices [Note: change this in 2010 \u2013 consider "
                  "reflections too!]"),
            Quote(1, 79, "Now we consider a rotation matrix whose rows define the directions "
                  "of the camera's canonical axes in world coordinates. The three rows are "
                  r"$\mathbf{u}, \mathbf{v}, \mathbf{n}$ are orthonormal unit vectors."),
        ),
        r"Orthonormal rows make $R$ orthogonal, $\det R = \pm 1$. It is a rotation only if "
        r"$\det R = \mathbf{n}\cdot(\mathbf{u}\times\mathbf{v}) = +1$, i.e. "
        r"$\mathbf{n} = \mathbf{u} \times \mathbf{v}$ (a right-handed camera frame); "
        r"with $\mathbf{n} = -\mathbf{u}\times\mathbf{v}$ it is a reflection.",
        right=find_identity("n1_det_is_triple_product"),
        wrong=find_identity("n1_reflection_det_as_rotation"),
    )


def _n1_sensor_centre() -> Erratum:
    return Erratum(
        "n1_sensor_centre",
        N1_INT,
        (
            Quote(1, 141, "The sensor is made up of a square grid of sensor elements "
                  "(pixels)."),
            Quote(1, 153, r"It may indeed be at the center of the image, i.e. at position "
                  r"(\*,\*) as mentioned above."),
        ),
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
    )


def _notation_clashes() -> Erratum:
    return Erratum(
        "notation_clashes",
        "Both notes",
        (
            Quote(1, 65, "or perform a shear (not mentioned in class)"),
            Quote(1, 67, r"$\begin{bmatrix} x + sy \\ y \\ 1 \end{bmatrix}$"),
            Quote(1, 79, r"The three rows are $\mathbf{u}, \mathbf{v}, \mathbf{n}$ are "
                  "orthonormal unit vectors."),
            Quote(1, 143, "the (u, v) axes are parallel to the camera's x, y axes"),
            Quote(1, 159, "it is common to add yet one more parameter called the *skew "
                  "parameter s*."),
            Quote(2, 57, r"moves along the line from the origin through $e(\mathbf{x}_1) = "
                  "[a, b]^T$."),
            Quote(2, 75, r"the same 3D point $\mathcal{P}$"),
            Quote(2, 137, r"on the image plane $\mathcal{P}$ ."),
        ),
        r"Note 1 uses $(u, v)$ for sensor axes and $\mathbf{u}, \mathbf{v}$ for rows of "
        r"$R$, and $s$ for both shear and skew; note 2 writes $e(\mathbf{x}_1)$ for the "
        r"point with $c = 1$ although $x_1$ is a coordinate, and calls the image plane "
        r"$\mathcal{P}$, the name of the world point (it is $\mathcal{P}^2$). "
        r"Harmless once noticed; the book uses distinct names. The skew really is a shear "
        r"of the pixel grid, with factor $s/(f m_y)$.",
        right=find_identity("n1_K_skew_is_shear"),
        kind="remark",
    )


def _n2_y_prime_two_meanings() -> Erratum:
    u = vector(*sp.symbols("u_1 u_2"))  # canonical (unitless) coordinates e(Pi X')
    S_p = sp.diag(s1p, s2p)
    c0p = vector(c01p, c02p)
    Ks_p = block(S_p, c0p)
    Kf_p = sp.diag(f2, f2, 1)
    return Erratum(
        "n2_y_prime_two_meanings",
        f"{N2_INTRO}; {N2_PROJ}",
        (
            Quote(2, 15, "The new point is then projected to the image plane to obtain "
                  "camera coordinates\u00b2 $\\mathbf{y}' = [y'_1, y'_2]^T$, and this point "
                  "in turn is converted to image coordinates $\\boldsymbol{\\eta}' = "
                  "[\\eta'_1, \\eta'_2]^T$ through another affine transformation"),
            Quote(2, 17, r"$\boldsymbol{\eta}' = \begin{bmatrix} s'_1 & 0 \\ 0 & s'_2 "
                  r"\end{bmatrix} \mathbf{y}' + \mathbf{c}'_0$"),
            Quote(2, 23, r"$\eta'_1 = s'_1 f' \frac{\mathbf{i}^T(\mathbf{X} - "
                  r"\mathbf{t})}{\mathbf{k}^T(\mathbf{X} - \mathbf{t})} + c'_{01}$"),
            Quote(2, 89, r"$\mathbf{x} \sim \Pi\mathbf{X} \quad \text{and} \quad \mathbf{y}' "
                  r"\sim \Pi\mathbf{X}'$ [...] $\boldsymbol{\xi} \sim K_s K_f \mathbf{x} "
                  r"\quad \text{and} \quad \boldsymbol{\eta}' \sim K'_s K'_f \mathbf{y}'$"),
            Quote(2, 99, r"If image coordinates ξ, η' are in pixels and world and "
                  r"image coordinates $\mathbf{X}, \mathbf{X}'$ , $\mathbf{x}, \mathbf{y}'$ "
                  "are, say, in millimeters, then $s_1, s_2, s'_1, s'_2$ are in pixels per "
                  "millimeter and $f, f'$ are in millimeters."),
        ),
        r"Two different vectors share the name. The key relations' $\mathbf{y}' \sim "
        r"\Pi\mathbf{X}'$ is *canonical* (focal length 1, no unit: a ratio "
        r"$X'_1/X'_3$); the introduction's $\mathbf{y}'$ is $f'$ times its Euclidean "
        r"form, in millimetres. With $\mathbf{u} = e(\Pi\mathbf{X}')$ the canonical point, "
        r"$e(K'_s K'_f\, h(\mathbf{u})) = S'(f'\mathbf{u}) + \mathbf{c}'_0$. The units line "
        r"is right for $\mathbf{X}, \mathbf{X}'$ and for the introduction's $\mathbf{y}'$; "
        r"canonical $\mathbf{x}, \mathbf{y}'$ have no unit.",
        right=Identity(
            "erratum_y_prime_right",
            e(Ks_p * Kf_p * h(u)),
            S_p * (f2 * u) + c0p,
            f"{N2_PROJ}: the introduction's y' is f' times the canonical point",
        ),
        wrong=Identity(
            "erratum_y_prime_as_printed",
            e(Ks_p * Kf_p * h(u)),
            S_p * u + c0p,
            f"{N2_PROJ}: as printed, one y' in both eta' = S' y' + c'_0 and eta' ~ K'_s K'_f y'",
        ),
    )


def _n2_centre_excluded() -> Erratum:
    X4n = sp.Symbol("X_4", nonzero=True)
    centre = vector(0, 0, 0, X4n)
    return Erratum(
        "n2_centre_excluded",
        N2_CANON,
        (
            Quote(2, 121, r"consistently with the fact that all points in $\mathcal{P}^3$ on "
                  r"the line through the origin and the point with Euclidean coordinates "
                  r"$[X_1, X_2, X_3]^T$ project onto the same image point, because the "
                  "origin is the center of projection."),
            Quote(2, 133, r"A point in $\mathcal{P}^3$ with $X_3 = 0$ is a point on the "
                  "(projective) plane through the center of projection and parallel to the "
                  "image plane. Appropriately, it projects to point at infinity"),
            Quote(2, 135, r"$\begin{bmatrix} X_1 \\ X_2 \\ 0 \end{bmatrix}$"),
        ),
        r"Both need the centre of projection excluded. The centre $[0, 0, 0, X_4]^T$ lies on "
        r"every such line and on the plane $X_3 = 0$, and $\Pi$ maps it to the zero vector, "
        r"which is no point of $\mathcal{P}^2$: the centre has no image. Every *other* point "
        r"of the plane $X_3 = 0$ has $(X_1, X_2) \neq (0, 0)$ and does project to the point "
        r"at infinity $[X_1, X_2, 0]^T$.",
        right=Identity(
            "erratum_centre_has_no_image",
            PI * centre,
            ZERO3,
            f"{N2_CANON}: Pi maps the centre (0, 0, 0, X_4) to the zero vector",
        ),
        wrong=Identity(
            "erratum_centre_projects_as_printed",
            PI * centre,
            vector(0, 0, 0),
            f"{N2_CANON}: as printed, the centre (X_3 = 0) would project to [X_1, X_2, 0] "
            "= [0, 0, 0], taken for a point",
            relation="~",
        ),
    )


def _camera_y_axis() -> Erratum:
    R = rotation_from_quaternion(q_a, q_b, q_c, q_d)
    flipped = sp.Matrix.vstack(R.row(0), -R.row(1), R.row(2))
    return Erratum(
        "camera_y_axis",
        f"{N1_ROT}; {N2_PROJ}",
        (
            Quote(1, 79, "The other two rows are the camera's x and y axes which are "
                  'perpendicular to the n vector. These define the "left-right" and '
                  '"up-down" directions of the camera.'),
            Quote(2, 73, "its positive $X_1$ axis pointing to the right\u00b3 along the rows "
                  "of the camera sensor. As a consequence, the positive $X_2$ axis points "
                  "downwards along the columns of the sensor."),
        ),
        r"Not an error, but 'up-down' leaves the sign open, and the sign is forced. With "
        r"$X_1$ and $X_3$ fixed, reversing $X_2$ reverses the handedness of the frame (the "
        r"determinant changes sign), so a right-handed frame with $X_1$ to the right and $X_3$ "
        r"forward has $X_2$ pointing down. The intrinsics force the same: pixel rows are "
        r"counted from the top of the image, and $\eta_2 = f m_y Y/Z + p_y$ grows with $Y$ "
        r"when $f m_y > 0$, so camera $+Y$ must point down.",
        right=Identity(
            "erratum_flipping_y_flips_handedness",
            flipped.det(),
            -1,
            f"{N1_ROT}: a rotation with its second row negated has determinant -1",
            statement=r"\det \begin{bmatrix} \mathbf{u}^T \\ -\mathbf{v}^T \\ "
            r"\mathbf{n}^T \end{bmatrix} = -1",
        ),
        kind="remark",
    )


ERRATA: tuple[Callable[[], Erratum], ...] = (
    _n2_x_sim_h_e_X,
    _n2_shapes,
    _n2_xi_equals_PX,
    _n1_scaling_2d_symbols,
    _direction_sign,
    _n1_extrinsic_order,
    _n1_extrinsic_words,
    _n1_equiv_symbol,
    _n1_reflections,
    _camera_y_axis,
    _n1_sensor_centre,
    _n1_grid_origin,
    _n2_y_prime_two_meanings,
    _n2_centre_excluded,
    _notation_clashes,
)
"""Every erratum, in the order the appendix lists them."""


@cache
def errata() -> tuple[Erratum, ...]:
    """Return the errata of both notes, each with a corrected identity that holds.

    Built once per process (the book asks for them in most chapters).

    Examples
    --------
    >>> all(err.right.holds() for err in errata())
    True

    """
    return tuple(fn() for fn in ERRATA)
