"""ps8_two_views: two views (F from a pose and from two cameras, epipoles, the eight-point
algorithm, the pose from E) and calibration in practice (the absolute conic, K from vanishing
points, PnP), with a diagnosis of a calibration that went wrong.

The hidden two-view scenes are ps6's: a cloud of points in a 2-unit cube around the origin seen
by two cameras 6-10 units away, 1-3 units apart, looking at the cloud; PnP's scenes are one
camera 4-8 units from 12 points of the same cube. Every point is in front of every camera by at
least 4 units, and no scene is near a degenerate one (no coplanar points, no zero baseline).

Two parts estimate from noisy pixels (0.5 px, rounded to 0.01 px), and are graded by what the
estimate is for, never by agreement with the reference's method (:class:`EpipolarFit`,
:class:`PoseReprojects`): F must have rank 2 and a sum of Sampson distances within a
noise-scaled margin of the least any rank-2 F reaches on the same data; [R | t] must be a
rotation and a translation whose reprojection error is within a margin of the least any pose
reaches. The pose from E is graded by the properties that define it (:class:`CheiralPose`): R
a rotation, [t]x R = E up to scale, t of any positive length and the points in front of both
cameras. The self-check's public scenes are noiseless: there every correct method returns the
same value, compared by value.
"""

import functools
import json
from dataclasses import dataclass

import numpy as np
import projective_camera as pc
import sympy as sp

from .. import generators as gen
from ..compare import Allclose, Projective
from ..generators import portable
from ..mistakes.two_view_estimation import pose_from_essential_first
from ._notebook import Notebook
from .ps6_two_cameras import axis_angle, look_at, two_cameras_on_points

NOTEBOOK = Notebook(__name__)


@NOTEBOOK.function
def fundamental_from_pose(K1, K2, R, t):
    return pc.fundamental_matrix(K1, K2, R, t)


@NOTEBOOK.function
def fundamental_from_cameras(P1, P2):
    return pc.fundamental_from_projections(P1, P2)


@NOTEBOOK.function
def epipoles(F):
    return np.array(pc.epipoles(F))


@NOTEBOOK.function
def enforce_rank_2(F):
    U, s, Vt = np.linalg.svd(np.asarray(F, dtype=float))
    return U @ np.diag([s[0], s[1], 0.0]) @ Vt


@NOTEBOOK.function
def eight_point(x1, x2):
    # the notebook's steps (normalise, the null vector, rank 2, undo), calling enforce_rank_2
    # as the solution does, so that a wrong enforce_rank_2 breaks this part too
    x1, x2 = np.asarray(x1, dtype=float), np.asarray(x2, dtype=float)
    T1, T2 = pc.normalization_matrix(x1), pc.normalization_matrix(x2)
    a = np.hstack([x1, np.ones((len(x1), 1))]) @ T1.T
    b = np.hstack([x2, np.ones((len(x2), 1))]) @ T2.T
    A = (b[:, :, None] * a[:, None, :]).reshape(len(a), 9)
    return T2.T @ enforce_rank_2(np.linalg.svd(A)[2][-1].reshape(3, 3)) @ T1


@NOTEBOOK.function
def pose_from_essential(E, K1, K2, x1, x2):
    R, t = pc.pose_from_essential(E, K1, K2, x1, x2)
    return np.column_stack([R, t])


@NOTEBOOK.function
def absolute_conic(K):
    return pc.image_of_absolute_conic(K)


@NOTEBOOK.function
def calibration_from_vanishing(v1, v2, v3):
    return pc.calibration_from_vanishing_points(v1, v2, v3)


@NOTEBOOK.function
def pnp_pose(K, X, pixels):
    R, t = pc.pnp(K, X, pixels)
    return np.column_stack([R, t])


#: Pixel noise of the estimation parts' hidden scenes (standard deviation, pixels).
NOISE = 0.5
#: Correspondences per eight-point scene and points per PnP scene.
EIGHT_POINT_PAIRS, PNP_POINTS = 20, 12

#: Margins, in noise variances, by which an acceptable estimate's sum of squares may exceed
#: the least one. A pose: 38.3, chi^2_6's upper 1e-6 quantile (the argument of
#: :mod:`coursecheck.properties` for ps7's 48.9, with a pose's six parameters): a refined pose
#: is within its own error of the best one. F: the eight-point estimate minimises an algebraic
#: error, not the Sampson distance, so its excess is not chi^2-distributed; measured on 160
#: hidden scenes it is at most 28 (median 1.3); 100 keeps every normalised eight-point
#: variant, while F^T, a full-rank F or another scene's F exceed it by orders of magnitude.
F_EXCESS_SIGMAS2, POSE_EXCESS_SIGMAS2 = 100.0, 38.3
#: Relative slack for rounding in the comparisons of sums of squares.
ROUNDING = 1e-9
#: Largest sigma_3 / sigma_1 of a matrix that counts as rank 2: an SVD's zeroed singular
#: value comes back at about 1e-17 after the denormalisation; a linear estimate from noisy
#: pixels, not made singular, has 1e-4 or more.
RANK_RTOL = 1e-9


def _h(x):
    return np.hstack([x, np.ones((len(x), 1))])


def sampson_residuals(F, x1, x2):
    """Signed square roots of the Sampson distances of the correspondences (pixels), scale-free
    in F: ``h(x2)^T F h(x1) / sqrt((F h(x1))_1^2 + (F h(x1))_2^2 + (F^T h(x2))_1^2 +
    (F^T h(x2))_2^2)``."""
    a, b = _h(x1), _h(x2)
    Fa, Ftb = a @ F.T, b @ F
    algebraic = np.sum(b * Fa, axis=1)
    return algebraic / np.sqrt(Fa[:, 0] ** 2 + Fa[:, 1] ** 2 + Ftb[:, 0] ** 2 + Ftb[:, 1] ** 2)


def _rotvec(w):
    from scipy.spatial.transform import Rotation

    return Rotation.from_rotvec(w).as_matrix()


def _least_squares(residuals, x0):
    from scipy.optimize import least_squares

    return least_squares(residuals, x0, method="trf", x_scale="jac", xtol=1e-12, ftol=1e-12,
                         gtol=1e-12, max_nfev=2000).x


@functools.lru_cache(maxsize=256)
def _least_sampson(key: str) -> tuple:
    """The least sum of Sampson distances of any rank-2 F on the data, and the noise variance
    it implies, ``S / (N - 7)``: F = U diag(1, s, 0) V^T refined from the reference's
    eight-point estimate over its 7 parameters (two rotations and s)."""
    x1, x2 = (np.asarray(a, dtype=float) for a in json.loads(key))
    U0, s0, Vt0 = np.linalg.svd(pc.eight_point(x1, x2))

    def F_of(p):
        return _rotvec(p[:3]) @ U0 @ np.diag([1.0, p[6], 0.0]) @ Vt0 @ _rotvec(p[3:6])

    def residuals(p):
        return sampson_residuals(F_of(p), x1, x2)

    r = residuals(_least_squares(residuals, np.r_[np.zeros(6), s0[1] / s0[0]]))
    least = float(r @ r)
    return least, least / (len(x1) - 7)


@dataclass(frozen=True)
class EpipolarFit(Projective):
    """F estimated from the case's noisy correspondences ``(x1, x2)``: accepted when it has rank
    2 and its sum of Sampson distances on them is at most the least any rank-2 F reaches plus
    :data:`F_EXCESS_SIGMAS2` noise variances (any scale, any sign: the distances are
    scale-free). Compared up to scale (:class:`~coursecheck.compare.Projective`) on noiseless
    public scenes and to name a mistake."""

    @property
    def describe(self) -> str:
        """Say how values are compared, for the feedback."""
        return ("by what F is for: rank 2, and a sum of Sampson distances on the data at most "
                f"{F_EXCESS_SIGMAS2:g} noise variances above the least any rank-2 F reaches")

    def accepts(self, got, expected, case) -> bool:
        """Whether ``got`` is a rank-2 F that explains the case's correspondences."""
        F = np.asarray(got, dtype=float)
        if F.shape != (3, 3) or not np.all(np.isfinite(F)):
            return False
        s = np.linalg.svd(F, compute_uv=False)
        if s[0] == 0.0 or s[2] > RANK_RTOL * s[0]:
            return False
        x1, x2 = (np.asarray(a, dtype=float) for a in case["args"])
        r = sampson_residuals(F / s[0], x1, x2)
        if not np.all(np.isfinite(r)):
            return False
        least, variance = _least_sampson(json.dumps(case["args"]))
        return float(r @ r) <= least * (1.0 + ROUNDING) + F_EXCESS_SIGMAS2 * variance


def _is_rotation(R) -> bool:
    return bool(np.allclose(R @ R.T, np.eye(3), atol=1e-6) and np.linalg.det(R) > 0)


def _depths(R, t, q1, q2):
    """Depths in both cameras of the points triangulated (linear, SVD) from canonical
    coordinates q1, q2 with P1 = [I | 0], P2 = [R | t]."""
    P1, P2 = np.hstack([np.eye(3), np.zeros((3, 1))]), np.column_stack([R, t])
    X = pc.triangulate(P1, P2, q1[:, :2] / q1[:, 2:], q2[:, :2] / q2[:, 2:])
    return X[:, 2], X @ R[2] + t[2]


@dataclass(frozen=True)
class CheiralPose(Allclose):
    """``[R | t]`` chosen from the case's E: accepted when R is a rotation, ``[t]x R`` equals the
    essential matrix closest to E up to scale and sign, and more than half the case's points
    triangulate in front of both cameras (the four poses of E share the first two properties;
    only one has the third). ``t`` may have any positive length. Compared entry by entry (the
    task asks for |t| = 1) on public cases and to name a mistake."""

    @property
    def describe(self) -> str:
        """Say how values are compared, for the feedback."""
        return ("by what the pose is: R a rotation, [t]x R equal to E's closest essential "
                "matrix up to scale, and the "
                "points triangulated in front of both cameras")

    def accepts(self, got, expected, case) -> bool:
        """Whether ``got`` is the pose of the case's E that sees its points in front."""
        pose = np.asarray(got, dtype=float)
        if pose.shape != (3, 4) or not np.all(np.isfinite(pose)):
            return False
        R, t = pose[:, :3], pose[:, 3]
        if not _is_rotation(R) or np.linalg.norm(t) == 0.0:
            return False
        E, K1, K2, x1, x2 = (np.asarray(a, dtype=float) for a in case["args"])
        U, _, Vt = np.linalg.svd(E)
        essential = U @ np.diag([1.0, 1.0, 0.0]) @ Vt   # the closest essential matrix
        t_cross = np.cross(np.eye(3), t)          # row i is e_i x t: the matrix [t]x
        if not pc.projectively_equal(t_cross @ R, essential, rtol=1e-6, atol=1e-9):
            return False
        q1, q2 = np.linalg.solve(K1, _h(x1).T).T, np.linalg.solve(K2, _h(x2).T).T
        d1, d2 = _depths(R, t / np.linalg.norm(t), q1, q2)
        return bool(np.mean((d1 > 0) & (d2 > 0)) > 0.5)


def _pose_residuals(R, t, K, X, pixels):
    x = (X @ R.T + t) @ K.T
    return (x[:, :2] / x[:, 2:] - pixels).ravel()


@functools.lru_cache(maxsize=256)
def _least_reprojection(key: str) -> tuple:
    """The least sum of squared reprojection errors of any pose of the case's camera, and the
    noise variance it implies, ``SSR / (2N - 6)`` (refined from the reference's PnP)."""
    K, X, pixels = (np.asarray(a, dtype=float) for a in json.loads(key))
    R0, t0 = pc.pnp(K, X, pixels)

    def residuals(p):
        return _pose_residuals(_rotvec(p[:3]) @ R0, p[3:], K, X, pixels)

    r = residuals(_least_squares(residuals, np.r_[np.zeros(3), t0]))
    least = float(r @ r)
    return least, least / (len(r) - 6)


@dataclass(frozen=True)
class PoseReprojects(Allclose):
    """``[R | t]`` of a camera with known K from the case's noisy 3D-2D correspondences:
    accepted when R is a rotation, every point is in front, and the sum of squared reprojection
    errors is at most the least any pose reaches plus :data:`POSE_EXCESS_SIGMAS2` noise
    variances. Compared entry by entry on noiseless public scenes and to name a mistake."""

    @property
    def describe(self) -> str:
        """Say how values are compared, for the feedback."""
        return ("by what the pose is for: R a rotation, and squared reprojection errors at most "
                f"{POSE_EXCESS_SIGMAS2:g} noise variances above the best pose's")

    def accepts(self, got, expected, case) -> bool:
        """Whether ``got`` is a pose that reprojects the case's points well enough."""
        pose = np.asarray(got, dtype=float)
        if pose.shape != (3, 4) or not np.all(np.isfinite(pose)):
            return False
        R, t = pose[:, :3], pose[:, 3]
        K, X, pixels = (np.asarray(a, dtype=float) for a in case["args"])
        if not _is_rotation(R) or np.any(X @ R[2] + t[2] <= 0):
            return False
        r = _pose_residuals(R, t, K, X, pixels)
        least, variance = _least_reprojection(json.dumps(case["args"]))
        return float(r @ r) <= least * (1.0 + ROUNDING) + POSE_EXCESS_SIGMAS2 * variance


# -- scenes and cases -------------------------------------------------------------------------

def _scene(rng, n: int):
    """Two cameras on a cloud of ``n`` points, and the pose from camera 1 to camera 2 in the
    library's convention (x_c2 = R x_c1 + t)."""
    cams, X = two_cameras_on_points(rng, n)
    (_, R1, C1), (_, R2, C2) = cams
    R, t = R2 @ R1.T, R2 @ (C1 - C2)
    return cams, X, R, t


def _noisy(pixels, rng, noise):
    return np.round(pixels + rng.normal(0.0, noise, pixels.shape), 2) if noise else pixels


def _cases_from_pose(rng):
    cases = []
    for _ in range(4):
        t = rng.normal(size=3)
        cases.append({"args": [gen.calibration(rng).tolist(), gen.calibration(rng).tolist(),
                               axis_angle(rng, 0.6).tolist(), np.round(t, 3).tolist()]})
    return cases


def _cases_from_cameras(rng):
    cases = []
    for _ in range(4):
        cams, *_ = _scene(rng, 3)
        Ps = [pc.projection_matrix(*cam) * rng.choice([-1.0, 1.0]) * rng.uniform(1e-3, 1e-2)
              for cam in cams]
        cases.append({"args": [P.tolist() for P in Ps]})
    return cases


def _cases_epipoles(rng):
    cases = []
    for _ in range(4):
        cams, _, R, t = _scene(rng, 3)
        F = pc.fundamental_matrix(cams[0][0], cams[1][0], R, t)
        cases.append({"args": [(F / np.linalg.norm(F) * rng.uniform(1.0, 10.0)).tolist()]})
    return cases


def _cases_rank_2(rng):
    cases = []
    for _ in range(4):
        F = rng.normal(size=(3, 3))      # full rank, distinct singular values almost surely
        s = np.linalg.svd(F, compute_uv=False)
        if s[1] - s[2] > 0.1 * s[0] and s[2] > 0.05 * s[0]:
            cases.append({"args": [np.round(F, 3).tolist()]})
    while len(cases) < 4:
        cases += _cases_rank_2(rng)[: 4 - len(cases)]
    return cases


def _pixel_pairs(rng, n: int, noise: float):
    cams, X, _, _ = _scene(rng, n)
    x1, x2 = (pc.project(pc.projection_matrix(*cam), X) for cam in cams)
    return [_noisy(x1, rng, noise).tolist(), _noisy(x2, rng, noise).tolist()]


def _cases_eight_point(rng):
    return [{"args": _pixel_pairs(rng, EIGHT_POINT_PAIRS, NOISE)} for _ in range(4)]


def _cases_eight_point_noiseless(rng):
    return [{"args": _pixel_pairs(rng, n, 0.0)} for n in (8, 12, 20)]


def _cases_pose(rng, noise: float = NOISE):
    cases = []
    while len(cases) < 6:        # one pose of four: six cases, so that a guess loses points
        cams, X, R, t = _scene(rng, 10)
        # E as an estimate comes: two different singular values (an exact E's two equal ones
        # leave its SVD's U and V arbitrary in a plane, so that which of the four poses comes
        # first would change with the last digit); its closest essential matrix is the truth
        U, _, Vt = np.linalg.svd(pc.essential_matrix(R, t))
        E = U @ np.diag([1.0, rng.uniform(0.8, 0.95), 0.0]) @ Vt
        E = np.asarray(portable((E * rng.choice([-1.0, 1.0]) * rng.uniform(0.5, 5.0)).tolist()))
        # as ps7 keeps the cases where every sign mistake shows: the first of the four poses
        # numpy's SVD gives (the catalogue's no_cheirality_test) is never the right one here
        first = pose_from_essential_first(E, None, None, None, None)
        if np.allclose(first, np.column_stack([R, t / np.linalg.norm(t)]), atol=1e-6):
            continue
        x1, x2 = (_noisy(pc.project(pc.projection_matrix(*cam), X), rng, noise)
                  for cam in cams)
        cases.append({"args": [E.tolist(), cams[0][0].tolist(), cams[1][0].tolist(),
                               x1.tolist(), x2.tolist()]})
    return cases


def _cases_conic(rng):
    return [{"args": [gen.calibration(rng).tolist()]} for _ in range(4)]


def _cases_vanishing(rng):
    cases = []
    while len(cases) < 4:
        f = float(np.round(rng.uniform(600.0, 1500.0), 1))
        K = np.array([[f, 0.0, np.round(rng.uniform(560.0, 720.0), 1)],
                      [0.0, f, np.round(rng.uniform(400.0, 560.0), 1)], [0.0, 0.0, 1.0]])
        R = gen.rotation(rng)
        # every world axis at least 20 degrees out of the image plane: finite vanishing points
        # within about 3 focal lengths of the principal point
        if np.all(np.abs(R[2]) > np.sin(np.radians(20.0))):
            v = (K @ R).T
            cases.append({"args": [(p[:2] / p[2]).tolist() for p in v]})
    return cases


def _pnp_scene(rng, noise: float):
    K = gen.calibration(rng)
    C = rng.normal(size=3)
    C = C / np.linalg.norm(C) * rng.uniform(4.0, 8.0)
    R = look_at(rng, C, rng.normal(0.0, 0.2, 3))
    X = np.round(rng.uniform(-1.0, 1.0, (PNP_POINTS, 3)), 3)
    pixels = _noisy(pc.project(pc.projection_matrix(K, R, C), X), rng, noise)
    return {"args": [K.tolist(), X.tolist(), pixels.tolist()]}


def _cases_pnp(rng):
    return [_pnp_scene(rng, NOISE) for _ in range(4)]


def _cases_pnp_noiseless(rng):
    return [_pnp_scene(rng, 0.0) for _ in range(3)]


#: The stereo rig of the symbolic part: two cameras with the same K (focal length f, principal
#: point p), camera 2 displaced by the baseline b along camera 1's x axis.
f_, b_ = sp.symbols("f b", positive=True)
x1_, y1_, x2_, y2_, px_, py_ = sp.symbols("x1 y1 x2 y2 p_x p_y", real=True)
RANGES = {"f": (300.0, 1500.0), "b": (0.1, 2.0), "p_x": (200.0, 700.0), "p_y": (150.0, 500.0),
          "x1": (0.0, 1280.0), "y1": (0.0, 960.0), "x2": (0.0, 1280.0), "y2": (0.0, 960.0)}


def _epipolar_constraint():
    """h(xi2)^T F h(xi1) of the rig (a 1x1 Matrix, as sympy's product gives it), F = K^-T [t]x
    K^-1 with t = -R C2 = (-b, 0, 0) for R = I."""
    K = sp.Matrix([[f_, 0, px_], [0, f_, py_], [0, 0, 1]])
    t_cross = sp.Matrix([[0, 0, 0], [0, 0, b_], [0, -b_, 0]])
    F = K.inv().T * t_cross * K.inv()
    return (sp.Matrix([[x2_, y2_, 1]]) * F * sp.Matrix([x1_, y1_, 1])).applyfunc(sp.expand)


def _cases_symbolic(rng):
    return gen.subs_cases(rng, RANGES)


#: The causes part 11 names, as the notebook's sympy symbols: the answer is one of them.
CAUSES = ("noise", "coplanar", "normalisation", "too_few", "distortion")
#: The diagnosis of part 11: the target was a plane.
DIAGNOSIS = sp.Symbol("coplanar")


def _cases_diagnosis(rng):
    """Each cause a distinct value, never 0 or 1, in a new order every case: one cause's value
    is right on every case, no other answer on any."""
    cases = []
    for _ in range(3):
        values = rng.permutation(len(CAUSES)) * 10.0 + rng.uniform(2.0, 9.0)
        cases.append({"subs": {c: float(np.round(v, 3)) for c, v in zip(CAUSES, values,
                                                                         strict=True)}})
    return cases


NOTEBOOK.part("ps8_fundamental_from_pose", "fundamental_from_pose", _cases_from_pose,
              Projective(),
              book="epipolar_geometry.html#the-fundamental-matrix")
NOTEBOOK.sympy_part("ps8_epipolar_symbolic", "epipolar_constraint", _epipolar_constraint(),
                    _cases_symbolic, symbolic=RANGES,
                    book="epipolar_geometry.html#the-fundamental-matrix")
NOTEBOOK.part("ps8_fundamental_from_cameras", "fundamental_from_cameras", _cases_from_cameras,
              Projective(),
              book="epipolar_geometry.html#the-fundamental-matrix")
# each epipole up to its own scale: an epipole at infinity (sideways motion) has no w = 1 form
NOTEBOOK.part("ps8_epipoles", "epipoles", _cases_epipoles, Projective(axis=-1),
              book="epipolar_geometry.html#epipoles-and-epipolar-lines")
NOTEBOOK.part("ps8_enforce_rank_2", "enforce_rank_2", _cases_rank_2, Projective(),
              book="epipolar_geometry.html#estimating-f-the-eight-point-algorithm-and-rank-2")
NOTEBOOK.part("ps8_eight_point", "eight_point", _cases_eight_point,
              EpipolarFit(rtol=1e-6, atol=1e-9), public_make_cases=_cases_eight_point_noiseless,
              book="epipolar_geometry.html#estimating-f-the-eight-point-algorithm-and-rank-2")
NOTEBOOK.part("ps8_pose_from_essential", "pose_from_essential", _cases_pose,
              CheiralPose(rtol=1e-6, atol=1e-6),
              public_make_cases=functools.partial(_cases_pose, noise=0.0),
              book="epipolar_geometry.html#from-e-back-to-the-cameras-four-poses-and-cheirality")
NOTEBOOK.part("ps8_absolute_conic", "absolute_conic", _cases_conic, Projective(),
              book="calibration_practice.html#sec-absolute-conic")
# square pixels and zero skew: K is unique with K[2, 2] = 1
NOTEBOOK.part("ps8_calibration_from_vanishing", "calibration_from_vanishing", _cases_vanishing,
              Allclose(rtol=1e-6, atol=1e-6),
              book="calibration_practice.html#sec-vanishing-calibration")
NOTEBOOK.part("ps8_pnp", "pnp_pose", _cases_pnp, PoseReprojects(rtol=1e-6, atol=1e-6),
              public_make_cases=_cases_pnp_noiseless,
              book="calibration_practice.html#sec-pnp")
NOTEBOOK.sympy_part("ps8_diagnosis", "diagnosis", DIAGNOSIS, _cases_diagnosis,
                    book="calibration.html#sec-dlt-degenerate")
