"""Input checks shared by the modules (private).

Every public function of the library funnels its array arguments through these helpers so that
wrong input always fails the same way: a ``ValueError`` saying what was expected and what came.
"""

from __future__ import annotations

import numbers

import numpy as np

_MAX_LISTED = 10


def describe_indices(mask: np.ndarray) -> str:
    """Return the indices where ``mask`` is True as a short list for an error message."""
    idx = np.argwhere(mask)
    if mask.ndim == 1:
        items: list = [int(i) for i in idx[:, 0]]
    else:
        items = [tuple(int(j) for j in row) for row in idx]
    text = ", ".join(str(i) for i in items[:_MAX_LISTED])
    if len(items) > _MAX_LISTED:
        text += f", ... ({len(items)} in total)"
    return f"[{text}]"


def where_rows(mask: np.ndarray, noun: str = "rows") -> str:
    """Return ``" in rows [...]"`` for a batch mask, ``""`` for a single point (0-d mask)."""
    if mask.ndim == 0:
        return ""
    return f" in {noun} {describe_indices(mask)}"


def as_float_array(x, name: str) -> np.ndarray:
    """Convert ``x`` to a float64 array, refusing non-numeric input (bool, complex, str)."""
    if isinstance(x, str | bytes):
        raise ValueError(f"{name} must be numeric, got a string")
    try:
        a = np.asarray(x)
    except (ValueError, TypeError) as exc:
        # Ragged nested lists end up here with numpy >= 1.24.
        raise ValueError(
            f"{name} must be a numeric array-like with rows of equal length, got "
            f"{type(x).__name__} that numpy cannot make an array of"
        ) from exc
    if a.dtype == object:
        flat = a.ravel()
        bad = [v for v in flat if isinstance(v, str | bytes | bool | complex | np.bool_)]
        if bad or any(not isinstance(v, numbers.Number) and not hasattr(v, "__float__")
                      for v in flat):
            raise ValueError(f"{name} must be numeric, got dtype object with non-numbers")
        try:
            return a.astype(np.float64)
        except (TypeError, ValueError) as exc:
            raise ValueError(
                f"{name} must be numeric, got dtype object that does not convert to float"
            ) from exc
    if a.dtype == np.bool_ or not (
        np.issubdtype(a.dtype, np.integer) or np.issubdtype(a.dtype, np.floating)
    ):
        raise ValueError(f"{name} must have a real numeric dtype, got {a.dtype}")
    return a.astype(np.float64, copy=False)


def check_finite(a: np.ndarray, name: str, rows: bool = False) -> None:
    """Raise if ``a`` holds NaN or inf; name the offending rows (points) or entries."""
    # One summation pass is much cheaper than an elementwise isfinite mask and NaN/inf always
    # propagate through it; only when it fails (or overflows) do we look for the culprits.
    with np.errstate(over="ignore", invalid="ignore"):
        total = a.sum()
    if np.isfinite(total):
        return
    bad = ~np.isfinite(a)
    if not bad.any():
        return
    if rows and a.ndim >= 1:
        bad_rows = bad.any(axis=-1)
        raise ValueError(f"{name} must be finite, got NaN or inf{where_rows(bad_rows)}")
    if a.ndim == 0:
        raise ValueError(f"{name} must be finite, got {float(a)}")
    raise ValueError(f"{name} must be finite, got NaN or inf at entries {describe_indices(bad)}")


def check_not_zero(x: np.ndarray, name: str) -> np.ndarray:
    """Raise for all-zero rows of homogeneous coordinates; return the mask of rows with w == 0.

    The all-zero vector represents no projective point (second note, section Homogeneous
    Coordinates), so every function taking homogeneous rows refuses it the same way.
    """
    zero = ~np.any(x != 0, axis=-1)
    if np.any(zero):
        what = "is the all-zero vector" if zero.ndim == 0 else "contains the all-zero vector"
        raise ValueError(
            f"{name} {what}{where_rows(zero)}, which is not a valid vector of homogeneous "
            "coordinates"
        )
    return x[..., -1] == 0


def _shape_text(dims: tuple[int, ...], single: bool) -> str:
    if single:
        return " or ".join(f"({d},)" for d in dims)
    return " or ".join(f"(N, {d})" for d in dims)


def as_points(
    x, name: str, dims: tuple[int, ...] | None = None, min_dim: int = 1, finite: bool = True
) -> np.ndarray:
    """Return ``x`` as a float array of row points, shape ``(..., n)``, finite by default.

    ``dims`` restricts the allowed lengths n of the last axis; otherwise any ``n >= min_dim``.
    ``finite=False`` leaves the finiteness test to the caller.
    """
    a = as_float_array(x, name)
    if dims is not None:
        ok = a.ndim >= 1 and a.shape[-1] in dims
        expected = _shape_text(dims, single=False)
    else:
        ok = a.ndim >= 1 and a.shape[-1] >= min_dim
        expected = f"(N, n) with n >= {min_dim}"
    if not ok or 0 in a.shape[-1:]:
        raise ValueError(f"{name} must have shape {expected}, got {a.shape}")
    if finite:
        check_finite(a, name, rows=True)
    return a


def as_vector(x, name: str, length: int) -> np.ndarray:
    """Return ``x`` as a finite float vector of the given length."""
    a = as_float_array(x, name)
    if a.shape != (length,):
        raise ValueError(f"{name} must have shape ({length},), got {a.shape}")
    check_finite(a, name)
    return a


def as_matrix(x, name: str, shape: tuple[int, int]) -> np.ndarray:
    """Return ``x`` as a finite float matrix of exactly the given shape."""
    a = as_float_array(x, name)
    if a.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {a.shape}")
    check_finite(a, name)
    return a


def as_square_matrices(x, name: str) -> np.ndarray:
    """Return ``x`` as a finite stack of square matrices, shape ``(..., n, n)``."""
    a = as_float_array(x, name)
    if a.ndim < 2 or a.shape[-1] != a.shape[-2] or a.shape[-1] == 0:
        raise ValueError(f"{name} must have shape (n, n) or (..., n, n), got {a.shape}")
    check_finite(a, name)
    return a


def as_scalar(x, name: str, positive: bool = False, nonzero: bool = False) -> float:
    """Return ``x`` as a finite Python float, optionally required positive or non-zero."""
    a = as_float_array(x, name)
    if a.shape != ():
        raise ValueError(f"{name} must be a scalar, got shape {a.shape}")
    value = float(a)
    if not np.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value}")
    if positive and not value > 0:
        raise ValueError(f"{name} must be positive, got {value}")
    if nonzero and value == 0:
        raise ValueError(f"{name} must be non-zero, got {value}")
    return value


def as_angles(x, name: str) -> np.ndarray:
    """Return ``x`` as a finite float array of angles of any shape (scalar or batch)."""
    a = as_float_array(x, name)
    check_finite(a, name)
    return a
