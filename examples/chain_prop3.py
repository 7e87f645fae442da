"""Prop. 3 holds a perturbed (2, 5) chain in the tube around the origin.

The chain is pushed by an unbounded, time-varying g0, and the law (17) keeps x within the
tube |x| <= |f_eps| + |x~| while x~ = x - f(alpha) decays exponentially.

Run: python examples/chain_prop3.py
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from transverse import ChainLaw, chain_transverse_function

__all__ = ["ChainDemo", "chain_demo", "demo_perturbation"]


def demo_perturbation(t, x):
    """g0 of the demo: unbounded in t and in x, and time-varying.

    Its size is kept at 1e-2: with the shipped n = 5 coefficients sigma_min(H) is ~1e-6 at
    unit size, so compensating an O(1) perturbation takes angle rates ~1e5 rad/s, which an
    ODE solver resolves only slowly (see the issue note on conditioning).
    """
    out = np.empty_like(x)
    out[..., 0] = 0.5 * np.sin(t) + 0.1 * x[..., 0] ** 2
    out[..., 1] = 0.2 * t * x[..., 2]
    out[..., 2] = np.cos(t)
    out[..., 3] = 0.1 * t
    out[..., 4] = 0.3 * np.sin(2 * t) + x[..., 0] * x[..., 3]
    return 0.01 * out


@dataclass(frozen=True)
class ChainDemo:
    """Result of :func:`chain_demo`: samples of time, |x|, |x - f(alpha)| and |u|."""

    t: np.ndarray
    state_norm: np.ndarray
    error_norm: np.ndarray
    control_norm: np.ndarray
    eps: float
    tube: float

    def table(self) -> str:
        """The samples as an aligned text table."""
        lines = [f"(2,5) chain, Prop. 3, eps = {self.eps:g}: tube |f_eps| <= {self.tube:.4f}",
                 f"{'t':>6} {'|x|':>11} {'|x - f(a)|':>12} {'|u|':>10}"]
        lines += [f"{t:6.1f} {s:11.4e} {e:12.4e} {u:10.3f}" for t, s, e, u in
                  zip(self.t, self.state_norm, self.error_norm, self.control_norm, strict=True)]
        return "\n".join(lines)


def chain_demo(duration: float = 8.0, eps: float = 1.0) -> ChainDemo:
    """Run the (2, 5) chain demo: Prop. 3 with K = -I from a state off the tube."""
    f = chain_transverse_function(5, eps)
    law = ChainLaw(f, K=-1.0, g0=demo_perturbation)
    alpha0 = np.zeros(3)
    x0 = f.value(alpha0) + 0.01 * eps * np.array([1.0, -1.0, 1.0, 1.0, -1.0])
    sol = solve_ivp(law.closed_loop, (0.0, duration), np.r_[x0, alpha0], method="DOP853",
                    rtol=1e-8, atol=1e-10, dense_output=True)
    t = np.linspace(0.0, duration, int(duration) + 1)
    y = sol.sol(t).T
    x, alpha = y[:, :5], y[:, 5:]
    u, _ = law(t, x, alpha)
    return ChainDemo(t, np.linalg.norm(x, axis=1), np.linalg.norm(x - f.value(alpha), axis=1),
                     np.linalg.norm(u, axis=1), eps, f.size)


if __name__ == "__main__":
    print(chain_demo().table())
