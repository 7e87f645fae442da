"""Law (4): U_bar = -H^+ (k (x - f(alpha)) + g0(x, t)), H^+ = H^T (H H^T)^-1."""

from __future__ import annotations

import numpy as np

from .._validate import positive
from ..functions.base import TransverseFunction
from ..systems import ControlAffineSystem
from .base import FeedbackLaw, require_transverse

__all__ = ["TransverseLaw", "pinv_solve"]


def pinv_solve(H: np.ndarray, v: np.ndarray) -> np.ndarray:
    """H^+ v with H^+ = H^T (H H^T)^-1, for H of shape (..., n, nbar), nbar >= n."""
    y = np.linalg.solve(H @ np.swapaxes(H, -1, -2), v[..., None])
    return (np.swapaxes(H, -1, -2) @ y)[..., 0]


class TransverseLaw(FeedbackLaw):
    """The basic transverse-function law (4) for any control-affine system.

    Makes x - f(alpha) converge to zero when eps and the initial error are small enough and
    k is large enough (section 2). With n_bar > n, H^+ is the minimum-norm right inverse.

    Parameters
    ----------
    system : ControlAffineSystem
        Control fields and the known drift g0.
    f : TransverseFunction
        Transverse to the system's fields (certified at construction).
    k : float
        Gain, k > 0.
    """

    def __init__(self, system: ControlAffineSystem, f: TransverseFunction, k: float = 1.0):
        self.system, self.f = system, f
        self.k = positive(k, "k")
        self.certificate = require_transverse(system, f)

    def extended_control(self, t, x, alpha):
        t, x, alpha = self._inputs(t, x, alpha)
        value, jac = self.f.value_and_jacobian(alpha)
        H = np.concatenate([self.system.G(value), -jac], axis=-1)  # (2), f evaluated once
        return -pinv_solve(H, self.k * (x - value) + self.system.g0(t, x))
