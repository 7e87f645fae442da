"""Transverse functions for (2, n) chain systems: Proposition 2, its dilation, and its
coefficients.

Prop. 2's factors are used in two ways: the printed recursion (``construction="paper"``),
and their untruncated product in the chain's group (``"product"``, the default), which
agrees with it for n <= 4 and stays usable for n >= 6 where the printed recursion needs
coefficients separated by factors of 1e3 to 1e13 (see :class:`ChainTransverseFunction`).

The seed only says that suitable coefficients mu_3..mu_n exist. They are searched here:
maximise the smallest singular value of H(alpha) over the torus, for the function scaled to
unit size (max over the torus of |f| = 1), so that eps is an error size: for eps <= 1,
|f_eps(alpha)| <= eps for every alpha. The coefficients found are committed in
``transverse/data/chain_mu.json``; ``scripts/search_chain_coefficients.py`` regenerates them.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from functools import cache
from importlib import resources
from math import factorial

import numpy as np
import sympy as sp
from scipy.optimize import brentq, minimize

from .. import _components as comp
from .._validate import positive
from ..errors import DimensionError, ParameterError, ShapeError
from ..systems import ChainSystem
from .base import TransverseFunction
from .certify import (
    certify,
    matrix_scales,
    scaled_singular_value,
    smallest_singular_value,
    transversality_matrix,
)
from .torus import default_points_per_axis, torus_grid, torus_minimum

__all__ = [
    "ChainTransverseFunction",
    "CoefficientSearch",
    "chain_transverse_function",
    "search_coefficients",
    "stored_coefficients",
]

MAX_STORED_N = 8


def chain_weights(n: int) -> np.ndarray:
    """Dilation weights r = (1, 1, 2, ..., n-1) of the (2, n) chain system."""
    return np.array([1, *range(1, n)], dtype=float)


def _check_n(n) -> int:
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 3:
        raise DimensionError(f"chain dimension must be an integer n >= 3, got n = {n!r}")
    return int(n)


class ChainTransverseFunction(TransverseFunction):
    """f_eps of Proposition 2: a function T^{n-2} -> R^n transverse to the (2, n) chain.

    Built by the recursion (math.md section 2, the seed's misprint in f^3 corrected)::

        f^3 = (mu3 sin a3, mu3 cos a3, mu3^2 sin(2 a3) / 4)
        f^l = (f^{l-1} + (mu_l sin a_l, 0, ..., 0, mu_l^{l-2} cos a_l),
               mu_l^{l-1} sin(2 a_l) / 4 + mu_l^{l-2} cos(a_l) f^{l-1}_1)

    then dilated: f_eps = (eps f_1, eps f_2, eps^2 f_3, ..., eps^{n-1} f_n), and optionally
    stretched by the chain's second dilation, component k >= 2 multiplied by eta.

    Parameters
    ----------
    mu : sequence of n-2 floats
        Coefficients mu_3..mu_n, all non-zero for transversality.
    eps : float
        Dilation parameter, eps > 0.
    eta : float
        Second dilation, eta > 0 (default 1, Prop. 2's f_eps). The chain (16) is invariant
        under x -> (a x1, b x2, a b x3, a^2 b x4, ..., a^(n-2) b xn), u -> (a u1, b u2), so
        (a, b) = (eps, eps eta) keeps transversality just as eps does: H is multiplied by
        invertible diagonal matrices on both sides. eta trades the components against each
        other (for a vehicle: heading and steering against lateral reach).
    construction : {"product", "paper"}
        ``"paper"``: the recursion above, as printed. ``"product"`` (default): the same
        factors multiplied in the chain's group without truncating at each level (see
        :func:`_product_form`); identical to ``"paper"`` for n <= 4. For n >= 6 the printed
        recursion is transverse only for super-exponentially separated mu (mu_6 / mu_5 ~
        1e3, mu_7 / mu_6 ~ 1e13), unusable in floating point; the product is transverse
        with mu_l / mu_{l-1} ~ 4-6.

    Notes
    -----
    Scaling every mu_l by lambda dilates f by lambda (each component has the degree of its
    weight in mu), so coefficients and eps are redundant up to that scale; the stored
    coefficients fix it by max |f^n| = 1.
    """

    def __init__(self, mu, eps: float = 1.0, construction: str = "product",
                 eta: float = 1.0) -> None:
        if construction not in CONSTRUCTIONS:
            raise ParameterError(f"construction must be one of {sorted(CONSTRUCTIONS)}, got "
                                 f"{construction!r}")
        self.construction = construction
        self._form = CONSTRUCTIONS[construction]
        mu_arr = np.asarray(mu, dtype=float)
        if mu_arr.ndim != 1 or mu_arr.size < 1:
            raise ShapeError(f"mu must be a sequence of n-2 >= 1 coefficients, got {mu!r}")
        if not np.all(np.isfinite(mu_arr)):
            raise ParameterError(f"mu must be finite, got {tuple(mu_arr)}")
        self.mu = tuple(float(m) for m in mu_arr)
        self.eps = positive(eps, "eps")
        self.eta = positive(eta, "eta")
        self.n = mu_arr.size + 2
        self.n_angles = self.n - 2
        self.weights = chain_weights(self.n)
        self._scale = self.eps**self.weights * np.where(np.arange(self.n) >= 1, self.eta, 1.0)
        self._scale_list = self._scale.tolist()

    def with_eps(self, eps: float, eta: float = 1.0) -> ChainTransverseFunction:
        """The same coefficients with other dilations eps and eta."""
        return ChainTransverseFunction(self.mu, eps, self.construction, eta)

    def _evaluate(self, alpha):
        value, jac = self._form(alpha, self.mu)
        return value * self._scale, jac * self._scale[:, None]

    def components(self, alpha: tuple) -> tuple[list, list]:
        """Value and Jacobian on components: ``alpha`` is a tuple of n-2 angle components.

        Returns the n value components and the n x (n-2) Jacobian as nested lists; the hot
        path of the feedback laws (numpy scalars for one state).
        """
        n, k, sc = self.n, self.n_angles, self._scale_list
        if self.construction == "product":
            flat = _product_form_fn(n)(*alpha, *self.mu)
            value = [flat[i] * sc[i] for i in range(n)]
            jac = [[flat[n + i * k + j] * sc[i] for j in range(k)] for i in range(n)]
            return value, jac
        v, J = self._evaluate(comp.join(alpha))
        return list(comp.split(v)), [list(comp.split(J[..., i, :])) for i in range(n)]

    def symbolic(self) -> tuple[sp.Matrix, tuple[sp.Symbol, ...]]:
        """f_eps in the angles a3..an, with mu, eps and eta as exact rationals.

        The rationals are the binary values of the floats, so the expressions are exactly
        the function the numerical code evaluates, up to its rounding.
        """
        f, a, m = _symbolic_form(self.n, self.construction)
        exact = dict(zip(m, (sp.Rational(v) for v in self.mu), strict=True))
        scale = [sp.Rational(self.eps) ** int(w) * (sp.Rational(self.eta) if i >= 1 else 1)
                 for i, w in enumerate(self.weights)]
        return sp.Matrix([sc * e.subs(exact) for sc, e in zip(scale, f, strict=True)]), a

    @property
    def size(self) -> float:
        """max over the torus of |f_eps(alpha)| (grid, then refinement)."""
        return _size(self.mu, self.eps, self.construction, self.eta)

    def __repr__(self) -> str:
        mu = ", ".join(f"{m:.6g}" for m in self.mu)
        eta = f", eta={self.eta:g}" if self.eta != 1 else ""
        return (f"ChainTransverseFunction(mu=({mu}), eps={self.eps:g}{eta}, "
                f"construction={self.construction!r})")


def _chain_recursion(alpha: np.ndarray, mu: tuple[float, ...]) -> tuple[np.ndarray, np.ndarray]:
    """Value and exact Jacobian of the undilated f^n; a loop over l = 3..n, not over points."""
    n = len(mu) + 2
    batch = alpha.shape[:-1]
    s, c = np.sin(alpha), np.cos(alpha)
    s2, c2 = 2.0 * s * c, c * c - s * s
    f = np.zeros((*batch, n))
    jac = np.zeros((*batch, n, n - 2))
    m = mu[0]
    f[..., 0], f[..., 1], f[..., 2] = m * s[..., 0], m * c[..., 0], m * m * s2[..., 0] / 4
    jac[..., 0, 0], jac[..., 1, 0] = m * c[..., 0], -m * s[..., 0]
    jac[..., 2, 0] = m * m * c2[..., 0] / 2
    for j in range(1, n - 2):  # j indexes alpha_l with l = j + 3
        l = j + 3
        m = mu[j]
        m_pow = m ** (l - 2)
        f1, jac1 = f[..., 0].copy(), jac[..., 0, :].copy()
        f[..., 0] += m * s[..., j]
        jac[..., 0, j] += m * c[..., j]
        f[..., l - 2] += m_pow * c[..., j]
        jac[..., l - 2, j] -= m_pow * s[..., j]
        f[..., l - 1] = m ** (l - 1) * s2[..., j] / 4 + m_pow * c[..., j] * f1
        jac[..., l - 1, :] = m_pow * c[..., j][..., None] * jac1
        jac[..., l - 1, j] += m ** (l - 1) * c2[..., j] / 2 - m_pow * s[..., j] * f1
    return f, jac


def _product_form(alpha: np.ndarray, mu: tuple[float, ...]) -> tuple[np.ndarray, np.ndarray]:
    """Value and exact Jacobian of the untruncated product f = h_n * ... * h_3.

    The product is taken in the chain's group, (x*y)_1 = x1 + y1,
    (x*y)_k = y_k + sum_{j<=k-2} x_{k-j} y1^j / j!, for which g1 and g2 are left-invariant;
    h_l is f^3's circle in the coordinates (x1, x_{l-1}, x_l) with weights. Prop. 2's
    recursion is this product truncated to R^l at every level. See :func:`_product_form_fn`
    for the closed form.
    """
    n = len(mu) + 2
    flat = comp.join(_product_form_fn(n)(*comp.split(alpha), *mu))
    return flat[..., :n], flat[..., n:].reshape(*flat.shape[:-1], n, n - 2)


@cache
def _product_form_fn(n: int):
    """The closed form of the product, lambdified once per n with mu as arguments.

    With s_k = sum_{j=3..k} mu_j sin a_j (s_2 = 0), c_k = mu_k^{k-2} cos a_k and
    d_k = mu_k^{k-1} sin(2 a_k) / 4:

        f_1 = s_n,
        f_i = sum_{k=3}^{min(i+1, n)} c_k s_{k-1}^{i+1-k} / (i+1-k)!
              + sum_{k=3}^{i} d_k s_{k-1}^{i-k} / (i-k)!          (i = 2..n)

    Returns ``fn(a_3..a_n, mu_3..mu_n) -> [f_1..f_n, df_1/da_3, ..., df_n/da_n]`` (the
    Jacobian row-major), sympy's exact derivative with common subexpressions shared; it
    runs on numpy scalars (one robot) and on arrays (a batch or a grid) alike.
    """
    f, a, m = _symbolic_form(n, "product")
    jac = f.jacobian(sp.Matrix(a))
    return sp.lambdify([*a, *m], [*f, *jac], modules="numpy", cse=True)


@cache
def _symbolic_form(n: int, construction: str) -> tuple[sp.Matrix, tuple, tuple]:
    """f^n undilated, as sympy expressions in the angles a3..an and the coefficients m3..mn.

    ``"product"``: the closed form of :func:`_product_form_fn`; ``"paper"``: the recursion
    of :class:`ChainTransverseFunction`.
    """
    a = sp.symbols(f"a3:{n + 1}", real=True)
    m = sp.symbols(f"m3:{n + 1}", real=True)
    if construction == "paper":
        f = [m[0] * sp.sin(a[0]), m[0] * sp.cos(a[0]), m[0] ** 2 * sp.sin(2 * a[0]) / 4]
        for l in range(4, n + 1):
            ml, al, f1 = m[l - 3], a[l - 3], f[0]
            f[0] = f[0] + ml * sp.sin(al)
            f[l - 2] = f[l - 2] + ml ** (l - 2) * sp.cos(al)
            f.append(ml ** (l - 1) * sp.sin(2 * al) / 4 + ml ** (l - 2) * sp.cos(al) * f1)
        return sp.Matrix(f), a, m
    s = {2: sp.Integer(0)}
    for k in range(3, n + 1):
        s[k] = s[k - 1] + m[k - 3] * sp.sin(a[k - 3])
    c = {k: m[k - 3] ** (k - 2) * sp.cos(a[k - 3]) for k in range(3, n + 1)}
    d = {k: m[k - 3] ** (k - 1) * sp.sin(a[k - 3]) * sp.cos(a[k - 3]) / 2
         for k in range(3, n + 1)}
    f = [s[n]]
    for i in range(2, n + 1):
        f.append(sum(c[k] * s[k - 1] ** (i + 1 - k) / factorial(i + 1 - k)
                     for k in range(3, min(i + 1, n) + 1))
                 + sum(d[k] * s[k - 1] ** (i - k) / factorial(i - k) for k in range(3, i + 1)))
    return sp.Matrix(f), a, m


CONSTRUCTIONS = {"product": _product_form, "paper": _chain_recursion}


@cache
def _size(mu: tuple[float, ...], eps: float, construction: str = "product",
          eta: float = 1.0) -> float:
    f = ChainTransverseFunction(mu, eps, construction, eta)
    res = torus_minimum(lambda a: -np.linalg.norm(f.value(a), axis=-1), f.n_angles,
                        points_per_axis=default_points_per_axis(f.n_angles, 50_000))
    return -res.value


def _unit_scale(mu: np.ndarray, grid: np.ndarray, construction: str) -> float:
    """lambda such that max over ``grid`` of |f(lambda mu)| = 1, from one grid evaluation."""
    n = mu.size + 2
    values, _ = CONSTRUCTIONS[construction](grid, tuple(mu))
    r = chain_weights(n)
    sq = values**2

    def excess(log_lam):
        return np.log(np.max(sq @ np.exp(2 * r * log_lam))) / 2

    return float(np.exp(brentq(excess, -30.0, 30.0)))


@dataclass(frozen=True)
class CoefficientSearch:
    """Result of :func:`search_coefficients`.

    Attributes
    ----------
    n : int
        Chain dimension.
    mu : tuple of float
        Coefficients mu_3..mu_n, scaled so that max |f| = 1 over the torus.
    construction : str
        ``"product"`` or ``"paper"``.
    min_singular_value : float
        Smallest singular value of H over the torus (from :func:`certify`).
    holds : bool
        Whether :func:`certify` certifies the result.
    size : float
        max |f| over the torus after refinement (1 up to the grid's resolution).
    seconds : float
        Wall time of the search.
    evaluations : int
        Objective evaluations of the optimiser.
    """

    n: int
    mu: tuple[float, ...]
    construction: str
    min_singular_value: float
    holds: bool
    size: float
    seconds: float
    evaluations: int


def search_coefficients(
    n: int, *, construction: str = "product", score: str = "raw", grid_budget: int = 4_000,
    refine: int = 8, scan: int = 21,
) -> CoefficientSearch:
    """Search mu_3..mu_n maximising the worst-case smallest singular value of H.

    The score of a candidate is sigma_min(H) over the torus (coarse grid, then batched local
    refinement) for the function scaled to unit size; the scale is fixed by that
    normalisation, so the search runs over the n-3 ratios log(mu_l / mu_{l-1}). Most of that
    space is not transverse (the score is 0 there), so the search follows the recursion of
    Prop. 2: for l = 4..n it scans the new ratio with the earlier ones kept, then polishes
    all ratios with Nelder-Mead on log(score). The result is certified on a fine grid.

    Parameters
    ----------
    n : int
        Chain dimension, 3 <= n.
    construction : {"product", "paper"}
        See :class:`ChainTransverseFunction`.
    score : {"raw", "equilibrated"}
        ``"raw"``: sigma_min of H itself (the criterion above). ``"equilibrated"``: sigma_min
        of H with fixed row and column scales (what :func:`certify` decides ``holds`` on),
        for dimensions where the raw value is too small to certify (n = 8).
    grid_budget : int
        Grid points of each score evaluation.
    refine : int
        Local refinements of each score evaluation (see :func:`torus_minimum`).
    scan : int
        Values of each new ratio tried, over log ratios in [0, 5].
    """
    n = _check_n(n)
    if score not in ("raw", "equilibrated"):
        raise ParameterError(f"score must be 'raw' or 'equilibrated', got {score!r}")
    t0 = time.perf_counter()
    evaluations = 0
    system_by_n = {}

    def normalised(log_ratios: np.ndarray) -> np.ndarray:
        mu = np.exp(np.concatenate([[0.0], np.cumsum(log_ratios)]))
        k = mu.size
        grid = torus_grid(k, default_points_per_axis(k, 4 * grid_budget))
        return mu * _unit_scale(mu, grid, construction)

    def log_score(log_ratios: np.ndarray) -> float:
        nonlocal evaluations
        evaluations += 1
        f = ChainTransverseFunction(normalised(log_ratios), 1.0, construction)
        system = system_by_n.setdefault(f.n, ChainSystem(f.n))
        scales = matrix_scales(transversality_matrix(system, f, torus_grid(f.n_angles, 6)))

        def sigma_min(alpha):
            H = transversality_matrix(system, f, alpha)
            if score == "equilibrated":
                return scaled_singular_value(H, scales)
            return smallest_singular_value(H, scales)

        # Refinement matters: on a coarse grid alone the optimiser learns to hide the
        # near-singular points between grid nodes.
        points = max(4, int(grid_budget ** (1 / f.n_angles)))
        value = torus_minimum(sigma_min, f.n_angles, points_per_axis=points,
                              refine=refine).value
        return float(np.log(max(value, 1e-300)))

    ratios = np.zeros(0)
    for _ in range(4, n + 1):
        trials = [np.append(ratios, r) for r in np.linspace(0.0, 5.0, scan)]
        ratios = max(trials, key=log_score)
        ratios = minimize(lambda r: -log_score(r), ratios, method="Nelder-Mead",
                          options={"xatol": 1e-3, "fatol": 1e-4, "maxiter": 200 * ratios.size}).x
    mu = normalised(ratios)
    # The coarse grid can miss the peak of |f|: fix the scale on the refined size, so that
    # eps <= 1 really bounds |f_eps| by eps.
    log_lam = brentq(lambda s: np.log(_size(tuple(mu * np.exp(s)), 1.0, construction)),
                     -0.5, 0.5, xtol=1e-10)
    mu = mu * np.exp(log_lam)
    cert = certify(ChainSystem(n), ChainTransverseFunction(mu, 1.0, construction))
    return CoefficientSearch(n, tuple(float(m) for m in mu), construction,
                             cert.min_singular_value, cert.holds,
                             _size(tuple(mu), 1.0, construction), time.perf_counter() - t0,
                             evaluations)


@cache
def stored_coefficients() -> dict[int, dict]:
    """The searched coefficients shipped with the package, keyed by n (3..8).

    Each entry has ``mu``, ``construction``, ``min_singular_value`` and ``size`` (see
    :class:`CoefficientSearch`).
    """
    text = resources.files("transverse").joinpath("data/chain_mu.json").read_text()
    return {int(n): entry for n, entry in json.loads(text)["coefficients"].items()}


def chain_transverse_function(
    n: int, eps: float = 1.0, mu=None, construction: str = "product"
) -> ChainTransverseFunction:
    """The Prop. 2 function for the (2, n) chain, with searched or given coefficients.

    Parameters
    ----------
    n : int
        Chain dimension, n >= 3. Searched coefficients are shipped for n <= 8; beyond,
        pass ``mu`` or run :func:`search_coefficients`.
    eps : float
        Dilation, eps > 0. With the shipped coefficients max |f| = 1 at eps = 1, so for
        eps <= 1, |f_eps(alpha)| <= eps everywhere on the torus.
    mu : sequence of n-2 floats, optional
        Coefficients mu_3..mu_n to use instead of the shipped ones.
    construction : {"product", "paper"}
        Used with ``mu``; the shipped coefficients carry their own.

    Returns
    -------
    ChainTransverseFunction
    """
    n = _check_n(n)
    eps = positive(eps, "eps")
    if mu is None:
        table = stored_coefficients()
        if n not in table:
            raise DimensionError(
                f"no stored coefficients for n = {n} (stored: {sorted(table)}); pass mu= or "
                "run transverse.search_coefficients(n)")
        mu, construction = table[n]["mu"], table[n]["construction"]
    elif len(mu) != n - 2:
        raise ShapeError(f"mu must have n-2 = {n - 2} entries for n = {n}, got {len(mu)}")
    return ChainTransverseFunction(mu, eps, construction)
