"""Symbols, section labels and block matrices shared by the derivations of both notes.

The symbols are module constants so that an identity of one chapter and the identity
of another that the book sets side by side use the very same sympy symbols.
"""

from __future__ import annotations

import sympy as sp

from .core import rotation_from_quaternion, vector

# Where each identity comes from: the first words of every Identity.note.
N1_HOMOG = "Note 1, Introduction to homogeneous coordinates"
N1_INF = "Note 1, Points at infinity"
N1_2D = "Note 1, Homogeneous coordinates in 2D"
N1_ROT = "Note 1, Rotation matrices"
N1_EXT = "Note 1, Camera extrinsic parameters"
N1_PROJ = "Note 1, Projection matrix (3D to 2D)"
N1_INT = "Note 1, Camera intrinsic parameters"
N2_INTRO = "Note 2, Introduction"
N2_HOMOG = "Note 2, Homogeneous coordinates"
N2_PROJ = "Note 2, Projection equations in homogeneous coordinates"
N2_CANON = "Note 2, The canonical camera"

# Points, translations, scale factors.
X, Y, Z = sp.symbols("X Y Z")
x, y = sp.symbols("x y")
t_x, t_y, t_z = sp.symbols("t_x t_y t_z")
w, eps, f = sp.symbols("w epsilon f", nonzero=True)
sigma_X, sigma_Y, sigma_Z = sp.symbols("sigma_X sigma_Y sigma_Z")
sigma_x, sigma_y = sp.symbols("sigma_x sigma_y")
X1, X2, X3, X4 = sp.symbols("X_1 X_2 X_3 X_4")
X_vec = vector(X1, X2, X3)
theta = sp.Symbol("theta", real=True)
s_shear = sp.Symbol("s")

# A rotation is parametrised by a quaternion (a, b, c, d): see rotation_from_quaternion.
q_a, q_b, q_c, q_d = sp.symbols("a b c d", real=True)

# Extrinsics (note 1) and the rigid motion of note 2.
C_w = vector(*sp.symbols("C_x C_y C_z"))
Xw = vector(*sp.symbols("X_w Y_w Z_w"))
t_vec = vector(*sp.symbols("t_1 t_2 t_3"))

# Intrinsics: note 1's f, m, p, s, alpha and note 2's primed camera D.
m_x, m_y, p_x, p_y = sp.symbols("m_x m_y p_x p_y")
skew = sp.Symbol("s")
alpha_x, alpha_y = sp.symbols("alpha_x alpha_y")
f2 = sp.Symbol("f'", nonzero=True)
s1p, s2p = sp.symbols("s'_1 s'_2")
c01p, c02p = sp.symbols("c'_{01} c'_{02}")

I3 = sp.eye(3)
ZERO3 = sp.zeros(3, 1)

PI = sp.eye(3).row_join(sp.zeros(3, 1))
"""The canonical projection matrix ``[I | 0]`` (3x4)."""


def block(A: sp.Matrix, b: sp.Matrix) -> sp.Matrix:
    """Return the (n+1)x(n+1) matrix ``[A b; 0 1]``."""
    n = A.shape[0]
    top = A.row_join(b)
    return top.col_join(sp.zeros(1, n).row_join(sp.Matrix([1])))


def embed(A: sp.Matrix) -> sp.Matrix:
    """Return ``[A 0; 0 1]``."""
    return block(A, sp.zeros(A.shape[0], 1))


def translation_block(t: sp.Matrix) -> sp.Matrix:
    """Return ``[I t; 0 1]``."""
    return block(sp.eye(t.shape[0]), t)


def rotation_2d(angle) -> sp.Matrix:
    """Return the 2x2 rotation by ``angle``."""
    return sp.Matrix([[sp.cos(angle), -sp.sin(angle)], [sp.sin(angle), sp.cos(angle)]])


def focal_projection(focal) -> sp.Matrix:
    """Return note 1's 3x4 ``[f 0 0 0; 0 f 0 0; 0 0 1 0]``."""
    return sp.Matrix([[focal, 0, 0, 0], [0, focal, 0, 0], [0, 0, 1, 0]])


def rigid_motion() -> tuple[sp.Matrix, sp.Matrix]:
    """Return note 2's general rotation R and ``G = [R -Rt; 0 1]``."""
    R = rotation_from_quaternion(q_a, q_b, q_c, q_d)
    return R, block(R, -R * t_vec)
