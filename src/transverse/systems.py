"""Control-affine systems x' = g0(t, x) + sum_i g_i(x) u_i, batched over leading axes.

The seed's system (3). Control fields g_1..g_m and the drift or known perturbation g0 are
given as numpy callables or as sympy expressions (lambdified once). ``ChainSystem`` is the
(2, n) chain system (16) with its dilation weights, used by Propositions 1-3.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import sympy as sp

from ._symbolic import as_sympy_vector, lambdify_vector
from ._validate import as_batch
from .errors import DimensionError, ParameterError, ShapeError

__all__ = ["ChainSystem", "ControlAffineSystem"]

FieldFn = Callable[[np.ndarray], np.ndarray]
DriftFn = Callable[[np.ndarray, np.ndarray], np.ndarray]


class ControlAffineSystem:
    """A control-affine system x' = g0(t, x) + G(x) u, equation (3) of the seed.

    Parameters
    ----------
    fields : sequence of m callables or sympy vectors
        The control vector fields g_1..g_m. A callable maps x of shape (..., n) to (..., n);
        a sympy vector (Matrix or list of n expressions) is written in ``state``.
    g0 : callable, sympy vector or None
        Drift or known perturbation g0(t, x) -> (..., n). ``None`` means no drift.
        A sympy vector is written in ``state`` and ``time``.
    n : int, optional
        State dimension; required when every field is a callable.
    state : sequence of sympy symbols, optional
        The state coordinates; required for sympy fields.
    time : sympy symbol, optional
        The time symbol of a sympy ``g0``.
    weights : sequence of int, optional
        Dilation weights r_1..r_n when the fields are homogeneous of degree -1 (section 3);
        they define the blocks of Proposition 1's saturation.

    Attributes
    ----------
    n, m : int
        State and control dimensions.
    symbolic_fields : list of sympy Matrix or None
        The fields in ``state`` when they were given symbolically (used by :func:`larc`).
    """

    def __init__(
        self,
        fields: Sequence[FieldFn | sp.Matrix | Sequence],
        g0: DriftFn | sp.Matrix | Sequence | None = None,
        *,
        n: int | None = None,
        state: Sequence[sp.Symbol] | None = None,
        time: sp.Symbol | None = None,
        weights: Sequence[int] | None = None,
    ) -> None:
        if len(fields) == 0:
            raise DimensionError("a control-affine system needs at least one control field")
        self.state = tuple(state) if state is not None else None
        self.time = time
        # A constant field written with plain numbers, beside symbolic ones, is symbolic too.
        symbolic = [not callable(g) for g in fields]
        if any(symbolic) and self.state is None:
            raise DimensionError("sympy control fields need the state symbols: pass state=...")
        if n is None:
            if self.state is None:
                raise DimensionError("pass n= (the state dimension) for callable fields")
            n = len(self.state)
        self.n = int(n)
        self.m = len(fields)
        self.symbolic_fields: list[sp.Matrix] | None = None
        if all(symbolic):
            self.symbolic_fields = [as_sympy_vector(g, f"g{i + 1}") for i, g in enumerate(fields)]
        self._fields: list[FieldFn] = []
        for i, (g, sym) in enumerate(zip(fields, symbolic, strict=True)):
            if sym:
                vec = as_sympy_vector(g, f"g{i + 1}")
                if vec.shape[0] != self.n:
                    raise ShapeError(f"g{i + 1} has {vec.shape[0]} components, expected {self.n}")
                _check_symbols(vec, self.state, f"g{i + 1}")
                fn = lambdify_vector(vec, self.state)
                self._fields.append(lambda x, fn=fn: fn(*np.moveaxis(x, -1, 0)))
            else:
                self._fields.append(g)
        self._g0 = self._make_g0(g0)
        self.weights = tuple(int(r) for r in weights) if weights is not None else None
        if self.weights is not None and len(self.weights) != self.n:
            raise ShapeError(f"weights {self.weights} must have {self.n} entries")

    def _make_g0(self, g0) -> DriftFn | None:
        if g0 is None or callable(g0):
            return g0
        if self.state is None:
            raise DimensionError("a sympy g0 needs the state symbols: pass state=...")
        vec = as_sympy_vector(g0, "g0")
        if vec.shape[0] != self.n:
            raise ShapeError(f"g0 has {vec.shape[0]} components, expected {self.n}")
        t = self.time if self.time is not None else sp.Symbol("t")
        _check_symbols(vec, (*self.state, t), "g0")
        fn = lambdify_vector(vec, (t, *self.state))
        return lambda t_, x: fn(np.asarray(t_, dtype=float), *np.moveaxis(x, -1, 0))

    @property
    def has_drift(self) -> bool:
        """True when the system has a drift or perturbation term g0."""
        return self._g0 is not None

    def G(self, x) -> np.ndarray:
        """Control matrix [g_1(x) ... g_m(x)], shape (..., n, m)."""
        x = as_batch(x, self.n, "state x")
        return np.stack([np.broadcast_to(g(x), x.shape) for g in self._fields], axis=-1)

    def g0(self, t, x) -> np.ndarray:
        """Drift g0(t, x), shape (..., n); zeros when the system has none."""
        x = as_batch(x, self.n, "state x")
        if self._g0 is None:
            return np.zeros_like(x)
        return np.broadcast_to(self._g0(t, x), x.shape)

    def rhs(self, t, x, u) -> np.ndarray:
        """x' = g0(t, x) + G(x) u for controls u of shape (..., m)."""
        u = as_batch(u, self.m, "control u")
        return self.g0(t, x) + np.einsum("...ij,...j->...i", self.G(x), u)

    def with_drift(self, g0: DriftFn | sp.Matrix | Sequence | None) -> ControlAffineSystem:
        """The same control fields with another drift g0."""
        fields = self.symbolic_fields if self.symbolic_fields is not None else self._fields
        return ControlAffineSystem(fields, g0, n=self.n, state=self.state, time=self.time,
                                   weights=self.weights)


def _check_symbols(vec: sp.Matrix, allowed, name: str) -> None:
    unknown = vec.free_symbols - set(allowed)
    if unknown:
        raise ParameterError(f"{name} uses symbols {sorted(map(str, unknown))} that are not "
                             "state coordinates: substitute numbers for parameters")


class ChainSystem(ControlAffineSystem):
    """The (2, n) chain system (16): x1' = u1, x2' = u2, x_k' = x_{k-1} u1 (k = 3..n).

    g1(x) = (1, 0, x2, ..., x_{n-1}), g2 = (0, 1, 0, ..., 0). The fields are homogeneous of
    degree -1 for the weights r = (1, 1, 2, ..., n-1).

    Parameters
    ----------
    n : int
        Chain dimension, n >= 3.
    g0 : callable, sympy vector or None
        Known additive perturbation g0(t, x) -> (..., n), possibly unbounded (Prop. 3).
    """

    def __init__(self, n: int, g0: DriftFn | sp.Matrix | Sequence | None = None) -> None:
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 3:
            raise DimensionError(f"a (2, n) chain system needs an integer n >= 3, got n = {n!r}")
        n = int(n)
        x = sp.symbols(f"x1:{n + 1}")
        g1 = [sp.Integer(1), sp.Integer(0), *x[1 : n - 1]]
        g2 = [sp.Integer(0), sp.Integer(1)] + [sp.Integer(0)] * (n - 2)
        super().__init__([g1, g2], g0, state=x, time=sp.Symbol("t"),
                         weights=(1, *range(1, n)))

    def G(self, x) -> np.ndarray:
        """[g1(x) g2], shape (..., n, 2); analytic, no lambdified call on the hot path."""
        x = as_batch(x, self.n, "state x")
        out = np.zeros((*x.shape, 2))
        out[..., 0, 0] = 1.0
        out[..., 2:, 0] = x[..., 1:-1]
        out[..., 1, 1] = 1.0
        return out

    def with_drift(self, g0) -> ChainSystem:
        """The chain system with another perturbation g0."""
        return ChainSystem(self.n, g0)
