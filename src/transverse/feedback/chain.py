"""Proposition 3: law (17) for the (2, n) chain with any known perturbation g0."""

from __future__ import annotations

from math import factorial

import numpy as np

from ..errors import NotHurwitzError, ShapeError
from ..functions.base import TransverseFunction
from ..systems import ChainSystem, DriftFn
from .base import FeedbackLaw, require_transverse

__all__ = ["ChainLaw", "chain_shift", "exp_shift"]


def chain_shift(n: int) -> np.ndarray:
    """The nilpotent A of (17): ones at (i+1, i) for i = 2..n-1 (1-based), zero elsewhere.

    g1(x) - g1(y) = A (x - y) for the chain's g1, which is why (17) works.
    """
    A = np.zeros((n, n))
    idx = np.arange(1, n - 1)
    A[idx + 1, idx] = 1.0
    return A


def exp_shift(n: int, s) -> np.ndarray:
    """e^{A s} for the chain's A, batched over s: shape (..., n, n).

    A^{n-1} = 0, so the series stops: e^{A s} = sum_{j < n-1} (A s)^j / j!, exactly.
    Entry (i, j) is s^(i-j) / (i-j)! for 2 <= j <= i (1-based), plus 1 at (1, 1).
    """
    s = np.asarray(s, dtype=float)
    i, j = np.indices((n, n))
    lag = i - j
    inside = (j >= 1) & (lag >= 0)
    inv_fact = np.where(inside, 1.0 / np.array([factorial(max(v, 0)) for v in lag.ravel()])
                        .reshape(n, n), 0.0)
    inv_fact[0, 0] = 1.0
    powers = s[..., None, None] ** np.where(inside, lag, 0)
    return powers * inv_fact


def as_hurwitz(K, n: int) -> np.ndarray:
    """K as an (n, n) Hurwitz matrix; a scalar or a vector means a diagonal matrix."""
    K_arr = np.asarray(K, dtype=float)
    if K_arr.ndim == 0:
        K_arr = K_arr * np.eye(n)
    elif K_arr.ndim == 1:
        K_arr = np.diag(K_arr)
    if K_arr.shape != (n, n):
        raise ShapeError(f"K must be a scalar, a length-{n} diagonal or {n} x {n}, got shape "
                         f"{np.shape(K)}")
    if not np.all(np.isfinite(K_arr)):
        raise NotHurwitzError(f"K must be finite, got {K_arr.tolist()}")
    eig = np.linalg.eigvals(K_arr)
    if np.max(eig.real) >= 0:
        raise NotHurwitzError(f"K is not Hurwitz: eigenvalue {eig[np.argmax(eig.real)]:.4g} "
                              f"has non-negative real part (K = {K_arr.tolist()})")
    return K_arr


class ChainLaw(FeedbackLaw):
    """Law (17) of Proposition 3 for the perturbed (2, n) chain system.

        U_bar = H^-1 [ e^{A x1} (K + g0_1 A) e^{-A x1} x~ - g0(x, t) ],  x~ = x - f(alpha)

    It makes z = e^{-A x1} x~ obey z' = K z exactly, whatever g0 (even unbounded).

    Parameters
    ----------
    f : TransverseFunction
        Transverse to the (2, n) chain, n = f.n, with n - 2 angles (H square).
    K : float, sequence or (n, n) array
        Hurwitz gain; a scalar k < 0 means k I, a vector a diagonal.
    g0 : callable or None
        The known perturbation g0(t, x) -> (..., n); None for none.

    Notes
    -----
    e^{A x1} A e^{-A x1} = A (they commute), so the bracket is applied as
    (e^{A x1} K e^{-A x1} + g0_1 A) x~.
    """

    def __init__(self, f: TransverseFunction, K=-1.0, g0: DriftFn | None = None):
        self.system = ChainSystem(f.n, g0)
        if f.n_angles != f.n - 2:
            raise ShapeError(f"ChainLaw needs n - 2 = {f.n - 2} angles (H square), f has "
                             f"{f.n_angles}; use TransverseLaw for n_bar > n")
        self.f = f
        self.n = f.n
        self.K = as_hurwitz(K, self.n)
        self.A = chain_shift(self.n)
        self.certificate = require_transverse(self.system, f)

    def extended_control(self, t, x, alpha):
        t, x, alpha = self._inputs(t, x, alpha)
        value, jac = self.f.value_and_jacobian(alpha)
        x_tilde = x - value
        g0 = self.system.g0(t, x)
        E = exp_shift(self.n, x[..., 0])
        E_inv = exp_shift(self.n, -x[..., 0])
        w = np.einsum("...ij,...j->...i", E_inv, x_tilde)
        rhs = np.einsum("...ij,...j->...i", E, w @ self.K.T)
        rhs[..., 2:] += g0[..., :1] * x_tilde[..., 1:-1]  # g0_1 A x~
        rhs -= g0
        H = np.concatenate([self.system.G(value), -jac], axis=-1)
        return np.linalg.solve(H, rhs[..., None])[..., 0]

    def z(self, x, alpha) -> np.ndarray:
        """z = e^{-A x1} (x - f(alpha)), the coordinates in which z' = K z."""
        x = np.asarray(x, dtype=float)
        return np.einsum("...ij,...j->...i", exp_shift(self.n, -x[..., 0]),
                         x - self.f.value(alpha))
