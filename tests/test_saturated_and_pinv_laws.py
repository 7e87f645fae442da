"""Proposition 1 (bounded control, global convergence at rate k0) and law (4) with n_bar > n."""

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

import transverse as tv

G0_AMPLITUDES = np.array([0.5, 0.3, 0.4])


def bounded_g0(t, x):
    out = np.empty_like(x)
    out[..., 0] = G0_AMPLITUDES[0] * np.sin(t)
    out[..., 1] = G0_AMPLITUDES[1] * np.cos(2 * t)
    out[..., 2] = G0_AMPLITUDES[2] * np.tanh(x[..., 0])
    return out


def run_prop1(x_tilde0, k, duration, rtol):
    f = tv.chain_transverse_function(3)
    law = tv.SaturatedLaw(tv.ChainSystem(3, bounded_g0), f, k0=1.0, k=k)
    alpha0 = np.array([0.4])
    x0 = f.value(alpha0) + x_tilde0
    sol = solve_ivp(law.closed_loop, (0.0, duration), np.r_[x0, alpha0], method="DOP853",
                    rtol=rtol, atol=rtol * 1e-2, dense_output=True)
    assert sol.success, sol.message
    t = np.linspace(0.0, duration, 40 * int(duration) + 1)
    y = sol.sol(t).T
    U = law.extended_control(t, y[:, :3], y[:, 3:])
    error = np.linalg.norm(y[:, :3] - f.value(y[:, 3:]), axis=1)
    # sup |g0| <= |amplitudes| for this g0.
    return law, t, U, error, law.control_bound(np.linalg.norm(G0_AMPLITUDES))


def fitted_rate(t, error, low=1e-9, high=1e-3):
    tail = (error < high) & (error > low)
    assert tail.sum() > 20, "the error never entered the fitting band"
    return -np.polyfit(t[tail], np.log(error[tail]), 1)[0]


@pytest.mark.parametrize("x_tilde0", [np.array([0.0, 0.0, 1000.0]),
                                      np.array([700.0, 0.0, -700.0])])
def test_prop1_bounded_control_and_rate_k0_from_states_of_size_1e3(x_tilde0):
    # Starts with x~2 = 0: the block (x~1, x~2) then shrinks along its ray, so x~2 stays 0
    # and x~3 is not inflated through x~2 u1 (the generic start is the slow test below).
    law, t, U, error, bound = run_prop1(x_tilde0, k=(0.01, 0.01), duration=28.0, rtol=1e-9)
    assert np.linalg.norm(U, axis=1).max() <= bound
    assert error[-1] < 1e-6 * error[0]
    assert fitted_rate(t, error) == pytest.approx(law.k0, rel=0.05)


@pytest.mark.slow
def test_prop1_from_a_generic_state_of_size_1e3():
    # x~2(0) != 0 makes x~3 grow to ~1e4 through x~2 u1 before it decays (the cascade in
    # Prop. 1's proof): about two minutes of integration.
    law, t, U, error, bound = run_prop1(np.array([700.0, -40.0, -1000.0]), k=(0.01, 5e-4),
                                        duration=40.0, rtol=1e-9)
    assert np.linalg.norm(U, axis=1).max() <= bound
    assert fitted_rate(t, error) == pytest.approx(law.k0, rel=0.05)


def test_law4_with_a_redundant_extra_angle_converges_from_small_errors():
    a, b = sp.symbols("a b")
    mu, eps = 0.97, 0.3
    # f^3 plus a second angle that moves x1 only: H is 3 x 4 and keeps rank 3 (its first
    # three columns are those of f^3, det = mu^2 eps^2 / 2).
    expr = [eps * (mu * sp.sin(a) + 0.4 * sp.sin(b)), eps * mu * sp.cos(a),
            eps**2 * mu**2 * sp.sin(2 * a) / 4]
    f = tv.SymbolicTransverseFunction(expr, [a, b])

    def g0(t, x):
        zero = np.zeros(x.shape[:-1])
        return np.stack([0.1 * np.sin(t) + zero, 0.05 + zero, 0.1 * np.cos(t) + zero], axis=-1)

    law = tv.TransverseLaw(tv.ChainSystem(3, g0), f, k=3.0)
    rng = np.random.default_rng(4)
    for _ in range(3):
        alpha0 = rng.uniform(0, 2 * np.pi, 2)
        x0 = f.value(alpha0) + rng.uniform(-0.05, 0.05, 3)
        sol = solve_ivp(law.closed_loop, (0.0, 6.0), np.r_[x0, alpha0], method="DOP853",
                        rtol=1e-10, atol=1e-12)
        x, alpha = sol.y[:3, -1], sol.y[3:, -1]
        err0 = np.linalg.norm(x0 - f.value(alpha0))
        # Law (4) gives x~' = -k x~ + (G(x) - G(f)) u: close to e^{-k t} for small errors.
        assert np.linalg.norm(x - f.value(alpha)) < 1e-5 * err0
        # Both angles moved: the pseudo-inverse spreads the effort over the redundant one.
        assert np.all(np.abs(alpha - alpha0) > 1e-3)
