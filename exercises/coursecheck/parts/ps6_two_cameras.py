"""ps6_two_cameras: relative pose, the homography of a rotating camera, rays and triangulation."""

import numpy as np
import projective_camera as pc
from projective_camera import ray_midpoint, relative_pose, rotation_homography, triangulate

from .. import generators as gen
from ..compare import Allclose, Projective
from ._notebook import Notebook

NOTEBOOK = Notebook(__name__)
NOTEBOOK.library(relative_pose, rotation_homography, ray_midpoint, triangulate)


@NOTEBOOK.function
def pixels_in_rotated_view(K1, K2, R, pixels):
    return pc.transfer_pixels(rotation_homography(K1, K2, R), pixels)


@NOTEBOOK.function
def ray_directions(K, R, pixels):
    return pc.back_project(K, R, np.zeros(3), pixels)[1]


@NOTEBOOK.function
def ray_angle(K, x1, x2):
    a = pc.canonical_image_coordinates(K, np.hstack([x1, np.ones((len(x1), 1))]))
    b = pc.canonical_image_coordinates(K, np.hstack([x2, np.ones((len(x2), 1))]))
    cos = np.sum(a * b, axis=1) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))
    return np.arccos(np.clip(cos, -1.0, 1.0))


def look_at(rng, C, target):
    """A rotation whose optical axis (third row) points from C to target, random roll."""
    z = np.asarray(target, dtype=float) - C
    z /= np.linalg.norm(z)
    x = np.cross(rng.normal(size=3), z)
    x /= np.linalg.norm(x)
    return np.vstack([x, np.cross(z, x), z])


def axis_angle(rng, max_angle: float) -> np.ndarray:
    """A rotation about a random axis by an angle of up to ``max_angle`` (either sign)."""
    k = rng.normal(size=3)
    k /= np.linalg.norm(k)
    a = rng.uniform(0.2, 1.0) * max_angle * rng.choice([-1.0, 1.0])
    S = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + np.sin(a) * S + (1.0 - np.cos(a)) * S @ S


def image_pixels(rng, K, n: int, field: float = 0.4) -> np.ndarray:
    """Pixels of directions within ``atan(field)`` of the optical axis, rounded to 0.01."""
    x = np.column_stack([rng.uniform(-field, field, (n, 2)), np.ones(n)]) @ K.T
    return np.round(x[:, :2] / x[:, 2:], 2)


def two_cameras_on_points(rng, n: int, baseline=(1.0, 3.0)):
    """Two cameras 6-10 units from a cloud of ``n`` points around the origin."""
    X = rng.uniform(-1.0, 1.0, (n, 3))
    cams = []
    first = rng.normal(size=3)
    first /= np.linalg.norm(first)
    C1 = first * rng.uniform(6.0, 10.0)
    side = np.cross(first, rng.normal(size=3))
    C2 = C1 + side / np.linalg.norm(side) * rng.uniform(*baseline)
    for C in (C1, C2):
        C = np.round(C, 2)
        cams.append((gen.calibration(rng), look_at(rng, C, rng.normal(0.0, 0.2, 3)), C))
    return cams, np.round(X, 3)


def _cases_relative_pose(rng):
    return [{"args": [gen.rotation(rng).tolist(), gen.center(rng).tolist(),
                      gen.rotation(rng).tolist(), gen.center(rng).tolist()]} for _ in range(4)]


def _cases_homography(rng):
    return [{"args": [gen.calibration(rng).tolist(), gen.calibration(rng).tolist(),
                      axis_angle(rng, 0.6).tolist()]} for _ in range(4)]


def _cases_rotated_view(rng):
    cases = []
    for n in (4, 3, 5, 6):
        K1, K2 = gen.calibration(rng), gen.calibration(rng)
        # a small turn keeps every ray of the 22-degree cone in front of the turned camera
        cases.append({"args": [K1.tolist(), K2.tolist(), axis_angle(rng, 0.5).tolist(),
                               image_pixels(rng, K1, n).tolist()]})
    return cases


def _cases_ray_directions(rng):
    cases = []
    for n in (3, 4, 2, 5):
        K = gen.calibration(rng)
        cases.append({"args": [K.tolist(), gen.rotation(rng).tolist(),
                               image_pixels(rng, K, n, field=0.7).tolist()]})
    return cases


def _cases_midpoint(rng):
    cases = []
    for n in (3, 4, 2, 5):
        (_, _, C1), (_, _, C2) = two_cameras_on_points(rng, n)[0]
        X = rng.uniform(-1.0, 1.0, (n, 3))
        # noisy rays: they miss each other, so the midpoint differs from either closest point
        d1 = np.round(X - C1 + rng.normal(0.0, 0.05, (n, 3)), 3)
        d2 = np.round(X - C2 + rng.normal(0.0, 0.05, (n, 3)), 3)
        cases.append({"args": [C1.tolist(), d1.tolist(), C2.tolist(), d2.tolist()]})
    return cases


def _cases_triangulate(rng):
    cases = []
    for n in (3, 4, 5, 2):
        cams, X = two_cameras_on_points(rng, n)
        Ps = [pc.projection_matrix(*cam) for cam in cams]
        pix = [pc.project(P, X) for P in Ps]
        # the exact pixels at full precision: every correct method gives the point back
        cases.append({"args": [Ps[0].tolist(), Ps[1].tolist(), pix[0].tolist(),
                               pix[1].tolist()]})
    return cases


def _cases_ray_angle(rng):
    cases = []
    for n in (3, 4, 2, 5):
        K = gen.calibration(rng)
        cases.append({"args": [K.tolist(), image_pixels(rng, K, n, field=0.6).tolist(),
                               image_pixels(rng, K, n, field=0.6).tolist()]})
    return cases


# the rigid transform itself, last row (0, 0, 0, 1), as the visible tests ask: entry by entry
NOTEBOOK.part("ps6_relative_pose", "relative_pose", _cases_relative_pose, Allclose())
NOTEBOOK.part("ps6_rotation_homography", "rotation_homography", _cases_homography,
              Projective())
NOTEBOOK.part("ps6_pixels_in_rotated_view", "pixels_in_rotated_view", _cases_rotated_view,
              Allclose(rtol=1e-6, atol=1e-6))
NOTEBOOK.part("ps6_ray_directions", "ray_directions", _cases_ray_directions, Allclose())
NOTEBOOK.part("ps6_ray_midpoint", "ray_midpoint", _cases_midpoint, Allclose())
NOTEBOOK.part("ps6_triangulate", "triangulate", _cases_triangulate,
              Allclose(rtol=1e-6, atol=1e-6))
NOTEBOOK.part("ps6_ray_angle", "ray_angle", _cases_ray_angle, Allclose())
