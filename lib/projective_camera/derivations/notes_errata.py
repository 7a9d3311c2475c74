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
    N2_PROJ,
    PI,
    X1,
    X2,
    X3,
    X4,
    C_w,
    X,
    Y,
    Z,
    block,
    embed,
    eps,
    f,
    sigma_X,
    sigma_x,
    sigma_Y,
    sigma_y,
    w,
    x,
    y,
)
from .core import Erratum, Identity, e, general_matrix, h, vector
from .registry import find_identity


def _n2_x_sim_h_e_X() -> Erratum:
    X4n = sp.Symbol("X_4", nonzero=True)
    Xf = vector(X1, X2, X3, X4n)
    return Erratum(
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
    )


def _n2_shapes() -> Erratum:
    s1, s2, c01, c02 = sp.symbols("s_1 s_2 c_{01} c_{02}")
    K = block(sp.diag(s1, s2), vector(c01, c02)) * sp.diag(f, f, 1)
    return Erratum(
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
        wrong=Identity(
            "erratum_direction_as_vector",
            vector(a, b, 0),
            vector(-a, -b, 0),
            f"{N2_HOMOG}: the vector reading: (a, b, 0) and (-a, -b, 0) differ",
        ),
    )


def _n1_extrinsic_order() -> Erratum:
    A = general_matrix("r", 3, 3)
    C = C_w
    return Erratum(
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
            block(A, -A * C),
            embed(A) * block(I3, -C),
            f"{N1_EXT}: rotation after translation",
        ),
        wrong=Identity(
            "erratum_extrinsic_order_wrong",
            block(A, -A * C),
            block(I3, -C) * embed(A),
            f"{N1_EXT}: translation after rotation (the other order)",
        ),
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
        wrong=Identity(
            "erratum_epsilon_point_not_equal",
            vector(X, Y, Z, eps),
            h(vector(X, Y, Z) / eps),
            f"{N1_INF}: (X, Y, Z, eps) and (X/eps, ..., 1) are not equal as vectors",
        ),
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
    )


ERRATA: tuple[Callable[[], Erratum], ...] = (
    _n2_x_sim_h_e_X,
    _n2_shapes,
    _n2_xi_equals_PX,
    _n1_scaling_2d_symbols,
    _direction_sign,
    _n1_extrinsic_order,
    _n1_equiv_symbol,
    _n1_reflections,
    _n1_sensor_centre,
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
