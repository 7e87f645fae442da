"""Component-wise evaluation: split a (..., k) array into k arrays and join them back, and
the elementary functions the component code is written with.

Hot paths (a control step for one robot) are written on components so that the same code
runs a batch on arrays (:data:`ARRAY`), one robot on Python floats (:data:`FLOAT`), and, to
generate a one-robot fast path from it, on sympy expressions (see ``trackers/kernels.py``).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import sympy as sp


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
    """The angle a in [-pi, pi) (arrays and floats alike)."""
    return (a + np.pi) % (2 * np.pi) - np.pi


class Backend(NamedTuple):
    """The functions component code calls, for one kind of number."""

    cos: object
    sin: object
    tan: object
    arctan: object
    sqrt: object
    wrap: object


#: numpy arrays (a batch, a grid, a time series)
ARRAY = Backend(np.cos, np.sin, np.tan, np.arctan, np.sqrt, wrap_angle)
#: Python floats (one robot)
FLOAT = Backend(math.cos, math.sin, math.tan, math.atan, math.sqrt, wrap_angle)
#: sympy expressions: what a formula is traced with, to derive or compile it
SYMBOLIC = Backend(sp.cos, sp.sin, sp.tan, sp.atan, sp.sqrt,
                   lambda a: sp.Mod(a + sp.pi, 2 * sp.pi) - sp.pi)
