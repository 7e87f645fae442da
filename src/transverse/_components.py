"""Component-wise evaluation: split a (..., k) array into k arrays and join them back.

Hot paths (a control step for one robot) are written on components so that a single robot
runs on numpy scalars, which are an order of magnitude cheaper than 0-d arrays, while a batch
runs the very same code on arrays.
"""

from __future__ import annotations

import numpy as np


def split(a: np.ndarray) -> tuple:
    """The k components of ``a`` (..., k): numpy scalars for 1-D ``a``, arrays otherwise."""
    if a.ndim == 1:
        return tuple(a)
    return tuple(np.moveaxis(a, -1, 0))


def join(parts) -> np.ndarray:
    """Stack components along a new last axis, broadcasting constants and scalars."""
    if not any(isinstance(p, np.ndarray) and p.ndim for p in parts):
        return np.array(parts, dtype=float)
    return np.stack(np.broadcast_arrays(*(np.asarray(p, dtype=float) for p in parts)), axis=-1)


def wrap_angle(a):
    """The angle a in [-pi, pi)."""
    return (a + np.pi) % (2 * np.pi) - np.pi
