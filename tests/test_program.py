"""Straight-line programs: forward-mode derivatives through named assignments are the
derivatives of the expanded expressions, and their lambdified form evaluates them."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from transverse._program import Program


def test_derivatives_through_assignments_equal_those_of_the_expanded_expression():
    x, y, t = sp.symbols("x y t", real=True)
    program = Program((x, y, t))
    field = {x: sp.cos(t), y: sp.sin(t), t: sp.tan(y) / 2}
    a = program.let(sp.sin(x * t) + y**2)
    b = program.let(a * sp.exp(-y) / (1 + a**2))
    c = program.let(program.derivative(b, field, "g") / (2 + sp.cos(a)))
    expanded = {a: sp.sin(x * t) + y**2}
    expanded[b] = expanded[a] * sp.exp(-y) / (1 + expanded[a] ** 2)

    def lie(e):
        return sum(e.diff(v) * w for v, w in field.items())

    expanded[c] = lie(expanded[b]) / (2 + sp.cos(expanded[a]))
    outputs = [c, program.derivative(c, field, "g"), *program.gradient(c)]
    truth = [expanded[c], lie(expanded[c]), *(expanded[c].diff(v) for v in (x, y, t))]
    fn = program.lambdify((x, y, t), outputs)
    exact = sp.lambdify((x, y, t), truth)
    rng = np.random.default_rng(0)
    for point in rng.uniform(-1, 1, (20, 3)):
        np.testing.assert_allclose(fn(*point), exact(*point), rtol=1e-12, atol=1e-12)
    # only what the outputs need is evaluated, and the math module works too
    assert len(program.needed([a])) == 1
    np.testing.assert_allclose(program.lambdify((x, y, t), outputs, "math")(0.3, -0.2, 0.7),
                               exact(0.3, -0.2, 0.7), rtol=1e-12)


def test_a_derivative_key_is_bound_to_its_field():
    # Derivatives of the assignments are shared per key; a second field under the same key
    # would silently reuse the first one's, so it is refused.
    x, y = sp.symbols("x y", real=True)
    program = Program((x, y))
    a = program.let(sp.sin(x) * y)
    da = program.lambdify((x, y), [program.derivative(a, {x: 1}, "k")])
    assert da(0.4, 2.0)[0] == pytest.approx(np.cos(0.4) * 2.0)
    with pytest.raises(ValueError, match="another field"):
        program.derivative(a, {y: 1}, "k")
