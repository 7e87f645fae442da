"""Proposition 3: along the simulated closed loop, z = e^{-A x1} (x - f(alpha)) obeys z' = K z."""

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from scipy.linalg import expm

import transverse as tv
from transverse.feedback.chain import chain_shift, exp_shift
from transverse.functions.chain import ChainTransverseFunction


def unbounded_g0(t, x, scale=1.0):
    """Unbounded and time-varying: t x3, sin t, x1^2, ... (the issue's example components)."""
    out = np.empty_like(x)
    out[..., 0] = np.sin(t) + 0.2 * x[..., 0] ** 2
    out[..., 1] = t * x[..., 2]
    out[..., 2] = np.cos(2 * t) + x[..., 0] * x[..., 1]
    t = np.asarray(t, dtype=float)[..., None]
    out[..., 3:] = 0.3 * np.sin((np.arange(3, x.shape[-1]) + 1) * t) * (1 + t)
    return scale * out


def gain(n):
    """A non-normal Hurwitz K, so that z' = K z is not just decoupled decay."""
    return -np.diag(np.linspace(1.0, 2.0, n)) + np.diag(np.full(n - 1, 0.4), 1)


def test_exp_shift_is_the_matrix_exponential():
    for n in (3, 5, 8):
        A = chain_shift(n)
        s = np.array([-1.7, 0.0, 0.4, 2.3])
        np.testing.assert_allclose(exp_shift(n, s), np.stack([expm(A * v) for v in s]),
                                   rtol=1e-13, atol=1e-13)
        # g1(x) - g1(y) = A (x - y): the identity behind (17).
        x, y = np.random.default_rng(n).normal(size=(2, n))
        G = tv.ChainSystem(n).G(np.stack([x, y]))[..., 0]
        np.testing.assert_allclose(G[0] - G[1], A @ (x - y), atol=1e-14)


def closed_loop_z_error(f, K, x0, alpha0, duration, scale):
    law = tv.ChainLaw(f, K, lambda t, x: unbounded_g0(t, x, scale))
    sol = solve_ivp(law.closed_loop, (0.0, duration), np.r_[x0, alpha0], method="DOP853",
                    rtol=1e-12, atol=1e-14, dense_output=True)
    assert sol.success, sol.message
    t = np.linspace(0.0, duration, 41)
    y = sol.sol(t).T
    z = law.z(y[:, : f.n], y[:, f.n :])
    predicted = np.stack([expm(K * s) @ z[0] for s in t])
    return np.max(np.linalg.norm(z - predicted, axis=1) / np.linalg.norm(predicted, axis=1)), y


# The angle rates are ~ |x~| / sigma_min(H): sigma_min ~ 1e-5 for n = 5 makes an O(1) g0
# cost minutes of integration (not accuracy), hence the smaller sizes. n = 7 is out of
# reach: sigma_min ~ 1e-12 gives rates ~ 1e8 |x~_1| and x - f(alpha) is then rounding
# noise amplified 1e12 times (measured; see the issue note).
@pytest.mark.parametrize(("n", "size"), [(3, 1.0), (4, 0.1), (5, 0.01)])
def test_z_follows_exp_Kt_under_unbounded_time_varying_perturbation(n, size):
    f = tv.chain_transverse_function(n, eps=0.5)
    rng = np.random.default_rng(n)
    alpha0 = rng.uniform(0, 2 * np.pi, n - 2)
    x0 = f.value(alpha0) + size * rng.uniform(-0.5, 0.5, n)
    error, y = closed_loop_z_error(f, gain(n), x0, alpha0, duration=3.0, scale=size)
    assert error < 1e-6
    # Hence x~ = e^{A x1} z is bounded by |e^{A x1(T)}| |e^{KT}| |e^{-A x1(0)}| |x~(0)|.
    x_tilde = y[:, :n] - f.value(y[:, n:])
    bound = (np.linalg.norm(exp_shift(n, y[-1, 0]), 2) * np.linalg.norm(expm(3.0 * gain(n)), 2)
             * np.linalg.norm(exp_shift(n, -y[0, 0]), 2) * np.linalg.norm(x_tilde[0]))
    assert np.linalg.norm(x_tilde[-1]) <= bound
    assert bound < 0.5 * np.linalg.norm(x_tilde[0])


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.floats(0.2, 3.0), min_size=1, max_size=2),
       st.lists(st.sampled_from([-1.0, 1.0]), min_size=2, max_size=2))
def test_random_certified_mu_give_a_converging_closed_loop(magnitudes, signs):
    mu = [m * s for m, s in zip(magnitudes, signs, strict=False)]
    n = len(mu) + 2
    f = ChainTransverseFunction(mu, eps=0.5)
    cert = tv.certify(tv.ChainSystem(n), f, grid_budget=20_000)
    assume(cert.holds and cert.min_singular_value > 1e-4)
    law = tv.ChainLaw(f, -1.5, unbounded_g0)
    x0 = np.full(n, 0.3)
    sol = solve_ivp(law.closed_loop, (0.0, 6.0), np.r_[x0, np.zeros(n - 2)], method="DOP853",
                    rtol=1e-9, atol=1e-11)
    assert sol.success
    x, alpha = sol.y[:n, -1], sol.y[n:, -1]
    x_tilde0 = x0 - f.value(np.zeros(n - 2))
    # |z(t)| = e^{-1.5 t} |z(0)| exactly for K = -1.5 I; x~ = e^{A x1} z.
    z_end = law.z(x, alpha)
    z0 = law.z(x0, np.zeros(n - 2))
    assert np.linalg.norm(z_end) == pytest.approx(np.exp(-9.0) * np.linalg.norm(z0), rel=1e-4)
    assert np.linalg.norm(x - f.value(alpha)) < 1e-2 * np.linalg.norm(x_tilde0)


@pytest.mark.parametrize("n", [3, 4, 5, 6])
def test_structured_solve_and_shift_agree_with_dense_linear_algebra(n):
    from transverse.feedback.chain import apply_exp_shift, solve_chain_H

    rng = np.random.default_rng(n)
    f = ChainTransverseFunction(rng.uniform(0.5, 2.0, n - 2))
    alpha = rng.uniform(0, 2 * np.pi, (30, n - 2))
    value, jac = f.value_and_jacobian(alpha)
    H = tv.transversality_matrix(tv.ChainSystem(n), f, alpha)
    rhs = rng.normal(size=(30, n))
    U = solve_chain_H(value, jac, rhs)
    np.testing.assert_allclose(np.einsum("...ij,...j->...i", H, U), rhs, rtol=1e-9, atol=1e-9)
    s = rng.normal(size=30)
    np.testing.assert_allclose(apply_exp_shift(s, rhs),
                               np.einsum("...ij,...j->...i", exp_shift(n, s), rhs), atol=1e-12)
