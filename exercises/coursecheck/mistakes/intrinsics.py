"""Mistakes in the calibration matrix K and its inverse."""

import numpy as np

from . import Mistake

swapped_principal_point = Mistake(
    "swapped_principal_point",
    "swaps p_x and p_y in the calibration matrix (p_x belongs in K[0, 2], p_y in K[1, 2])",
)
skew_wrong_entry = Mistake(
    "skew_wrong_entry",
    "puts the skew s in K[1, 0] instead of K[0, 1] (K is upper triangular)",
)
forgot_pixel_scaling = Mistake(
    "forgot_pixel_scaling",
    "uses f instead of f m_x and f m_y on the diagonal of K (forgets the pixel scaling)",
)
K_instead_of_K_inverse = Mistake(
    "K_instead_of_K_inverse",
    "multiplies the pixels by K instead of K^-1 to get canonical coordinates",
)


@K_instead_of_K_inverse.replaces("canonical_coordinates")
def canonical_coordinates_times_K(K, pixels):
    xi = np.asarray(pixels, dtype=float)
    x = np.hstack([xi, np.ones((len(xi), 1))]) @ np.asarray(K, dtype=float).T
    return x[:, :2] / x[:, 2:]
