"""Calibration in practice and OpenGL's projection, derived.

For the book's chapters "Calibration in practice" and "Graphics conventions" (Hartley &
Zisserman, Multiple View Geometry, 2nd ed., sections 8.5-8.8 and 7.4; Zhang, "A flexible new
technique for camera calibration", 2000). Every identity is a proof for symbolic values:
calibration matrices are general upper-triangular ones (skew included) unless the identity is
about square pixels, and where a rotation's orthogonality matters it is the quaternion rotation
of :func:`~projective_camera.derivations.core.rotation_from_quaternion` (every rotation).
"""

from __future__ import annotations

import sympy as sp

from .common import I3, C_w, alpha_x, alpha_y, p_x, p_y, q_a, q_b, q_c, q_d, skew
from .core import Identity, general_matrix, rotation_from_quaternion, vector

B_IAC = "Beyond the notes, the image of the absolute conic"
B_ZHANG = "Beyond the notes, Zhang's planar calibration"
B_DIST = "Beyond the notes, radial distortion"
B_GL = "Beyond the notes, OpenGL's projection"


def _calibration() -> sp.Matrix:
    """Return a general upper-triangular K (skew included) with K[2, 2] = 1."""
    return sp.Matrix([[alpha_x, skew, p_x], [0, alpha_y, p_y], [0, 0, 1]])


def _camera():
    """Return K (general upper triangular), R (every rotation) and P = K R [I | -C]."""
    K = _calibration()
    R = rotation_from_quaternion(q_a, q_b, q_c, q_d)
    return K, R, K * R * I3.row_join(-C_w)


def _direction(name: str) -> sp.Matrix:
    return vector(*sp.symbols(f"{name}_1 {name}_2 {name}_3", real=True))


def absolute_conic() -> tuple[Identity, ...]:
    """Return omega* = K K^T for every pose, v_i^T omega v_j = d_i . d_j, square pixels' omega."""
    K, R, P = _camera()
    d1, d2 = _direction("d"), _direction("e")
    M = P[:, :3]                       # P on the plane at infinity: (d, 0) -> M d
    omega = (K * K.T).inv()
    v1, v2 = M * d1, M * d2            # the vanishing points of d1 and d2
    f = sp.Symbol("f", positive=True)
    K_square = sp.Matrix([[f, 0, p_x], [0, f, p_y], [0, 0, 1]])
    omega_square = (K_square * K_square.T).inv() * f**2
    return (
        Identity(
            "b_iac_centre_drops_out",
            P * d1.col_join(sp.zeros(1, 1)),
            K * R * d1,
            f"{B_IAC}: a point at infinity (d, 0) is imaged by K R d, whatever the centre C",
            assumptions="P = K R [I | -C], any C",
            statement=r"P \begin{bmatrix}\mathbf{d}\\ 0\end{bmatrix} = K R\,\mathbf{d}",
        ),
        Identity(
            "b_iac_dual_invariant",
            M * M.T,
            K * K.T,
            f"{B_IAC}: (K R)(K R)^T = K K^T for every rotation, so the dual image of the "
            "absolute conic omega* = K K^T, and omega = (K K^T)^-1, depend on K alone",
            assumptions="R a rotation (any quaternion), K upper triangular",
            statement=r"(KR)(KR)^\top = K K^\top = \omega^*",
        ),
        Identity(
            "b_iac_angle",
            v1.T * omega * v2,
            d1.T * d2,
            f"{B_IAC}: the vanishing points v_i = K R d_i of two directions satisfy "
            "v1^T omega v2 = d1 . d2, so orthogonal directions give v1^T omega v2 = 0",
            assumptions="R a rotation (any quaternion), K invertible upper triangular",
            statement=r"\mathbf{v}_1^\top \omega\, \mathbf{v}_2 = \mathbf{d}_1^\top \mathbf{d}_2",
        ),
        Identity(
            "b_iac_square_pixels",
            omega_square,
            sp.Matrix([[1, 0, -p_x], [0, 1, -p_y], [-p_x, -p_y, f**2 + p_x**2 + p_y**2]]),
            f"{B_IAC}: with square pixels and zero skew, f^2 omega has the form "
            "[[w1, 0, w2], [0, w1, w3], [w2, w3, w4]]: four unknowns up to scale, so three "
            "orthogonality constraints fix it, p = -(w2, w3) / w1 and f^2 = w4 / w1 - |p|^2",
            assumptions="K = [[f, 0, p_x], [0, f, p_y], [0, 0, 1]], f > 0",
            statement=r"f^2\,\omega = \begin{bmatrix}1 & 0 & -p_x\\ 0 & 1 & -p_y\\ -p_x & -p_y "
                      r"& f^2 + p_x^2 + p_y^2\end{bmatrix}",
        ),
    )


def zhang_constraints() -> tuple[Identity, ...]:
    """Return the plane Z = 0 imaged by K [r1 r2 t] and the two constraints per view on B."""
    K, R, _ = _camera()
    t = vector(*sp.symbols("t_1 t_2 t_3", real=True))
    X, Y = sp.symbols("X Y", real=True)
    R_any = general_matrix("r", 3, 3)
    H = K * R.col(0).row_join(R.col(1)).row_join(t)
    h1, h2 = H.col(0), H.col(1)
    B = K.inv().T * K.inv()
    b = sp.symbols("B_11 B_12 B_22 B_13 B_23 B_33")
    B_sym = sp.Matrix([[b[0], b[1], b[3]], [b[1], b[2], b[4]], [b[3], b[4], b[5]]])
    G = general_matrix("h", 3, 3)
    g1, g2 = G.col(0), G.col(1)
    v12 = vector(g1[0] * g2[0], g1[0] * g2[1] + g1[1] * g2[0], g1[1] * g2[1],
                 g1[2] * g2[0] + g1[0] * g2[2], g1[2] * g2[1] + g1[1] * g2[2], g1[2] * g2[2])
    return (
        Identity(
            "b_zhang_plane_homography",
            K * R_any.row_join(t) * vector(X, Y, 0, 1),
            K * R_any.col(0).row_join(R_any.col(1)).row_join(t) * vector(X, Y, 1),
            f"{B_ZHANG}: on the plane Z = 0 the third column of R meets a zero, so the camera "
            "K [R | t] acts on (X, Y, 1) as the homography H = K [r1 r2 t]",
            assumptions="R any 3x3",
            statement=r"K[R \mid \mathbf{t}]\,(X, Y, 0, 1)^\top = K[\mathbf{r}_1\ \mathbf{r}_2\ "
                      r"\mathbf{t}]\,(X, Y, 1)^\top",
        ),
        Identity(
            "b_zhang_orthogonal_columns",
            h1.T * B * h2,
            sp.zeros(1, 1),
            f"{B_ZHANG}: with B = K^-T K^-1, h1^T B h2 = r1 . r2 = 0",
            assumptions="H = K [r1 r2 t], R a rotation (any quaternion)",
            statement=r"\mathbf{h}_1^\top B\, \mathbf{h}_2 = 0",
        ),
        Identity(
            "b_zhang_equal_norms",
            h1.T * B * h1 - h2.T * B * h2,
            sp.zeros(1, 1),
            f"{B_ZHANG}: h1^T B h1 = |r1|^2 = 1 = |r2|^2 = h2^T B h2",
            assumptions="H = K [r1 r2 t], R a rotation (any quaternion)",
            statement=r"\mathbf{h}_1^\top B\, \mathbf{h}_1 = \mathbf{h}_2^\top B\, \mathbf{h}_2",
        ),
        Identity(
            "b_zhang_linear_in_B",
            g1.T * B_sym * g2,
            v12.T * vector(*b),
            f"{B_ZHANG}: h_i^T B h_j is linear in B's six distinct entries: v_ij . b with "
            "b = (B11, B12, B22, B13, B23, B33), so each view gives two rows, v_12 and "
            "v_11 - v_22, of a homogeneous system V b = 0",
            assumptions="B symmetric, H any 3x3",
            statement=r"\mathbf{h}_1^\top B\, \mathbf{h}_2 = \mathbf{v}_{12}^\top \mathbf{b}",
        ),
    )


def radial_distortion() -> tuple[Identity, ...]:
    """Return the distorted pixel's offset (xi - p)(k1 r^2 + k2 r^4), linear in (k1, k2)."""
    K = _calibration()
    x, y, k1, k2 = sp.symbols("x y k_1 k_2", real=True)
    r2 = x**2 + y**2
    ideal = K * vector(x, y, 1)
    distorted = K * vector(x * (1 + k1 * r2 + k2 * r2**2), y * (1 + k1 * r2 + k2 * r2**2), 1)
    offset = (ideal[:2, 0] - vector(p_x, p_y))
    return (
        Identity(
            "b_distortion_linear",
            (distorted - ideal)[:2, 0],
            offset.row_join(offset) * sp.diag(r2, r2**2) * vector(k1, k2),
            f"{B_DIST}: the distorted pixel minus the ideal one is (xi - p) (k1 r^2 + k2 r^4), "
            "r^2 = x^2 + y^2 of the canonical coordinates: with K and the poses known, two "
            "linear equations per point in (k1, k2)",
            assumptions="K any upper triangular (skew included)",
            statement=r"\boldsymbol{\xi}_d - \boldsymbol{\xi} = (\boldsymbol{\xi} - \mathbf{p})"
                      r"\,(k_1 r^2 + k_2 r^4)",
        ),
    )


def opengl_depth() -> tuple[Identity, ...]:
    """Return OpenGL's depth in NDC: near -> -1, far -> +1, an affine function of 1 / z."""
    n, f, z = sp.symbols("n f z", positive=True)
    depth_row = vector(0, 0, -(f + n) / (f - n), -2 * f * n / (f - n)).T
    eye = vector(sp.Symbol("x_e"), sp.Symbol("y_e"), -z, 1)  # depth z in front: z_gl = -z
    z_ndc = (depth_row * eye)[0] / z                          # clip w = -z_gl = z
    return (
        Identity(
            "b_opengl_ndc_depth",
            z_ndc,
            (f + n) / (f - n) - 2 * f * n / ((f - n) * z),
            f"{B_GL}: z_ndc = (f + n) / (f - n) - 2 f n / ((f - n) z), affine in 1 / z, not z",
            assumptions="0 < n < f, z > 0 the metric depth",
            statement=r"z_{\mathrm{ndc}} = \frac{f + n}{f - n} - \frac{2 f n}{(f - n)\, z}",
        ),
        Identity(
            "b_opengl_near_far",
            vector(z_ndc.subs(z, n), z_ndc.subs(z, f)),
            vector(-1, 1),
            f"{B_GL}: the near plane z = n maps to -1 and the far plane z = f to +1",
            assumptions="0 < n < f",
            statement=r"z_{\mathrm{ndc}}(n) = -1, \quad z_{\mathrm{ndc}}(f) = 1",
        ),
        Identity(
            "b_opengl_depth_slope",
            sp.cancel(sp.diff(z_ndc, z)),
            2 * f * n / ((f - n) * z**2),
            f"{B_GL}: d z_ndc / dz = 2 f n / ((f - n) z^2): the resolution of the depth "
            "buffer falls with the square of the distance",
            assumptions="0 < n < f, z > 0",
            statement=r"\frac{d z_{\mathrm{ndc}}}{dz} = \frac{2 f n}{(f - n)\, z^2}",
        ),
    )


CALIBRATION_PRACTICE = (absolute_conic, zhang_constraints, radial_distortion, opengl_depth)
"""The derivations of the chapters "Calibration in practice" and "Graphics conventions"."""
