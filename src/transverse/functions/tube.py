"""The tube in time: a transverse function's two dilations as functions of t, and the
sizing that turns a precision into them (docs/mathematics.md sections 13 and 14).

Both function families the trackers use have two dilations (a, b):

* the (2, n) chain's Prop. 2 function, component k scaled by a^p_k b^q_k with
  (a, b) = (eps, eps eta) (:func:`dilation_exponents`);
* the SE(2) function f = (a sin alpha, a b sin(2 alpha) / 4, arctan(b cos alpha)),
  a = eps, b = eps eta.

A :class:`Tube` holds their logarithms (A, B) = (log a, log b) as functions of time with
their rates: fixed at the target for a run started inside it, or a funnel from a first
tube that fits the initial error (:meth:`Tube.start`). The laws compensate the known df/dt,
so z' = K z holds whatever the schedule; the sizes a later law chooses plug in here.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache

import numpy as np
from scipy.optimize import brentq

from .._validate import positive
from ..errors import ParameterError
from .chain import ChainTransverseFunction
from .torus import default_points_per_axis, torus_grid, torus_minimum

__all__ = [
    "Tube",
    "TubeBounds",
    "chain_log_dilations",
    "chain_tube_bounds",
    "dilation_exponents",
    "dilation_scale",
    "is_fixed",
    "position_radius",
    "se2_radius",
]

#: relative size below which a funnel's remaining shrink is rounding: the tube is then
#: the target one exactly, and f stops moving
CLOSED = 1e-15


@dataclass(frozen=True)
class TubeBounds:
    """The set the tracked body stays in after the transient, relative to the reference.

    Attributes
    ----------
    position_radius : float
        max over the torus of the distance between the tracked point and the reference point
        when the error x - f(alpha) is zero.
    heading_bound : float
        max of the heading error there (radians).
    steer_bound : float or None
        A car's largest steering angle there (radians).
    """

    position_radius: float
    heading_bound: float
    steer_bound: float | None = None


def dilation_exponents(n: int) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """(p, q): component k of the (2, n) chain's f scales as a^p_k b^q_k.

    The chain (16) is invariant under x -> (a x1, b x2, a b x3, a^2 b x4, ..., a^(n-2) b xn),
    u -> (a u1, b u2), so p = (1, 0, 1, 2, ..., n-2) and q = (0, 1, 1, ..., 1); Prop. 2's
    f_eps with the second dilation eta is (a, b) = (eps, eps eta).
    """
    return (1, 0, *range(1, n - 1)), (0, *[1] * (n - 1))


def dilation_scale(a, b, exponents) -> list:
    """The factors a^p_k b^q_k of the components of f, on components: floats, arrays that
    broadcast, or sympy symbols (``exponents`` = (p, q) as integers)."""
    p, q = exponents
    return [a**pk * b**qk for pk, qk in zip(p, q, strict=True)]


def is_fixed(rate_a, rate_b) -> bool:
    """Whether the rates of :meth:`Tube.size` are exactly zero numbers: a fixed tube, whose
    df/dt terms a law may skip (arrays or symbols are a moving tube)."""
    return type(rate_a) is float and type(rate_b) is float and rate_a == rate_b == 0.0


class Tube:
    """The tube in time: log a(t), log b(t) and their rates, and the target's bounds.

    Parameters
    ----------
    sizing : callable
        ``sizing(radius) -> (log a, log b)``: the dilations of the widest tube of that
        position radius within the tracker's angle limits.
    radius : float
        The target tube's position radius (``tube_fraction * precision``).
    bounds : TubeBounds
        The target tube's position radius, heading and steering bounds.
    funnel_rate : float or None
        lambda (1/s) of the funnel (see :meth:`start`); None: the tube is always the target.
    first_tube : float
        The first tube's radius is at least this many times the target's (>= 1).

    Attributes
    ----------
    log_target : (float, float)
        (log a, log b) of the target tube.
    """

    def __init__(self, sizing: Callable[[float], tuple[float, float]], radius: float,
                 bounds: TubeBounds, *, funnel_rate: float | None = None,
                 first_tube: float = 1.0) -> None:
        self._sizing = sizing
        self.radius = positive(radius, "radius")
        self.bounds = bounds
        self.funnel_rate = None if funnel_rate is None else positive(funnel_rate,
                                                                     "funnel_rate")
        self.first_tube = positive(first_tube, "first_tube")
        if self.first_tube < 1:
            raise ParameterError(f"first_tube must be >= 1 (a multiple of the target tube), "
                                 f"got {first_tube!r}")
        A, B = sizing(self.radius)
        self.log_target = (float(A), float(B))
        self._target = (math.exp(A), math.exp(B), 0.0, 0.0)
        self.schedule = None

    def sizing(self, radius: float) -> tuple[float, float]:
        """(log a, log b) of this tube's shape at position radius ``radius``."""
        return self._sizing(float(radius))

    @property
    def position_radius(self) -> float:
        """The target tube's position radius (m)."""
        return self.bounds.position_radius

    @property
    def heading_bound(self) -> float:
        """The target tube's heading bound (rad)."""
        return self.bounds.heading_bound

    @property
    def steer_bound(self) -> float | None:
        """The target tube's steering bound (rad), for a car."""
        return self.bounds.steer_bound

    def reset(self) -> None:
        """Forget the run's schedule: the tube is the target one."""
        self.schedule = None

    def start(self, t0: float, e0) -> None:
        """Size the first tube to the initial position error(s) ``e0`` (the funnel).

        With ``funnel_rate`` lambda the dilations move log-linearly from those of a tube of
        radius max(first_tube * radius, e0) to the target ones:
        log a(t) = log a_inf + (log a_0 - log a_inf) e^{-lambda (t - t0)}, and likewise b.
        The tube reaches the target after ln(ln(a_0 / a_inf) / ln(1 / tube_fraction)) /
        lambda seconds or so. In a batch each robot has its own first tube, interpolated in
        log radius between dilations solved at radii a factor 1.5 apart, so robots in one
        batch do not affect each other.
        """
        self.schedule = None
        if self.funnel_rate is None:
            return
        e0 = np.maximum(np.asarray(e0, dtype=float), self.first_tube * self.radius)
        if float(np.max(e0)) <= self.radius:
            return
        A, B = self.log_target
        if e0.ndim == 0:
            A0, B0 = self._sizing(float(f"{float(e0):.3g}"))
            dA, dB = float(A0 - A), float(B0 - B)
        else:
            steps = int(np.ceil(np.log(np.max(e0) / self.radius) / np.log(1.5))) + 1
            radii = self.radius * 1.5 ** np.arange(steps + 1)
            table = np.array([self._sizing(float(f"{r:.6g}"))
                              for r in radii])  # a few radii, not a loop over robots
            log_e, log_r = np.log(e0), np.log(radii)
            dA = np.interp(log_e, log_r, table[:, 0]) - A
            dB = np.interp(log_e, log_r, table[:, 1]) - B
        self.schedule = (float(t0), dA, dB)
        spread = max(float(np.max(np.abs(dA))), float(np.max(np.abs(dB))))
        if spread == 0.0:  # an error just past the target rounds to its size: no funnel
            self.schedule = None
            return
        # after this time the remaining shrink is rounding: the tube is the target one
        self._closes_at = float(t0) + max(0.0, math.log(spread / CLOSED)) / self.funnel_rate

    def start_size(self):
        """:meth:`size` at the run's start (the first tube; the target without a funnel)."""
        return self.size(0.0 if self.schedule is None else self.schedule[0])

    def fixed_at(self, t) -> bool:
        """Whether the tube is the target one, to rounding, at time(s) t (f then is fixed)."""
        if self.schedule is None:
            return True
        return (float(t) if np.ndim(t) == 0 else float(np.min(t))) > self._closes_at

    def size(self, t):
        """(a, b, a'/a, b'/b) at time t: floats for one robot at one time, else arrays
        broadcast over t and the batch's robots."""
        schedule = self.schedule
        if schedule is None:
            return self._target
        t0, dA, dB = schedule
        lam = self.funnel_rate
        A, B = self.log_target
        if type(t) is float and type(dA) is float:  # one robot, one time: plain floats
            if t > self._closes_at:
                return self._target
            phi = math.exp(-lam * max(t - t0, 0.0))
            return (math.exp(A + dA * phi), math.exp(B + dB * phi), -lam * phi * dA,
                    -lam * phi * dB)
        if self.fixed_at(t):
            return self._target
        phi = np.exp(-lam * np.maximum(np.asarray(t, dtype=float) - t0, 0.0))
        return np.exp(A + dA * phi), np.exp(B + dB * phi), -lam * phi * dA, -lam * phi * dB


# --- the chain function's sizing ---------------------------------------------------------

@cache
def chain_log_dilations(unit: ChainTransverseFunction, position: tuple[int, int],
                        limits: tuple[tuple[int, float], ...], radius: float
                        ) -> tuple[float, float]:
    """(log a, log b): tube position radius ``radius``, and max |x_i| <= c for each (i, c).

    Component i scales as a^p_i b^q_i (:func:`dilation_exponents`), so in (log a, log b)
    each limit is a half-plane. The tube is made as wide as the limits allow: one limit is
    active, which fixes a line along which the position radius is monotone and is solved
    for; the feasible solution is kept. The grid maximum is then checked by refinement and
    the radius target lowered until the true radius does not exceed ``radius``.
    """
    n = unit.n
    values = _unit_grid_values(unit)
    peak = np.max(np.abs(values), axis=0)
    p, q = (np.array(e, dtype=float) for e in dilation_exponents(n))
    i, j = position
    caps = [(h, np.log(c / peak[h])) for h, c in limits]

    def log_radius(A, B):
        sc = np.exp(p * A + q * B)
        return np.log(np.max(np.hypot(sc[i] * values[..., i], sc[j] * values[..., j])))

    def solve(target):
        for h, cap in caps:
            if q[h]:
                point = lambda s, h=h, cap=cap: (s, (cap - p[h] * s) / q[h])  # noqa: E731
            else:
                point = lambda s, h=h, cap=cap: (cap / p[h], s)  # noqa: E731
            g = lambda s, point=point: log_radius(*point(s)) - target  # noqa: E731
            if g(-40.0) * g(40.0) > 0:
                continue
            A, B = point(brentq(g, -40.0, 40.0))
            if all(p[m] * A + q[m] * B <= c + 1e-9 for m, c in caps):
                return A, B
        raise ParameterError(f"no dilation of the (2, {n}) function meets a tube radius "
                             f"{radius:g} within the angle limits {limits}")

    target = np.log(radius)
    for _ in range(6):
        A, B = solve(target)
        true = position_radius(unit.with_eps(math.exp(A), math.exp(B - A)), position)
        if true <= radius * (1 + 1e-9):
            break
        target -= 1.5 * (np.log(true) - np.log(radius))
    return float(A), float(B)


@cache
def _unit_grid_values(unit: ChainTransverseFunction) -> np.ndarray:
    """The unit function on a torus grid, shared by every dilation solved for it."""
    k = unit.n_angles
    return unit.value(torus_grid(k, default_points_per_axis(k, 50_000)))


def position_radius(f, position: tuple[int, int]) -> float:
    """max over the torus of |(f_i, f_j)|, (i, j) = ``position`` (grid, then refinement)."""
    i, j = position
    res = torus_minimum(lambda a: -np.hypot(*np.moveaxis(f.value(a)[..., [i, j]], -1, 0)),
                        f.n_angles, points_per_axis=default_points_per_axis(f.n_angles, 50_000))
    return -res.value


def chain_tube_bounds(f, position: tuple[int, int], heading_error: Callable,
                      steer: tuple[int, float] | None = None) -> TubeBounds:
    """The bounds of the tube of f: its position radius, the largest heading error
    ``heading_error(f(alpha))`` over the torus and, for a car whose steering angle is
    arctan(|x_i| / scale) at most (``steer = (i, scale)``), the largest steering angle."""
    pts = default_points_per_axis(f.n_angles, 50_000)
    heading = torus_minimum(lambda a: -np.abs(heading_error(f.value(a))), f.n_angles,
                            points_per_axis=pts)
    steer_bound = None
    if steer is not None:
        i, scale = steer
        steer_bound = -torus_minimum(lambda a: -np.arctan(np.abs(f.value(a)[..., i]) / scale),
                                     f.n_angles, points_per_axis=pts).value
    return TubeBounds(position_radius(f, position), -heading.value, steer_bound)


# --- the SE(2) function's sizing ---------------------------------------------------------

@cache
def se2_radius(b: float, centre: float = 0.0) -> float:
    """max over alpha of |f_p| / a = sqrt(sin^2 alpha + b^2 sin^2 alpha (cos alpha / 2 -
    c)^2), c the centre."""
    def negative(al):
        s = np.sin(al[..., 0])
        return -np.hypot(s, b * s * (np.cos(al[..., 0]) / 2 - centre))

    return -torus_minimum(negative, 1, points_per_axis=4096).value
