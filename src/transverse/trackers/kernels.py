"""One-robot fast paths, generated from the laws' own component code.

A control step for one robot is dominated by Python's cost per operation on numpy scalars.
Each law is written once, on components (``ChainLaw.components_for`` in a chart, the SE(2)
law of :mod:`.se2`), and runs a batch on arrays. To make the one-robot path, the same code
runs once on sympy symbols (``_components.SYMBOLIC``), and the expression it builds is compiled,
common subexpressions shared, into a single function of Python floats (sympy's
``lambdify`` with the ``math`` module). The fast path is the law itself, not a copy of it;
``tests/test_kernels.py`` checks the two against each other at random states.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import sympy as sp

from .._program import Program

__all__ = ["compile_floats", "exact"]


def exact(exprs: Sequence) -> list:
    """``exprs`` with every float replaced by the rational it is exactly.

    A traced law carries its gains and constants as sympy Floats, which the code printer
    writes with 15 digits; as rationals they print exactly, so the compiled function uses
    the very numbers the array path does.
    """
    out = []
    for e in exprs:
        e = sp.sympify(e)
        out.append(e.xreplace({v: sp.Rational(v) for v in e.atoms(sp.Float)}))
    return out


def compile_floats(args: Sequence[Sequence[sp.Symbol]], outputs: Sequence,
                   program: Program | None = None) -> Callable:
    """``fn(*groups) -> list of floats``: ``outputs`` compiled for Python floats.

    ``args`` are groups of symbols, each passed as one sequence of floats (a
    configuration, a pose, ...: unpacked inside, cheaper than one long argument list).
    ``program`` holds the named assignments the outputs use, if any (a train's chart).
    """
    args = [list(group) for group in args]
    outputs = exact(outputs)
    if program is None:
        return sp.lambdify(list(args), outputs, modules="math", cse=True)
    return program.lambdify(args, outputs, modules="math")
