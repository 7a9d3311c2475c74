"""The 2D transformation hierarchy and the homographies between views, derived.

For the book's chapters "The 2D transformation hierarchy" and "Homographies between views"
(Hartley & Zisserman, Multiple View Geometry, 2nd ed., sections 2.3-2.4, 8.1, 13.1 and 4.1).
Every identity is a proof for symbolic values: H is a general invertible 3x3 matrix, a conic
a general symmetric one, a camera a general 3x4 matrix, the calibration matrices general
upper-triangular ones; where the proof needs no rotation, R is any 3x3 matrix, which proves
more. The relative pose is the library's, ``X_c2 = R X_c1 + t``.
"""

from __future__ import annotations

import sympy as sp

from .core import Identity, general_matrix, vector

B_HIER = "Beyond the notes, the 2D transformation hierarchy"
B_HOM = "Beyond the notes, homographies between views"


def _rotation_2d(theta) -> sp.Matrix:
    return sp.Matrix([[sp.cos(theta), -sp.sin(theta)], [sp.sin(theta), sp.cos(theta)]])


def _calibration(suffix: str) -> sp.Matrix:
    ax, ay = sp.symbols(f"alpha_x{suffix} alpha_y{suffix}", nonzero=True)
    s, px, py = sp.symbols(f"s{suffix} p_x{suffix} p_y{suffix}")
    return sp.Matrix([[ax, s, px], [0, ay, py], [0, 0, 1]])


def _cross_ratio(a, b, c, d):
    # the cross-ratio of four points of a line, given by their coordinates along it
    return (c - a) * (d - b) / ((c - b) * (d - a))


def invariants() -> tuple[Identity, ...]:
    """Return what each class keeps: length, angle, ratio of areas, parallelism, cross-ratio."""
    theta = sp.Symbol("theta", real=True)
    scale = sp.Symbol("s", positive=True)
    u = vector(*sp.symbols("u_1 u_2", real=True))
    v = vector(*sp.symbols("v_1 v_2", real=True))
    R = _rotation_2d(theta)
    A = general_matrix("a", 2, 2)
    affine = A.row_join(vector(*sp.symbols("t_x t_y"))).col_join(sp.Matrix([[0, 0, 1]]))
    direction = vector(*sp.symbols("d_1 d_2"), 0)
    points = sp.symbols("a b c d", real=True)
    p, q, r, w = sp.symbols("p q r w")  # the 1D homography x -> (p x + q) / (r x + w)

    def moved(x):
        return (p * x + q) / (r * x + w)

    return (
        Identity(
            "b_isometry_keeps_length",
            ((R * u).T * (R * u))[0],
            (u.T * u)[0],
            f"{B_HIER}: a rotation keeps the squared length of every difference vector u "
            "(a translation does not change differences), so an isometry keeps lengths",
            assumptions="theta real",
            statement=r"\|R(\theta)\,\mathbf{u}\|^2 = \|\mathbf{u}\|^2",
        ),
        Identity(
            "b_similarity_scales_dot_products",
            ((scale * R * u).T * (scale * R * v))[0],
            scale**2 * (u.T * v)[0],
            f"{B_HIER}: a similarity s R multiplies every dot product by s^2, so the cosine "
            "u.v / (|u| |v|) of every angle, and every ratio of lengths, is unchanged",
            assumptions="s > 0, theta real",
            statement=r"(sR\mathbf{u})^\top (sR\mathbf{v}) = s^2\,\mathbf{u}^\top\mathbf{v}",
        ),
        Identity(
            "b_affine_scales_areas",
            (A * u).row_join(A * v).det(),
            A.det() * u.row_join(v).det(),
            f"{B_HIER}: an affine map multiplies the signed area det[u v] of every "
            "parallelogram by det A, so ratios of areas are unchanged",
            assumptions="A any 2x2 matrix",
            statement=r"\det[A\mathbf{u}\ \ A\mathbf{v}] = \det A\,\det[\mathbf{u}\ \ \mathbf{v}]",
        ),
        Identity(
            "b_affine_keeps_infinity",
            affine * direction,
            (A * direction[:2, :]).col_join(sp.Matrix([0])),
            f"{B_HIER}: an affine map sends a point at infinity (d, 0) to a point at infinity "
            "(A d, 0): parallel lines, which meet there, stay parallel",
            assumptions="A any 2x2 matrix, t any vector",
            statement=r"\begin{bmatrix} A & \mathbf{t} \\ \mathbf{0}^\top & 1 \end{bmatrix}"
                      r"\begin{bmatrix} \mathbf{d} \\ 0 \end{bmatrix} = "
                      r"\begin{bmatrix} A\mathbf{d} \\ 0 \end{bmatrix}",
        ),
        Identity(
            "b_cross_ratio_invariant",
            sp.cancel(_cross_ratio(*(moved(x) for x in points))),
            _cross_ratio(*points),
            f"{B_HIER}: a projective map of a line, x -> (p x + q) / (r x + w), keeps the "
            "cross-ratio (a, b; c, d) = (c - a)(d - b) / ((c - b)(d - a)) of any four points",
            assumptions="p w - q r != 0; a, b, c, d distinct, none sent to infinity",
            statement=r"\big(x(a), x(b); x(c), x(d)\big) = (a, b; c, d) = "
                      r"\frac{(c - a)(d - b)}{(c - b)(d - a)}",
        ),
    )


def lines_and_conics() -> tuple[Identity, ...]:
    """Return the moved line H^-T l, the moved conic H^-T C H^-1 and the plane P^T l.

    ``H^-1 = adj(H) / det(H)``; the identities are written with the adjugate and the
    determinant cleared, so that both sides are polynomials (and the proofs take a second,
    not a minute): a homogeneous line or conic is the same after multiplication by
    ``det(H)`` or ``det(H)^2``.
    """
    H = general_matrix("h", 3, 3)
    adjugate, det = H.adjugate(), H.det()
    x = vector(*sp.symbols("x_1 x_2 x_3"))
    line = vector(*sp.symbols("l_1 l_2 l_3"))
    c11, c12, c13, c22, c23, c33 = sp.symbols("c_11 c_12 c_13 c_22 c_23 c_33")
    C = sp.Matrix([[c11, c12, c13], [c12, c22, c23], [c13, c23, c33]])
    P = general_matrix("p", 3, 4)
    X = vector(*sp.symbols("X_1 X_2 X_3 X_4"))
    return (
        Identity(
            "b_adjugate_inverse",
            adjugate * H,
            det * sp.eye(3),
            f"{B_HIER}: adj(H) H = det(H) I, so H^-1 = adj(H) / det(H) and H^-T ~ adj(H)^T",
            assumptions="H any 3x3 matrix",
            statement=r"\operatorname{adj}(H)\,H = \det(H)\,I",
        ),
        Identity(
            "b_line_under_homography",
            (adjugate.T * line).T * (H * x),
            det * line.T * x,
            f"{B_HIER}: when points move by x' = H x, lines move by l' = H^-T l "
            "(~ adj(H)^T l): then l'^T x' is l^T x times det H, so a point lies on the moved "
            "line exactly when it lay on the line",
            assumptions="H any invertible 3x3 matrix",
            statement=r"(\det H\, H^{-\top}\mathbf{l})^\top (H\mathbf{x}) = "
                      r"\det H\,\mathbf{l}^\top\mathbf{x}",
        ),
        Identity(
            "b_conic_under_homography",
            (H * x).T * (adjugate.T * C * adjugate) * (H * x),
            det**2 * x.T * C * x,
            f"{B_HIER}: a conic x^T C x = 0 moves to C' = H^-T C H^-1 (~ adj(H)^T C adj(H), "
            "symmetric again): x'^T C' x' is x^T C x times det(H)^2 for x' = H x",
            assumptions="H invertible, C symmetric",
            statement=r"(H\mathbf{x})^\top \big(\det(H)^2 H^{-\top} C H^{-1}\big) "
                      r"(H\mathbf{x}) = \det(H)^2\,\mathbf{x}^\top C\,\mathbf{x}",
        ),
        Identity(
            "b_back_projected_plane",
            (P.T * line).T * X,
            line.T * (P * X),
            f"{B_HIER}: a world point X is on the plane P^T l exactly when its image P X is "
            "on the image line l: P^T l is the plane through the camera centre that projects "
            "to l",
            assumptions="P any 3x4 matrix",
            statement=r"(P^\top\mathbf{l})^\top\mathbf{X} = \mathbf{l}^\top (P\mathbf{X})",
        ),
    )


def view_homographies() -> tuple[Identity, ...]:
    """Return K2 R K1^-1 at any depth, K2 (R - t n^T / d) K1^-1 on the plane, the DLT rows."""
    K1, K2 = _calibration(""), _calibration("'")
    R = general_matrix("r", 3, 3)
    t = vector(*sp.symbols("t_1 t_2 t_3", real=True))
    xi = vector(*sp.symbols("xi_1 xi_2 xi_3"))
    depth = sp.Symbol("mu", nonzero=True)
    n1, n2 = sp.symbols("n_1 n_2")
    n3 = sp.Symbol("n_3", nonzero=True)
    d = sp.Symbol("d", nonzero=True)
    X1, X2 = sp.symbols("X_1 X_2")
    # a point of the plane n^T X + d = 0 (camera 1's frame), parametrised by X_1, X_2
    on_plane = vector(X1, X2, -(d + n1 * X1 + n2 * X2) / n3)
    n = vector(n1, n2, n3)
    H_plane = K2 * (R - t * n.T / d) * K1.inv()
    H = general_matrix("h", 3, 3)
    h1 = vector(*sp.symbols("u v w"))
    h2 = vector(*sp.symbols("u' v' w'"))
    zero = sp.zeros(1, 3)
    rows = sp.Matrix.vstack(
        zero.row_join(-h2[2] * h1.T).row_join(h2[1] * h1.T),
        (h2[2] * h1.T).row_join(zero).row_join(-h2[0] * h1.T),
    )
    return (
        Identity(
            "b_rotation_homography_any_depth",
            K2 * R * (depth * K1.inv() * xi),
            K2 * R * K1.inv() * xi,
            f"{B_HOM}: a second camera with the same centre, X_c2 = R X_c1, sees the point "
            "at any depth mu along the ray K1^-1 xi of a pixel at H xi, H = K2 R K1^-1: the "
            "depth is only the homogeneous scale",
            relation="~",
            assumptions="t = 0 (one centre), mu != 0, R any 3x3",
            statement=r"K_2 R\,(\mu K_1^{-1}\boldsymbol{\xi}) \sim K_2 R K_1^{-1}\boldsymbol{\xi}",
        ),
        Identity(
            "b_plane_induced_homography",
            (H_plane * (K1 * on_plane)).applyfunc(sp.cancel),
            (K2 * (R * on_plane + t)).applyfunc(sp.cancel),
            f"{B_HOM}: for a point of the plane n^T X_c1 + d = 0, -n^T X_c1 / d = 1, so "
            "R X_c1 + t = (R - t n^T / d) X_c1 and its two pixels are related by "
            "H = K2 (R - t n^T / d) K1^-1, whatever the point",
            assumptions="X on n^T X + d = 0; d != 0, n_3 != 0; R any 3x3",
            statement=r"K_2\big(R - \mathbf{t}\mathbf{n}^\top/d\big)K_1^{-1}\,(K_1\mathbf{X}) = "
                      r"K_2 (R\mathbf{X} + \mathbf{t})",
        ),
        Identity(
            "b_homography_dlt_rows",
            rows * H.reshape(9, 1),
            h2.cross(H * h1)[:2, :],
            f"{B_HOM}: the first two components of h(xi2) x H h(xi1) = 0 are linear in the "
            "nine entries of H, the DLT's rows [0, -w' h1^T, v' h1^T] and "
            "[w' h1^T, 0, -u' h1^T] (the third is a combination of them)",
            assumptions="h1 = (u, v, w), h2 = (u', v', w'); H any 3x3",
            statement=r"\begin{bmatrix} \mathbf{0}^\top & -w'\mathbf{h}_1^\top & "
                      r"v'\mathbf{h}_1^\top \\ w'\mathbf{h}_1^\top & \mathbf{0}^\top & "
                      r"-u'\mathbf{h}_1^\top \end{bmatrix} \operatorname{vec} H = "
                      r"\big(\mathbf{h}_2 \times H\mathbf{h}_1\big)_{1,2}",
        ),
    )


HIERARCHY = (invariants, lines_and_conics, view_homographies)
"""The derivations of the chapters "The 2D transformation hierarchy" and "Homographies between
views", in their order."""
