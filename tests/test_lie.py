"""Lie brackets and the LARC, checked against hand computations and known structure."""

from __future__ import annotations

import time

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from transverse.errors import NonFiniteError, ParameterError, ShapeError, TransverseError
from transverse.lie import LarcResult, larc, lie_bracket
from transverse.systems import ChainSystem, ControlAffineSystem

X, Y, TH, PHI = sp.symbols("x y theta phi")
X1, X2, X3 = R3 = sp.symbols("x1:4")

UNICYCLE = ([sp.cos(TH), sp.sin(TH), 0], [0, 0, 1])
CAR_L = sp.Rational(3, 2)
CAR = ([sp.cos(TH), sp.sin(TH), sp.tan(PHI) / CAR_L, 0], [0, 0, 0, 1])


def _trailers(d1: float = 0.6, d2: float = 0.8):
    """Unicycle with two on-axle trailers: controls (v0, omega0), state (x, y, th0, th1, th2)."""
    th0, th1, th2 = sp.symbols("theta0:3")
    v1 = sp.cos(th0 - th1)  # per unit v0
    g_v = [sp.cos(th0), sp.sin(th0), 0, sp.sin(th0 - th1) / d1, v1 * sp.sin(th1 - th2) / d2]
    g_omega = [0, 0, 1, 0, 0]
    return [g_v, g_omega], (X, Y, th0, th1, th2)


def _ad_name(j: int) -> str:
    name = "g2"
    for _ in range(j):
        name = f"[g1,{name}]"
    return name


def _vec(expr) -> sp.Matrix:
    return sp.Matrix(expr)


# -- lie_bracket ---------------------------------------------------------------------------


def test_unicycle_bracket_matches_hand_computation():
    g1, g2 = map(_vec, UNICYCLE)
    b = lie_bracket(g1, g2, (X, Y, TH))
    # Dg2 = 0 and Dg1 has only the theta column (-sin, cos, 0): [g1,g2] = -Dg1 g2.
    assert sp.simplify(b - sp.Matrix([sp.sin(TH), -sp.cos(TH), 0])) == sp.zeros(3, 1)
    assert sp.simplify(lie_bracket(g2, g1, (X, Y, TH)) + b) == sp.zeros(3, 1)


def _flow(field_fn, x0, t):
    sol = solve_ivp(lambda _t, x: field_fn(x), (0.0, t), x0, rtol=1e-12, atol=1e-14,
                    method="DOP853")
    return sol.y[:, -1]


def test_bracket_sign_agrees_with_flow_commutator():
    """phi^g_{-t} phi^f_{-t} phi^g_t phi^f_t (x) = x + t^2 [f, g](x) + O(t^3)."""
    state = (X, Y, TH, PHI)
    f, g = map(_vec, CAR)
    f_fn = sp.lambdify([state], list(f), "numpy")
    g_fn = sp.lambdify([state], list(g), "numpy")
    x0 = np.array([0.2, -0.4, 0.7, 0.3])
    t = 1e-3
    x = _flow(f_fn, x0, t)
    x = _flow(g_fn, x, t)
    x = _flow(lambda z: -np.asarray(f_fn(z), dtype=float), x, t)
    x = _flow(lambda z: -np.asarray(g_fn(z), dtype=float), x, t)
    numeric = (x - x0) / t**2
    exact = np.array(lie_bracket(f, g, state).subs(dict(zip(state, x0, strict=True))),
                     dtype=float).ravel()
    np.testing.assert_allclose(numeric, exact, atol=5e-3 * np.linalg.norm(exact))
    assert np.linalg.norm(exact) > 0.1


_coeff = st.integers(min_value=-3, max_value=3)
_MONOMIALS = [sp.Integer(1), X1, X3, X1 * X2, X2**2]


@st.composite
def _poly_fields(draw):
    return sp.Matrix([sum(draw(_coeff) * m for m in _MONOMIALS) for _ in range(3)])


@settings(max_examples=15, deadline=None)
@given(_poly_fields(), _poly_fields(), _poly_fields())
def test_antisymmetry_and_jacobi_identity(f, g, h):
    def br(a, b):
        # Expanded, polynomial brackets stay small; the identities are checked exactly.
        return lie_bracket(a, b, R3).expand()

    assert (br(f, g) + br(g, f)).expand() == sp.zeros(3, 1)
    jacobi = br(f, br(g, h)) + br(g, br(h, f)) + br(h, br(f, g))
    assert jacobi.expand() == sp.zeros(3, 1)


def test_bracket_is_not_symmetric_in_general():
    # Guards the two tests above against a bracket that is identically zero.
    f, g = sp.Matrix([1, 0, 0]), sp.Matrix([0, 1, X1**2])
    assert lie_bracket(f, g, R3) == sp.Matrix([0, 0, 2 * X1])


def test_lie_bracket_rejects_wrong_length():
    with pytest.raises(ShapeError, match="components"):
        lie_bracket([1, 0], [0, 1, 0], R3)


# -- LARC satisfied --------------------------------------------------------------------------


@pytest.mark.parametrize("n", range(3, 9))
@pytest.mark.parametrize("where", ["origin", "random"])
def test_chain_system_spans_with_ad_g1_family(n, where):
    rng = np.random.default_rng(n)
    at = None if where == "origin" else rng.uniform(-2.0, 2.0, size=n)
    res = larc(ChainSystem(n), at=at)
    assert res.satisfied and res.rank == n == res.n
    names = [name for name, _ in res.spanning]
    assert names == ["g1"] + [_ad_name(j) for j in range(n - 1)]
    assert len(res.brackets) == n  # [g2, ad^j g2] = 0 and nothing else is generated
    assert res.depth == n - 1
    # ad_{g1}^j g2 = (-1)^j e_{j+2} with [f,g] = Dg f - Df g (constant fields).
    values = dict(res.spanning)
    for j in range(n - 1):
        expected = np.zeros(n)
        expected[j + 1] = (-1) ** j
        np.testing.assert_allclose(values[_ad_name(j)], expected, atol=1e-12)
    x = np.zeros(n) if at is None else at
    np.testing.assert_allclose(values["g1"], [1.0, 0.0, *x[1:-1]], atol=1e-12)


@pytest.mark.parametrize("theta", [0.0, 0.9, -2.5, 3.1])
def test_unicycle_larc(theta):
    res = larc(list(UNICYCLE), (X, Y, TH), at=[1.0, -2.0, theta])
    assert res.satisfied and res.depth == 2
    basis = np.column_stack([v for _, v in res.spanning])
    # det of columns (c, s, 0), (0, 0, 1), (s, -c, 0) is c^2 + s^2 = 1 everywhere.
    assert np.linalg.det(basis) == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("point", [(0, 0, 0, 0), (0.5, -1, 2.0, 1.2), (3, 1, -1.0, -1.4)])
def test_car_larc(point):
    res = larc(list(CAR), (X, Y, TH, PHI), at=point)
    assert res.satisfied and res.rank == 4 and res.depth == 3
    assert [name for name, _ in res.spanning] == ["g1", "g2", "[g1,g2]", "[g1,[g1,g2]]"]
    basis = np.column_stack([v for _, v in res.spanning])
    # By hand: |det(g1, g2, [g1,g2], [g1,[g1,g2]])| = sec^4(phi) / L^2.
    expected = 1.0 / (np.cos(point[3]) ** 4 * float(CAR_L) ** 2)
    assert abs(np.linalg.det(basis)) == pytest.approx(expected, rel=1e-9)


def test_car_needs_brackets_of_length_three():
    res = larc(list(CAR), (X, Y, TH, PHI), at=(0, 0, 0.3, 0.2), max_depth=2)
    assert not res.satisfied and res.rank == 3
    assert "max_depth" in res.message


@pytest.mark.parametrize("point", [
    (0.0, 0.0, 0.0, 0.0, 0.0),
    (1.0, -0.5, 0.4, -0.6, 0.5),        # beta1 = 1.0, beta2 = -1.1
    (-2.0, 3.0, 2.8, 1.7, 0.5),         # beta1 = 1.1, beta2 = 1.2
    (0.3, 0.1, -1.0, 0.2, -1.2),        # beta1 = -1.2, beta2 = 1.4
])
def test_two_trailers_larc(point):
    fields, state = _trailers()
    res = larc(fields, state, at=point)
    assert res.satisfied and res.rank == 5 and res.n == 5
    assert res.depth == 4


def test_two_trailers_growth_vector():
    # Goursat structure: the flag grows (2, 3, 4, 5), so length 3 brackets give rank 4 only.
    fields, state = _trailers()
    ranks = [larc(fields, state, at=(0.1, 0.2, 0.5, 0.1, -0.3), max_depth=k).rank
             for k in (1, 2, 3, 4)]
    assert ranks == [2, 3, 4, 5]


def test_system_input_matches_field_input():
    # sympy Matrices: ControlAffineSystem reads a plain-int list such as [0, 0, 1] as a
    # callable, not as a symbolic field.
    system = ControlAffineSystem([sp.Matrix(g) for g in UNICYCLE], state=(X, Y, TH))
    a = larc(system, at=[0, 0, 0.4])
    b = larc(list(UNICYCLE), (X, Y, TH), at={TH: 0.4, "x": 0, Y: 0})
    assert a.satisfied and b.satisfied
    for (na, va), (nb, vb) in zip(a.spanning, b.spanning, strict=True):
        assert na == nb
        np.testing.assert_allclose(va, vb)


def test_fields_defined_only_away_from_the_unit_cube():
    # sqrt(x1 - 5) is NaN on the default sample cube; the point x1 = 6 is in the domain.
    # [g1, g2] = -Dg1 g2 = (0, 0, -sqrt(x1 - 5)) = (0, 0, -1) there.
    res = larc([[1, 0, sp.sqrt(X1 - 5) * X2], [0, 1, 0]], R3, at=[6.0, 0.0, 0.0])
    assert res.satisfied
    np.testing.assert_allclose(dict(res.spanning)["[g1,g2]"], [0, 0, -1], atol=1e-12)


# -- LARC not satisfied ----------------------------------------------------------------------


def test_constant_fields_close_at_once():
    start = time.perf_counter()
    res = larc([[1, 0, 0], [0, 1, 0]], R3, at=[0.3, 0.2, -1.0], max_depth=50)
    assert time.perf_counter() - start < 1.0
    assert not res.satisfied and res.rank == 2
    assert res.depth == 2 and set(res.brackets) == {"g1", "g2"}
    assert "closes" in res.message


def test_involutive_nonconstant_pair():
    g1, g2 = sp.Matrix([1, 0, X2]), sp.Matrix([0, 1, X1])
    # dx3 - x2 dx1 - x1 dx2 = d(x3 - x1 x2) annihilates both: the pair is integrable.
    assert lie_bracket(g1, g2, R3) == sp.zeros(3, 1)
    for at in ([0, 0, 0], [1.5, -0.7, 2.0]):
        res = larc([g1, g2], R3, at=at, max_depth=10)
        assert res.rank == 2 and not res.satisfied and res.depth == 2


def test_involutive_pair_through_nonlinear_diffeomorphism():
    # Push e1, e2 through y = (x1, x2 + x1^2, x3 + sin x2); brackets of pushed-forward
    # commuting fields vanish, though not term by term before simplification.
    phi = sp.Matrix([X1, X2 + X1**2, X3 + sp.sin(X2)])
    jac = phi.jacobian(R3)
    back = {X2: X2 - X1**2}
    g1 = (jac * sp.Matrix([1, 0, 0])).subs(back)
    g2 = (jac * sp.Matrix([0, 1, 0])).subs(back)
    res = larc([g1, g2], R3, at=[0.4, 0.9, -0.3], max_depth=10)
    assert res.rank == 2 and not res.satisfied and res.depth == 2


def test_commuting_fields_whose_bracket_is_zero_only_after_simplification():
    # Unit radial field and a helical field (rotation + x3 drift) commute, but the raw
    # bracket is a sum of sqrt terms that sympy does not cancel on its own.
    rho = sp.sqrt(X1**2 + X2**2)
    g1, g2 = sp.Matrix([X1 / rho, X2 / rho, 0]), sp.Matrix([-X2, X1, 1])
    raw = lie_bracket(g1, g2, R3)
    assert raw.is_zero_matrix is not True
    assert sp.simplify(raw) == sp.zeros(3, 1)
    res = larc([g1, g2], R3, at=[0.6, -0.8, 0.1], max_depth=3)
    assert res.rank == 2 and not res.satisfied
    assert res.depth == 2 and set(res.brackets) == {"g1", "g2"}


def test_rotation_fields_close_on_sign_duplicates():
    # so(3): [g1,g2] = -+g3 and [g1,g3], [g2,g3] are +- g2, g1: closed at length 3,
    # and the orbits are spheres, so the rank is 2 off the origin and 0 at it.
    g1, g2 = [0, -X3, X2], [X3, 0, -X1]
    res = larc([g1, g2], R3, at=[0.3, -0.5, 0.8], max_depth=10)
    assert res.rank == 2 and res.depth == 3 and len(res.brackets) == 3
    sphere_normal = np.array([0.3, -0.5, 0.8])
    for name, v in res.spanning:
        assert abs(v @ sphere_normal) < 1e-12, name
    at_origin = larc([g1, g2], R3, max_depth=10)
    assert at_origin.rank == 0 and at_origin.spanning == []


def test_constant_multiple_is_a_duplicate():
    # [g1, g2] = 2 g1: nothing new, so the algebra closes with rank 2.
    res = larc([[1, 0, 0], [2 * X1, 1, 0]], R3, at=[0.5, 0.5, 0.5], max_depth=10)
    assert set(res.brackets) == {"g1", "g2"} and res.rank == 2 and res.depth == 2


def test_rank_rises_after_a_depth_that_adds_nothing_at_the_point():
    # [g1,g2] = (0, 0, 2 x1) vanishes at the origin; [g1,[g1,g2]] = (0, 0, 2) does not.
    res = larc([[1, 0, 0], [0, 1, X1**2]], R3)
    assert res.satisfied and res.depth == 3
    values = dict(res.spanning)
    assert "[g1,g2]" not in values
    np.testing.assert_allclose(values["[g1,[g1,g2]]"], [0, 0, 2])


# -- bad input --------------------------------------------------------------------------------


def test_point_of_wrong_length():
    with pytest.raises(ShapeError, match=r"2 entries, expected 3"):
        larc(list(UNICYCLE), (X, Y, TH), at=[0.0, 1.0])


def test_point_with_nan_names_the_coordinate():
    with pytest.raises(NonFiniteError, match="theta"):
        larc(list(UNICYCLE), (X, Y, TH), at=[0.0, 1.0, float("nan")])


def test_dict_point_missing_a_coordinate():
    with pytest.raises(ShapeError, match="missing"):
        larc(list(UNICYCLE), (X, Y, TH), at={X: 0.0, Y: 1.0})


def test_system_without_symbolic_fields():
    system = ControlAffineSystem([lambda x: np.ones_like(x), lambda x: x], n=3)
    with pytest.raises(TransverseError, match="symbolic"):
        larc(system)


def test_parameters_must_be_numeric():
    length = sp.Symbol("L")
    with pytest.raises(ParameterError, match="L"):
        larc([[sp.cos(TH), sp.sin(TH), sp.tan(PHI) / length, 0], [0, 0, 0, 1]],
             (X, Y, TH, PHI))


def test_fields_undefined_at_point():
    with pytest.raises(NonFiniteError, match="g1"):
        larc([[1, 0, 1 / X1], [0, 1, 0]], R3)


@pytest.mark.parametrize("kwargs", [{"max_depth": 0}, {"tol": 0.0}, {"tol": float("nan")}])
def test_bad_options(kwargs):
    with pytest.raises(ParameterError):
        larc(list(UNICYCLE), (X, Y, TH), **kwargs)


def test_summary_reports_the_result():
    res = larc(list(UNICYCLE), (X, Y, TH))
    assert isinstance(res, LarcResult)
    text = str(res)
    assert text == res.summary()
    assert res.message in text and "[g1,g2]" in text and "rank 3" in text
