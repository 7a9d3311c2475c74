"""Mistakes with homogeneous coordinates."""

import numpy as np

from . import Mistake

drop_w_without_dividing = Mistake(
    "drop_w_without_dividing",
    "drops the last homogeneous coordinate without dividing the others by it",
)


@drop_w_without_dividing.replaces("from_homogeneous")
def from_homogeneous_without_dividing(points):
    points = np.asarray(points, dtype=float)
    return points[:, :-1]


@drop_w_without_dividing.replaces("apply_transform")
def apply_transform_without_dividing(M, points):
    points = np.asarray(points, dtype=float)
    X = np.hstack([points, np.ones((points.shape[0], 1))])
    return (X @ np.asarray(M, dtype=float).T)[:, :-1]
