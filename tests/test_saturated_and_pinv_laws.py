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


# Prop. 1 holds from every start and for every k_i > 0, so any start is a test of it; what
# makes one a test of the saturation is its depth k_i |x~^i|. The law's term is
# k0 sat(x~)^i = (k0 / k_i) y / (1 + |y|) with y = k_i x~^i, so (x~, k) -> (lam x~, k / lam)
# keeps every y and rescales the term by lam: starts of size 1e2 with k_i = 0.1 are as deep
# in saturation (k_i |x~^i| = 7 to 10, |U| reaching 0.5-0.8 of its bound) as starts of size
# 1e3 with k_i = 0.01, without the angle rates ~ |U| / sigma_min of a ten times larger
# bound, which make that loop stiff (a minute of DOP853 from a generic start). On the rays
# x~2 = 0 the block (x~1, x~2) shrinks along its ray, so x~3 is not driven through x~2 u1;
# the generic start (every block non-zero, x~2 != 0) is, which is the cascade of the proof.
@pytest.mark.parametrize("x_tilde0", [np.array([0.0, 0.0, 100.0]),
                                      np.array([70.0, 0.0, -70.0]),
                                      np.array([70.0, -4.0, -100.0])],
                         ids=["ray-x3", "ray-x1-x3", "generic"])
def test_prop1_bounded_control_and_rate_k0_from_saturated_states(x_tilde0):
    k = (0.1, 0.1)
    law, t, U, error, bound = run_prop1(x_tilde0, k=k, duration=28.0, rtol=1e-9)
    depth = [k_i * np.linalg.norm(x_tilde0[block])
             for k_i, block in zip(k, law.blocks, strict=True)]
    assert max(depth) >= 7  # the start is deep in saturation, as described above
    assert np.linalg.norm(U, axis=1).max() <= bound
    assert error[-1] < 1e-6 * error[0]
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
