"""The same classic mistakes in the sympy parts: a variant of a sympy answer is a function
without parameters that builds the wrong expression (with ``sp`` only), and its solution cell
assigns it to the notebook's variable (see :func:`coursecheck.mistakes.variant_source`)."""

import sympy as sp

from .calibration import cross_product_reversed, p_stacked_by_columns
from .camera import direction_w_one
from .extrinsics import R_instead_of_R_transpose
from .homogeneous import drop_w_without_dividing
from .two_view import homography_K_not_inverted, homography_R_transposed


@drop_w_without_dividing.replaces("e_of_scaled")
def e_of_scaled_without_dividing():
    M = sp.Matrix(3, 3, sp.symbols("m1:4(1:4)"))
    x, y, w = sp.symbols("x y w")
    v = M * sp.Matrix([w * x, w * y, w])
    return sp.Matrix([v[0], v[1]])


@direction_w_one.replaces("limit_image")
def limit_image_direction_w_one():
    M = sp.Matrix(3, 3, sp.symbols("m1:4(1:4)"))
    d1, d2 = sp.symbols("d1 d2")
    image = M * sp.Matrix([d1, d2, 1])
    return sp.Matrix([image[0] / image[2], image[1] / image[2]])


@R_instead_of_R_transpose.replaces("G_inverse")
def G_inverse_without_transpose():
    theta = sp.Symbol("theta", real=True)
    t = sp.Matrix(sp.symbols("t1:4", real=True))
    Rz = sp.Matrix([[sp.cos(theta), -sp.sin(theta), 0], [sp.sin(theta), sp.cos(theta), 0],
                    [0, 0, 1]])
    return sp.Matrix(sp.BlockMatrix([[Rz, t], [sp.zeros(1, 3), sp.ones(1, 1)]]))


# ps6's symbols, written out in each variant: a variant is a whole solution cell, sp only
@homography_K_not_inverted.replaces("H_rotation")
def H_rotation_K_not_inverted():
    f1, g1, u1, v1, f2, g2, u2, v2 = sp.symbols("f1 g1 u1 v1 f2 g2 u2 v2", positive=True)
    k1, k2 = sp.symbols("k1 k2", real=True)
    K1 = sp.Matrix([[f1, k1, u1], [0, g1, v1], [0, 0, 1]])
    K2 = sp.Matrix([[f2, k2, u2], [0, g2, v2], [0, 0, 1]])
    R = sp.Matrix(3, 3, sp.symbols("r1:4(1:4)", real=True))
    return K2 * R * K1


@homography_R_transposed.replaces("H_rotation")
def H_rotation_R_transposed():
    f1, g1, u1, v1, f2, g2, u2, v2 = sp.symbols("f1 g1 u1 v1 f2 g2 u2 v2", positive=True)
    k1, k2 = sp.symbols("k1 k2", real=True)
    K1 = sp.Matrix([[f1, k1, u1], [0, g1, v1], [0, 0, 1]])
    K2 = sp.Matrix([[f2, k2, u2], [0, g2, v2], [0, 0, 1]])
    R = sp.Matrix(3, 3, sp.symbols("r1:4(1:4)", real=True))
    return K2 * R.T * K1.inv()


# ps7's symbols, written out in each variant: x h(X)^T blocks of the cross product's rows
@cross_product_reversed.replaces("A_point")
def A_point_reversed():
    x, y, w = sp.symbols("x y w", real=True)
    Xh = sp.Matrix([sp.symbols("X1:5", real=True)])
    zero = sp.zeros(1, 4)
    return sp.Matrix([[zero, w * Xh, -y * Xh], [-w * Xh, zero, x * Xh]])


@p_stacked_by_columns.replaces("A_point")
def A_point_columns():
    x, y, w = sp.symbols("x y w", real=True)
    X = sp.symbols("X1:5", real=True)
    cross = sp.Matrix([[0, -w, y], [w, 0, -x]])
    # entry 3 k + j of vec P is P[j, k]: its coefficient is cross[:, j] X_k
    return sp.Matrix(2, 12, lambda i, c: cross[i, c % 3] * X[c // 3])
