"""ps6_two_cameras: relative pose, the homography of a rotating camera, rays and triangulation."""

import numpy as np
import projective_camera as pc
import sympy as sp
from projective_camera import ray_midpoint, relative_pose, triangulate

from .. import generators as gen
from ..compare import Allclose, Projective
from ._notebook import Notebook

NOTEBOOK = Notebook(__name__)
NOTEBOOK.library(relative_pose, ray_midpoint, triangulate)


@NOTEBOOK.function
def rotation_homography(P1, P2):
    # P2 = M2 M1^-1 P1 when both cameras share their centre: the left 3x3 blocks say it all
    P1, P2 = np.asarray(P1, dtype=float), np.asarray(P2, dtype=float)
    return P2[:, :3] @ np.linalg.inv(P1[:, :3])


@NOTEBOOK.function
def pixels_in_rotated_view(P1, P2, pixels):
    P1, P2 = np.asarray(P1, dtype=float), np.asarray(P2, dtype=float)
    x = pc.to_homogeneous(np.asarray(pixels, dtype=float)) @ rotation_homography(P1, P2).T
    # the ray of h(xi) points in front of camera 1 along sign(det M1) M1^-1 h(xi), and camera 2
    # sees a point in front when sign(det M2) w2 > 0: P and -P are the same camera
    depth_sign = np.sign(np.linalg.det(P1[:, :3]) * np.linalg.det(P2[:, :3])) * x[:, 2]
    return pc.from_homogeneous(x[depth_sign > 0])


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


def cameras_sharing_a_centre(rng, turn: np.ndarray, signs=(1.0, 1.0)):
    """Two cameras ``P = s K R [I | -C]`` with one centre C, camera 2 turned from camera 1 by
    ``turn`` (camera 2's frame = turn times camera 1's), each multiplied by its sign in
    ``signs`` times a scale in [0.5, 3]. Returns ``P1, P2, K1, R1, R2``."""
    C, R1 = gen.center(rng), gen.rotation(rng)
    K1, K2 = gen.calibration(rng), gen.calibration(rng)
    R2 = turn @ R1
    P1, P2 = (sign * rng.uniform(0.5, 3.0) * pc.projection_matrix(K, R, C)
              for sign, K, R in zip(signs, (K1, K2), (R1, R2), strict=True))
    return P1, P2, K1, R1, R2


def turn_of_the_axis(rng, low: float, high: float) -> np.ndarray:
    """A rotation about a random axis of the camera's image plane (perpendicular to its optical
    axis) by an angle in [low, high] radians: the optical axis turns by that angle."""
    phi = rng.uniform(0.0, 2.0 * np.pi)
    k = np.array([np.cos(phi), np.sin(phi), 0.0])
    S = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    a = rng.uniform(low, high)
    return np.eye(3) + np.sin(a) * S + (1.0 - np.cos(a)) * S @ S


#: The signs of the two cameras, one pair per hidden case: P and -P are the same camera, and a
#: rule that reads in front / behind from w alone is wrong exactly when det M1 det M2 < 0.
CAMERA_SIGNS = ((1.0, 1.0), (-1.0, 1.0), (1.0, -1.0), (-1.0, -1.0))


def _cases_homography(rng):
    return [{"args": [P.tolist() for P in
                      cameras_sharing_a_centre(rng, axis_angle(rng, 0.6), signs)[:2]]}
            for signs in CAMERA_SIGNS]


def front_and_back_pixels(rng, K1, R1, R2, n: int) -> np.ndarray:
    """``n`` pixels of camera 1 (within 56 degrees of its axis), at least one whose ray camera
    2 sees and one behind it, none within 11.5 degrees of camera 2's image plane (their pixels
    would lie far off any image)."""
    while True:
        xi = image_pixels(rng, K1, 4 * n, field=1.5)
        rays = np.linalg.solve(K1, pc.to_homogeneous(xi).T).T @ R1   # world, in front of 1
        cos = (rays @ R2[2]) / np.linalg.norm(rays, axis=1)
        xi, cos = xi[np.abs(cos) > 0.2], cos[np.abs(cos) > 0.2]
        if np.any(cos > 0) and np.any(cos < 0) and len(xi) >= n:
            # the first ray in front and the first behind, then the others as they came
            first = [np.flatnonzero(cos > 0)[0], np.flatnonzero(cos < 0)[0]]
            others = [i for i in range(len(xi)) if i not in first]
            return xi[rng.permutation(first + others[:n - 2])]


def _cases_rotated_view(rng):
    cases = []
    for n, signs in zip((4, 3, 5, 6), CAMERA_SIGNS, strict=True):
        # a turn of 75-105 degrees puts camera 2's axis across camera 1's wide cone of rays
        P1, P2, K1, R1, R2 = cameras_sharing_a_centre(rng, turn_of_the_axis(rng, 1.3, 1.83),
                                                     signs)
        cases.append({"args": [P1.tolist(), P2.tolist(),
                               front_and_back_pixels(rng, K1, R1, R2, n).tolist()]})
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


def _homography_symbolic():
    """The H with P2 = H P1 exactly for P1 = K1 [I | -C], P2 = K2 R [I | -C]: K2 R K1^-1."""
    f1, g1, u1, v1, f2, g2, u2, v2, k1, k2 = sp.symbols("f1 g1 u1 v1 f2 g2 u2 v2 k1 k2")
    K1 = sp.Matrix([[f1, k1, u1], [0, g1, v1], [0, 0, 1]])
    K2 = sp.Matrix([[f2, k2, u2], [0, g2, v2], [0, 0, 1]])
    return K2 * sp.Matrix(3, 3, sp.symbols("r1:4(1:4)")) * K1.inv()


#: Where the symbolic part's sample points lie: focal lengths and principal points positive
#: (the notebook declares them so), skews and the nine entries of R of either sign; the centre
#: C is sampled too, so that an answer in which C cancels only after simplifying is still read.
RANGES = {**{name: (400.0, 1200.0) for name in ("f1", "g1", "f2", "g2")},
          **{name: (100.0, 500.0) for name in ("u1", "v1", "u2", "v2")},
          "k1": (0.0, 2.0, True), "k2": (0.0, 2.0, True),
          **{f"r{i}{j}": (0.0, 1.0, True) for i in range(1, 4) for j in range(1, 4)},
          **{f"C{i}": (0.0, 2.0, True) for i in range(1, 4)}}


def _cases_symbolic(rng):
    return gen.subs_cases(rng, RANGES)


# the rigid transform itself, last row (0, 0, 0, 1), as the visible tests ask: entry by entry
NOTEBOOK.part("ps6_relative_pose", "relative_pose", _cases_relative_pose, Allclose(),
              book="two_cameras.html#the-rigid-transformation-g")
NOTEBOOK.part("ps6_rotation_homography", "rotation_homography", _cases_homography,
              Projective(),
              book="homographies.html#sec-rotation-homography")
NOTEBOOK.part("ps6_pixels_in_rotated_view", "pixels_in_rotated_view", _cases_rotated_view,
              Allclose(rtol=1e-6, atol=1e-6),
              book="homographies.html#sec-pixels-rotated-view")
NOTEBOOK.part("ps6_ray_directions", "ray_directions", _cases_ray_directions, Allclose(),
              book="camera_anatomy.html#sec-back-projection")
NOTEBOOK.part("ps6_ray_midpoint", "ray_midpoint", _cases_midpoint, Allclose(),
              book="camera_anatomy.html#sec-back-projection")
NOTEBOOK.part("ps6_triangulate", "triangulate", _cases_triangulate,
              Allclose(rtol=1e-6, atol=1e-6),
              book="camera_anatomy.html#sec-back-projection")
NOTEBOOK.part("ps6_ray_angle", "ray_angle", _cases_ray_angle, Allclose(),
              book="camera_anatomy.html#sec-back-projection")
NOTEBOOK.sympy_part("ps6_homography_symbolic", "H_rotation", _homography_symbolic(),
                    _cases_symbolic, symbolic=RANGES,
                    book="homographies.html#sec-rotation-homography")
