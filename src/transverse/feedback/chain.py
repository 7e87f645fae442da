"""Proposition 3: law (17) for the (2, n) chain with any known perturbation g0."""

from __future__ import annotations

from math import factorial

import numpy as np

from .. import _components as comp
from ..errors import NotHurwitzError, ShapeError
from ..functions.base import TransverseFunction
from ..functions.chain import ChainTransverseFunction
from ..systems import ChainSystem, DriftFn
from .base import FeedbackLaw, require_transverse

__all__ = [
    "ChainLaw",
    "apply_exp_shift",
    "chain_shift",
    "exp_shift",
    "exp_shift_components",
    "solve_chain_H",
    "solve_chain_components",
]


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


def apply_exp_shift(s, v: np.ndarray) -> np.ndarray:
    """e^{A s} v for vectors v of shape (..., n), without forming the matrix."""
    return comp.join(exp_shift_components(s, comp.split(np.asarray(v, dtype=float))))


def exp_shift_components(s, v) -> list:
    """e^{A s} v on components: (e^{A s} v)_i = v_i + sum_{1 <= j < i} s^(i-j)/(i-j)! v_j.

    0-based; component 0 is unchanged and does not feed the others (A's first column is 0).
    """
    n = len(v)
    powers = [1.0, s]
    for j in range(2, n - 1):
        powers.append(powers[-1] * s / j)
    return [v[0], *(sum(powers[i - j] * v[j] for j in range(1, i + 1)) for i in range(1, n))]


def solve_chain_H(value: np.ndarray, jac: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """Solve H U = rhs for the chain's H = [g1(f) | g2 | -df/dalpha], batched."""
    n = value.shape[-1]
    J = [list(comp.split(jac[..., i, :])) for i in range(n)]
    return comp.join(solve_chain_components(list(comp.split(value)), J,
                                            list(comp.split(rhs))))


def solve_chain_components(value: list, jac: list, rhs: list) -> list:
    """:func:`solve_chain_H` on components (value, rhs: n lists; jac: n x (n-2)).

    The structure of g1 = (1, 0, f2, ..., f_{n-1}) and g2 = e2 eliminates u1 and u2
    exactly: rows 3..n give (f_{i-1} J_1 - J_i) alpha_dot = rhs_i - f_{i-1} rhs_1, an
    (n-2) x (n-2) system (a scalar for n = 3), then u1 = rhs_1 + J_1 alpha_dot and
    u2 = rhs_2 + J_2 alpha_dot, with J_i the i-th row of df/dalpha (1-based). Far cheaper
    than a batched LU of H for the small matrices of a control loop.
    """
    n = len(value)
    k = n - 2
    M = [[value[r + 1] * jac[0][c] - jac[r + 2][c] for c in range(k)] for r in range(k)]
    b = [rhs[r + 2] - value[r + 1] * rhs[0] for r in range(k)]
    if k == 1:
        ad = [b[0] / M[0][0]]
    elif k == 2:
        det = M[0][0] * M[1][1] - M[0][1] * M[1][0]
        ad = [(M[1][1] * b[0] - M[0][1] * b[1]) / det, (M[0][0] * b[1] - M[1][0] * b[0]) / det]
    else:
        Ma = np.stack(np.broadcast_arrays(*(comp.join(row) for row in M)), axis=-2)
        ad = list(comp.split(np.linalg.solve(Ma, comp.join(b)[..., None])[..., 0]))
    u1 = rhs[0] + sum(jac[0][c] * ad[c] for c in range(k))
    u2 = rhs[1] + sum(jac[1][c] * ad[c] for c in range(k))
    return [u1, u2, *ad]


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
        # the non-zero entries of K per row, so a diagonal K costs n products
        self._K_rows = [[(float(K_ij), j) for j, K_ij in enumerate(row) if K_ij != 0]
                        for row in self.K]
        self.certificate = require_transverse(self.system, f)

    def extended_control(self, t, x, alpha):
        t, x, alpha = self._inputs(t, x, alpha)
        return self.extended_control_for(x, alpha, self.system.g0(t, x))

    def extended_control_for(self, x: np.ndarray, alpha: np.ndarray,
                             g0: np.ndarray) -> np.ndarray:
        """U_bar of (17) for a known value g0 of the perturbation at (t, x).

        For callers that compute g0 themselves, such as a vehicle tracker whose g0 is the
        chart's Jacobian applied to the reference frame's motion. No input checks: x,
        alpha and g0 must be float arrays of trailing shapes n, n - 2 and n.
        """
        return comp.join(self.components(comp.split(x), comp.split(alpha), comp.split(g0)))

    def components(self, x, alpha, g0) -> list:
        """(17) on components: x, g0 of length n, alpha of n - 2; returns U_bar's n parts."""
        n = self.n
        if isinstance(self.f, ChainTransverseFunction):
            value, jac = self.f.components(alpha)
        else:
            v, J = self.f.value_and_jacobian(comp.join(alpha))
            value = list(comp.split(v))
            jac = [list(comp.split(J[..., i, :])) for i in range(n)]
        return self.components_for(value, jac, x, g0)

    def components_for(self, value, jac, x, g0, f_dot=None, split: bool = False):
        """(17) for given f(alpha), df/dalpha and, if f also moves in time, df/dt.

        A time-varying f_t adds the known -df/dt to x~' and nothing to x1', so (17)
        becomes U_bar = H^-1 [e^{A x1} (K + g0_1 A) e^{-A x1} x~ - g0 + df/dt] and still
        gives z' = K z exactly.

        With ``split``, returns (U_ff, U_fb): U_ff = H^-1 [g0_1 A x~ - g0 + df/dt], the part
        that carries the reference's and the tube's motion, and U_fb = H^-1 e^{A x1} K z,
        the feedback; U_ff + s U_fb gives z' = s K z (docs/mathematics.md section 19).
        """
        n = self.n
        x_tilde = [xi - fi for xi, fi in zip(x, value, strict=True)]
        x1 = x[0]
        z = exp_shift_components(-x1, x_tilde)
        Kz = [sum(kij * z[j] for kij, j in row) for row in self._K_rows]
        fb = exp_shift_components(x1, Kz)
        # g0_1 A x~ - g0; A x~ shifts x~_1..x~_{n-2} down into rows 2..n-1 (0-based)
        ff = [-g0[i] + (g0[0] * x_tilde[i - 1] if i >= 2 else 0.0) for i in range(n)]
        if f_dot is not None:
            ff = [r + d for r, d in zip(ff, f_dot, strict=True)]
        if split:
            return (solve_chain_components(value, jac, ff),
                    solve_chain_components(value, jac, fb))
        return solve_chain_components(value, jac, [a + b for a, b in zip(ff, fb, strict=True)])

    def z(self, x, alpha) -> np.ndarray:
        """z = e^{-A x1} (x - f(alpha)), the coordinates in which z' = K z."""
        x = np.asarray(x, dtype=float)
        return apply_exp_shift(-x[..., 0], x - self.f.value(alpha))
