"""Judge an estimate by what it is for, not by the method that produced it.

A camera estimated from noisy 3D-2D correspondences is not unique: the normalised DLT with two
equations per point, the same with all three equations of x x PX = 0, an eigenvector instead of
an SVD, a refinement by least squares... each returns another camera, all of them correct. The
comparisons here therefore grade *properties* of the answer, on the case's own data, against
the smallest sum of squared reprojection errors any camera reaches on it (``SSR_min``, of the
maximum-likelihood camera, found by Levenberg-Marquardt from the reference's DLT):

* **a camera reprojects the data** (:class:`Reprojects`): its sum of squares is at most
  ``SSR_min + EXCESS_SIGMAS2 sigma^2``;
* **an RMS error is that of a sound estimate** (:class:`ReprojectionRms`):
  ``SSR_min <= N rms^2 <= SSR_min + RMS_EXCESS_SIGMAS2 sigma^2`` (tighter, see there);
* **K, R or C is close to the scene's** (:class:`NearScene`): some camera with exactly that K
  (R, C), the other parameters free, reprojects the data within the same bound. Every factor
  of an acceptable camera passes by construction, and the region is the likelihood-ratio
  confidence region of the true camera: tolerances in every direction set by the noise and
  the geometry of that very scene (tight where the data pin a parameter down, loose along
  the focal length / distance trade-off of a far camera), exact on noiseless data.

Why 48.9. Write an estimate's parameters as the maximum-likelihood ones plus ``d``: to first
order its sum of squares exceeds ``SSR_min`` by ``d^T J^T J d`` (J: the Jacobian of the 2N
reprojection errors with respect to the 11 parameters). The true camera, and any estimator
whose deviation from the maximum-likelihood one is at most as large as that estimate's own
error (covariance ``c sigma^2 (J^T J)^-1``, ``c <= 1``: the three-equation DLT has c = 0.3,
measured), exceeds it by ``sigma^2 c chi^2_11``, beyond chi^2_11's upper 1e-6 quantile, 48.9,
once in a million scenes. The noise's variance is estimated from the data,
``sigma^2 = SSR_min / (2N - 11)``, so nothing about the scene generator is assumed.

Each class keeps the entry-by-entry (or up-to-scale) comparison of its base class for
``__call__``: that is what the public self-check compares, on *noiseless* scenes, where every
correct method returns the same camera up to rounding, and what names a catalogued mistake (the
student's output equal to the mistake's). The grader calls :func:`accepts`, which also passes
the case's inputs.
"""

from __future__ import annotations

import functools
import json
import math
from dataclasses import dataclass

import numpy as np

from .compare import Allclose, Projective
from .selfcheck import sum_of_squares  # one computation for the hidden tests and self-check

__all__ = ["EXCESS_SIGMAS2", "NOISELESS_SIGMA", "RMS_EXCESS_SIGMAS2", "NearScene",
           "ReprojectionRms", "Reprojects", "SceneFit", "accepts", "public_bound", "scene_fit",
           "sum_of_squares"]

#: Largest excess of an estimate's sum of squared reprojection errors over the smallest one, in
#: units of the noise's variance: chi^2 with 11 degrees of freedom, upper 1e-6 quantile.
EXCESS_SIGMAS2 = 48.9

#: The same excess for an RMS error alone (:class:`ReprojectionRms`), which comes without its
#: camera: a number in a band as wide as the cameras' (up to 1.41 times the smallest RMS on 30
#: points) could be guessed. 20 keeps every linear DLT (two or three equations per point: at
#: most 13 on 160 measured scenes, ``tests/test_calibration_tolerances.py``) and every refined
#: estimate (less than the DLT's), and keeps the band below 1.2 times the smallest RMS.
RMS_EXCESS_SIGMAS2 = 20.0

#: Relative slack for rounding in the comparisons of sums of squares.
ROUNDING = 1e-9

#: Below this pixel noise (estimated from the data) a scene is noiseless: every correct method
#: returns the same camera there, so the public self-check compares values. Noiseless public
#: scenes reach about 1e-9 px (their points are rounded to 0.1 mm, their pixels are not); a
#: noisy one has 0.5 px or more.
NOISELESS_SIGMA = 1e-3

#: Significant digits of a shipped bound (:func:`public_bound`): an SSR found by a search moves
#: in its last digits from one CPU to another, so the bound is rounded outwards to 9 digits (a
#: relative change of 1e-9, far inside the noise's).
BOUND_DIGITS = 9


def accepts(compare, got, expected, case) -> bool:
    """Grade one case: a property comparison sees the case's inputs, any other compares values.

    Parameters
    ----------
    compare : callable
        The part's comparison.
    got, expected : array_like
        The student's value and the reference's.
    case : dict
        The case (``{"args": [...]}``) both were computed on.

    Returns
    -------
    bool
    """
    judge = getattr(compare, "accepts", None)
    if judge is None:
        return bool(compare(got, expected))
    return bool(judge(got, expected, case))


def _rotation(w):
    """Rodrigues: the rotation by |w| about w (written out in scalars: a search calls it at
    every step, where numpy's small-array calls cost five times as much)."""
    x, y, z = float(w[0]), float(w[1]), float(w[2])
    angle = math.sqrt(x * x + y * y + z * z)
    if angle < 1e-300:
        return np.eye(3)
    x, y, z = x / angle, y / angle, z / angle
    s, c = math.sin(angle), 1.0 - math.cos(angle)
    # I + sin(angle) S + (1 - cos(angle)) S^2, with S = [u]x and S^2 = u u^T - I
    return np.array([[1.0 + c * (x * x - 1.0), c * x * y - s * z, c * x * z + s * y],
                     [c * x * y + s * z, 1.0 + c * (y * y - 1.0), c * y * z - s * x],
                     [c * x * z - s * y, c * y * z + s * x, 1.0 + c * (z * z - 1.0)]])


def _decompose(P):
    """K (positive diagonal, K[2, 2] = 1), R (det +1) and C of a finite camera."""
    from projective_camera import decompose_projection

    return decompose_projection(P)


def _camera(theta, R0):
    fx, s, px, fy, py = theta[:5]
    K = np.array([[fx, s, px], [0.0, fy, py], [0.0, 0.0, 1.0]])
    return _with_centre(K @ (_rotation(theta[5:8]) @ R0), theta[8:11])


def _with_centre(M, C):
    """[M | -M C]."""
    P = np.empty((3, 4))
    P[:, :3] = M
    P[:, 3] = -(M @ C)
    return P


#: dR/dw_i at w = 0: the generators [e_i]x.
_GENERATORS = np.array([[[0.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]],
                        [[0.0, 0.0, 1.0], [0.0, 0.0, 0.0], [-1.0, 0.0, 0.0]],
                        [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]]])


def _rotation_derivatives(w, R=None):
    """dR/dw_i (i = 0, 1, 2) of the Rodrigues rotation R(w), as a (3, 3, 3) array (``R``:
    R(w) itself, when the caller has it already).

    Gallego and Yezzi's form, dR/dw_i = (w_i [w]x + [w x (I - R) e_i]x) R / |w|^2, which at
    w = 0 is [e_i]x. (Written out entry by entry: it runs in every step of a search.)
    """
    w = np.asarray(w, dtype=float)
    w0, w1, w2 = float(w[0]), float(w[1]), float(w[2])
    angle2 = w0 * w0 + w1 * w1 + w2 * w2
    if angle2 < 1e-24:
        return _GENERATORS
    R = _rotation(w) if R is None else R
    V = (np.eye(3) - R).tolist()
    c = [(w1 * V[2][i] - w2 * V[1][i], w2 * V[0][i] - w0 * V[2][i],
          w0 * V[1][i] - w1 * V[0][i]) for i in range(3)]  # w x (column i of V)
    # w_i [w]x + [c_i]x, for i = 0, 1, 2
    S = np.array([[[0.0, -wi * w2 - c2, wi * w1 + c1],
                   [wi * w2 + c2, 0.0, -wi * w0 - c0],
                   [-wi * w1 - c1, wi * w0 + c0, 0.0]]
                  for wi, (c0, c1, c2) in zip((w0, w1, w2), c, strict=True)])
    return S @ R / angle2


def _camera_and_derivatives(theta, R0):
    """:func:`_camera`'s P and its derivatives dP/dtheta_k for the 11 parameters, as a (3, 4)
    and an (11, 3, 4) array (one rotation for both: a search asks for both at each step)."""
    fx, s, px, fy, py = theta[:5]
    K = np.array([[fx, s, px], [0.0, fy, py], [0.0, 0.0, 1.0]])
    Rw = _rotation(theta[5:8])
    R = Rw @ R0
    C = theta[8:11]
    RM = _with_centre(R, C)
    out = np.zeros((11, 3, 4))
    for k, (i, j) in enumerate(((0, 0), (0, 1), (0, 2), (1, 1), (1, 2))):
        out[k, i] = RM[j]  # dK/dK_ij = e_i e_j^T: row i of P gains row j of R M
    dM = K @ (_rotation_derivatives(theta[5:8], Rw) @ R0)  # K dR/dw_i R0, for i = 0, 1, 2
    out[5:8, :, :3] = dM
    out[5:8, :, 3] = -(dM @ C)
    KR = K @ R
    out[8:11, :, 3] = -KR.T  # dP/dC_j: the last column gains -K R e_j
    return _with_centre(KR, C), out


def _residuals(P, Xh, pixels):
    x = Xh @ P.T
    return (x[:, :2] / x[:, 2:] - pixels).ravel()


def _residual_jacobian(P, dP, Xh):
    """The Jacobian of :func:`_residuals` (2N rows, in its order) with respect to parameters
    whose P-derivatives are ``dP`` (k, 3, 4): exact, where finite differences took 12
    evaluations of the residuals per step of the search (most of a ps7 notebook's grading)."""
    x = Xh @ P.T  # (N, 3)
    k = dP.shape[0]
    dx = (Xh @ dP.reshape(3 * k, 4).T).reshape(len(Xh), k, 3)  # dx[n, k] = dP_k X_n
    w = x[:, None, 2:3]
    duv = (dx[:, :, :2] * w - x[:, None, :2] * dx[:, :, 2:]) / (w * w)
    return duv.transpose(0, 2, 1).reshape(-1, k)


def _least_squares(residuals, theta0, jacobian="2-point"):
    """Minimise the sum of squares from ``theta0`` (trust region: on the far scenes' long
    curved valley of focal length against distance, Levenberg-Marquardt needs 3-10 times as
    many evaluations). A search that needs more than 3000 evaluations stops there."""
    from scipy.optimize import least_squares

    return least_squares(residuals, theta0, jac=jacobian, method="trf", x_scale="jac",
                         xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=3000).x


@dataclass(frozen=True)
class SceneFit:
    """The maximum-likelihood camera of one set of correspondences.

    Attributes
    ----------
    ssr : float
        The smallest sum of squared reprojection errors any camera reaches (pixels squared).
    variance : float
        The pixel noise's variance estimated from it, ``ssr / (2N - 11)``.
    theta : ndarray
        The camera's 11 parameters: fx, s, px, fy, py, a rotation vector (0: R is ``R``), C.
    R : ndarray
        Its rotation.
    X, pixels : ndarray
        The data.
    """

    ssr: float
    variance: float
    theta: np.ndarray
    R: np.ndarray
    X: np.ndarray
    pixels: np.ndarray

    @property
    def bound(self) -> float:
        """The largest sum of squares an acceptable camera may have."""
        return self.ssr * (1.0 + ROUNDING) + EXCESS_SIGMAS2 * self.variance

    def profile(self, fixed: slice, value, R=None, start=None) -> float:
        """The smallest sum of squares of a camera whose parameters ``fixed`` are ``value``
        (with ``R`` given: whose rotation is ``R``), the other parameters free, searched from
        the maximum-likelihood camera's and from ``start`` (11 parameters); once a camera
        within :attr:`bound` is found, its sum of squares.

        A search stops at the first camera it evaluates within the bound: that camera is
        the witness the answer needs, and the search's own end could only be as good or
        better (the trust region takes every step that lowers the sum of squares), so the
        verdict is the one the whole search gives, reached sooner."""
        R0 = self.R if R is None else R
        bound, best = self.bound, np.inf
        for theta in (self.theta, start):
            if theta is None or not np.all(np.isfinite(theta)):
                continue
            x0, plain, jacobian = self.search_problem(fixed, value, R0, theta)

            def residuals(x, plain=plain):
                r = plain(x)
                if r @ r <= bound:
                    raise _WithinBound(float(r @ r))
                return r

            try:
                r = residuals(x0)
                r = residuals(_least_squares(residuals, x0, jacobian))
                best = min(best, float(r @ r))
            except _WithinBound as found:
                return found.ssr
        return best

    def search_problem(self, fixed: slice, value, R0, theta):
        """One search of :meth:`profile`: the parameters ``fixed`` held at ``value``, the
        rotation ``R(w) R0``, the others free and started from ``theta`` (11 parameters).

        Returns
        -------
        x0 : ndarray
            The free parameters' start.
        residuals, jacobian : callable
            The reprojection errors of the free parameters, and their exact Jacobian.
        """
        Xh = np.hstack([self.X, np.ones((len(self.X), 1))])
        free = np.ones(11, dtype=bool)
        free[fixed] = False
        full = np.array(theta, dtype=float)
        full[fixed] = value

        def parameters(x):
            t = full.copy()
            t[free] = x
            return t

        def residuals(x):
            return _residuals(_camera(parameters(x), R0), Xh, self.pixels)

        def jacobian(x):
            P, dP = _camera_and_derivatives(parameters(x), R0)
            return _residual_jacobian(P, dP[free], Xh)

        return full[free], residuals, jacobian


class _WithinBound(Exception):  # noqa: N818 - not an error: how a search reports its witness
    """Raised out of :meth:`SceneFit.profile`'s search at a camera within the bound."""

    def __init__(self, ssr: float):
        super().__init__(ssr)
        self.ssr = ssr


def _linear_start(fit: SceneFit, quantity: str, value, R0) -> np.ndarray | None:
    """Parameters of the camera a linear DLT finds with K, R or C held at ``value`` (the other
    start of :meth:`SceneFit.profile`: far from the maximum-likelihood camera, as a far
    scene's C may be, its parameters are a poor start)."""
    from projective_camera import dlt_projection
    from scipy.spatial.transform import Rotation

    X, pixels = fit.X, fit.pixels
    try:
        if quantity == "C":  # x ~ M (X - C): a DLT for the 3x3 M alone, normalised
            from projective_camera import normalization_matrix

            Y = X - value
            Y = Y / np.mean(np.linalg.norm(Y, axis=1))
            T = normalization_matrix(pixels)
            x = np.hstack([pixels, np.ones((len(pixels), 1))]) @ T.T
            zero = np.zeros_like(Y)
            A = np.vstack([np.hstack([Y, zero, -x[:, :1] * Y]),
                           np.hstack([zero, Y, -x[:, 1:2] * Y])])
            M = np.linalg.solve(T, np.linalg.svd(A)[2][-1].reshape(3, 3))
            K, R, _ = _decompose(np.hstack([M, -(M @ value)[:, None]]))
            C = value
        elif quantity == "K":  # K^-1 x ~ R [I | -C] X: the DLT of canonical coordinates
            q = np.linalg.solve(value, np.hstack([pixels, np.ones((len(pixels), 1))]).T).T
            K, (_, R, C) = value, _decompose(dlt_projection(X, q[:, :2] / q[:, 2:]))
        else:  # x ~ K [I | -R C] (R X): the DLT of the rotated points
            K, _, C_rotated = _decompose(dlt_projection(X @ value.T, pixels))
            R, C = value, value.T @ C_rotated
    except (ValueError, np.linalg.LinAlgError):
        return None
    w = Rotation.from_matrix(R @ R0.T).as_rotvec()
    return np.array([K[0, 0], K[0, 1], K[0, 2], K[1, 1], K[1, 2], *w, *C])


@functools.lru_cache(maxsize=256)
def _fit(key: str) -> SceneFit:
    X, pixels, start = (np.asarray(a, dtype=float) for a in json.loads(key))
    Xh = np.hstack([X, np.ones((len(X), 1))])
    K0, R0, C0 = _decompose(start)
    theta0 = np.array([K0[0, 0], K0[0, 1], K0[0, 2], K0[1, 1], K0[1, 2], 0.0, 0.0, 0.0, *C0])

    def residuals(theta):
        return _residuals(_camera(theta, R0), Xh, pixels)

    def jacobian(theta):
        return _residual_jacobian(*_camera_and_derivatives(theta, R0), Xh)

    theta = _least_squares(residuals, theta0, jacobian)
    r = residuals(theta)
    R = _rotation(theta[5:8]) @ R0
    theta[5:8] = 0.0
    ssr = float(r @ r)
    return SceneFit(ssr, ssr / (len(r) - len(theta)), theta, R, X, pixels)


def scene_fit(X, pixels, start) -> SceneFit:
    """The maximum-likelihood camera of ``X`` and ``pixels``, refined from the camera ``start``
    (the reference's DLT estimate); cached, since every part of a scene asks for it."""
    key = json.dumps([np.asarray(a, dtype=float).tolist() for a in (X, pixels, start)])
    return _fit(key)


def _start(X, pixels):
    from projective_camera import dlt_projection

    return dlt_projection(X, pixels)


def _data(case):
    X, pixels = (np.asarray(a, dtype=float) for a in case["args"][:2])
    return X, pixels, scene_fit(X, pixels, _start(X, pixels))


def _outwards(value: float, up: bool) -> float:
    """``value`` rounded to :data:`BOUND_DIGITS` significant digits, up or down."""
    if value <= 0.0:
        return 0.0
    step = 10.0 ** (np.floor(np.log10(value)) - BOUND_DIGITS + 1)
    # printed back to its digits: the stepped value written as the decimal it stands for
    return float(f"{(np.ceil if up else np.floor)(value / step) * step:.{BOUND_DIGITS}g}")


def public_bound(compare, case) -> dict | None:
    """What a self-check needs to judge an answer on a noisy public scene as the hidden tests
    do, with numpy alone: for :class:`Reprojects` the largest sum of squared reprojection
    errors an acceptable camera has, for :class:`ReprojectionRms` the band of sound RMS errors.

    Parameters
    ----------
    compare : callable
        A part's comparison.
    case : dict
        A public case, ``{"args": [X, pixels]}``.

    Returns
    -------
    bound : dict or None
        ``{"type": "ssr", "max": ..., "best": ..., "sigma": ...}`` or ``{"type": "rms", "min":
        ..., "max": ..., "sigma": ...}`` (pixels squared, pixels), rounded outwards; None for
        another comparison or for a noiseless scene (:data:`NOISELESS_SIGMA`), where values are
        compared.
    """
    if not isinstance(compare, Reprojects | ReprojectionRms):
        return None
    X, _, fit = _data(case)
    sigma = float(np.sqrt(fit.variance))
    if sigma < NOISELESS_SIGMA:
        return None
    shown = float(f"{sigma:.3g}")
    if isinstance(compare, Reprojects):
        return {"type": "ssr", "max": _outwards(fit.bound, up=True),
                "best": _outwards(fit.ssr, up=False), "sigma": shown}
    low, high = _rms_band(fit, len(X))
    return {"type": "rms", "min": _outwards(np.sqrt(low), up=False),
            "max": _outwards(np.sqrt(high), up=True), "sigma": shown}


def _rms_band(fit: SceneFit, n: int) -> tuple[float, float]:
    """The squared RMS errors a sound estimate can have on ``n`` points: (low, high)."""
    low = fit.ssr / n * (1.0 - ROUNDING)
    high = (fit.ssr * (1.0 + ROUNDING) + RMS_EXCESS_SIGMAS2 * fit.variance) / n
    return low, high


@dataclass(frozen=True)
class Reprojects(Projective):
    """A camera estimated from the case's correspondences: graded by how well it reprojects
    them (within ``EXCESS_SIGMAS2`` noise variances of the best camera's sum of squares)."""

    @property
    def describe(self) -> str:
        """Say how values are compared, for the feedback."""
        return ("by what the camera is for: its squared reprojection errors may exceed the "
                f"best camera's by at most {EXCESS_SIGMAS2:g} times the pixel noise's variance")

    def accepts(self, got, expected, case) -> bool:
        """Whether the camera ``got`` reprojects the case's points well enough."""
        X, pixels, fit = _data(case)
        return sum_of_squares(got, X, pixels) <= fit.bound


@dataclass(frozen=True)
class ReprojectionRms(Allclose):
    """The RMS reprojection error of a camera estimated from the case's correspondences: any
    value that an acceptable camera (see :class:`Reprojects`) can have."""

    @property
    def describe(self) -> str:
        """Say how values are compared, for the feedback."""
        return ("as the RMS error of a sound estimate: at least the best camera's, and its "
                f"square at most {RMS_EXCESS_SIGMAS2:g} noise variances / N above")

    def accepts(self, got, expected, case) -> bool:
        """Whether ``got`` is an RMS error some acceptable camera has on the case's data."""
        value = np.asarray(got, dtype=float)
        if value.shape != ():
            return False
        X, _, fit = _data(case)
        low, high = _rms_band(fit, len(X))
        return bool(low <= float(value) ** 2 <= high)


@dataclass(frozen=True)
class NearScene(Allclose):
    """K, R or C calibrated from the case's correspondences: accepted when some camera with
    exactly that factor reprojects the data as well as an acceptable camera must.

    Parameters
    ----------
    quantity : str
        ``"K"`` (K[2, 2] must be 1 and the entries below the diagonal 0; its five others are
        held), ``"R"`` (a rotation) or ``"C"`` (the centre).
    """

    quantity: str = "K"

    @property
    def describe(self) -> str:
        """Say how values are compared, for the feedback."""
        return ("by how close it is to the scene's camera: some camera with exactly this "
                f"{self.quantity} reprojects the data within {EXCESS_SIGMAS2:g} noise "
                "variances of the best camera's squared errors")

    def accepts(self, got, expected, case) -> bool:
        """Whether some camera with exactly ``got`` as its K (R, C) reprojects the case's
        points as well as an acceptable camera must (cached: naming a mistake asks again for
        the mistake's output on every failing case of every answer)."""
        value = np.asarray(got, dtype=float)
        if value.size > 9 or not np.all(np.isfinite(value)):
            return False
        return _near_scene(self.quantity, json.dumps(value.tolist()),
                           json.dumps(case["args"][:2]))


@functools.lru_cache(maxsize=1024)
def _near_scene(quantity: str, value_key: str, case_key: str) -> bool:
    """:meth:`NearScene.accepts` on JSON keys."""
    value = np.asarray(json.loads(value_key), dtype=float)
    _, _, fit = _data({"args": json.loads(case_key)})
    if quantity == "K":
        if value.shape != (3, 3):
            return False
        scale = max(abs(value[0, 0]), 1.0)
        structure = abs(value[2, 2] - 1.0) + np.abs(value[[1, 2, 2], [0, 0, 1]]).sum()
        if structure > 1e-9 * scale:
            return False
        fixed, held, R = slice(0, 5), value[[0, 0, 0, 1, 1], [0, 1, 2, 1, 2]], None
    elif quantity == "R":
        if value.shape != (3, 3) or not np.allclose(value @ value.T, np.eye(3), atol=1e-6) \
                or np.linalg.det(value) < 0:
            return False
        fixed, held, R = slice(5, 8), 0.0, value
    else:
        if value.shape != (3,):
            return False
        fixed, held, R = slice(8, 11), value, None
    start = _linear_start(fit, quantity, value, fit.R if R is None else R)
    return fit.profile(fixed, held, R=R, start=start) <= fit.bound
