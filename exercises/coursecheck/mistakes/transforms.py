"""Mistakes in applying a matrix to points written as rows."""

import numpy as np

from . import Mistake

row_vs_column = Mistake(
    "row_vs_column",
    "applies the matrix to row points as X @ M instead of X @ M.T",
)


@row_vs_column.replaces("apply_transform")
def apply_transform_row_vs_column(M, points):
    X = np.hstack([np.asarray(points, dtype=float), np.ones((len(points), 1))])
    Y = X @ np.asarray(M, dtype=float)  # rows times M: should be M.T
    return Y[:, :-1] / Y[:, -1:]


@row_vs_column.replaces("to_camera_coordinates")
def to_camera_coordinates_row_vs_column(R, C, X):
    R, C, X = (np.asarray(a, dtype=float) for a in (R, C, X))
    E = np.eye(4)
    E[:3, :3] = R
    E[:3, 3] = -R @ C
    return (np.hstack([X, np.ones((X.shape[0], 1))]) @ E)[:, :3]
