"""The SE(2) transverse function for the unicycle (docs/mathematics.md section 6, beyond the seed).

On the group SE(2), with the unicycle's left-invariant fields X1 = (cos theta, sin theta, 0)
and X2 = (0, 0, 1),

    f(alpha) = (eps sin alpha, (eps^2 eta / 4) sin 2 alpha, arctan(eps eta cos alpha))

is transverse for every eps, eta > 0: it is the image of Prop. 2's f^3 under the local chart
(x, tan theta, y). Working on the group rather than in a chart removes the chart's
|theta - theta_r| < pi/2 restriction.
"""

from __future__ import annotations

import numpy as np

from .._components import ARRAY, Backend
from .._validate import positive
from .base import TransverseFunction

__all__ = ["SE2TransverseFunction", "se2_components", "se2_time_derivative"]


def se2_components(alpha, a, b, xp: Backend = ARRAY) -> tuple:
    """(f_x, f_y, f_theta) and their alpha-derivatives for the dilations (a, b) = (eps,
    eps eta), on components of any shape (floats, arrays, or sympy with its backend)."""
    sa, ca = xp.sin(alpha), xp.cos(alpha)
    fx, fy, fth = a * sa, a * b * sa * ca / 2, xp.arctan(b * ca)
    dfx, dfy = a * ca, a * b * (ca * ca - sa * sa) / 2
    dfth = -b * sa / (1 + b * b * ca * ca)
    return fx, fy, fth, dfx, dfy, dfth


def se2_time_derivative(alpha, a, b, rate_a, rate_b, xp: Backend = ARRAY) -> tuple:
    """(df_x/dt, df_y/dt, df_theta/dt) at fixed alpha when the dilations move with the
    logarithmic rates a'/a = ``rate_a`` and b'/b = ``rate_b`` (docs/mathematics.md section 14)."""
    sa, ca = xp.sin(alpha), xp.cos(alpha)
    return (a * rate_a * sa, a * b * (rate_a + rate_b) * sa * ca / 2,
            b * rate_b * ca / (1 + b * b * ca * ca))


class SE2TransverseFunction(TransverseFunction):
    """f: T^1 -> SE(2), values (x, y, theta).

    Parameters
    ----------
    eps, eta : float
        Size and shape, both > 0. The position part has radius about eps; the heading part
        has amplitude arctan(eps eta).

    Notes
    -----
    H(alpha) = [X1(f), X2(f), -df/dalpha] has det H = w2(alpha), the second component of
    w = f^-1 df/dalpha (:meth:`twist`), equal to -eps^2 eta / (2 sqrt(1 + eps^2 eta^2
    cos^2 alpha)) < 0 (docs/mathematics.md section 6): transversality holds everywhere,
    analytically.
    """

    n = 3
    n_angles = 1

    def __init__(self, eps: float, eta: float) -> None:
        self.eps = positive(eps, "eps")
        self.eta = positive(eta, "eta")

    def components(self, a):
        """(f_x, f_y, f_theta) and their alpha-derivatives, on components of any shape."""
        return se2_components(a, self.eps, self.eps * self.eta)

    def twist(self, a):
        """w = f^-1 df/dalpha = (R(-f_theta) (f_x', f_y'), f_theta'), components."""
        _fx, _fy, fth, dfx, dfy, dfth = self.components(a)
        c, s = np.cos(fth), np.sin(fth)
        return c * dfx + s * dfy, c * dfy - s * dfx, dfth

    def _evaluate(self, alpha):
        fx, fy, fth, dfx, dfy, dfth = self.components(alpha[..., 0])
        return np.stack([fx, fy, fth], -1), np.stack([dfx, dfy, dfth], -1)[..., None]

    def __repr__(self) -> str:
        return f"SE2TransverseFunction(eps={self.eps:g}, eta={self.eta:g})"
