"""The same classic mistakes in the sympy parts: a variant of a sympy answer is a function
without parameters that builds the wrong expression (with ``sp`` only), and its solution cell
assigns it to the notebook's variable (see :func:`coursecheck.mistakes.variant_source`)."""

import sympy as sp

from .camera import direction_w_one, k_is_e3, no_perspective_divide
from .extrinsics import R_instead_of_R_transpose, wrong_sign_of_C
from .homogeneous import drop_w_without_dividing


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


@no_perspective_divide.replaces("image_point")
def image_point_without_divide():
    f = sp.Symbol("f")
    X = sp.Matrix(sp.symbols("X1:5"))
    return sp.Matrix([f * X[0], f * X[1]])


@wrong_sign_of_C.replaces("eta")
def eta_plus_t():
    f, s1, s2, c1, c2 = sp.symbols("f s1 s2 c1 c2", positive=True)
    t = sp.Matrix(sp.symbols("t1:4", real=True))
    X = sp.Matrix(sp.symbols("X1:4", real=True))
    R = sp.Matrix(3, 3, sp.symbols("r1:4(1:4)", real=True))
    xi = sp.Matrix([[s1 * f, 0, c1], [0, s2 * f, c2], [0, 0, 1]]) * R * (X + t)  # X - t
    return sp.Matrix([xi[0] / xi[2], xi[1] / xi[2]])


@k_is_e3.replaces("eta")
def eta_depth_is_Z():
    f, s1, s2, c1, c2 = sp.symbols("f s1 s2 c1 c2", positive=True)
    t = sp.Matrix(sp.symbols("t1:4", real=True))
    X = sp.Matrix(sp.symbols("X1:4", real=True))
    R = sp.Matrix(3, 3, sp.symbols("r1:4(1:4)", real=True))
    d = X - t
    depth = d[2]  # should be k^T (X - t), (R.row(2) * d)[0]
    eta = sp.Matrix([s1 * f * (R.row(0) * d)[0] / depth + c1,
                     s2 * f * (R.row(1) * d)[0] / depth + c2])
    return eta
