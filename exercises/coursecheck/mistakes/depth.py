"""Mistakes in the depth of a point in front of a camera given at any scale and sign.

For ``P = k K R [I | -C]`` (``K33 = 1``) the third homogeneous coordinate of a point's image is
``w = k r3 . (X - C)``, and the third row of M is ``m3 = k r3``: the depth ``r3 . (X - C)`` is
``sign(det M) w / ||m3||`` (Hartley & Zisserman, section 6.2.3). Each mistake below keeps
part of that and drops the rest; ps4's cases (``|k| != 1``, both signs, points on both sides
of the camera) tell every one of them apart from the depth and from each other.
"""

import numpy as np

from . import Mistake

depth_unnormalised = Mistake(
    "depth_unnormalised",
    "returns w, the third coordinate of P h(X), as the depth: that is the depth only for "
    "P = K R [I | -C] exactly; P is known up to a scale k, which multiplies w, so divide by "
    "||m3|| and fix the sign with sign(det M)",
)
depth_sign_ignored = Mistake(
    "depth_sign_ignored",
    "divides w by ||m3|| but forgets sign(det M): P and -P are the same camera, and -P "
    "flips the sign of w, so every depth comes out with the wrong sign when det M < 0",
)
depth_row_norm = Mistake(
    "depth_row_norm",
    "divides w by the norm of the whole third row of P (four entries) instead of ||m3||, the "
    "norm of its first three: the fourth entry, -k r3 . C, is no part of the scale k",
)
depth_as_distance = Mistake(
    "depth_as_distance",
    "returns the distance ||X - C|| from the centre (with the depth's sign): the depth is "
    "measured along the principal axis, r3 . (X - C), not along the ray",
)


@depth_unnormalised.replaces("point_depth")
def point_depth_unnormalised(P, X):
    X = np.asarray(X, dtype=float)
    return np.hstack([X, np.ones((len(X), 1))]) @ np.asarray(P, dtype=float)[2]


@depth_sign_ignored.replaces("point_depth")
def point_depth_sign_ignored(P, X):
    P, X = np.asarray(P, dtype=float), np.asarray(X, dtype=float)
    w = np.hstack([X, np.ones((len(X), 1))]) @ P[2]
    return w / np.linalg.norm(P[2, :3])


@depth_row_norm.replaces("point_depth")
def point_depth_row_norm(P, X):
    P, X = np.asarray(P, dtype=float), np.asarray(X, dtype=float)
    w = np.hstack([X, np.ones((len(X), 1))]) @ P[2]
    return np.sign(np.linalg.det(P[:, :3])) * w / np.linalg.norm(P[2])


@depth_as_distance.replaces("point_depth")
def point_depth_as_distance(P, X):
    P, X = np.asarray(P, dtype=float), np.asarray(X, dtype=float)
    C = -np.linalg.solve(P[:, :3], P[:, 3])
    w = np.hstack([X, np.ones((len(X), 1))]) @ P[2]
    return np.sign(np.linalg.det(P[:, :3]) * w) * np.linalg.norm(X - C, axis=1)
