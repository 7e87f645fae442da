"""Transverse functions for (2, n) chain systems: Proposition 2, its dilation, and its
coefficients.

Prop. 2's factors are used in three ways: the printed recursion (``construction="paper"``);
their untruncated product in the chain's group (``"product"``), which agrees with it for
n <= 4 and stays usable for n >= 6 where the printed recursion needs coefficients separated
by factors of 1e3 to 1e13; and the product of the exact group exponentials of which each
factor is the truncation (``"exponential"``), better conditioned for n >= 5 (see
:class:`ChainTransverseFunction`).

The seed only says that suitable coefficients mu_3..mu_n exist. They were searched offline
(:mod:`transverse.functions.search`) for the function scaled to unit size (max over the
torus of |f| = 1), so that eps is an error size: for eps <= 1, |f_eps(alpha)| <= eps for
every alpha. The product's maximise the smallest singular value of H(alpha) over the torus;
the exponential construction's amplitudes (mu, nu) minimise the control gain sup |E H^+|
(n = 5; n = 6 was tuned for sigma_min, n = 7, 8 reuse the product's mu). All are committed
in ``transverse/data/chain_mu.json``, certified: ``scripts/search_chain_coefficients.py``
regenerates the product's, ``scripts/exponential_coefficients.py`` the exponential ones
from their starts.
"""

from __future__ import annotations

import json
from functools import cache
from importlib import resources
from math import factorial

import numpy as np
import sympy as sp

from .. import _components as comp
from .._validate import positive
from ..errors import DimensionError, ParameterError, ShapeError
from .base import TransverseFunction
from .torus import default_points_per_axis, torus_minimum

__all__ = [
    "ChainTransverseFunction",
    "chain_transverse_function",
    "stored_coefficients",
]


def chain_weights(n: int) -> np.ndarray:
    """Dilation weights r = (1, 1, 2, ..., n-1) of the (2, n) chain system."""
    return np.array([1, *range(1, n)], dtype=float)


def _check_n(n) -> int:
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 3:
        raise DimensionError(f"chain dimension must be an integer n >= 3, got n = {n!r}")
    return int(n)


class ChainTransverseFunction(TransverseFunction):
    """f_eps of Proposition 2: a function T^{n-2} -> R^n transverse to the (2, n) chain.

    Built by the recursion (docs/mathematics.md section 2, the seed's misprint in f^3 corrected)::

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
    construction : {"product", "paper", "exponential"}
        ``"paper"``: the recursion above, as printed. ``"product"`` (default): the same
        factors multiplied in the chain's group without truncating at each level (see
        :func:`_product_form`); identical to ``"paper"`` for n <= 4 (the stored default of
        :func:`chain_transverse_function` for n <= 4; ``"exponential"`` is for n = 5..8).
        For n >= 6 the printed
        recursion is transverse only for super-exponentially separated mu (mu_6 / mu_5 ~
        1e3, mu_7 / mu_6 ~ 1e13), unusable in floating point; the product is transverse
        with mu_l / mu_{l-1} ~ 4-6. ``"exponential"``: the product of the group
        exponentials E_l = exp(mu_l sin(a_l) X_1 + nu_l cos(a_l) e_{l-1}), of which the
        product's factors are the first-order truncation (see :func:`_exponential_form`).
    nu : sequence of n-2 floats, optional
        ``"exponential"`` only: the cos amplitudes nu_3..nu_n, default mu_l^(l-2) (the
        product's circles, exponentiated). Free amplitudes are better conditioned.

    Notes
    -----
    Scaling every mu_l by lambda (and nu_l by lambda^(l-2)) dilates f by lambda (each
    component has the degree of its weight in the coefficients), so coefficients and eps
    are redundant up to that scale; the stored coefficients fix it by max |f^n| = 1.

    Two functions are equal when their construction, coefficients and dilations are.
    """

    def __init__(self, mu, eps: float = 1.0, construction: str = "product",
                 eta: float = 1.0, nu=None) -> None:
        if construction not in CONSTRUCTIONS:
            raise ParameterError(f"construction must be one of {sorted(CONSTRUCTIONS)}, got "
                                 f"{construction!r}")
        self.construction = construction
        self._form = CONSTRUCTIONS[construction]
        mu_arr = _coefficient_array(mu, "mu")
        self.mu = tuple(float(m) for m in mu_arr)
        self.n = mu_arr.size + 2
        if nu is not None and construction != "exponential":
            raise ParameterError(f"nu (free cos amplitudes) is for construction="
                                 f"'exponential', not {construction!r}")
        if construction == "exponential":
            nu_arr = (mu_arr ** np.arange(1, self.n - 1) if nu is None
                      else _coefficient_array(nu, "nu"))
            if nu_arr.size != mu_arr.size:
                raise ShapeError(f"nu must have as many entries as mu ({mu_arr.size}), got "
                                 f"{nu_arr.size}")
            self.nu = tuple(float(v) for v in nu_arr)
        else:
            self.nu = None
        self.eps = positive(eps, "eps")
        self.eta = positive(eta, "eta")
        self.n_angles = self.n - 2
        self.weights = chain_weights(self.n)
        self._scale = self.eps**self.weights * np.where(np.arange(self.n) >= 1, self.eta, 1.0)
        self._scale_list = self._scale.tolist()

    @property
    def coefficients(self) -> tuple[float, ...]:
        """Every coefficient of the construction: mu, then nu for ``"exponential"``."""
        return self.mu + (self.nu or ())

    def _key(self) -> tuple:
        return (self.construction, self.coefficients, self.eps, self.eta)

    def __eq__(self, other) -> bool:
        if not isinstance(other, ChainTransverseFunction):
            return NotImplemented
        return self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())

    def with_scale(self, lam: float) -> ChainTransverseFunction:
        """The coefficients dilated by ``lam`` (mu_l -> lam mu_l, nu_l -> lam^(l-2) nu_l),
        which dilates the undilated function by lam; eps and eta are kept."""
        nu = None if self.nu is None else np.asarray(self.nu) * lam ** np.arange(1, self.n - 1)
        return ChainTransverseFunction(np.asarray(self.mu) * lam, self.eps, self.construction,
                                       self.eta, nu=nu)

    def with_eps(self, eps: float, eta: float = 1.0) -> ChainTransverseFunction:
        """The same coefficients with other dilations eps and eta."""
        return ChainTransverseFunction(self.mu, eps, self.construction, eta, nu=self.nu)

    def _evaluate(self, alpha):
        value, jac = self._form(alpha, self.coefficients)
        return value * self._scale, jac * self._scale[:, None]

    def value(self, alpha) -> np.ndarray:
        """f_eps(alpha), shape (..., n): the closed form without its Jacobian (grids)."""
        alpha = self._angles(alpha)
        if self.construction == "paper":
            return self._evaluate(alpha)[0]
        flat = _closed_value_fn(self.n, self.construction)(*comp.split(alpha),
                                                           *self.coefficients)
        return comp.join(flat) * self._scale

    def components(self, alpha: tuple) -> tuple[list, list]:
        """Value and Jacobian on components: ``alpha`` is a tuple of n-2 angle components.

        Returns the n value components and the n x (n-2) Jacobian as nested lists; the hot
        path of the feedback laws (numpy scalars for one state).
        """
        n, k, sc = self.n, self.n_angles, self._scale_list
        if self.construction != "paper":
            flat = _closed_form_fn(n, self.construction)(*alpha, *self.coefficients)
            value = [flat[i] * sc[i] for i in range(n)]
            jac = [[flat[n + i * k + j] * sc[i] for j in range(k)] for i in range(n)]
            return value, jac
        v, J = self._evaluate(comp.join(alpha))
        return list(comp.split(v)), [list(comp.split(J[..., i, :])) for i in range(n)]

    def symbolic(self) -> tuple[sp.Matrix, tuple[sp.Symbol, ...]]:
        """f_eps in the angles a3..an, with its coefficients, eps and eta as exact rationals.

        The rationals are the binary values of the floats, so the expressions are exactly
        the function the numerical code evaluates, up to its rounding.
        """
        f, a, m = _symbolic_form(self.n, self.construction)
        exact = dict(zip(m, (sp.Rational(v) for v in self.coefficients), strict=True))
        scale = [sp.Rational(self.eps) ** int(w) * (sp.Rational(self.eta) if i >= 1 else 1)
                 for i, w in enumerate(self.weights)]
        return sp.Matrix([sc * e.subs(exact) for sc, e in zip(scale, f, strict=True)]), a

    @property
    def size(self) -> float:
        """max over the torus of |f_eps(alpha)| (grid, then refinement)."""
        return _size(self)

    def __repr__(self) -> str:
        mu = ", ".join(f"{m:.6g}" for m in self.mu)
        nu = "" if self.nu is None else ", nu=(" + ", ".join(f"{v:.6g}" for v in self.nu) + ")"
        eta = f", eta={self.eta:g}" if self.eta != 1 else ""
        return (f"ChainTransverseFunction(mu=({mu}){nu}, eps={self.eps:g}{eta}, "
                f"construction={self.construction!r})")


def _coefficient_array(values, name: str) -> np.ndarray:
    arr = np.asarray(values, dtype=float)
    if arr.ndim != 1 or arr.size < 1:
        raise ShapeError(f"{name} must be a sequence of n-2 >= 1 coefficients, got {values!r}")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"{name} must be finite, got {tuple(arr)}")
    return arr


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
    recursion is this product truncated to R^l at every level. See :func:`_closed_form_fn`
    for the closed form.
    """
    return _closed_form(alpha, mu, "product")


def _exponential_form(alpha: np.ndarray, coefficients: tuple[float, ...]
                      ) -> tuple[np.ndarray, np.ndarray]:
    """Value and exact Jacobian of f = E_n * ... * E_3, E_l the group exponential.

    E_l(a) = exp(mu_l sin(a) X_1 + nu_l cos(a) e_{l-1}) from the identity, in the chain's
    group (see :func:`_product_form`): with s = mu_l sin a, its components are s, then 0 up
    to e_{l-1}, then nu_l cos(a) s^(k-l+1) / (k-l+2)! for k >= l-1. The product's factor
    h_l keeps the first two of these terms; the rest make each factor an exact
    one-parameter displacement along the loop, which is better conditioned for n >= 5.
    ``coefficients`` is (mu_3..mu_n, nu_3..nu_n).
    """
    return _closed_form(alpha, coefficients, "exponential")


def _closed_form(alpha, coefficients, construction):
    n = len(coefficients) // (2 if construction == "exponential" else 1) + 2
    flat = comp.join(_closed_form_fn(n, construction)(*comp.split(alpha), *coefficients))
    return flat[..., :n], flat[..., n:].reshape(*flat.shape[:-1], n, n - 2)


@cache
def _closed_form_fn(n: int, construction: str):
    """The closed form of a group product, lambdified once per n with its coefficients
    as arguments.

    For ``"product"``:

    With s_k = sum_{j=3..k} mu_j sin a_j (s_2 = 0), c_k = mu_k^{k-2} cos a_k and
    d_k = mu_k^{k-1} sin(2 a_k) / 4:

        f_1 = s_n,
        f_i = sum_{k=3}^{min(i+1, n)} c_k s_{k-1}^{i+1-k} / (i+1-k)!
              + sum_{k=3}^{i} d_k s_{k-1}^{i-k} / (i-k)!          (i = 2..n)

    Returns ``fn(a_3..a_n, coefficients) -> [f_1..f_n, df_1/da_3, ..., df_n/da_n]`` (the
    Jacobian row-major), sympy's exact derivative with common subexpressions shared; it
    runs on numpy scalars (one robot) and on arrays (a batch or a grid) alike.
    """
    f, a, m = _symbolic_form(n, construction)
    jac = f.jacobian(sp.Matrix(a))
    return sp.lambdify([*a, *m], [*f, *jac], modules="numpy", cse=True)


@cache
def _closed_value_fn(n: int, construction: str):
    """The value part of :func:`_closed_form_fn`: ``fn(a_3..a_n, coefficients) -> [f_1..f_n]``
    (the same expressions, lambdified without the Jacobian)."""
    f, a, m = _symbolic_form(n, construction)
    return sp.lambdify([*a, *m], list(f), modules="numpy", cse=True)


@cache
def _symbolic_form(n: int, construction: str) -> tuple[sp.Matrix, tuple, tuple]:
    """f^n undilated, as sympy expressions in the angles a3..an and the coefficients m3..mn.

    ``"product"``: the closed form of :func:`_closed_form_fn`; ``"paper"``: the recursion
    of :class:`ChainTransverseFunction`; ``"exponential"``: the product of
    :func:`_exponential_form`, whose coefficient symbols are m3..mn then b3..bn.
    """
    a = sp.symbols(f"a3:{n + 1}", real=True)
    m = sp.symbols(f"m3:{n + 1}", real=True)
    if construction == "exponential":
        b = sp.symbols(f"b3:{n + 1}", real=True)
        f = None
        for l in range(n, 2, -1):  # E_n * E_{n-1} * ... * E_3, left to right
            s_l = m[l - 3] * sp.sin(a[l - 3])
            c_l = b[l - 3] * sp.cos(a[l - 3])
            e = [s_l] + [c_l * s_l ** (k - l + 1) / factorial(k - l + 2) if k >= l - 1
                         else sp.Integer(0) for k in range(2, n + 1)]
            f = e if f is None else _group_product(f, e)
        return sp.Matrix(f), a, (*m, *b)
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


def _group_product(x: list, y: list) -> list:
    """(x*y)_1 = x1 + y1, (x*y)_k = y_k + sum_{j=0}^{k-2} x_{k-j} y1^j / j! (1-based)."""
    return [x[0] + y[0]] + [
        y[k] + sum(x[k - j] * y[0] ** j / factorial(j) for j in range(k))
        for k in range(1, len(x))]


CONSTRUCTIONS = {"product": _product_form, "paper": _chain_recursion,
                 "exponential": _exponential_form}


@cache
def _size(f: ChainTransverseFunction) -> float:
    res = torus_minimum(lambda a: -np.linalg.norm(f.value(a), axis=-1), f.n_angles,
                        points_per_axis=default_points_per_axis(f.n_angles, 50_000))
    return -res.value


@cache
def _stored_tables() -> dict[str, dict[int, dict]]:
    text = resources.files("transverse").joinpath("data/chain_mu.json").read_text()
    data = json.loads(text)
    return {"product": {int(n): e for n, e in data["coefficients"].items()},
            "exponential": {int(n): e for n, e in data.get("exponential", {}).items()}}


def stored_coefficients(construction: str | None = None) -> dict[int, dict]:
    """The coefficients shipped with the package, keyed by n.

    Each entry has ``mu``, ``construction``, ``min_singular_value``, ``size`` and
    ``score`` (see :class:`~transverse.functions.search.CoefficientSearch`);
    ``"exponential"`` entries also have ``nu`` and ``effort`` (sup over the torus of
    |E H^+|, E selecting (u1, u2): the gain from the right-hand side of (17) to the
    controls, for the unit-size function).

    Parameters
    ----------
    construction : {None, "product", "exponential"}
        None (default): for each n the entry :func:`chain_transverse_function` uses, the
        exponential one where there is one, else the product one.
    """
    tables = _stored_tables()
    if construction is None:
        return {**tables["product"], **tables["exponential"]}
    if construction not in tables:
        raise ParameterError(f"stored coefficients are for construction 'product' or "
                             f"'exponential', not {construction!r}")
    return dict(tables[construction])


def chain_transverse_function(
    n: int, eps: float = 1.0, mu=None, construction: str | None = None, nu=None
) -> ChainTransverseFunction:
    """The Prop. 2 function for the (2, n) chain, with stored or given coefficients.

    Parameters
    ----------
    n : int
        Chain dimension, n >= 3. Coefficients are shipped for n <= 8; beyond, pass ``mu``
        or run :func:`~transverse.functions.search.search_coefficients`.
    eps : float
        Dilation, eps > 0. With the shipped coefficients max |f| = 1 at eps = 1, so for
        eps <= 1, |f_eps(alpha)| <= eps everywhere on the torus.
    mu, nu : sequences of n-2 floats, optional
        Coefficients to use instead of the shipped ones (``nu``: ``"exponential"`` only).
    construction : {None, "product", "paper", "exponential"}
        With ``mu``: the construction (default ``"product"``). Without: which stored
        coefficients; None takes the exponential construction where it is stored (n = 5..8,
        better conditioned: see ``stored_coefficients("exponential")``) and the product
        elsewhere.

    Returns
    -------
    ChainTransverseFunction
    """
    n = _check_n(n)
    eps = positive(eps, "eps")
    if mu is None:
        if nu is not None:
            raise ParameterError("nu is given without mu")
        if construction == "paper":
            raise ParameterError("no coefficients are stored for construction 'paper'; pass mu")
        table = stored_coefficients(construction)
        if n not in table:
            raise DimensionError(
                f"no stored coefficients for n = {n} (stored: {sorted(table)}); pass mu= or "
                "run transverse.search_coefficients(n)")
        entry = table[n]
        return ChainTransverseFunction(entry["mu"], eps, entry["construction"],
                                       nu=entry.get("nu"))
    if len(mu) != n - 2:
        raise ShapeError(f"mu must have n-2 = {n - 2} entries for n = {n}, got {len(mu)}")
    default = "exponential" if nu is not None else "product"
    return ChainTransverseFunction(mu, eps, construction or default, nu=nu)
