"""A catalogue of classic wrong variants of the reference functions.

Each :class:`Mistake` holds a function with the *same signature* as the reference function it
corrupts, so a checker can run it on the same cases as the reference and, when a student's
answer matches it, show its ``description`` as feedback. Every variant differs from its
reference on generic input (``tests/test_mistakes.py`` checks it); some coincide on special
input (``skew_wrong_entry`` when ``s = 0``, ``R_instead_of_R_transpose`` when R is symmetric).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from . import camera, canonical, extrinsics, homogeneous, intrinsics, rotations, transforms

__all__ = ["Mistake", "MISTAKES"]


@dataclass(frozen=True)
class Mistake:
    """A named wrong variant of a reference function.

    Parameters
    ----------
    name : str
        Identifier, also the key in :data:`MISTAKES`.
    description : str
        The sentence shown as feedback, e.g. "uses +RC instead of -RC in the extrinsic matrix".
    function : callable
        The wrong implementation, same signature as ``reference``.
    reference : callable or None, optional (default: None)
        The reference function of this library that ``function`` corrupts.

    See Also
    --------
    MISTAKES : The catalogue.

    Examples
    --------
    >>> m = MISTAKES["plus_RC"]
    >>> m.reference is extrinsics.world_to_camera
    True
    >>> m.function(np.eye(3), [1.0, 2.0, 3.0])[:3, 3]
    array([1., 2., 3.])

    """

    name: str
    description: str
    function: Callable
    reference: Callable | None = None


def no_perspective_divide(P, X, on_principal_plane="raise"):
    """Wrong ``project``: return the first two homogeneous coordinates, not divided by w."""
    return camera.project_homogeneous(P, X)[..., :2]


def plus_RC(R, C):
    """Wrong ``world_to_camera``: ``[R +RC; 0 1]``."""
    r, c = np.asarray(R, dtype=float), np.asarray(C, dtype=float)
    out = np.eye(4)
    out[:3, :3] = r
    out[:3, 3] = r @ c
    return out


def translate_then_rotate_wrong_order(R, C):
    """Wrong ``world_to_camera``: ``X_c = R X - C`` (subtract C after rotating), ``[R -C; 0 1]``."""
    out = np.eye(4)
    out[:3, :3] = np.asarray(R, dtype=float)
    out[:3, 3] = -np.asarray(C, dtype=float)
    return out


def R_instead_of_R_transpose(G):
    """Wrong ``invert_rigid_transform``: ``[R -R d; 0 1]`` instead of ``[R^T -R^T d; 0 1]``."""
    g = np.asarray(G, dtype=float)
    out = np.eye(4)
    out[:3, :3] = g[:3, :3]
    out[:3, 3] = -g[:3, :3] @ g[:3, 3]
    return out


def axes_as_columns(u, v, n):
    """Wrong ``rotation_from_axes``: u, v, n as columns (this is R^T)."""
    return np.column_stack([np.asarray(a, dtype=float) for a in (u, v, n)])


def row_vs_column(M, points):
    """Wrong ``apply_transform``: ``X @ M`` instead of ``X @ M.T`` on row points."""
    m = np.asarray(M, dtype=float)
    x = np.asarray(points, dtype=float)
    n = m.shape[0] - 1
    if x.shape[-1] == n + 1:
        return x @ m
    out = homogeneous.to_homogeneous(x) @ m
    return out[..., :n] / out[..., n:]


def swapped_principal_point(f, m_x, m_y, p_x, p_y, s=0.0):
    """Wrong ``calibration_matrix``: p_y in ``K[0, 2]`` and p_x in ``K[1, 2]``."""
    return np.array([[f * m_x, s, p_y], [0.0, f * m_y, p_x], [0.0, 0.0, 1.0]], dtype=float)


def skew_wrong_entry(f, m_x, m_y, p_x, p_y, s=0.0):
    """Wrong ``calibration_matrix``: skew in ``K[1, 0]`` instead of ``K[0, 1]``."""
    return np.array([[f * m_x, 0.0, p_x], [s, f * m_y, p_y], [0.0, 0.0, 1.0]], dtype=float)


def forgot_pixel_scaling(f, m_x, m_y, p_x, p_y, s=0.0):
    """Wrong ``calibration_matrix``: f on the diagonal instead of ``f m_x`` and ``f m_y``."""
    return np.array([[f, s, p_x], [0.0, f, p_y], [0.0, 0.0, 1.0]], dtype=float)


def minus_C_not_rotated(K, R, C):
    """Wrong ``projection_matrix``: ``K [R | -C]`` instead of ``K [R | -RC]``."""
    k, r, c = (np.asarray(a, dtype=float) for a in (K, R, C))
    return k @ np.hstack([r, -c[:, None]])


def K_instead_of_K_inverse(K, pixels):
    """Wrong ``canonical_image_coordinates``: multiplies by K instead of K^{-1}."""
    return canonical.pixels_from_canonical(K, pixels)


def drop_w_without_dividing(points):
    """Wrong ``from_homogeneous``: drops the last coordinate without dividing by it."""
    return np.asarray(points, dtype=float)[..., :-1]


_CATALOGUE = [
    Mistake(
        "no_perspective_divide",
        "returns the first two homogeneous coordinates without dividing by the third "
        "(the perspective divide)",
        no_perspective_divide,
        camera.project,
    ),
    Mistake(
        "plus_RC",
        "uses +RC instead of -RC in the extrinsic matrix [R -RC; 0 1]",
        plus_RC,
        extrinsics.world_to_camera,
    ),
    Mistake(
        "translate_then_rotate_wrong_order",
        "computes R X - C (rotates, then subtracts C) instead of R (X - C)",
        translate_then_rotate_wrong_order,
        extrinsics.world_to_camera,
    ),
    Mistake(
        "R_instead_of_R_transpose",
        "uses R where R^T is meant: the inverse of [R d; 0 1] is [R^T -R^T d; 0 1]",
        R_instead_of_R_transpose,
        extrinsics.invert_rigid_transform,
    ),
    Mistake(
        "axes_as_columns",
        "puts the camera axes u, v, n in the columns of R instead of its rows (that is R^T)",
        axes_as_columns,
        rotations.rotation_from_axes,
    ),
    Mistake(
        "row_vs_column",
        "applies the matrix to row points as X @ M instead of X @ M.T",
        row_vs_column,
        transforms.apply_transform,
    ),
    Mistake(
        "swapped_principal_point",
        "swaps p_x and p_y in the calibration matrix (p_x belongs in K[0, 2], p_y in K[1, 2])",
        swapped_principal_point,
        intrinsics.calibration_matrix,
    ),
    Mistake(
        "skew_wrong_entry",
        "puts the skew s in K[1, 0] instead of K[0, 1] (K is upper triangular)",
        skew_wrong_entry,
        intrinsics.calibration_matrix,
    ),
    Mistake(
        "forgot_pixel_scaling",
        "uses f instead of f m_x and f m_y on the diagonal of K (forgets the pixel scaling)",
        forgot_pixel_scaling,
        intrinsics.calibration_matrix,
    ),
    Mistake(
        "minus_C_not_rotated",
        "uses -C instead of -RC in the last column of P = K [R | -RC]",
        minus_C_not_rotated,
        camera.projection_matrix,
    ),
    Mistake(
        "K_instead_of_K_inverse",
        "multiplies the pixels by K instead of K^-1 to get canonical coordinates",
        K_instead_of_K_inverse,
        canonical.canonical_image_coordinates,
    ),
    Mistake(
        "drop_w_without_dividing",
        "drops the last homogeneous coordinate without dividing the others by it",
        drop_w_without_dividing,
        homogeneous.from_homogeneous,
    ),
]

MISTAKES: dict[str, Mistake] = {m.name: m for m in _CATALOGUE}
"""The catalogue: mistake name -> :class:`Mistake`."""
