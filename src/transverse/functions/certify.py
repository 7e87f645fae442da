"""Transversality certificate: the smallest singular value of H(alpha) over the whole torus.

Theorem 1's condition (1)-(2): f is transverse to g_1..g_m when

    H(alpha) = [ g_1(f(alpha)) ... g_m(f(alpha)) | -df/dalpha_{m+1} ... -df/dalpha_nbar ]

has rank n for every alpha. The certificate is the minimum over the torus of sigma_min(H),
found on a regular grid and refined locally from the worst grid points, then re-evaluated at
the worst point in 50-digit arithmetic when f and the fields have a symbolic form.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mpmath
import numpy as np
import sympy as sp

from ..errors import ShapeError
from ..systems import ControlAffineSystem
from .base import TransverseFunction
from .torus import default_points_per_axis, torus_grid, torus_minimum

HIGH_PRECISION_DIGITS = 50
AGREEMENT = 1e-2  # double vs 50-digit sigma_min at the worst point, relative

__all__ = [
    "Certificate",
    "certify",
    "control_gain",
    "matrix_scales",
    "scaled_singular_value",
    "smallest_singular_value",
    "transversality_matrix",
]


def transversality_matrix(system: ControlAffineSystem, f: TransverseFunction, alpha) -> np.ndarray:
    """H(alpha) of equation (2), shape (..., n, m + n_angles)."""
    value, jac = f.value_and_jacobian(alpha)
    return np.concatenate([system.G(value), -jac], axis=-1)


def control_gain(system: ControlAffineSystem, f: TransverseFunction, *,
                 points_per_axis: int | None = None, refine: int = 6) -> float:
    """sup over the torus of |E H(alpha)^+|_2, E selecting the system's inputs.

    Law (4)/(17) solves H (u, alpha') = r for the smallest-norm solution, so this is the
    largest control |u| per unit of the right-hand side r (which holds K x~ and the
    perturbation). For a chain function dilated to tube size d it scales as d times the
    unit-size value, in the tube's graded units: it is the figure to compare functions by
    for the controls they need, where sigma_min(H) is not invariant under reparametrising
    the torus. A grid, then refinement of its worst points (:func:`torus_minimum`).
    """
    m = system.m

    def negative_gain(alpha):
        pinv = np.linalg.pinv(transversality_matrix(system, f, alpha))
        return -np.linalg.svd(pinv[..., :m, :], compute_uv=False)[..., 0]

    points = points_per_axis or default_points_per_axis(f.n_angles, 20_000)
    return -torus_minimum(negative_gain, f.n_angles, points_per_axis=points,
                          refine=refine).value


def matrix_scales(H: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Fixed row and column scales equilibrating H over a sample of angles.

    Row i is scaled by the largest |H_ij| over the sample, then column j of the row-scaled
    matrix likewise (LAPACK's geequ, but one scaling for the whole torus). Multiplying by
    fixed invertible diagonal matrices does not change the rank, and for the graded H of a
    high-order chain function (entries from 1 down to 1e-20) it restores the digits that a
    singular value decomposition of H itself loses.
    """
    flat = np.abs(H).reshape(-1, *H.shape[-2:])
    row = flat.max(axis=(0, 2))
    row = np.where(row > 0, row, 1.0)
    col = (flat / row[:, None]).max(axis=(0, 1))
    col = np.where(col > 0, col, 1.0)
    return row, col


def scaled_singular_value(H: np.ndarray, scales) -> np.ndarray:
    """sigma_min of the equilibrated matrix diag(1/row) H diag(1/col), batched."""
    row, col = scales
    return np.linalg.svd(H / row[:, None] / col, compute_uv=False)[..., -1]


def smallest_singular_value(H: np.ndarray, scales=None) -> np.ndarray:
    """sigma_min of H itself, batched, accurate even when H is badly graded.

    For square H it is 1 / |H^-1|_2 with H^-1 = diag(1/col) Hs^-1 diag(1/row) taken from
    the SVD of the equilibrated Hs: small singular values are then exact to relative
    precision instead of to 1e-16 |H|. Otherwise (n_bar > n) the plain SVD of H.
    """
    if scales is None or H.shape[-1] != H.shape[-2]:
        return np.linalg.svd(H, compute_uv=False)[..., -1]
    row, col = scales
    U, S, Vt = np.linalg.svd(H / row[:, None] / col)
    singular = S[..., -1] <= 0
    S = np.where(singular[..., None], 1.0, S)
    inverse = (np.swapaxes(Vt, -1, -2) / S[..., None, :]) @ np.swapaxes(U, -1, -2)
    inverse = inverse / col[:, None] / row
    norm = np.linalg.svd(inverse, compute_uv=False)[..., 0]
    return np.where(singular, 0.0, 1.0 / norm)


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
        True when the equilibrated H keeps sigma_min > rtol * sigma_max everywhere, and the
        50-digit value at the worst point (when there is one) confirms the double one:
        rank H = n on the whole torus.
    scaled_min_singular_value : float
        Smallest singular value of the equilibrated H (see :func:`matrix_scales`) over the
        torus: the number ``holds`` is decided on, free of H's grading.
    scaled_worst_alpha : ndarray
        Where it is attained.
    max_singular_value : float
        Largest singular value of H over the grid (the scale of H).
    verified_min_singular_value : float or None
        ``scaled_min_singular_value`` recomputed at ``scaled_worst_alpha`` in 50-digit
        arithmetic from the symbolic forms of f and of the fields (None without them).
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
    scaled_min_singular_value: float
    scaled_worst_alpha: np.ndarray
    max_singular_value: float
    verified_min_singular_value: float | None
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
            ax.plot(grid, values, label=f"angle {i + 1} varied, others at the worst point")
        ax.axhline(self.min_singular_value, color="k", lw=0.8, ls="--", label="certified minimum")
        ax.set_xlabel("angle (rad)")
        ax.set_ylabel("sigma_min H")
        verdict, _, detail = self.message.partition(": ")
        ax.set_title(f"{verdict}\n{detail.split(' at alpha')[0]}", fontsize=9)
        ax.legend(fontsize=7)
        ax.figure.tight_layout()
        return ax


def certify(
    system: ControlAffineSystem,
    f: TransverseFunction,
    *,
    points_per_axis: int | None = None,
    grid_budget: int = 200_000,
    refine: int = 4,
    rtol: float | None = None,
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
    rtol : float, optional
        ``holds`` requires sigma_min > rtol * sigma_max for the equilibrated H everywhere.
        Default ``10 * n_bar * 2.2e-16``: a computed singular value is within about
        ``n_bar * 2.2e-16 * sigma_max`` of the exact one (LAPACK's error bound for the SVD,
        with the entries of the equilibrated H at most 1), so a minimum ten times above it
        cannot be rounding noise hiding a rank drop. Where f and the fields are symbolic,
        the minimum is also recomputed in 50-digit arithmetic and must agree to 1 %, which
        covers rounding in the evaluation of H itself.

    Returns
    -------
    Certificate
    """
    if f.n != system.n:
        raise ShapeError(f"f has values in R^{f.n} but the system's state is in R^{system.n}")
    k = f.n_angles
    n_bar = system.m + k
    p = points_per_axis or default_points_per_axis(k, grid_budget)
    if rtol is None:
        rtol = 10.0 * n_bar * np.finfo(float).eps
    if n_bar < system.n:
        return Certificate(0.0, np.zeros(k), False, 0.0, np.zeros(k), 0.0, None, 0.0, p, 0,
                           rtol,
                           f"not transverse: H is {system.n} x {n_bar}, rank n = {system.n} "
                           "is impossible")
    coarse = torus_grid(k, min(p, default_points_per_axis(k, 20_000)))
    H_coarse = transversality_matrix(system, f, coarse)
    scales = matrix_scales(H_coarse)
    sigma_max = float(np.max(np.linalg.svd(H_coarse, compute_uv=False)[..., 0]))
    scaled_max = float(np.max(np.linalg.svd(H_coarse / scales[0][:, None] / scales[1],
                                            compute_uv=False)[..., 0]))

    def sigma_min(alpha):
        return smallest_singular_value(transversality_matrix(system, f, alpha), scales)

    def scaled_min(alpha):
        return scaled_singular_value(transversality_matrix(system, f, alpha), scales)

    found = torus_minimum(sigma_min, k, points_per_axis=p, refine=refine)
    found_scaled = torus_minimum(scaled_min, k, points_per_axis=p, refine=refine)
    holds = bool(found_scaled.value > rtol * scaled_max)
    verdict = "transverse" if holds else "NOT transverse"
    verified = None
    H_exact = _high_precision_matrix(system, f)
    if H_exact is not None:
        verified = _high_precision_sigma_min(H_exact, found_scaled.alpha, scales)
        if holds and abs(verified - found_scaled.value) > AGREEMENT * verified:
            holds, verdict = False, "NOT certified (H in double precision is rounding noise)"
    message = (f"{verdict}: min sigma_min(H) = {found.value:.4g} at alpha = "
               f"{np.array2string(found.alpha, precision=3)} (sigma_max {sigma_max:.3g}); "
               f"equilibrated: {found_scaled.value:.4g} (threshold {rtol * scaled_max:.2g}"
               + ("" if verified is None else f", {verified:.4g} in 50 digits") + ")")
    line = np.linspace(0.0, 2 * np.pi, 361)
    slices = []
    for i in range(k):
        pts = np.repeat(found.alpha[None, :], line.size, axis=0)
        pts[:, i] = line
        slices.append((line, sigma_min(pts)))
    return Certificate(found.value, found.alpha, holds, found_scaled.value, found_scaled.alpha,
                       sigma_max, verified, found.grid_value, p,
                       found.evaluations + found_scaled.evaluations, rtol, message,
                       tuple(slices))


def _high_precision_matrix(system: ControlAffineSystem, f: TransverseFunction):
    """H(alpha) as an mpmath function of the angles, or None without symbolic forms."""
    form = f.symbolic()
    if form is None or system.symbolic_fields is None:
        return None
    expr, angles = form
    at_f = dict(zip(system.state, expr, strict=True))
    G = sp.Matrix.hstack(*(sp.Matrix(g).subs(at_f) for g in system.symbolic_fields))
    H = sp.Matrix.hstack(G, -expr.jacobian(sp.Matrix(angles)))
    return sp.lambdify(angles, H, modules="mpmath")


def _high_precision_sigma_min(H_exact, alpha: np.ndarray, scales) -> float:
    """sigma_min of the equilibrated H at ``alpha``, in 50-digit arithmetic."""
    row, col = scales
    with mpmath.workdps(HIGH_PRECISION_DIGITS):
        H = mpmath.matrix(H_exact(*(mpmath.mpf(float(a)) for a in alpha)))
        for i in range(H.rows):
            for j in range(H.cols):
                H[i, j] /= mpmath.mpf(float(row[i])) * mpmath.mpf(float(col[j]))
        sigma = mpmath.svd_r(H, compute_uv=False)
        return float(min(sigma[i] for i in range(len(sigma))))
