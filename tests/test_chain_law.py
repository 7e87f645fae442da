"""Proposition 3: along the simulated closed loop, z = e^{-A x1} (x - f(alpha)) obeys z' = K z."""

import mpmath
import numpy as np
import pytest
import sympy as sp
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
# reach in double precision: sigma_min ~ 1e-12 makes the loop stiff, and at a size where
# it is not (1e-10) x - f(alpha) is rounding noise amplified by H's conditioning: measured
# 2e-4 relative after 0.5 s, in 120 s of DOP853 (Radau: over 600 s). Prop. 3 at n = 6..8 is
# checked pointwise instead, below.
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


def mp_column(values):
    return mpmath.matrix([mpmath.mpf(float(v)) for v in values])


@pytest.mark.parametrize("n", [3, 4, 5, 6, 7, 8])
def test_the_closed_loop_vector_field_gives_z_dot_equal_K_z_at_every_order(n):
    # Prop. 3 pointwise, where integrating is out of reach (n >= 6): at random (t, x, alpha)
    # take y' = (x', alpha') from the law in double, then compute z' = e^{-A x1} (x' - J alpha'
    # - A x1' x~) in 50 digits with f and J from f's exact symbolic form. Exactly, z' = K z.
    # In double, the law's solve of H w = rhs (w = (u, alpha')) is backward stable for the
    # equilibrated H = R Hs C: its residual is at most about n u |R| |Hs| |C w|, which
    # e^{-A x1} carries into z'. That is the bound (measured at 0.001-0.08 of it for
    # n = 3..8). It is below 1e-3 up to n = 7 and ~1 at n = 8 (sigma_min 3e-17: the law
    # is at the end of double precision there), so the error must also stay below 5 %,
    # where a wrong law is off by O(1).
    from transverse.functions.certify import matrix_scales

    f = tv.chain_transverse_function(n, eps=0.5)
    expr, angles = f.symbolic()
    f_mp = sp.lambdify(angles, expr, "mpmath")
    J_mp = sp.lambdify(angles, expr.jacobian(sp.Matrix(angles)), "mpmath")
    K = gain(n)
    law = tv.ChainLaw(f, K, unbounded_g0)
    rng = np.random.default_rng(n)
    A = mpmath.matrix(chain_shift(n).tolist())
    for _ in range(10):
        alpha = rng.uniform(0, 2 * np.pi, n - 2)
        x = f.value(alpha) + 1e-2 * rng.uniform(-1, 1, n)
        t = rng.uniform(0, 5)
        dy = law.closed_loop(t, np.r_[x, alpha])
        with mpmath.workdps(50):
            angles_mp = [mpmath.mpf(float(a)) for a in alpha]
            x_tilde = mp_column(x) - mpmath.matrix(f_mp(*angles_mp))
            E = mpmath.expm(-A * mpmath.mpf(float(x[0])))
            z = E * x_tilde
            z_dot = E * (mp_column(dy[:n]) - mpmath.matrix(J_mp(*angles_mp)) * mp_column(dy[n:])
                         - A * x_tilde * mpmath.mpf(float(dy[0])))
            Kz = mpmath.matrix(K.tolist()) * z
            error = float(mpmath.norm(z_dot - Kz) / mpmath.norm(Kz))
            H = tv.transversality_matrix(tv.ChainSystem(n), f, alpha)
            row, col = matrix_scales(H[None])
            ER = float(mpmath.mnorm(E * mpmath.diag([mpmath.mpf(float(r)) for r in row]), "F"))
            Kz_norm = float(mpmath.norm(Kz))
        g0 = unbounded_g0(t, x)
        w = np.r_[dy[0] - g0[0], dy[1] - g0[1], dy[n:]]  # x' = g0 + G u, G's rows 1-2 = I
        bound = (n * np.finfo(float).eps * ER * np.linalg.norm(H / row[:, None] / col, 2)
                 * np.linalg.norm(col * w) / Kz_norm)
        assert error < 0.05
        assert error <= bound, (error, bound)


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
