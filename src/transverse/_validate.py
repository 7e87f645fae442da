"""Input checks shared by the numerical modules: shape, finiteness, positivity."""

from __future__ import annotations

import numpy as np

from .errors import NonFiniteError, ParameterError, ShapeError


def as_batch(value, trailing: int, name: str) -> np.ndarray:
    """Return ``value`` as a float array whose last axis has length ``trailing``.

    Raises :class:`ShapeError` for a wrong trailing shape and :class:`NonFiniteError` for NaN
    or infinity, naming ``name`` and the offending value.
    """
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0 or arr.shape[-1] != trailing:
        raise ShapeError(
            f"{name} must have trailing dimension {trailing}, got shape {arr.shape}"
        )
    check_finite(arr, name)
    return arr


def check_finite(arr: np.ndarray, name: str) -> None:
    """Raise :class:`NonFiniteError` naming the first non-finite entry of ``arr``."""
    if not np.isfinite(arr).all():
        bad = np.argwhere(~np.isfinite(arr))[0]
        where = tuple(int(i) for i in bad)
        raise NonFiniteError(f"{name} contains {arr[where]!r} at index {where}")


def positive(value, name: str) -> float:
    """Return ``value`` as a float, raising :class:`ParameterError` unless finite and > 0."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a positive number, got {value!r}") from None
    if not np.isfinite(v) or v <= 0:
        raise ParameterError(f"{name} must be a positive number, got {value!r}")
    return v
