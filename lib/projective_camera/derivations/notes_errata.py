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
    focal_projection,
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
    # nonzero alpha, beta. Every such representative is ~ P X; the note's = picks one.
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
        r"Not an error: homogeneous coordinates are defined only up to a nonzero factor, and "
        r"$\boldsymbol{\xi} = P\mathbf{X}$ chooses one representative of the image point. "
        r"With the note's own definitions a representative is $\boldsymbol{\xi} = "
        r"\alpha\beta\, P\mathbf{X}$ for some $\alpha, \beta \neq 0$, so the statement "
        r"about the *point* is $\boldsymbol{\xi} \sim P\mathbf{X}$ (and $\boldsymbol{\eta}' "
        r"\sim P'\mathbf{X}$), which is how this book writes it; the $=$ is right for the "
        r"representative it defines.",
        right=Identity(
            "erratum_xi_sim_PX",
            xi,
            P * Xg,
            f"{N2_PROJ}: xi ~ P X for every representative xi of the image point",
            relation="~",
            assumptions="alpha != 0, beta != 0 (xi ~ K_s K_f x and x ~ Pi X, as the note "
            "defines them)",
        ),
        kind="remark",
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
        N2_HOMOG,
        (
            Quote(2, 57, "If c tends to zero, the point moves further and further from the "
                  "origin and in either direction, depending on the sign of c ."),
            Quote(2, 59, r"A projective point at infinity, $[a, b, 0]^T$ with $(a, b) \neq "
                  r"(0, 0)$, can be usefully used to represent the *direction* of the "
                  r"half-line through the origin and Euclidean point $[a, b]^T$."),
        ),
        r"Projective equality allows negative $\alpha$, so $(a, b, 0) \sim (-a, -b, 0)$: a "
        r"point at infinity is an unoriented direction, shared by both half-lines of a line "
        r"through the origin, as line 57 itself says ($c \to 0$ from either sign reaches "
        r"it). It cannot tell the half-line through $[a, b]^T$ from the opposite one; keeping "
        r"the sign requires restricting to $\alpha > 0$ (oriented projective geometry). "
        r"Note 1's 'a point in direction (X, Y, Z)' (line 41) is fair: it warns (line 49) "
        r"that a point at infinity is not a vector.",
        right=Identity(
            "erratum_direction_unsigned",
            vector(a, b, 0),
            vector(-a, -b, 0),
            f"{N2_HOMOG}: corrected: (a, b, 0) ~ (-a, -b, 0)",
            relation="~",
        ),
        # No `wrong`: the note writes no identity that could be checked false; the
        # slip is in the word 'half-line'.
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
        r"Not an error: the sentence names the two factors, and the display fixes their "
        r"order, rotation times translation, so that the translation by $-\mathbf{C}$ acts "
        r"first. The order matters, which the sentence leaves to the display: the other "
        r"product is $[R\ {-\mathbf{C}};\ \mathbf{0}^T\ 1]$, a different matrix.",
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
        r"Right under the note's convention: $\mathbf{C}$ is the camera's position, and "
        r"it is the translation of the factor $[I\ {-\mathbf{C}};\ \mathbf{0}^T\ 1]$ "
        r"(by $-\mathbf{C}$). A reader who knows $[R\ \mathbf{t};\ \mathbf{0}^T\ 1]$ "
        r"(OpenCV's `tvec`) should not take 'the translation vector' for that $\mathbf{t}$: "
        r"it is $\mathbf{t} = -R\mathbf{C}$, and the centre is recovered as $\mathbf{C} = "
        r"-R^T\mathbf{t}$. And 'extrinsic coordinates' means the extrinsic *parameters*.",
        right=Identity(
            "erratum_centre_from_translation",
            -R.T * t,
            C_w,
            f"{N1_EXT}: with t = -R C, the centre is C = -R^T t (R any rotation)",
            statement=r"\mathbf{t} = -R\mathbf{C} \implies -R^T\mathbf{t} = \mathbf{C}",
        ),
        kind="remark",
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
    column = sp.Symbol("i", integer=True, nonnegative=True)
    width = sp.Symbol("W", integer=True, positive=True)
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
        r"sensor counted from 0 with pixel centres at the integers (OpenCV's convention), "
        r"i.e. $((W-1)/2, (H-1)/2)$: the mean of the pixel centres $0, \dots, W - 1$. "
        r"(Counting pixel *corners* from 0, pixel $i$ covering $[i, i + 1)$, the same "
        r"point is $(W/2, H/2)$.) The 'square grid' is a regular "
        r"grid, not a square sensor, and its cells need not be square ($m_x \ne m_y$ "
        r"in general).",
        right=Identity(
            "erratum_sensor_centre",
            sp.summation(column, (column, 0, width - 1)) / width,
            (width - 1) / 2,
            f"{N1_INT}: the centre of a grid of W pixels whose centres are 0, ..., W - 1 is "
            "the mean of those centres, (W - 1) / 2 (W = 2048: 1023.5)",
            assumptions="pixel centres at the integers 0, ..., W - 1, W >= 1",
            statement=r"\frac{1}{W}\sum_{i=0}^{W-1} i = \frac{W - 1}{2}",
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


def _n1_line_without_origin() -> Erratum:
    X, Y, Z = sp.symbols("X Y Z")
    point = vector(X, Y, Z, 1)
    return Erratum(
        "n1_line_without_origin",
        N1_HOMOG,
        (
            Quote(1, 25, r"$\{\ (wX,wY,wZ,w)\ :\ w\neq 0\ \}$"),
            Quote(1, 27, r"is a line in $\Re^4$ that passes through the origin and through "
                  r"the point (X, Y, Z, 1) in $\Re^4$ ."),
        ),
        r"The set leaves out $w = 0$, so it does not pass through the origin: it is the line "
        r"through the origin and $(X, Y, Z, 1)$ *with the origin removed*. Every point of it "
        r"is $\sim (X, Y, Z, 1)$; the origin $(0, 0, 0, 0)$, which would be $w = 0$, is no "
        r"vector of homogeneous coordinates at all (note 2 says so, line 49), and is "
        r"$\sim$ to nothing.",
        right=Identity(
            "erratum_line_points_represent_one_point",
            w * point,
            point,
            f"{N1_HOMOG}: every (wX, wY, wZ, w), w != 0, represents (X, Y, Z)",
            relation="~",
            assumptions="w != 0",
        ),
        wrong=Identity(
            "erratum_origin_on_the_set_as_printed",
            sp.zeros(4, 1),
            point,
            f"{N1_HOMOG}: as printed, the origin would be a point of the set, w (X, Y, Z, 1) "
            "with some w != 0",
            relation="~",
        ),
    )


def _n1_ray_of_the_limit() -> Erratum:
    X, Y, Z = sp.symbols("X Y Z")
    epsilon = sp.Symbol("epsilon", positive=True)
    moving = vector(X, Y, Z, epsilon)
    return Erratum(
        "n1_ray_of_the_limit",
        N1_INF,
        (
            Quote(1, 41, r"If we let $\epsilon \to 0$ , then the corresponding 3D point "
                  r"$(\frac{X}{\epsilon}, \frac{Y}{\epsilon}, \frac{Z}{\epsilon})$ goes to "
                  "infinity, and stays along the line from the origin through the point "
                  "(X, Y, Z, 1)."),
        ),
        r"The moving point is a point of $\Re^3$ and stays on the line (indeed the "
        r"half-line, $\epsilon > 0$) from the origin of $\Re^3$ through the 3D point "
        r"$(X, Y, Z)$. The line of $\Re^4$ through the origin and $(X, Y, Z, 1)$ is another "
        r"thing: it is the homogeneous representation of the *fixed* point $(X, Y, Z)$ "
        r"(line 27), and the moving point's representative $(\frac{X}{\epsilon}, "
        r"\frac{Y}{\epsilon}, \frac{Z}{\epsilon}, 1) \sim (X, Y, Z, \epsilon)$ lies on it "
        r"only for $\epsilon = 1$.",
        right=Identity(
            "erratum_limit_stays_on_the_3d_line",
            e(moving),
            vector(X, Y, Z),
            f"{N1_INF}: (X, Y, Z) / epsilon is on the line of R^3 through 0 and (X, Y, Z)",
            relation="~",
            assumptions="epsilon > 0, (X, Y, Z) != 0",
        ),
        wrong=Identity(
            "erratum_limit_on_the_4d_line_as_printed",
            h(e(moving)),
            vector(X, Y, Z, 1),
            f"{N1_INF}: as printed, (X/eps, Y/eps, Z/eps, 1) on the line of R^4 through the "
            "origin and (X, Y, Z, 1), for every epsilon > 0",
            relation="~",
        ),
    )


def _n1_rank_needs_focal_length() -> Erratum:
    focal = sp.Symbol("f")  # any real number, 0 included: the claim is about which f
    Pf = focal_projection(focal)
    minors = sp.Matrix([Pf[:, [j for j in range(4) if j != k]].det() for k in range(4)])
    return Erratum(
        "n1_rank_needs_focal_length",
        N1_PROJ,
        (Quote(1, 133, "The projection matrix is not invertible. It is of rank 3."),),
        r"Only when $f \neq 0$. The four $3 \times 3$ minors of the matrix are "
        r"$0, 0, 0$ and $f^2$, so its rank is 3 exactly when $f \neq 0$; for $f = 0$ it is "
        r"$[\mathbf{0}\ \mathbf{0}\ \mathbf{e}_3\ \mathbf{0}]$, of rank 1, whose null "
        r"space is three-dimensional (every point goes to $(0, 0, Z)$), and the centre "
        r"$(0, 0, 0, 1)$ is no longer the only point without an image. A camera has "
        r"$f \neq 0$, which the note assumes without saying.",
        right=Identity(
            "erratum_projection_minors",
            minors,
            vector(0, 0, 0, focal**2),
            f"{N1_PROJ}: the 3x3 minors (column k left out) are 0, 0, 0, f^2: rank 3 iff "
            "f != 0",
            statement=r"\det P_{\hat 1} = \det P_{\hat 2} = \det P_{\hat 3} = 0, \quad "
            r"\det P_{\hat 4} = f^2 \implies (\operatorname{rank} P = 3 \iff f \neq 0)",
        ),
        wrong=Identity(
            "erratum_rank_3_for_every_f_as_printed",
            focal_projection(0).rank(),
            3,
            f"{N1_PROJ}: as printed, rank 3 for every f, f = 0 included",
            statement=r"\operatorname{rank} \begin{bmatrix} f & 0 & 0 & 0 \\ 0 & f & 0 & 0 "
            r"\\ 0 & 0 & 1 & 0 \end{bmatrix}_{f = 0} = 3",
        ),
    )


def _n2_canonical_needs_X3() -> Erratum:
    return Erratum(
        "n2_canonical_needs_X3",
        N2_CANON,
        (
            Quote(2, 121, "So all points with *Euclidean* coordinates"),
            Quote(2, 129, "project to image point"),
            Quote(2, 131, r"$e(\mathbf{x}) = \begin{bmatrix} \frac{x_1}{x_3} \\ "
                  r"\frac{x_2}{x_3} \end{bmatrix} = \begin{bmatrix} \frac{X_1}{X_3} \\ "
                  r"\frac{X_2}{X_3} \end{bmatrix}.$"),
        ),
        r"'All points' must be the points with $X_3 \neq 0$: for $X_3 = 0$ the fractions "
        r"are undefined, and $\Pi\mathbf{X} = (X_1, X_2, 0)$ is a point at infinity of the "
        r"image (as the note says itself at line 133), or no point at all for the centre "
        r"(erratum `n2_centre_excluded`). With $X_3 \neq 0$ the formula holds for finite "
        r"points and points at infinity alike.",
        right=find_identity("n2_canonical_finite"),
    )


def _n2_defined_up_to_scale() -> Erratum:
    R = rotation_from_quaternion(q_a, q_b, q_c, q_d)
    t = vector(*sp.symbols("t_1 t_2 t_3"))
    G = block(R, -R * t)
    s1, s2, c01, c02 = sp.symbols("s_1 s_2 c_{01} c_{02}")
    Ks = block(sp.diag(s1, s2), vector(c01, c02))
    lam, kappa = sp.symbols("lambda kappa", nonzero=True)
    G_any, Ks_any = lam * G, kappa * Ks  # any matrices the relations G ~ ..., K_s ~ ... allow
    return Erratum(
        "n2_defined_up_to_scale",
        N2_PROJ,
        (
            Quote(2, 77, r"$\mathbf{X}' \sim G\mathbf{X} \quad \text{where} \quad G \sim "
                  r"\begin{bmatrix} R & -R\mathbf{t} \\ \mathbf{0}^T & 1 \end{bmatrix}$"),
            Quote(2, 79, "be the rigid transformation between the two reference systems."),
            Quote(2, 89, r"$K_s \sim \left[\begin{array}{c|c} S & \mathbf{c}_0 \\ \hline "
                  r"\mathbf{0}_2^T & 1 \end{array} \right]$"),
        ),
        r"With $\sim$, $G$ and $K_s$ are fixed only up to a nonzero factor: $\lambda\,[R\ "
        r"{-R\mathbf{t}};\ \mathbf{0}^T\ 1]$ satisfies the relation for every $\lambda "
        r"\neq 0$, but its upper-left block $\lambda R$ is a rotation only for $\lambda = "
        r"\pm 1$ (and $(\lambda R)^T(\lambda R) = \lambda^2 I$), and the last column of "
        r"$\kappa K_s$ is $\kappa\,(\mathbf{c}_0, 1)$, not the principal point. The "
        r"blocks the note reads off ($R$ a rotation, equation (2); $\mathbf{s}' = "
        r"-R\mathbf{t}$, equation (3); $s_1, s_2, \mathbf{c}_0$ in pixels, line 99) belong "
        r"to the one representative whose last diagonal entry is 1. So $G$ and $K_s$ should "
        r"be defined with $=$, as $K_f$ is (line 89), or read after dividing by that entry.",
        right=Identity(
            "erratum_normalise_by_last_entry",
            sp.diag(G_any / G_any[3, 3], Ks_any / Ks_any[2, 2]),
            sp.diag(G, Ks),
            f"{N2_PROJ}: dividing any representative by its last diagonal entry gives back "
            "G = [R -Rt; 0 1] and K_s = [S c_0; 0 1]",
            assumptions="lambda != 0, kappa != 0",
            statement=r"\frac{\lambda G}{(\lambda G)_{44}} = G, \quad \frac{\kappa K_s}"
            r"{(\kappa K_s)_{33}} = K_s",
        ),
        wrong=Identity(
            "erratum_scaled_block_is_rotation_as_printed",
            # factored, so that the book shows lambda^2 I rather than its quaternion terms
            (G_any[:3, :3].T * G_any[:3, :3]).applyfunc(sp.factor),
            I3,
            f"{N2_PROJ}: as printed, every G ~ [R -Rt; 0 1] has a rotation as its block",
            assumptions="lambda != 0",
            statement=r"(\lambda R)^T (\lambda R) = I",
        ),
    )


ERRATA: tuple[Callable[[], Erratum], ...] = (
    _n2_x_sim_h_e_X,
    _n2_shapes,
    _n2_xi_equals_PX,
    _n2_defined_up_to_scale,
    _n1_scaling_2d_symbols,
    _n1_line_without_origin,
    _n1_ray_of_the_limit,
    _direction_sign,
    _n1_extrinsic_order,
    _n1_extrinsic_words,
    _n1_equiv_symbol,
    _n1_reflections,
    _n1_rank_needs_focal_length,
    _camera_y_axis,
    _n1_sensor_centre,
    _n1_grid_origin,
    _n2_y_prime_two_meanings,
    _n2_centre_excluded,
    _n2_canonical_needs_X3,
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
