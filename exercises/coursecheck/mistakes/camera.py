"""Mistakes in the projection matrix and in projecting points."""

import numpy as np

from . import Mistake
from .extrinsics import plus_RC

no_perspective_divide = Mistake(
    "no_perspective_divide",
    "returns the first two homogeneous coordinates without dividing by the third "
    "(the perspective divide)",
)
minus_C_not_rotated = Mistake(
    "minus_C_not_rotated",
    "uses -C instead of -RC in the last column of P = K [R | -RC]",
)


@no_perspective_divide.replaces("project")
def project_without_divide(P, X):
    X = np.asarray(X, dtype=float)
    x = np.hstack([X, np.ones((X.shape[0], 1))]) @ np.asarray(P, dtype=float).T
    return x[:, :2]


@no_perspective_divide.replaces("pixels")
def pixels_without_divide(K, R, C, X):
    K, R, C, X = (np.asarray(a, dtype=float) for a in (K, R, C, X))
    P = K @ R @ np.hstack([np.eye(3), -C.reshape(3, 1)])
    return (np.hstack([X, np.ones((X.shape[0], 1))]) @ P.T)[:, :2]


@plus_RC.replaces("projection_matrix")
def projection_matrix_plus_RC(K, R, C):
    return K @ R @ np.hstack([np.eye(3), np.reshape(C, (3, 1))])


@minus_C_not_rotated.replaces("projection_matrix")
def projection_matrix_C_not_rotated(K, R, C):
    return K @ np.hstack([R, -np.reshape(C, (3, 1))])
