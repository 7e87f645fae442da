"""Proposition 1: law (7) with the blockwise saturated error (8)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .._validate import positive
from ..errors import DimensionError, ShapeError
from ..functions.base import TransverseFunction
from ..functions.certify import certify
from ..systems import ControlAffineSystem
from .base import FeedbackLaw, require_transverse
from .pinv import pinv_solve

__all__ = ["SaturatedLaw"]


class SaturatedLaw(FeedbackLaw):
    """Law (7)-(8): U_bar = -H^+ (k0 sat(x~) + g0), sat(x~)^i = x~^i / (1 + k_i |x~^i|).

    For a homogeneous system (5) with bounded g0, the control is bounded and
    |x~(t)| e^{(k0 - s) t} -> 0 for every s > 0, from any initial state (Proposition 1).

    Parameters
    ----------
    system : ControlAffineSystem
        Homogeneous of degree -1 with dilation ``weights`` (``ChainSystem`` has them).
    f : TransverseFunction
        Transverse to the system's fields.
    k0 : float
        Convergence rate, k0 > 0.
    k : float or sequence of float
        Saturation gains k_i > 0, one per block (or one for all).

    Attributes
    ----------
    blocks : tuple of index arrays
        The sub-vectors x^1..x^p of (5): components of equal weight, by increasing weight.
    """

    def __init__(self, system: ControlAffineSystem, f: TransverseFunction, k0: float = 1.0,
                 k: float | Sequence[float] = 1.0):
        if system.weights is None:
            raise DimensionError("Prop. 1 needs a homogeneous system: give it weights=...")
        self.system, self.f = system, f
        self.k0 = positive(k0, "k0")
        levels, self._block_of = np.unique(np.asarray(system.weights), return_inverse=True)
        self.blocks = tuple(np.flatnonzero(self._block_of == b) for b in range(levels.size))
        k_arr = np.asarray(k, dtype=float)
        if k_arr.ndim == 0:
            k_arr = np.full(levels.size, float(k_arr))
        if k_arr.shape != (levels.size,):
            raise ShapeError(f"k must give one gain per block ({levels.size}), got {k!r}")
        self.k_blocks = tuple(positive(v, f"k_{i + 1}") for i, v in enumerate(k_arr))
        self._k_per_component = np.asarray(self.k_blocks)[self._block_of]
        self.certificate = require_transverse(system, f)

    def saturate(self, x_tilde: np.ndarray) -> np.ndarray:
        """The saturated error (8), each block shrunk by 1 / (1 + k_i |x~^i|)."""
        sq = np.zeros((*x_tilde.shape[:-1], len(self.blocks)))
        np.add.at(np.moveaxis(sq, -1, 0), self._block_of, np.moveaxis(x_tilde**2, -1, 0))
        norms = np.sqrt(sq)[..., self._block_of]
        return x_tilde / (1.0 + self._k_per_component * norms)

    def control_bound(self, g0_bound: float) -> float:
        """Bound on |U_bar| from (7), given sup |g0| < K0 = ``g0_bound``.

        Each saturated block has norm < 1 / k_i, so |k0 sat(x~)| < k0 sqrt(sum 1/k_i^2), and
        |H^+| = 1 / sigma_min(H) <= 1 / (certified minimum over the torus of f itself).
        """
        sat = self.k0 * np.sqrt(np.sum(1.0 / np.square(self.k_blocks)))
        if not hasattr(self, "_own_certificate"):  # f at its own eps, not the cached eps = 1
            self._own_certificate = certify(self.system, self.f)
        return float((sat + g0_bound) / self._own_certificate.min_singular_value)

    def extended_control(self, t, x, alpha):
        t, x, alpha = self._inputs(t, x, alpha)
        value, jac = self.f.value_and_jacobian(alpha)
        H = np.concatenate([self.system.G(value), -jac], axis=-1)  # (2), f evaluated once
        return -pinv_solve(H, self.k0 * self.saturate(x - value) + self.system.g0(t, x))
