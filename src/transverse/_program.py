"""Straight-line programs of sympy expressions, differentiated in forward mode.

A train's chart is built by repeated Lie derivatives, z_k = L_g1 z_{k+1} / L_g1 x_N. As
expression trees these grow geometrically: sympy's ``diff`` and ``lambdify`` walk the tree,
not the shared graph, and the 3-trailer chart took minutes. Here every intermediate result
is a named assignment ``s_i = e_i`` (each e_i small, in the inputs and earlier names), and
derivatives are taken in forward mode through the assignments, as automatic
differentiation does: d s_i = sum_j de_i/dq_j v_j + sum_m de_i/ds_m d s_m. The result is
exact (the same derivative, differently written) and its size grows linearly.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

import sympy as sp

__all__ = ["Program"]


class Program:
    """Assignments over ``inputs``, with forward-mode derivatives along vector fields.

    Parameters
    ----------
    inputs : sequence of sympy Symbols
        The independent variables (a vehicle's configuration symbols).
    """

    def __init__(self, inputs: Sequence[sp.Symbol]) -> None:
        self.inputs = tuple(inputs)
        self._values: dict[sp.Symbol, sp.Expr] = {}  # in program order
        self._order: dict[sp.Symbol, int] = {}
        self._derivatives: dict[str, dict[sp.Symbol, sp.Expr]] = {}
        self._fields: dict[str, dict[sp.Symbol, sp.Expr]] = {}

    def let(self, expr) -> sp.Expr:
        """Name ``expr`` (returned as is if it is a number or a single symbol)."""
        expr = sp.sympify(expr)
        if expr.is_Atom:
            return expr
        name = sp.Symbol(f"p_{len(self._values)}_")
        self._order[name] = len(self._values)
        self._values[name] = expr
        return name

    def _named(self, expr) -> list[sp.Symbol]:
        return [s for s in expr.free_symbols if s in self._values]

    def derivative(self, expr, direction: Mapping[sp.Symbol, sp.Expr], key: str) -> sp.Expr:
        """The derivative of ``expr`` along the field ``direction`` (input -> component).

        ``key`` names the field: derivatives of the assignments are kept per key and shared
        by later calls with the same key, which must pass the same field (ValueError if
        not: a stale memo would silently give another field's derivative).
        """
        expr = sp.sympify(expr)
        field = {q: sp.sympify(v) for q, v in direction.items()}
        if self._fields.setdefault(key, field) != field:
            raise ValueError(f"derivative key {key!r} was used with another field")
        memo = self._derivatives.setdefault(key, {})
        pending = [s for s, _ in self.needed([expr]) if s not in memo]
        for s in pending:  # in program order: each after the names it uses
            memo[s] = self.let(self._direct(self._values[s], field, memo))
        return self._direct(expr, field, memo)

    def _direct(self, expr, direction, memo) -> sp.Expr:
        terms = [expr.diff(q) * v for q, v in direction.items() if v != 0 and expr.has(q)]
        terms += [expr.diff(s) * memo[s] for s in self._named(expr) if memo[s] != 0]
        return sp.Add(*terms)

    def gradient(self, expr) -> list[sp.Expr]:
        """d expr / d input, for every input (a Jacobian row)."""
        return [self.derivative(expr, {q: 1}, f"d/d{q}") for q in self.inputs]

    def needed(self, outputs: Sequence) -> list[tuple[sp.Symbol, sp.Expr]]:
        """The assignments ``outputs`` depend on, in program order."""
        seen, stack = set(), [s for e in outputs for s in self._named(sp.sympify(e))]
        while stack:
            s = stack.pop()
            if s not in seen:
                seen.add(s)
                stack.extend(self._named(self._values[s]))
        return [(s, self._values[s]) for s in sorted(seen, key=self._order.__getitem__)]

    def lambdify(self, args: Sequence[sp.Symbol], outputs: Sequence,
                 modules: str = "numpy") -> Callable:
        """``fn(*args) -> list of outputs``: the needed assignments, then the outputs.

        Common subexpressions are shared across the assignments and the outputs (sympy's
        ``cse`` on the small expressions, not on the expanded tree).
        """
        outputs = [sp.sympify(e) for e in outputs]
        assignments = self.needed(outputs)

        def program_cse(exprs):
            names = [s for s, _ in assignments]
            replacements, reduced = sp.cse([e for _, e in assignments] + list(exprs),
                                           symbols=sp.numbered_symbols("c_"), order="none")
            # cse's names may use the program's and the program's may use cse's: order all
            # of them so that each comes after what it uses (depth-first, iteratively).
            values = dict(replacements)
            values.update(zip(names, reduced[:len(names)], strict=True))
            ordered, done = [], set()
            for root in [*names, *values]:
                stack = [(root, False)]
                while stack:
                    node, expanded = stack.pop()
                    if node in done:
                        continue
                    if expanded:
                        done.add(node)
                        ordered.append((node, values[node]))
                        continue
                    stack.append((node, True))
                    stack.extend((d, False) for d in values[node].free_symbols
                                 if d in values and d not in done)
            return ordered, reduced[len(names):]

        return sp.lambdify(list(args), outputs, modules=modules, cse=program_cse)
