"""Epipolar geometry derived: the constraint from two cameras, E's singular values, F from P1, P2.

For the book's chapter "Epipolar geometry" (Hartley & Zisserman, Multiple View Geometry, 2nd
ed., chapter 9). The relative pose is the library's: ``X_c2 = R X_c1 + t``. Every identity is a
proof for symbolic values: the calibration matrices are general upper-triangular ones, and
where the rotation's orthogonality matters it is the quaternion rotation of
:func:`~projective_camera.derivations.core.rotation_from_quaternion` (every rotation); where it
does not, R is a general 3x3 matrix, which proves more.
"""

from __future__ import annotations

import sympy as sp

from .core import Identity, general_matrix, rotation_from_quaternion, vector

B_EPI = "Beyond the notes, epipolar geometry"


def _cross_matrix(v: sp.Matrix) -> sp.Matrix:
    return sp.Matrix([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def _calibration(suffix: str) -> sp.Matrix:
    ax, ay = sp.symbols(f"alpha_x{suffix} alpha_y{suffix}", nonzero=True)
    s, px, py = sp.symbols(f"s{suffix} p_x{suffix} p_y{suffix}")
    return sp.Matrix([[ax, s, px], [0, ay, py], [0, 0, 1]])


def _t() -> sp.Matrix:
    return vector(*sp.symbols("t_1 t_2 t_3", real=True))


def epipolar_constraint() -> tuple[Identity, ...]:
    """``h(xi2)^T F h(xi1) = 0`` for the two images of any point, F = K2^-T [t]x R K1^-1."""
    K1, K2 = _calibration(""), _calibration("'")
    R = general_matrix("r", 3, 3)
    t = _t()
    Xc = vector(*sp.symbols("X_1 X_2 X_3", real=True))  # the point in camera 1's frame
    xi1 = K1 * Xc                # its pixel in camera 1, up to the depth
    xi2 = K2 * (R * Xc + t)      # and in camera 2
    E = _cross_matrix(t) * R
    F = K2.inv().T * E * K1.inv()
    return (
        Identity(
            "b_epipolar_constraint",
            (xi2.T * F * xi1).applyfunc(sp.cancel),
            sp.zeros(1, 1),
            f"{B_EPI}: the pixels of one point in two cameras satisfy x2^T F x1 = 0 with "
            "F = K2^-T [t]x R K1^-1 (the ray of x1, the ray of x2 and the baseline are "
            "coplanar); any depths scale both sides alike",
            assumptions="X_c2 = R X_c1 + t; K1, K2 invertible upper triangular; R any 3x3",
            statement=r"\tilde{\mathbf{x}}_2^\top K_2^{-\top} [\mathbf{t}]_\times R K_1^{-1} "
                      r"\tilde{\mathbf{x}}_1 = 0",
        ),
        Identity(
            "b_essential_constraint",
            (((R * Xc + t).T) * E * Xc).applyfunc(sp.expand),
            sp.zeros(1, 1),
            f"{B_EPI}: in canonical coordinates the constraint is x2^T E x1 = 0, E = [t]x R",
            assumptions="X_c2 = R X_c1 + t; R any 3x3",
            statement=r"\mathbf{X}_{c2}^\top [\mathbf{t}]_\times R\, \mathbf{X}_{c1} = 0",
        ),
    )


def essential_singular_values() -> tuple[Identity, ...]:
    """E E^T = |t|^2 I - t t^T, whose eigenvalues are |t|^2, |t|^2 and 0."""
    q = sp.symbols("a b c d", real=True)
    R = rotation_from_quaternion(*q)
    t = _t()
    E = _cross_matrix(t) * R
    EEt = (E * E.T).applyfunc(sp.cancel)
    norm2 = (t.T * t)[0]
    lam = sp.Symbol("lambda")
    gram = norm2 * sp.eye(3) - t * t.T
    return (
        Identity(
            "b_essential_gram",
            EEt,
            gram,
            f"{B_EPI}: E E^T = [t]x R R^T [t]x^T = |t|^2 I - t t^T, for every rotation R",
            assumptions="R a rotation (any quaternion), t any vector",
            statement=r"E E^\top = \|\mathbf{t}\|^2 I - \mathbf{t}\mathbf{t}^\top",
        ),
        Identity(
            "b_essential_eigenvalues",
            sp.factor((lam * sp.eye(3) - gram).det()),
            lam * (lam - norm2) ** 2,
            f"{B_EPI}: the characteristic polynomial of E E^T is lambda (lambda - |t|^2)^2, so "
            "E's singular values are |t|, |t| and 0 (1, 1, 0 for a unit t): two equal, one zero",
            assumptions="t any vector",
            statement=r"\det(\lambda I - E E^\top) = \lambda (\lambda - \|\mathbf{t}\|^2)^2",
        ),
    )


def fundamental_from_projections() -> tuple[Identity, ...]:
    """[e2]x P2 P1^+ for P1 = K1 [I | 0], P2 = K2 [R | t] is K2^-T [t]x R K1^-1 up to scale."""
    K1, K2 = _calibration(""), _calibration("'")
    R = general_matrix("r", 3, 3)
    t = _t()
    P1 = K1.row_join(sp.zeros(3, 1))
    P2 = (K2 * R).row_join(K2 * t)
    P1_pinv = P1.T * (P1 * P1.T).inv()  # P1 has full row rank
    C1 = vector(0, 0, 0, 1)             # P1 C1 = 0: camera 1's centre
    e2 = P2 * C1
    F_proj = (_cross_matrix(e2) * P2 * P1_pinv).applyfunc(sp.cancel)
    F_pose = (K2.inv().T * _cross_matrix(t) * R * K1.inv()).applyfunc(sp.cancel)
    return (
        Identity(
            "b_pseudo_inverse_of_K_I_0",
            P1_pinv.applyfunc(sp.cancel),
            K1.inv().col_join(sp.zeros(1, 3)),
            f"{B_EPI}: the pseudo-inverse of P1 = K1 [I | 0] is [K1^-1; 0]",
            assumptions="K1 invertible upper triangular",
        ),
        Identity(
            "b_fundamental_from_projections",
            F_proj.reshape(9, 1),
            F_pose.reshape(9, 1),
            f"{B_EPI}: F = [e2]x P2 P1^+ with e2 = P2 C1 equals K2^-T [t]x R K1^-1 up to "
            "scale (the factor is det K2, from [K2 t]x K2 = det(K2) K2^-T [t]x); entries "
            "stacked as a 9-vector",
            relation="~",
            assumptions="P1 = K1 [I | 0], P2 = K2 [R | t], t != 0; R any 3x3",
            statement=r"[\mathbf{e}_2]_\times P_2 P_1^{+} \sim K_2^{-\top} [\mathbf{t}]_\times R"
                      r" K_1^{-1}",
        ),
    )


EPIPOLAR = (epipolar_constraint, essential_singular_values, fundamental_from_projections)
"""The derivations of the chapter "Epipolar geometry", in its order."""
