"""ps7_calibration: calibrate a camera from 3D-2D correspondences (normalised DLT, RQ, errors).

The hidden scenes are a calibration target seen by a random camera, with pixel noise: a 400 mm
box of 30 points whose corner is 1.5-2.5 m from the world origin (coordinates in mm, as a
measured rig would have them), seen by a camera with focal lengths of 1000-1600 pixels and its
principal point near (640, 480). Two of a case list's four scenes are near (1.5-2.5 m, noise
0.5 px), two far (5-7 m, noise 4 px: where the book shows the plain DLT falling apart).

K, R and C are graded on other scenes, where the data determine them: a 1 m box seen from 2-3
m (it fills most of the image), noise 0.5 px. On the 400 mm box a small field of view lets the
focal length trade against the distance and the principal point against the rotation, so
every plausible K reprojects within the bound (the K of another scene passed 3 of 4 cases,
and values pasted from an earlier attempt earned points); on the 1 m box the K of another
scene passed none of 24 trials.

An estimate from noisy data is not unique, so the parts on those scenes grade what the answer
is for (:mod:`coursecheck.properties`): the camera reprojects the data within a noise-scaled
margin of the best camera's squared errors, the RMS error is one such a camera has, and K, R
and C are each the factor of such a camera. ``tests/test_exercises_alternatives.py`` grades
other correct estimators (all three equations of x x PX = 0, np.linalg.eigh instead of the
SVD, a least-squares refinement, scipy.linalg.rq) and the catalogued mistakes on them over
many seeds. Most of the self-check's public scenes are noiseless: there every correct method
returns the same camera, compared by value (``EXACT_*``). The camera and its RMS error are also
self-checked on one far noisy scene, by the bound the hidden tests apply, shipped with it.
"""

import numpy as np
import projective_camera as pc
import sympy as sp
from projective_camera import normalization_matrix, reprojection_errors

from .. import generators as gen
from ..compare import Allclose, Projective
from ..properties import NearScene, ReprojectionRms, Reprojects
from ._notebook import Notebook
from .ps6_two_cameras import look_at

NOTEBOOK = Notebook(__name__)
NOTEBOOK.library(normalization_matrix, reprojection_errors)


# The functions that the calibration parts chain call no other notebook function themselves
# (the DLT normalises, the decompositions factor, each on its own): a part's ``uses`` is then
# exactly what its solution cell calls, one level deep.
@NOTEBOOK.function
def dlt_projection(X, pixels):
    # the notebook's solution step by step, sign included: the SVD's sign decides whether
    # det M < 0, which the sign mistakes of the decomposition depend on
    X, pixels = np.asarray(X, dtype=float), np.asarray(pixels, dtype=float)
    U, T = pc.normalization_matrix(X), pc.normalization_matrix(pixels)
    Xh = np.hstack([X, np.ones((len(X), 1))]) @ U.T
    xh = np.hstack([pixels, np.ones((len(pixels), 1))]) @ T.T
    zero = np.zeros_like(Xh)
    A = np.vstack([np.hstack([Xh, zero, -xh[:, :1] * Xh]),
                   np.hstack([zero, Xh, -xh[:, 1:2] * Xh])])
    return np.linalg.solve(T, np.linalg.svd(A)[2][-1].reshape(3, 4)) @ U


@NOTEBOOK.function
def calibration_from_camera(P):
    return pc.decompose_projection(P)[0]


@NOTEBOOK.function
def rotation_from_camera(P):
    return pc.decompose_projection(P)[1]


@NOTEBOOK.function
def calibrated_K(X, pixels):
    return calibration_from_camera(dlt_projection(X, pixels))


@NOTEBOOK.function
def calibrated_R(X, pixels):
    return rotation_from_camera(dlt_projection(X, pixels))


@NOTEBOOK.function
def calibrated_C(X, pixels):
    P = dlt_projection(X, pixels)
    return np.linalg.solve(P[:, :3], -P[:, 3])


@NOTEBOOK.function
def rms_error(X, pixels):
    errors = reprojection_errors(dlt_projection(X, pixels), X, pixels)
    return np.sqrt(np.mean(errors ** 2))


#: Pixel noise of the near hidden scenes (standard deviation, pixels).
NOISE = 0.5
#: The far scenes: distance from the box's centre (mm) and pixel noise.
FAR, FAR_NOISE = (5000.0, 7000.0), 4.0
#: The scenes K, R and C are graded on: distance (mm) and the box's size (mm).
DETERMINED, DETERMINED_SIZE = (2000.0, 3000.0), 1000.0

#: Comparison by value, for the noiseless public scenes and for naming a catalogued mistake
#: (an output equal to the mistake's): every correct method agrees there up to rounding, which
#: the DLT's SVD keeps below 1e-9 relative on these scenes (1e-6 leaves a margin of 1000).
EXACT_P = Projective(rtol=1e-6, atol=1e-8)
EXACT_K = Allclose(rtol=1e-6, atol=1e-6)
EXACT_R = Allclose(rtol=0.0, atol=1e-6)
EXACT_C = Allclose(rtol=1e-6, atol=1e-4)
EXACT_RMS = Allclose(rtol=1e-6, atol=1e-6)


def scene(rng, n: int = 30, noise: float = NOISE, distance=(1500.0, 2500.0),
          size: float = 400.0):
    """Return ``K, R, C, X, pixels`` of one calibration scene (X in mm, pixels noisy; the
    camera ``distance`` mm from the centre of a box of ``size`` mm)."""
    fx = rng.uniform(1000.0, 1600.0)
    K = np.array([[fx, rng.uniform(-2.0, 2.0), rng.uniform(600.0, 680.0)],
                  [0.0, fx * rng.uniform(0.97, 1.03), rng.uniform(440.0, 520.0)],
                  [0.0, 0.0, 1.0]])
    corner = rng.uniform([1500.0, 500.0, 300.0], [2500.0, 1500.0, 700.0])
    centre = corner + size / 2
    v = rng.normal(size=3)
    C = centre + v / np.linalg.norm(v) * rng.uniform(*distance)
    R = look_at(rng, C, centre + rng.normal(0.0, 50.0, 3))
    X = np.round(corner + rng.uniform(0.0, size, (n, 3)), 1)
    pixels = pc.project(pc.projection_matrix(K, R, C), X) + rng.normal(0.0, noise, (n, 2))
    # noiseless pixels at full precision: rounding them would be noise of 0.003 px
    return K, R, C, X, np.round(pixels, 2) if noise else pixels


def _cases_scenes(rng):
    scenes = [scene(rng), scene(rng), scene(rng, noise=FAR_NOISE, distance=FAR),
              scene(rng, noise=FAR_NOISE, distance=FAR)]
    return [{"args": [X.tolist(), x.tolist()]} for *_, X, x in scenes]


def _cases_determined(rng):
    """Four scenes whose data determine K, R and C (see the module's docstring)."""
    scenes = [scene(rng, distance=DETERMINED, size=DETERMINED_SIZE) for _ in range(4)]
    return [{"args": [X.tolist(), x.tolist()]} for *_, X, x in scenes]


def _cases_noiseless(rng):
    scenes = [scene(rng, noise=0.0), scene(rng, noise=0.0, distance=FAR),
              scene(rng, noise=0.0, distance=DETERMINED, size=DETERMINED_SIZE)]
    return [{"args": [X.tolist(), x.tolist()]} for *_, X, x in scenes]


def _cases_public_scenes(rng):
    """The noiseless scenes, then one far noisy scene like the hidden ones: there the
    self-check judges the camera (its RMS error) by the bound it ships, as the hidden tests do
    (:func:`coursecheck.properties.public_bound`), and the plain DLT falls outside it."""
    far = scene(rng, noise=FAR_NOISE, distance=FAR)
    return _cases_noiseless(rng) + [{"args": [far[3].tolist(), far[4].tolist()]}]


def _cases_normalization(rng):
    cases = []
    for n, dim, scale in ((5, 2, 1000.0), (4, 3, 2000.0), (6, 2, 50.0), (5, 3, 10.0)):
        offset = rng.uniform(-scale, scale, dim)
        points = offset + rng.uniform(0.0, scale / 2, (n, dim))
        cases.append({"args": [np.round(points, 2).tolist()]})
    return cases


def _raw_signs_mixed(M) -> bool:
    """Whether RQ built from numpy's QR, as the notebook suggests, gives a K whose diagonal
    has both signs before the signs are fixed: then every sign mistake shows (with all three
    negative, dividing by K[2, 2] would repair K by accident)."""
    J = np.flipud(np.eye(3))
    signs = np.sign(np.diag(np.linalg.qr((J @ M).T)[1]))
    return bool(np.any(signs > 0) and np.any(signs < 0))


def _cases_camera(rng):
    cases = []
    while len(cases) < 4:
        # det M < 0, the case that needs care, every time (the visible test has det M > 0)
        K, R, C = scene(rng, n=6)[:3]
        P = -rng.uniform(1e-4, 1e-3) * pc.projection_matrix(K, R, C)
        if _raw_signs_mixed(-P[:, :3]):
            cases.append({"args": [P.tolist()]})
    return cases


def _cases_reprojection(rng):
    cases = []
    for n in (5, 3, 4, 6):
        K, R, C, X, x = scene(rng, n=n, noise=3.0)
        P = pc.projection_matrix(K, R, C) * rng.uniform(1e-4, 1e-3)
        cases.append({"args": [P.tolist(), X.tolist(), x.tolist()]})
    return cases


def _dlt_rows():
    """The first two components of h(xi) x P h(X) as rows acting on p = (p1; p2; p3), with the
    homogeneous pixel h(xi) = (x, y, w): [0, -w X^T, y X^T; w X^T, 0, -x X^T]."""
    x, y, w = sp.symbols("x y w")
    Xh = sp.Matrix([sp.symbols("X1:5")])
    zero = sp.zeros(1, 4)
    return sp.Matrix([[zero, -w * Xh, y * Xh], [w * Xh, zero, -x * Xh]])


#: Where the symbolic part's sample points lie: a pixel (x, y) and a w of either sign, a world
#: point of either sign. The rows are polynomials: no denominator to keep away from 0.
RANGES = {"x": (0.0, 1000.0), "y": (0.0, 1000.0), "w": (0.5, 2.0, True),
          **{f"X{i}": (0.0, 3.0, True) for i in range(1, 5)}}


def _cases_symbolic(rng):
    return gen.subs_cases(rng, RANGES)


NOTEBOOK.part("ps7_normalization_matrix", "normalization_matrix", _cases_normalization,
              Allclose(),
              book="calibration.html#sec-dlt-normalisation")
NOTEBOOK.part("ps7_dlt_projection", "dlt_projection", _cases_scenes, Reprojects(
    rtol=EXACT_P.rtol, atol=EXACT_P.atol), public_make_cases=_cases_public_scenes,
              book="calibration.html#sec-dlt-equations")
# K with a positive diagonal and K[2, 2] = 1, R with det +1: the factors are unique.
NOTEBOOK.part("ps7_camera_K", "calibration_from_camera", _cases_camera,
              Allclose(rtol=1e-6, atol=1e-8),
              book="camera_models.html#sec-rq")
NOTEBOOK.part("ps7_camera_R", "rotation_from_camera", _cases_camera,
              Allclose(rtol=1e-6, atol=1e-8),
              book="camera_models.html#sec-rq")
NOTEBOOK.part("ps7_reprojection_errors", "reprojection_errors", _cases_reprojection,
              Allclose(rtol=1e-6, atol=1e-6),
              book="calibration.html#sec-reprojection-error")
NOTEBOOK.part("ps7_calibrate_K", "calibrated_K", _cases_determined,
              NearScene(rtol=EXACT_K.rtol, atol=EXACT_K.atol, quantity="K"),
              public_make_cases=_cases_noiseless,
              book="camera_models.html#sec-rq")
NOTEBOOK.part("ps7_calibrate_R", "calibrated_R", _cases_determined,
              NearScene(rtol=EXACT_R.rtol, atol=EXACT_R.atol, quantity="R"),
              public_make_cases=_cases_noiseless,
              book="camera_models.html#sec-rq")
NOTEBOOK.part("ps7_calibrate_C", "calibrated_C", _cases_determined,
              NearScene(rtol=EXACT_C.rtol, atol=EXACT_C.atol, quantity="C"),
              public_make_cases=_cases_noiseless,
              book="camera_models.html#sec-rq")
NOTEBOOK.part("ps7_rms_error", "rms_error", _cases_scenes, ReprojectionRms(
    rtol=EXACT_RMS.rtol, atol=EXACT_RMS.atol), public_make_cases=_cases_public_scenes,
              book="calibration.html#sec-reprojection-error")
NOTEBOOK.sympy_part("ps7_dlt_rows_symbolic", "A_point", _dlt_rows(), _cases_symbolic,
                    symbolic=RANGES,
                    book="calibration.html#sec-dlt-equations")
