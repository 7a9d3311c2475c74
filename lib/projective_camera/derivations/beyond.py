"""Camera-model facts that the notes do not state, derived for the book's added chapters.

Hartley & Zisserman (ch. 6) and Szeliski (ch. 2) teach these with the finite camera:
the rotation about any axis (Rodrigues' formula), the anatomy of P (its columns, rows and
principal axis), back-projection, the field of view, the ``K [R | t]`` form, lines of P^2,
vanishing points and lines, the affine camera as a limit, the RQ decomposition, and the
equations of the DLT.  They are kept apart from
:data:`~projective_camera.derivations.registry.DERIVATIONS`, which maps the notes'
own equations.  Every function returns a tuple of :class:`Identity`; every identity
is a proof for symbolic values unless its ``kind`` says otherwise.
"""

from __future__ import annotations

import sympy as sp

from .common import I3, ZERO3, C_w, alpha_x, alpha_y, p_x, p_y, q_a, q_b, q_c, q_d, skew
from .core import (
    Identity,
    e,
    general_matrix,
    h,
    product,
    rotation_from_quaternion,
    vector,
)

B_AXIS = "Beyond the notes, rotation about an axis"
B_ANATOMY = "Beyond the notes, anatomy of P"
B_BACK = "Beyond the notes, back-projection"
B_CONV = "Beyond the notes, conventions"
B_LINES = "Beyond the notes, lines and vanishing points"
B_MODELS = "Beyond the notes, affine cameras and RQ"
B_DEGEN = "Beyond the notes, degenerate cameras"
B_DLT = "Beyond the notes, the DLT"


def _finite_camera():
    K = sp.Matrix([[alpha_x, skew, p_x], [0, alpha_y, p_y], [0, 0, 1]])
    R = rotation_from_quaternion(q_a, q_b, q_c, q_d)
    return K, R, K * R * I3.row_join(-C_w)


def _unit_axis() -> sp.Matrix:
    """Return every unit vector but (0, 0, -1), rational in (u, v).

    The inverse stereographic projection. It covers the axes of all rotations, since the
    axis -k with the angle -theta is the rotation of k with theta.
    """
    u, v = sp.symbols("u v", real=True)
    n = 1 + u**2 + v**2
    return sp.Matrix([2 * u / n, 2 * v / n, (1 - u**2 - v**2) / n])


def _cross_matrix(k: sp.Matrix) -> sp.Matrix:
    return sp.Matrix([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])


def _rodrigues(k: sp.Matrix, theta) -> sp.Matrix:
    K = _cross_matrix(k)
    return I3 + sp.sin(theta) * K + (1 - sp.cos(theta)) * K * K


def axis_angle() -> tuple[Identity, ...]:
    """Rodrigues' formula: the rotation by theta about a unit axis k, from the geometry."""
    theta = sp.Symbol("theta", real=True)
    k = _unit_axis()
    w = vector(*sp.symbols("w_1 w_2 w_3", real=True))
    a = vector(*sp.symbols("a_1 a_2 a_3", real=True))
    R = _rodrigues(k, theta)
    along = k.dot(w) * k
    e3 = sp.Matrix([0, 0, 1])
    return (
        Identity(
            "b_cross_product_matrix",
            _cross_matrix(a) * w,
            a.cross(w),
            f"{B_AXIS}: the cross product with a is multiplication by the skew-symmetric "
            "matrix [a]_x",
            statement=r"\mathbf{a} \times \mathbf{w} = [\mathbf{a}]_\times \mathbf{w}, \quad "
                      r"[\mathbf{a}]_\times = \begin{bmatrix} 0 & -a_3 & a_2 \\ a_3 & 0 & -a_1 "
                      r"\\ -a_2 & a_1 & 0 \end{bmatrix}",
        ),
        Identity(
            "b_rodrigues_from_geometry",
            R * w,
            along + sp.cos(theta) * (w - along) + sp.sin(theta) * k.cross(w),
            f"{B_AXIS}: Rodrigues' matrix keeps the part of w along the unit axis k and turns "
            "the perpendicular part by theta in the plane of w - (k.w)k and k x w",
            statement=r"R(\mathbf{k}, \theta) = I + \sin\theta\,[\mathbf{k}]_\times + "
                      r"(1 - \cos\theta)\,[\mathbf{k}]_\times^2 \\ R(\mathbf{k}, \theta)\,"
                      r"\mathbf{w} = (\mathbf{k}\cdot\mathbf{w})\,\mathbf{k} + \cos\theta\,"
                      r"\mathbf{w}_\perp + \sin\theta\,\mathbf{k} \times \mathbf{w}, \quad "
                      r"\mathbf{w}_\perp = \mathbf{w} - (\mathbf{k}\cdot\mathbf{w})\,\mathbf{k}",
            assumptions="|k| = 1 (every unit axis, parametrised rationally)",
        ),
        Identity(
            "b_rodrigues_fixes_axis",
            R * k,
            k,
            f"{B_AXIS}: the axis does not move",
            statement=r"R(\mathbf{k}, \theta)\,\mathbf{k} = \mathbf{k}",
            assumptions="|k| = 1",
        ),
        Identity(
            "b_rodrigues_is_proper",
            R.det(),
            1,
            f"{B_AXIS}: det R = +1, a rotation and not a reflection",
            statement=r"\det R(\mathbf{k}, \theta) = 1",
            assumptions="|k| = 1",
        ),
        Identity(
            "b_rodrigues_z_axis",
            _rodrigues(e3, theta),
            sp.Matrix([[sp.cos(theta), -sp.sin(theta), 0], [sp.sin(theta), sp.cos(theta), 0],
                       [0, 0, 1]]),
            f"{B_AXIS}: about the z axis it is the first note's rotation R_z",
            statement=r"R(\mathbf{e}_3, \theta) = R_z(\theta)",
        ),
    )


def camera_anatomy() -> tuple[Identity, ...]:
    """Columns, rows and principal axis of P = K R [I | -C] (H&Z 6.2)."""
    K, R, P = _finite_camera()
    Xw = vector(*sp.symbols("X_w Y_w Z_w"))
    lam = sp.Symbol("lambda", nonzero=True)
    M = P[:, :3]
    m3 = M.row(2).T
    depth = (R * (Xw - C_w))[2]
    out = [
        Identity(
            f"b_column_{k + 1}_vanishing_point",
            P * sp.eye(4).col(k),
            P.col(k),
            f"{B_ANATOMY}: column {k + 1} of P is the image of the point at infinity of "
            f"world axis {'XYZ'[k]}",
            kind="definition",
            statement=rf"P\,\mathbf{{e}}_{k + 1} = \mathbf{{p}}_{k + 1}",
        )
        for k in range(3)
    ]
    out += [
        Identity(
            "b_column_4_origin",
            P * h(ZERO3),
            -K * R * C_w,
            f"{B_ANATOMY}: the last column p_4 = -K R C is the image of the world origin",
            statement=r"P\,h(\mathbf{0}) = \mathbf{p}_4 = -KR\mathbf{C}",
        ),
        Identity(
            "b_row_3_is_depth",
            (P.row(2) * h(Xw))[0],
            depth,
            f"{B_ANATOMY}: the third row of P gives the depth of X in the camera frame, so "
            "the plane P^{3T} X = 0 is the principal plane",
            statement=r"\mathbf{P}^{3T} h(\mathbf{X}) = \big(R(\mathbf{X} - \mathbf{C})\big)_3",
        ),
        Identity(
            "b_rows_contain_centre",
            P * h(C_w),
            sp.zeros(3, 1),
            f"{B_ANATOMY}: each row of P is a plane through the centre C",
            statement=r"\mathbf{P}^{iT} h(\mathbf{C}) = 0 \quad (i = 1, 2, 3)",
        ),
        Identity(
            "b_principal_axis_direction",
            m3,
            R.row(2).T,
            f"{B_ANATOMY}: m^3, the first three entries of the third row, is the camera's "
            "forward axis (third row of R) in world coordinates",
            statement=r"\mathbf{m}^3 = \mathbf{r}^3",
        ),
        Identity(
            "b_principal_axis_sign",
            (lam * M).det() * (lam * m3),
            lam**4 * alpha_x * alpha_y * R.row(2).T,
            f"{B_ANATOMY}: for every scale lambda != 0 of P = K R [I | -C] (every K, every "
            "rotation R, every C), det(M) m^3 is lambda^4 alpha_x alpha_y times the forward "
            "axis r^3: a positive multiple of it when alpha_x alpha_y > 0, whatever the sign "
            "of lambda",
            assumptions="lambda != 0; forward when alpha_x alpha_y > 0 (K with a positive "
            "diagonal)",
            statement=r"\det(\lambda M)\,(\lambda\mathbf{m}^3) = \lambda^4 \alpha_x "
            r"\alpha_y\,\mathbf{r}^3",
        ),
    ]
    return tuple(out)


def back_projection() -> tuple[Identity, ...]:
    """Return the ray of a pixel (C + mu d, M d = x, H&Z 6.2.2) and the field of view."""
    K, R, P = _finite_camera()
    mu = sp.Symbol("mu", nonzero=True)
    dvec = vector(*sp.symbols("d_1 d_2 d_3"))
    theta = sp.Symbol("theta", real=True)
    # a direction of the camera's x-z plane at angle theta from the optical axis
    tilted = vector(sp.sin(theta), 0, sp.cos(theta))
    return (
        Identity(
            "b_ray_projects_to_pixel",
            P * h(C_w + mu * dvec),
            mu * (P[:, :3] * dvec),
            f"{B_BACK}: every point C + mu d of the ray with direction d = M^-1 x projects "
            "to mu x ~ x",
            statement=r"P\,h(\mathbf{C} + \mu\mathbf{d}) = \mu\,M\mathbf{d} = \mu\,\mathbf{x}"
            r" \quad (\mathbf{d} = M^{-1}\mathbf{x})",
        ),
        Identity(
            "b_field_of_view",
            e(K * tilted)[0],
            p_x + alpha_x * sp.tan(theta),
            f"{B_BACK}: the direction at angle theta from the optical axis, in the camera's "
            "x-z plane, lands on column p_x + alpha_x tan(theta), for every K (the skew "
            "does not enter); so the edge at column u is seen at the angle "
            "atan((u - p_x) / alpha_x), and with the principal point half-way between the "
            "edges, W / 2 from each, the horizontal field of view is 2 atan(W / (2 alpha_x))",
            assumptions="cos(theta) != 0 (the direction is not parallel to the image plane)",
            statement=r"e\big(K\,(\sin\theta, 0, \cos\theta)^T\big)_1 = p_x + "
            r"\alpha_x \tan\theta",
        ),
    )


def conventions() -> tuple[Identity, ...]:
    """K R [I | -C] = K [R | t] with t = -R C, and C = -R^T t (OpenCV's tvec is t)."""
    K, R, P = _finite_camera()
    t = -R * C_w
    flip = sp.diag(1, -1, -1)
    Xc = vector(*sp.symbols("X_c Y_c Z_c"))
    return (
        Identity(
            "b_K_R_t",
            P,
            K * R.row_join(t),
            f"{B_CONV}: K R [I | -C] = K [R | t] with t = -R C",
            statement=r"K R\,[\,I \mid -\mathbf{C}\,] = K\,[\,R \mid \mathbf{t}\,],"
            r" \quad \mathbf{t} = -R\mathbf{C}",
        ),
        Identity(
            "b_centre_from_t",
            -R.T * t,
            C_w,
            f"{B_CONV}: the centre is C = -R^T t",
            statement=r"-R^T\mathbf{t} = \mathbf{C}",
        ),
        Identity(
            "b_opengl_flip_is_rotation",
            flip.det(),
            1,
            f"{B_CONV}: diag(1, -1, -1), from the (x right, y down, z forward) camera frame "
            "to OpenGL's (x right, y up, looking down -z), is a rotation by pi about x",
            statement=r"\det \operatorname{diag}(1, -1, -1) = 1",
        ),
        Identity(
            "b_opengl_depth",
            (flip * Xc)[2],
            -Xc[2],
            f"{B_CONV}: a point in front of the camera (Z_c > 0) has negative OpenGL z",
            statement=r"z_{\mathrm{GL}} = -Z_c",
        ),
    )


def lines_and_vanishing() -> tuple[Identity, ...]:
    """Lines of P^2 by cross products; vanishing points K R d; vanishing lines K^-T R n."""
    x = vector(*sp.symbols("x_1 x_2 x_3"))
    y = vector(*sp.symbols("y_1 y_2 y_3"))
    a, b, c, c2 = sp.symbols("a b c c'")
    line = x.cross(y)
    K, R, P = _finite_camera()
    dvec = vector(*sp.symbols("d_1 d_2 d_3"))
    A = vector(*sp.symbols("A_1 A_2 A_3"))
    lam = sp.Symbol("lambda")
    n = vector(*sp.symbols("n_1 n_2 n_3"))
    l_van = K.inv().T * (R * n)
    return (
        Identity(
            "b_line_through_x",
            line.dot(x),
            0,
            f"{B_LINES}: the line l = x x y passes through x ...",
            statement=r"(\mathbf{x} \times \mathbf{y})^T \mathbf{x} = 0",
        ),
        Identity(
            "b_line_through_y",
            line.dot(y),
            0,
            f"{B_LINES}: ... and through y",
            statement=r"(\mathbf{x} \times \mathbf{y})^T \mathbf{y} = 0",
        ),
        Identity(
            "b_parallel_lines_meet_at_infinity",
            vector(a, b, c).cross(vector(a, b, c2)),
            (c2 - c) * vector(b, -a, 0),
            f"{B_LINES}: two parallel lines a x + b y + c = 0, a x + b y + c' = 0 meet at the "
            "point at infinity (b, -a, 0)",
            statement=r"(a, b, c)^T \times (a, b, c')^T = (c' - c)\,(b, -a, 0)^T",
        ),
        Identity(
            "b_vanishing_point",
            P * dvec.col_join(sp.Matrix([0])),
            K * R * dvec,
            f"{B_LINES}: the image of the point at infinity (d, 0) is the vanishing point "
            "v = K R d",
            statement=r"P \begin{bmatrix} \mathbf{d} \\ 0 \end{bmatrix} = KR\mathbf{d}",
        ),
        Identity(
            "b_line_images_approach_v",
            P * h(A + lam * dvec),
            P * h(A) + lam * K * R * dvec,
            f"{B_LINES}: the image of A + lambda d is P h(A) + lambda v, so it tends to v as "
            "lambda -> oo",
            statement=r"P\,h(\mathbf{A} + \lambda\mathbf{d}) = "
            r"P\,h(\mathbf{A}) + \lambda\,\mathbf{v}",
        ),
        Identity(
            "b_vanishing_line",
            (l_van.T * (K * R * dvec))[0],
            n.dot(dvec),
            f"{B_LINES}: l = K^-T R n contains the vanishing point of every direction d of "
            "the plane with normal n (n . d = 0): the vanishing line, the horizon for the ground",
            statement=r"(K^{-T}R\mathbf{n})^T (KR\mathbf{d}) = \mathbf{n}^T\mathbf{d}",
        ),
    )


def camera_models() -> tuple[Identity, ...]:
    """Return the affine camera as the limit of a dolly zoom, and RQ from QR by flipping rows.

    The dolly zoom (H&Z 6.3.1): every finite camera K R [I | -C] backs away along its
    forward axis r^3 to the centre C - t r^3 while its focal length grows by the factor
    (d_0 + t) / d_0, so that the plane through the scene point at depth d_0 keeps its
    magnification. Scaled by d_0 / (d_0 + t) (the same camera), it is K E_t, and E_t is
    exactly E_oo plus a term that d_0 / (d_0 + t) sends to zero as t -> oo: the limit is the
    affine camera K E_oo.
    """
    _, R, _ = _finite_camera()
    t = sp.Symbol("t", positive=True)
    d0 = sp.Symbol("d_0", positive=True)
    r3 = R.row(2)
    zoom = (d0 + t) / d0
    # P_t = K diag(zoom, zoom, 1) R [I | -(C - t r^3)], so (1 / zoom) P_t = K E_t: the
    # identity is proved for E_t, and K (fixed as t grows) multiplies both sides
    E_t = sp.diag(1, 1, 1 / zoom) * R * I3.row_join(-(C_w - t * r3.T))
    E_oo = R[:2, :].row_join(-R[:2, :] * C_w).col_join(sp.Matrix([[0, 0, 0, d0]]))
    vanishing = sp.Matrix([0, 0, 1]) * r3.row_join(sp.Matrix([[-(r3 * C_w)[0] - d0]]))
    J = sp.Matrix([[0, 0, 1], [0, 1, 0], [1, 0, 0]])
    U = sp.Matrix(3, 3, lambda i, j: sp.Symbol(f"u_{i + 1}{j + 1}") if j >= i else 0)
    flipped = J * U.T * J
    return (
        Identity(
            "b_affine_limit",
            E_t,
            E_oo + d0 / (d0 + t) * vanishing,
            f"{B_MODELS}: a finite camera K R [I | -C] that backs away along its axis r^3 by t "
            "while its focal length grows by (d_0 + t) / d_0 is, up to scale, K E_t with E_t "
            "equal to E_oo plus a term that vanishes as t -> oo; so the perspective camera "
            "tends to the affine camera P_oo = K E_oo, whose last row is proportional to "
            "(0, 0, 0, 1) and whose first two rows are those of the original camera (every "
            "K, every rotation R, every centre C)",
            assumptions="d_0 > 0, t > 0; K upper triangular with K_33 = 1, R a rotation",
            statement=r"\tfrac{d_0}{d_0 + t}\,P_t = K E_t, \quad E_t = E_\infty + "
            r"\tfrac{d_0}{d_0 + t}\,\mathbf{e}_3\,[\,\mathbf{r}^{3T} \mid "
            r"-\mathbf{r}^{3T}\mathbf{C} - d_0\,] \xrightarrow{t \to \infty} E_\infty = "
            r"\begin{bmatrix} \mathbf{r}^{1T} & -\mathbf{r}^{1T}\mathbf{C} \\ "
            r"\mathbf{r}^{2T} & -\mathbf{r}^{2T}\mathbf{C} \\ \mathbf{0}^T & d_0 "
            r"\end{bmatrix}",
        ),
        Identity(
            "b_flip_is_involution",
            product(J, J),
            I3,
            f"{B_MODELS}: the row-reversing permutation J satisfies J J = I",
            statement=r"J^2 = I",
        ),
        Identity(
            "b_flip_makes_upper_triangular",
            sp.Matrix([flipped[i, j] for i in range(3) for j in range(3) if j < i]),
            sp.zeros(3, 1),
            f"{B_MODELS}: J U^T J is upper triangular for every upper-triangular U, so the QR "
            "decomposition of (J M)^T gives M = (J U^T J)(J Q^T), an RQ decomposition",
            statement=r"(J U^T J)_{ij} = 0 \quad (i > j)",
        ),
    )


def dlt_equations() -> tuple[Identity, ...]:
    """Return the DLT's equations: ``x x P h(X)`` is linear in P's entries, of rank 2.

    For a homogeneous pixel ``x`` (any third coordinate, 0 included) the three equations
    are ``([x]_x kron h(X)^T) p``; ``x^T (x x P h(X)) = 0`` makes them dependent, and the
    adjugate of ``[x]_x`` is ``x x^T``, nonzero for ``x != 0``, so ``[x]_x`` has rank
    exactly 2 and the block ``[x]_x kron h(X)^T`` rank 2 x 1 = 2: two independent
    equations per correspondence, never fewer.
    """
    Xw = vector(*sp.symbols("X Y Z", real=True))
    x, y = sp.symbols("x y", real=True)
    pixel = vector(*sp.symbols("x_1 x_2 x_3", real=True))
    P = general_matrix("p", 3, 4)
    p = sp.Matrix(12, 1, list(P))                      # P's rows stacked
    Xh = h(Xw).T
    zero = sp.zeros(1, 4)
    first = Xh.row_join(zero).row_join(-x * Xh)        # [h(X)^T, 0, -x h(X)^T]
    second = zero.row_join(Xh).row_join(-y * Xh)       # [0, h(X)^T, -y h(X)^T]
    cross = h(vector(x, y)).cross(P * h(Xw))
    rows = sp.Matrix.vstack(-second, first, x * second - y * first)
    general = pixel.cross(P * h(Xw))
    return (
        Identity(
            "b_dlt_cross_is_linear",
            cross,
            rows * p,
            f"{B_DLT}: the cross product of the pixel h(xi) with P h(X) is a linear function "
            "of P's twelve entries, with rows built from h(X) and the pixel",
            statement=r"h(\boldsymbol{\xi}) \times P\tilde{\mathbf{X}} = \begin{bmatrix} "
                      r"\mathbf{0}^T & -\tilde{\mathbf{X}}^T & y\,\tilde{\mathbf{X}}^T \\ "
                      r"\tilde{\mathbf{X}}^T & \mathbf{0}^T & -x\,\tilde{\mathbf{X}}^T \\ "
                      r"-y\,\tilde{\mathbf{X}}^T & x\,\tilde{\mathbf{X}}^T & \mathbf{0}^T "
                      r"\end{bmatrix} \mathbf{p}, \quad \tilde{\mathbf{X}} = h(\mathbf{X})",
        ),
        Identity(
            "b_dlt_rows_kronecker",
            rows,
            sp.kronecker_product(_cross_matrix(h(vector(x, y))), Xh),
            f"{B_DLT}: the three rows are the Kronecker product [h(xi)]_x (x) h(X)^T",
            statement=r"A_i = [\,h(\boldsymbol{\xi})\,]_\times \otimes \tilde{\mathbf{X}}^T",
        ),
        Identity(
            "b_dlt_third_row_dependent",
            (pixel.T * general)[0],
            0,
            f"{B_DLT}: for every homogeneous pixel x = (x_1, x_2, x_3), every P and X, the "
            "equations c = x x P h(X) satisfy x_1 c_1 + x_2 c_2 + x_3 c_3 = 0, so at most two "
            "are independent",
            statement=r"\mathbf{x}^T (\mathbf{x} \times P\tilde{\mathbf{X}}) = "
                      r"x_1 c_1 + x_2 c_2 + x_3 c_3 = 0",
        ),
        Identity(
            "b_dlt_two_independent_rows",
            _cross_matrix(pixel).adjugate(),
            pixel * pixel.T,
            f"{B_DLT}: the adjugate of [x]_x (its 2x2 minors) is x x^T, nonzero for every "
            "pixel x != 0, so [x]_x has rank exactly 2, and [x]_x (x) h(X)^T rank 2 x 1 = 2: "
            "each correspondence gives exactly two independent equations, and P's 11 degrees "
            "of freedom need six points (5 1/2)",
            assumptions="x != 0 (a homogeneous pixel), h(X) != 0",
            statement=r"\operatorname{adj}\,[\mathbf{x}]_\times = \mathbf{x}\mathbf{x}^T "
                      r"\neq 0 \implies \operatorname{rank}\,[\mathbf{x}]_\times = 2",
        ),
    )


def _minors_3x3(P: sp.Matrix) -> sp.Matrix:
    """Return the four 3x3 minors of a 3x4 matrix (column k left out), as a column."""
    return sp.Matrix([P[:, [j for j in range(4) if j != k]].det() for k in range(4)])


def degenerate_cameras() -> tuple[Identity, ...]:
    """Return the rank-2 camera's null line, its image line and its detection by rank.

    Every 3x4 matrix of rank 2 factors as ``P = A B`` with ``A`` 3x2 and ``B`` 2x4, both
    of rank 2, so symbolic ``A`` and ``B`` cover every rank-2 ``P``.  The null space of
    ``B`` is spanned by two vectors built from the adjugate of ``B``'s left 2x2 block
    (polynomial, so no division), independent whenever that block is invertible
    (after reordering the columns of ``B``, some 2x2 block is, since ``B`` has rank 2).
    """
    A = general_matrix("a", 3, 2)
    B = general_matrix("b", 2, 4)
    P = A * B
    B2 = B[:, :2]
    D = B2.det()
    adj = B2.adjugate()
    n1 = (-adj * B[:, 2]).col_join(sp.Matrix([D, 0]))
    n2 = (-adj * B[:, 3]).col_join(sp.Matrix([0, D]))
    lam, mu = sp.symbols("lambda mu")
    Y = vector(*sp.symbols("Y_1:5"))
    line = A.col(0).cross(A.col(1))
    # an affine camera: last row (0, 0, 0, 1)
    Pa = general_matrix("m", 2, 4).col_join(sp.Matrix([[0, 0, 0, 1]]))
    cross = Pa[0, :3].T.cross(Pa[1, :3].T)
    rank2 = "P = A B, A 3x2 and B 2x4 symbolic (every rank-2 P is such a product)"
    return (
        Identity(
            "b_degenerate_null_space_is_line",
            P * (lam * n1 + mu * n2),
            sp.zeros(3, 1),
            f"{B_DEGEN}: a rank-2 P sends every point of the line through N_1 and N_2 to "
            "the zero vector: its null space is a line of P^3, not a point (no single centre)",
            assumptions=rank2 + "; lambda, mu any numbers",
            statement=r"P\,(\lambda \mathbf{N}_1 + \mu \mathbf{N}_2) = \mathbf{0}",
        ),
        Identity(
            "b_degenerate_null_points_independent",
            sp.Matrix.hstack(n1, n2)[2:, :].det(),
            D**2,
            f"{B_DEGEN}: N_1 and N_2 are independent when the left 2x2 block of B is "
            "invertible, so they span a line, not a single point",
            assumptions="det B_{12} != 0 (B's left 2x2 block; reorder columns otherwise)",
            statement=r"\det \begin{bmatrix} N_{13} & N_{23} \\ N_{14} & N_{24} "
            r"\end{bmatrix} = (\det B_{12})^2 \neq 0",
        ),
        Identity(
            "b_degenerate_images_on_line",
            line.T * P,
            sp.zeros(1, 4),
            f"{B_DEGEN}: every image P X of a rank-2 camera lies on the line l = a_1 x a_2 "
            "of P^2 (the columns of A span the image)",
            assumptions=rank2,
            statement=r"\mathbf{l}^T P = \mathbf{0}^T,\ \mathbf{l} = \mathbf{a}_1 \times "
            r"\mathbf{a}_2 \implies \mathbf{l}^T (P\mathbf{X}) = 0",
        ),
        Identity(
            "b_degenerate_planes_to_points",
            P * (Y + lam * n1 + mu * n2),
            P * Y,
            f"{B_DEGEN}: all points of the plane through the null line and Y have the same "
            "image as Y: a rank-2 P maps planes (of the pencil through its null line) to points",
            assumptions=rank2 + "; Y any point, lambda, mu any numbers",
            statement=r"P\,(\mathbf{Y} + \lambda \mathbf{N}_1 + \mu \mathbf{N}_2) = "
            r"P\mathbf{Y}",
        ),
        Identity(
            "b_degenerate_minors_vanish",
            _minors_3x3(P),
            sp.zeros(4, 1),
            f"{B_DEGEN}: every 3x3 minor of a rank-2 P is zero, det M (column 4 left out) "
            "among them; this is how a rank test detects it",
            assumptions=rank2,
            statement=r"\det P_{\hat k} = 0 \quad (k = 1, \dots, 4),\ \text{in "
            r"particular } \det M = 0",
        ),
        Identity(
            "b_affine_det_M_zero",
            Pa[:, :3].det(),
            0,
            f"{B_DEGEN}: an affine camera also has det M = 0, so det M = 0 alone does not "
            "tell an affine camera from a degenerate one",
            assumptions="P = [m_1^T; m_2^T; (0, 0, 0, 1)], m_1, m_2 symbolic",
            statement=r"\det M = \det \begin{bmatrix} m_{11} & m_{12} & m_{13} \\ m_{21} "
            r"& m_{22} & m_{23} \\ 0 & 0 & 0 \end{bmatrix} = 0",
        ),
        Identity(
            "b_affine_rank_3",
            _minors_3x3(Pa),
            sp.Matrix([cross[0], -cross[1], cross[2], 0]),
            f"{B_DEGEN}: the four 3x3 minors of an affine camera are, up to sign, the "
            "components of m_1 x m_2 (the cross product of the first two rows' left 3-blocks) "
            "and det M = 0; so rank P = 3 exactly when m_1 x m_2 != 0, i.e. when the top "
            "2x3 block has rank 2, whatever the fourth column",
            assumptions="P = [m_1^T; m_2^T; (0, 0, 0, 1)], m_1, m_2 symbolic",
            statement=r"(\det P_{\hat 1}, \det P_{\hat 2}, \det P_{\hat 3}, \det P_{\hat 4}) "
            r"= (c_1, -c_2, c_3, 0),\ \mathbf{c} = \bar{\mathbf{m}}_1 \times "
            r"\bar{\mathbf{m}}_2 \\ \operatorname{rank} P = 3 \iff \mathbf{c} \neq "
            r"\mathbf{0} \iff \operatorname{rank} \begin{bmatrix} \bar{\mathbf{m}}_1^T \\ "
            r"\bar{\mathbf{m}}_2^T \end{bmatrix} = 2",
        ),
    )


BEYOND = (axis_angle, camera_anatomy, back_projection, conventions, lines_and_vanishing,
          camera_models, degenerate_cameras, dlt_equations)
"""The derivations of the book's added chapters, in the order of the chapters."""
