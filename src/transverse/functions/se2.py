"""The SE(2) transverse function for the unicycle (docs/mathematics.md section 6, beyond the seed).

On the group SE(2), with the unicycle's left-invariant fields X1 = (cos theta, sin theta, 0)
and X2 = (0, 0, 1),

    f(alpha) = (eps sin alpha, (eps^2 eta / 4) sin 2 alpha, arctan(eps eta cos alpha))

is transverse for every eps, eta > 0: it is the image of Prop. 2's f^3 under the local chart
(x, tan theta, y). Working on the group rather than in a chart removes the chart's
|theta - theta_r| < pi/2 restriction.

Its centred form (centre c in [0, 1], docs/mathematics.md section 21)

    f_c(alpha) = (eps sin alpha, eps^2 eta (sin 2 alpha / 4 - c sin alpha),
                  arctan(eps eta (cos alpha - c)))

is the image of the chain function translated on the left by (0, -c eps eta, 0) in the
chain's group, so it is transverse for every c with the same det H. For c = 1, f(0) is the
identity: on an admissible reference the angle comes to rest there and the robot tracks
the reference exactly, whatever the tube's size.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.interpolate import CubicSpline

from .._components import ARRAY, Backend
from .._validate import positive
from ..errors import ParameterError
from .base import TransverseFunction

__all__ = ["SE2Shape", "SE2TransverseFunction", "check_centre", "se2_components",
           "se2_heading_amplitude", "se2_time_derivative"]


def se2_components(alpha, a, b, xp: Backend = ARRAY, centre: float = 0.0) -> tuple:
    """(f_x, f_y, f_theta) and their alpha-derivatives for the dilations (a, b) = (eps,
    eps eta) and the centre c, on components of any shape (floats, arrays, or sympy with
    its backend)."""
    sa, ca = xp.sin(alpha), xp.cos(alpha)
    d = ca - centre  # tan f_theta / b
    fx, fy, fth = a * sa, a * b * sa * (ca / 2 - centre), xp.arctan(b * d)
    dfx, dfy = a * ca, a * b * ((ca * ca - sa * sa) / 2 - centre * ca)
    dfth = -b * sa / (1 + b * b * d * d)
    return fx, fy, fth, dfx, dfy, dfth


def se2_time_derivative(alpha, a, b, rate_a, rate_b, xp: Backend = ARRAY,
                        centre=0.0, rate_centre=0.0) -> tuple:
    """(df_x/dt, df_y/dt, df_theta/dt) at fixed alpha when the dilations move with the
    logarithmic rates a'/a = ``rate_a`` and b'/b = ``rate_b`` and the centre c with
    c' = ``rate_centre`` (docs/mathematics.md sections 14 and 21)."""
    sa, ca = xp.sin(alpha), xp.cos(alpha)
    d = ca - centre
    return (a * rate_a * sa,
            a * b * ((rate_a + rate_b) * sa * (ca / 2 - centre) - rate_centre * sa),
            b * (rate_b * d - rate_centre) / (1 + b * b * d * d))


def se2_heading_amplitude(centre: float) -> float:
    """max over alpha of |cos alpha - c|: the heading part's amplitude is
    arctan(b (1 + c))."""
    return 1.0 + abs(centre)


class SE2TransverseFunction(TransverseFunction):
    """f: T^1 -> SE(2), values (x, y, theta).

    Parameters
    ----------
    eps, eta : float
        Size and shape, both > 0. The position part has radius about eps; the heading part
        has amplitude arctan(eps eta (1 + centre)).
    centre : float
        c in [0, 1]: the centred form (module docstring); 1 puts f(0) at the identity.

    Notes
    -----
    H(alpha) = [X1(f), X2(f), -df/dalpha] has det H = w2(alpha), the second component of
    w = f^-1 df/dalpha (:meth:`twist`), equal to -eps^2 eta / (2 sqrt(1 + eps^2 eta^2
    cos^2 alpha)) < 0 (docs/mathematics.md section 6): transversality holds everywhere,
    analytically.
    """

    n = 3
    n_angles = 1

    def __init__(self, eps: float, eta: float, centre: float = 0.0) -> None:
        self.eps = positive(eps, "eps")
        self.eta = positive(eta, "eta")
        self.centre = check_centre(centre)

    def components(self, a):
        """(f_x, f_y, f_theta) and their alpha-derivatives, on components of any shape."""
        return se2_components(a, self.eps, self.eps * self.eta, centre=self.centre)

    def twist(self, a):
        """w = f^-1 df/dalpha = (R(-f_theta) (f_x', f_y'), f_theta'), components."""
        _fx, _fy, fth, dfx, dfy, dfth = self.components(a)
        c, s = np.cos(fth), np.sin(fth)
        return c * dfx + s * dfy, c * dfy - s * dfx, dfth

    def _evaluate(self, alpha):
        fx, fy, fth, dfx, dfy, dfth = self.components(alpha[..., 0])
        return np.stack([fx, fy, fth], -1), np.stack([dfx, dfy, dfth], -1)[..., None]

    def __repr__(self) -> str:
        centre = f", centre={self.centre:g}" if self.centre else ""
        return f"SE2TransverseFunction(eps={self.eps:g}, eta={self.eta:g}{centre})"


def check_centre(centre) -> float:
    """The centre c of the SE(2) function, a number in [0, 1]."""
    try:
        c = float(centre)
    except (TypeError, ValueError):
        raise ParameterError(f"centre must be a number in [0, 1], got {centre!r}") from None
    if not 0.0 <= c <= 1.0:
        raise ParameterError(f"centre must be in [0, 1], got {centre!r}")
    return c


class SE2Shape:
    """The SE(2) function along an adaptive tube's sizes (docs/mathematics.md section 21).

    At log size rho = log(r / r_T) <= 0 the function has the centre c = (1 - (r / r_T)^2)^2
    (0 at and above the target), the heading bound's b = tan(heading_bound) / (1 + c), and
    the a that makes its position radius r = r_T e^rho. At the target it is the original
    function, which carries a sideways reference best; shrunk, it is centred, and the robot
    comes to rest near the reference itself, 2 r^2 / r_T from it on a line, rather than on
    the tube's edge. c is C^1 in rho.

    Parameters
    ----------
    heading_bound : float
        rad, the tube's largest heading error at every size.
    radius : float
        r_T, the target tube's position radius (m).
    """

    def __init__(self, heading_bound: float, radius: float) -> None:
        from .tube import se2_radius

        self.tan_bound = math.tan(heading_bound)
        self.radius = positive(radius, "radius")
        grid = np.linspace(0.0, 1.0, 33)
        log_r = [math.log(se2_radius(self.tan_bound / (1.0 + c), float(c))) for c in grid]
        self._log_unit_radius = CubicSpline(grid, log_r)

    def centre(self, rho) -> tuple[np.ndarray, np.ndarray]:
        """c(rho) and dc/drho."""
        e = np.exp(2.0 * np.minimum(np.asarray(rho, dtype=float), 0.0))  # (r / r_T)^2
        return (1.0 - e) ** 2, -4.0 * (1.0 - e) * e

    def sizes(self, rho) -> tuple[tuple, tuple]:
        """The law's size tuples (a, b, a'/a, b'/b, c, c') for a still tube and for
        rho' = 1 (the law is affine in rho')."""
        rho = np.asarray(rho, dtype=float)
        c, dc = self.centre(rho)
        log_r = self._log_unit_radius(c)
        dlog_r = self._log_unit_radius(c, 1)
        A = math.log(self.radius) + rho - log_r
        B = math.log(self.tan_bound) - np.log1p(c)
        a, b = np.exp(A), np.exp(B)
        still = np.zeros_like(a)
        return ((a, b, still, still, c, still),
                (a, b, 1.0 - dlog_r * dc, -dc / (1.0 + c), c, dc))
