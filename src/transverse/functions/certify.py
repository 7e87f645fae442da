"""Transversality certificate: the smallest singular value of H(alpha) over the whole torus.

Theorem 1's condition (1)-(2): f is transverse to g_1..g_m when

    H(alpha) = [ g_1(f(alpha)) ... g_m(f(alpha)) | -df/dalpha_{m+1} ... -df/dalpha_nbar ]

has rank n for every alpha. The certificate is the minimum over the torus of sigma_min(H),
found on a regular grid and refined locally from the worst grid points.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import ShapeError
from ..systems import ControlAffineSystem
from .base import TransverseFunction
from .torus import default_points_per_axis, torus_grid, torus_minimum

__all__ = ["Certificate", "certify", "transversality_matrix"]


def transversality_matrix(system: ControlAffineSystem, f: TransverseFunction, alpha) -> np.ndarray:
    """H(alpha) of equation (2), shape (..., n, m + n_angles)."""
    value, jac = f.value_and_jacobian(alpha)
    return np.concatenate([system.G(value), -jac], axis=-1)


def _sigma_extremes(H: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Smallest and largest singular values of H (n x nbar, nbar >= n), batched.

    A full SVD, not the eigenvalues of H H^T: those square the condition number, and at unit
    size sigma_min of a high-order chain function is small enough (1e-6 for n = 5) for that
    to lose every digit.
    """
    sv = np.linalg.svd(H, compute_uv=False)
    return sv[..., -1], sv[..., 0]


@dataclass(frozen=True)
class Certificate:
    """Result of :func:`certify`.

    Attributes
    ----------
    min_singular_value : float
        Smallest singular value of H over the torus (grid, then refinement).
    worst_alpha : ndarray
        Where it is attained.
    holds : bool
        True when ``min_singular_value > rtol * max_singular_value``: rank H = n everywhere.
    max_singular_value : float
        Largest singular value of H over the grid (the scale of H).
    grid_min : float
        Smallest value on the grid alone, before refinement.
    points_per_axis : int
        Grid resolution.
    evaluations : int
        Points at which sigma_min was evaluated.
    rtol : float
        Relative threshold used for ``holds``.
    message : str
        One-line verdict.
    """

    min_singular_value: float
    worst_alpha: np.ndarray
    holds: bool
    max_singular_value: float
    grid_min: float
    points_per_axis: int
    evaluations: int
    rtol: float
    message: str
    _slices: tuple = field(default=(), repr=False, compare=False)

    def __bool__(self) -> bool:
        return self.holds

    def plot(self, ax=None):
        """Plot sigma_min(H) along each angle through ``worst_alpha``."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(6, 3.5))
        for i, (grid, values) in enumerate(self._slices):
            ax.plot(grid, values, label=f"alpha_{i + 1} (others at worst)")
        ax.axhline(self.min_singular_value, color="k", lw=0.8, ls="--", label="certified minimum")
        ax.set_xlabel("angle (rad)")
        ax.set_ylabel("sigma_min H")
        ax.set_title(self.message, fontsize=9)
        ax.legend(fontsize=7)
        return ax


def certify(
    system: ControlAffineSystem,
    f: TransverseFunction,
    *,
    points_per_axis: int | None = None,
    grid_budget: int = 200_000,
    refine: int = 4,
    rtol: float = 1e-10,
) -> Certificate:
    """Certify that f is transverse to the control fields of ``system`` (condition (1)).

    Parameters
    ----------
    system : ControlAffineSystem
        Supplies g_1..g_m (its drift plays no part in transversality).
    f : TransverseFunction
        Candidate function T^k -> R^n; k + m = n_bar >= n.
    points_per_axis : int, optional
        Grid resolution per angle; default from ``grid_budget``.
    grid_budget : int
        Approximate number of grid points when ``points_per_axis`` is not given.
    refine : int
        Local refinements started from the worst distinct grid points.
    rtol : float
        ``holds`` requires sigma_min > rtol * sigma_max.

    Returns
    -------
    Certificate
    """
    if f.n != system.n:
        raise ShapeError(f"f has values in R^{f.n} but the system's state is in R^{system.n}")
    k = f.n_angles
    n_bar = system.m + k
    p = points_per_axis or default_points_per_axis(k, grid_budget)
    if n_bar < system.n:
        return Certificate(0.0, np.zeros(k), False, 0.0, 0.0, p, 0, rtol,
                           f"not transverse: H is {system.n} x {n_bar}, rank n = {system.n} "
                           "is impossible")

    def sigma_min(alpha):
        return _sigma_extremes(transversality_matrix(system, f, alpha))[0]

    found = torus_minimum(sigma_min, k, points_per_axis=p, refine=refine)
    coarse = torus_grid(k, min(p, default_points_per_axis(k, 20_000)))
    sigma_max = float(np.max(_sigma_extremes(transversality_matrix(system, f, coarse))[1]))
    holds = bool(found.value > rtol * sigma_max)
    verdict = "transverse" if holds else "NOT transverse"
    message = (f"{verdict}: min sigma_min(H) = {found.value:.4g} at alpha = "
               f"{np.array2string(found.alpha, precision=3)} (sigma_max {sigma_max:.3g})")
    line = np.linspace(0.0, 2 * np.pi, 361)
    slices = []
    for i in range(k):
        pts = np.repeat(found.alpha[None, :], line.size, axis=0)
        pts[:, i] = line
        slices.append((line, sigma_min(pts)))
    return Certificate(found.value, found.alpha, holds, sigma_max, found.grid_value, p,
                       found.evaluations, rtol, message, tuple(slices))
