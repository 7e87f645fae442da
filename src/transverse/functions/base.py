"""Transverse functions f: T^k -> R^n, the objects of Theorem 1's condition TC(0).

A transverse function is given by its value and its exact Jacobian on the torus; whether it
is transverse to a given set of control fields is decided by :func:`transverse.certify`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import sympy as sp

from .._symbolic import as_sympy_vector, lambdify_matrix, lambdify_vector
from .._validate import as_batch
from ..errors import ShapeError

__all__ = ["SymbolicTransverseFunction", "TransverseFunction"]


class TransverseFunction:
    """Base class: a smooth function f on the torus T^k with values in R^n.

    Subclasses implement :meth:`_evaluate`, returning value and Jacobian together (they share
    most of their work). ``alpha`` has shape (..., k); angles are taken modulo 2 pi.

    Attributes
    ----------
    n : int
        Dimension of the values (the state dimension of the system it is transverse to).
    n_angles : int
        Dimension k of the torus; k = n_bar - m in Theorem 1.
    """

    n: int
    n_angles: int

    def _evaluate(self, alpha: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        raise NotImplementedError

    def _angles(self, alpha) -> np.ndarray:
        return as_batch(alpha, self.n_angles, "alpha")

    def value(self, alpha) -> np.ndarray:
        """f(alpha), shape (..., n)."""
        return self._evaluate(self._angles(alpha))[0]

    def jacobian(self, alpha) -> np.ndarray:
        """df/dalpha, shape (..., n, n_angles); exact (analytic or symbolic)."""
        return self._evaluate(self._angles(alpha))[1]

    def value_and_jacobian(self, alpha) -> tuple[np.ndarray, np.ndarray]:
        """Both at once, for the feedback laws' hot path."""
        return self._evaluate(self._angles(alpha))

    def symbolic(self) -> tuple[sp.Matrix, tuple[sp.Symbol, ...]] | None:
        """f as exact sympy expressions in angle symbols, or None when it has no such form.

        :func:`transverse.certify` re-evaluates H in high precision from it, which is what
        makes a certificate of a badly graded H (high-order chains) trustworthy.
        """
        return None

    def __repr__(self) -> str:
        return f"{type(self).__name__}(n={self.n}, n_angles={self.n_angles})"


class SymbolicTransverseFunction(TransverseFunction):
    """A user's candidate function written with sympy; its Jacobian is derived symbolically.

    Parameters
    ----------
    expr : sympy Matrix or sequence of n expressions
        f(alpha) in the symbols ``angles``.
    angles : sequence of sympy symbols
        The torus coordinates, in order.

    Examples
    --------
    >>> import sympy as sp
    >>> a = sp.Symbol("a")
    >>> f = SymbolicTransverseFunction([sp.sin(a), sp.cos(a), sp.sin(2 * a) / 4], [a])
    >>> f.value([0.0]).round(3).tolist()
    [0.0, 1.0, 0.0]
    """

    def __init__(self, expr: sp.Matrix | Sequence, angles: Sequence[sp.Symbol]) -> None:
        self.angles = tuple(angles)
        self.expr = as_sympy_vector(expr, "expr")
        free = self.expr.free_symbols - set(self.angles)
        if free:
            raise ShapeError(f"f depends on symbols {sorted(map(str, free))} that are not angles")
        self.n = self.expr.shape[0]
        self.n_angles = len(self.angles)
        self.jacobian_expr = self.expr.jacobian(sp.Matrix(self.angles))
        self._value_fn = lambdify_vector(self.expr, self.angles)
        self._jac_fn = lambdify_matrix(self.jacobian_expr, self.angles)

    def _evaluate(self, alpha):
        cols = np.moveaxis(alpha, -1, 0)
        return self._value_fn(*cols), self._jac_fn(*cols)

    def symbolic(self) -> tuple[sp.Matrix, tuple[sp.Symbol, ...]]:
        """The expressions and angles it was built from."""
        return self.expr, self.angles
