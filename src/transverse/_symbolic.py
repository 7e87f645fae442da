"""Turn sympy expressions into batched numpy functions.

``sympy.lambdify`` returns a plain number for a constant component (``0``, ``1``), which
breaks stacking over a batch; the helpers here broadcast every component to the batch shape.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import sympy as sp


def as_sympy_vector(expr, name: str) -> sp.Matrix:
    """Return ``expr`` (a sympy Matrix or a sequence of expressions) as a column Matrix."""
    if isinstance(expr, sp.MatrixBase):
        return sp.Matrix(expr).reshape(len(expr), 1)
    if isinstance(expr, Sequence) and not isinstance(expr, str):
        return sp.Matrix([sp.sympify(e) for e in expr])
    raise TypeError(f"{name} must be a sympy Matrix or a sequence of expressions, got {expr!r}")


def lambdify_vector(
    exprs: sp.Matrix, args: Sequence[sp.Symbol]
) -> Callable[..., np.ndarray]:
    """Lambdify a column of expressions into ``fn(*arrays) -> (..., len(exprs))``.

    ``arrays`` are broadcast together; each output component is broadcast to their common
    shape, constants included. Common subexpressions are eliminated once for all components.
    """
    return broadcast_components(sp.lambdify(list(args), list(exprs), modules="numpy", cse=True))


def broadcast_components(components: Callable[..., list]) -> Callable[..., np.ndarray]:
    """Wrap ``components(*arrays) -> list`` into ``fn(*arrays) -> (..., len)``, every
    component (constants included) broadcast to the arrays' common shape."""

    def fn(*arrays):
        shape = np.broadcast_shapes(*(np.shape(a) for a in arrays))
        values = components(*arrays)
        return np.stack([np.broadcast_to(np.asarray(v, dtype=float), shape) for v in values],
                        axis=-1)

    return fn


def lambdify_matrix(
    exprs: sp.Matrix, args: Sequence[sp.Symbol]
) -> Callable[..., np.ndarray]:
    """Lambdify an (r x c) matrix into ``fn(*arrays) -> (..., r, c)``, broadcast as above."""
    return as_matrix_function(lambdify_vector(sp.Matrix(list(exprs)), args), exprs.shape)


def as_matrix_function(flat: Callable[..., np.ndarray], shape: tuple[int, int]
                       ) -> Callable[..., np.ndarray]:
    """Wrap ``flat(*arrays) -> (..., r c)`` (row-major) into ``fn(*arrays) -> (..., r, c)``."""
    rows, cols = shape

    def fn(*arrays):
        out = flat(*arrays)
        return out.reshape((*out.shape[:-1], rows, cols))

    return fn
