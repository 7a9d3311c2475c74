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
from .core import Erratum, Identity, e, general_matrix, h, rotation_from_quaternion, vector
from .registry import find_identity


def _n2_x_sim_h_e_X() -> Erratum:
    X4n = sp.Symbol("X_4", nonzero=True)
    Xf = vector(X1, X2, X3, X4n)
    return Erratum(
        "n2_x_sim_h_e_X",
        N2_CANON,
        r"'the equation $\mathbf{x} \sim \Pi\mathbf{X}$ can also be written as follows for "
        r"Euclidean points: $\mathbf{x} \sim h(e(\mathbf{X}))$ (check this!)'",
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
        lines="note 2, lines 141-145",
    )


def _n2_shapes() -> Erratum:
    s1, s2, c01, c02 = sp.symbols("s_1 s_2 c_{01} c_{02}")
    K = block(sp.diag(s1, s2), vector(c01, c02)) * sp.diag(f, f, 1)
    return Erratum(
        "n2_shapes",
        N2_PROJ,
        r"'The matrices $P, P', \Pi, K, K'$ are all $3 \times 4$.'",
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
        lines="note 2, line 113",
    )


def _n2_xi_equals_PX() -> Erratum:
    s1, s2, c01, c02 = sp.symbols("s_1 s_2 c_{01} c_{02}")
    K = block(sp.diag(s1, s2), vector(c01, c02)) * sp.diag(f, f, 1)
    X3n = sp.Symbol("X_3", nonzero=True)
    xi = e(K * PI * h(vector(X1, X2, X3n)))
    return Erratum(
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
        lines="note 2, line 111",
    )


def _n1_scaling_2d_symbols() -> Erratum:
    p = vector(x, y)
    return Erratum(
        "n1_scaling_2d_symbols",
        N1_2D,
        r"The 2D scaling writes $\sigma_x x, \sigma_y y$ in the vector but "
        r"$\sigma_X, \sigma_Y$ in the matrix.",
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
        lines="note 1, line 63",
    )


def _direction_sign() -> Erratum:
    a, b = sp.symbols("a b")
    return Erratum(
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
        # No `wrong`: neither note writes an identity that could be checked false; the
        # slip is in the words 'direction' and 'half-line'.
        lines="note 1, line 41; note 2, lines 57-59",
    )


def _n1_extrinsic_order() -> Erratum:
    A = general_matrix("r", 3, 3)
    C = C_w
    return Erratum(
        "n1_extrinsic_order",
        N1_EXT,
        r"'so the transformation from world to camera coordinates is the product of a "
        r"$4\times4$ translation matrix and a $4\times4$ rotation matrix', followed by "
        r"$[R\ {-RC};\ 0\ 1] = [R\ 0;\ 0\ 1]\,[I\ {-C};\ 0\ 1]$",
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
        lines="note 1, lines 107-109",
    )


def _n1_extrinsic_words() -> Erratum:
    R = rotation_from_quaternion(q_a, q_b, q_c, q_d)
    t = -R * C_w
    return Erratum(
        "n1_extrinsic_words",
        N1_EXT,
        r"'The rotation matrix $\mathbf{R}$ and the translation vector $\mathbf{C}$ define "
        r"the camera's extrinsic coordinates, namely its orientation and position'",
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
        lines="note 1, line 113",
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
        r"'We define the coordinate system such that the origin is at center of the grid', "
        r"then, to get pixels, 'add a translation component which is the pixel position of "
        r"the principal point'",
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
        lines="note 1, lines 143 and 153",
    )


def _n1_equiv_symbol() -> Erratum:
    return Erratum(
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
        kind="remark",
        lines="note 1, lines 31, 39, 127 and 165",
    )


def _n1_reflections() -> Erratum:
    return Erratum(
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
        lines="note 1, lines 77-81",
    )


def _n1_sensor_centre() -> Erratum:
    return Erratum(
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
        lines="note 1, lines 141 and 153",
    )


def _notation_clashes() -> Erratum:
    return Erratum(
        "notation_clashes",
        "Both notes",
        r"Note 1 uses $(u, v)$ for sensor axes and $\mathbf{u}, \mathbf{v}$ for rows of "
        r"$R$, and $s$ for both shear and skew; note 2 writes $e(\mathbf{x}_1)$ for the "
        r"point with $c = 1$ although $x_1$ is a coordinate, and calls the image plane "
        r"$\mathcal{P}$, the name of the world point (it is $\mathcal{P}^2$).",
        r"Harmless once noticed; the book uses distinct names. The skew really is a shear "
        r"of the pixel grid, with factor $s/(f m_y)$.",
        right=find_identity("n1_K_skew_is_shear"),
        kind="remark",
        lines="note 1, lines 67, 79, 143, 159; note 2, lines 57, 137",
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
        r"In the introduction $\mathbf{y}'$ is the projected point with the focal length in "
        r"it, and $\boldsymbol{\eta}' = S'\mathbf{y}' + \mathbf{c}'_0$; in the key "
        r"relations $\mathbf{y}' \sim \Pi\mathbf{X}'$ and "
        r"$\boldsymbol{\eta}' \sim K'_s K'_f \mathbf{y}'$; and 'world and image "
        r"coordinates $\mathbf{X}, \mathbf{X}', \mathbf{x}, \mathbf{y}'$ are, say, in "
        r"millimeters'.",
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
        lines="note 2, lines 15-17, 89 and 99",
    )


def _n2_centre_excluded() -> Erratum:
    X4n = sp.Symbol("X_4", nonzero=True)
    centre = vector(0, 0, 0, X4n)
    return Erratum(
        "n2_centre_excluded",
        N2_CANON,
        r"'all points in $\mathcal{P}^3$ on the line through the origin and the point with "
        r"Euclidean coordinates $[X_1, X_2, X_3]^T$ project onto the same image point'; "
        r"'A point in $\mathcal{P}^3$ with $X_3 = 0$ [...] projects to point at infinity "
        r"$[X_1, X_2, 0]^T$'",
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
        lines="note 2, lines 121 and 133",
    )


def _camera_y_axis() -> Erratum:
    R = rotation_from_quaternion(q_a, q_b, q_c, q_d)
    flipped = sp.Matrix.vstack(R.row(0), -R.row(1), R.row(2))
    return Erratum(
        "camera_y_axis",
        f"{N1_ROT}; {N2_PROJ}",
        r"Note 1: the rows $\mathbf{u}, \mathbf{v}$ of $R$ 'define the \"left-right\" and "
        r"\"up-down\" directions of the camera'; note 2: 'As a consequence, the positive "
        r"$X_2$ axis points downwards along the columns of the sensor.'",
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
        lines="note 1, line 79; note 2, line 73",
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
