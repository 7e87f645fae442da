"""A unicycle or a car pulling N trailers, hitched on the axle (docs/mathematics.md section 7).

Trailer i is hitched at the axle midpoint of body i-1 with hitch length d_i; its heading
obeys theta_i' = (v_{i-1} / d_i) sin(beta_i), beta_i = theta_{i-1} - theta_i, and its axle
moves at v_i = v_{i-1} cos(beta_i). A car tractor acts as one more trailer with d = L and
beta = steer. The last axle midpoint is a flat output; the chart to chain form is derived
symbolically from it by the recipe z_1 = x_N, z_n = y_N, z_k = L_X^{n-k} y_N with
X = g1 / L_g1 x_N (n = N + 3 for a unicycle, N + 4 for a car), then lambdified with common
subexpressions shared, like every chart.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import sympy as sp

from .. import _components as comp
from .._program import Program
from .._validate import positive
from ..errors import DomainError, ParameterError
from .base import Vehicle, check_angles_below, rectangle
from .car import CAR_LIMITS, SMALL_CAR, front_wheel_residual
from .chart import Chart
from .limits import Limits
from .unicycle import ROBOT_LIMITS, UNICYCLE_LIMITS

__all__ = ["MAX_HITCH", "CarTrailers", "UnicycleTrailers", "flat_output_chart"]

#: default bound on every hitch angle, rad: well short of a jack-knife (pi/2), which on
#: a real trailer the drawbar's stops reach first
MAX_HITCH = 1.0


def _hitches(hitches) -> tuple[float, ...]:
    if isinstance(hitches, int | float):
        hitches = [hitches]
    try:
        values = [float(d) for d in hitches]
    except (TypeError, ValueError):
        raise ParameterError(f"hitches must be a list of lengths in metres, got {hitches!r}"
                             ) from None
    if not values:
        raise ParameterError("a train needs at least one trailer (hitches is empty)")
    for i, d in enumerate(values, start=1):
        positive(d, f"hitch length d_{i}")
    return tuple(values)


class _Train(Vehicle):
    """What both trains share: the trailers' kinematics, geometry and domain."""

    hitches: tuple[float, ...]
    _first_trailer: int  # index of theta_1 in q
    _tractor_steer: int | None  # index of the steering angle, if any

    @property
    def n_trailers(self) -> int:
        return len(self.hitches)

    def _trailer_names(self) -> tuple[str, ...]:
        return tuple(f"theta_{i}" for i in range(1, self.n_trailers + 1))

    def _headings(self, q):
        """theta_0 (tractor), theta_1..theta_N from components or arrays."""
        return [q[2], *(q[self._first_trailer + i] for i in range(self.n_trailers))]

    def _trailer_rates(self, q, v0, xp=comp.ARRAY):
        """theta_1'..theta_N' for tractor speed v0, on components of the backend ``xp``."""
        th = self._headings(q)
        rates, v = [], v0
        for i, d in enumerate(self.hitches):
            beta = th[i] - th[i + 1]
            rates.append(v * xp.sin(beta) / d)
            v = v * xp.cos(beta)
        return rates

    def axles(self, q: np.ndarray) -> list[np.ndarray]:
        """Axle midpoints of the tractor and every trailer, each (..., 2)."""
        q = np.asarray(q, dtype=float)
        th = self._headings(np.moveaxis(q, -1, 0))
        p = q[..., :2]
        out = [p]
        for i, d in enumerate(self.hitches):
            p = p - d * np.stack([np.cos(th[i + 1]), np.sin(th[i + 1])], axis=-1)
            out.append(p)
        return out

    def tracked_pose(self, q):
        q = np.asarray(q, dtype=float)
        last = self.axles(q)[-1]
        return np.concatenate([last, q[..., self._first_trailer + self.n_trailers - 1,
                                         None]], axis=-1)

    def hitch_angles(self, q) -> np.ndarray:
        """beta_i = theta_{i-1} - theta_i, shape (..., N)."""
        q = np.asarray(q, dtype=float)
        th = self._headings(np.moveaxis(q, -1, 0))
        return np.stack([th[i] - th[i + 1] for i in range(self.n_trailers)], axis=-1)

    def angle_limits(self):
        """The car's steering angle (max_steer) and every hitch angle beta_i =
        theta_{i-1} - theta_i (max_hitch), those the train has limits for."""
        rows, bound, names = [], [], []
        if self._tractor_steer is not None and self.limits.max_steer is not None:
            rows.append(np.eye(self.dim)[self._tractor_steer])
            bound.append(self.limits.max_steer)
            names.append("max_steer")
        if self.limits.max_hitch is not None:
            heads = [2, *range(self._first_trailer, self._first_trailer + self.n_trailers)]
            for i in range(self.n_trailers):
                row = np.zeros(self.dim)
                row[heads[i]], row[heads[i + 1]] = 1.0, -1.0
                rows.append(row)
                bound.append(self.limits.max_hitch)
                names.append(f"max_hitch (beta_{i + 1})")
        return (np.array(rows).reshape(-1, self.dim), np.array(bound, dtype=float),
                tuple(names))

    def domain_violation(self, q):
        q = np.asarray(q, dtype=float)
        bad = np.any(np.abs(self.hitch_angles(q)) >= np.pi / 2, axis=-1)
        if self._tractor_steer is not None:
            bad |= np.abs(q[..., self._tractor_steer]) >= np.pi / 2
        return bad

    def check_domain(self, q, name="initial configuration"):
        q = np.asarray(q, dtype=float)
        if q.shape[-1] != self.dim:
            raise ParameterError(f"{name} has {q.shape[-1]} values; a {self.kind} with "
                                 f"{self.n_trailers} trailer(s) has {self.dim}: "
                                 f"{', '.join(self.config_names)}")
        if self._tractor_steer is not None:
            check_angles_below(q, [self._tractor_steer], ["steer"], name,
                               self.limits.max_steer)
        beta = np.abs(self.hitch_angles(q))
        i = int(np.argmax(np.max(beta.reshape(-1, self.n_trailers), axis=0)))
        if np.any(beta >= np.pi / 2):
            raise DomainError(f"{name} is jack-knifed: |beta_{i + 1}| = "
                              f"{beta[..., i].max():.4g} rad is not below pi/2")
        if self.limits.max_hitch is not None and np.any(beta > self.limits.max_hitch):
            raise DomainError(f"{name}: |beta_{i + 1}| = {beta[..., i].max():.4g} rad is "
                              f"beyond the hitch limit {self.limits.max_hitch:g} rad")

    def constraint_residual(self, t, q):
        """Lateral velocity of every axle midpoint (tractor first), (T-1, ..., N+1)."""
        q = np.asarray(q, dtype=float)
        th = self._headings(np.moveaxis(q, -1, 0))
        out = []
        dt = np.diff(t).reshape(-1, *[1] * (q.ndim - 2))
        for i, p in enumerate(self.axles(q)):
            dp = np.diff(p, axis=0) / dt[..., None]
            mid = (th[i][1:] + th[i][:-1]) / 2
            out.append(-dp[..., 0] * np.sin(mid) + dp[..., 1] * np.cos(mid))
        return np.stack(out, axis=-1)

    def _trailer_outlines(self, q):
        th = self._headings(np.moveaxis(np.asarray(q, dtype=float), -1, 0))
        axles = self.axles(q)
        bodies = []
        for i, d in enumerate(self.hitches):
            c, s = np.cos(th[i + 1]), np.sin(th[i + 1])
            p = axles[i + 1]
            bodies.append(rectangle(p[..., 0] + c * d * 0.35, p[..., 1] + s * d * 0.35,
                                    th[i + 1], 0.7 * d, 0.3))
        return bodies

    def describe(self) -> dict:
        return {**super().describe(), "hitches": list(self.hitches)}

    def chart(self, name: str = "flat") -> Chart:
        """The chain chart from the last axle (flat output), derived symbolically."""
        if name not in ("flat", "local"):
            raise ParameterError(f"unknown {self.kind} chart {name!r}; the train has the "
                                 f"flat-output chart 'flat'")
        return flat_output_chart(self)


class UnicycleTrailers(_Train):
    """A unicycle pulling N on-axle trailers: q = (x, y, theta, theta_1..theta_N).

    Parameters
    ----------
    hitches : sequence of N floats
        Hitch lengths d_1..d_N, metres (d_i from the axle of body i-1 to the axle of i).
    max_speed, max_accel, max_turn_rate, max_turn_accel, max_hitch : float, optional
        Limits of the tractor (as :class:`Unicycle`'s) and on every hitch angle, replacing
        those of ``limits``.
    limits : Limits, optional
        Default the MuJoCo robot's, with hitch angles up to :data:`MAX_HITCH`.
    """

    kind = "unicycle-trailers"
    control_names = ("v", "omega")
    limit_names = (*UNICYCLE_LIMITS, "max_hitch")

    def __init__(self, hitches: Sequence[float] = (0.6,), max_speed: float | None = None,
                 max_turn_rate: float | None = None, width: float = 0.4,
                 length: float = 0.5, *, max_accel: float | None = None,
                 max_turn_accel: float | None = None, max_hitch: float | None = None,
                 limits: Limits | None = None) -> None:
        self.hitches = _hitches(hitches)
        self.config_names = ("x", "y", "theta", *self._trailer_names())
        self.heading_indices = tuple(range(2, 3 + self.n_trailers))
        self._first_trailer = 3
        self._tractor_steer = None
        super().__init__(limits, max_speed=max_speed, max_accel=max_accel,
                         max_turn_rate=max_turn_rate, max_turn_accel=max_turn_accel,
                         max_hitch=max_hitch)
        self.width = positive(width, "width")
        self.length = positive(length, "length")

    @classmethod
    def default_limits(cls) -> Limits:
        """The MuJoCo robot's, and hitch angles up to :data:`MAX_HITCH`."""
        return ROBOT_LIMITS.replace(max_hitch=MAX_HITCH)

    def _rhs(self, q, w, xp=comp.ARRAY):
        v, om = w
        return (v * xp.cos(q[2]), v * xp.sin(q[2]), om, *self._trailer_rates(q, v, xp))

    def outlines(self, q):
        q = np.asarray(q, dtype=float)
        x, y, th = q[..., 0], q[..., 1], q[..., 2]
        c, s = np.cos(th), np.sin(th)
        body = rectangle(x + c * self.length * 0.2, y + s * self.length * 0.2, th,
                         self.length, self.width)
        return [body, *self._trailer_outlines(q)]


class CarTrailers(_Train):
    """A car pulling N on-axle trailers: q = (x, y, theta, steer, theta_1..theta_N).

    Parameters
    ----------
    wheelbase : float
        L, metres.
    hitches : sequence of N floats
        Hitch lengths, the first from the car's rear axle.
    max_speed, max_accel, max_steer, max_steer_rate, max_hitch : float, optional
        Limits of the car (as :class:`Car`'s) and on every hitch angle, replacing those of
        ``limits``.
    limits : Limits, optional
        Default a small car's, with hitch angles up to :data:`MAX_HITCH`.
    """

    kind = "car-trailers"
    control_names = ("v", "steer_rate")
    limit_names = (*CAR_LIMITS, "max_hitch")

    def __init__(self, wheelbase: float = 0.5, hitches: Sequence[float] = (0.6,),
                 max_speed: float | None = None, max_steer_rate: float | None = None,
                 width: float = 0.35, *, max_accel: float | None = None,
                 max_steer: float | None = None, max_hitch: float | None = None,
                 limits: Limits | None = None) -> None:
        self.hitches = _hitches(hitches)
        self.wheelbase = positive(wheelbase, "wheelbase")
        self.config_names = ("x", "y", "theta", "steer", *self._trailer_names())
        self.heading_indices = (2, *range(4, 4 + self.n_trailers))
        self._first_trailer = 4
        self._tractor_steer = 3
        super().__init__(limits, max_speed=max_speed, max_accel=max_accel,
                         max_steer=max_steer, max_steer_rate=max_steer_rate,
                         max_hitch=max_hitch)
        self.width = positive(width, "width")

    @classmethod
    def default_limits(cls) -> Limits:
        """A small car's, and hitch angles up to :data:`MAX_HITCH`."""
        return SMALL_CAR.replace(max_hitch=MAX_HITCH)

    def _rhs(self, q, w, xp=comp.ARRAY):
        v, phi_dot = w
        return (v * xp.cos(q[2]), v * xp.sin(q[2]), v * xp.tan(q[3]) / self.wheelbase,
                phi_dot, *self._trailer_rates(q, v, xp))

    def outlines(self, q):
        q = np.asarray(q, dtype=float)
        x, y, th, phi = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
        L = self.wheelbase
        c, s = np.cos(th), np.sin(th)
        body = rectangle(x + c * L / 2, y + s * L / 2, th, 1.3 * L, self.width)
        front = rectangle(x + c * L, y + s * L, th + phi, 0.3 * L, 0.08 * L)
        return [body, front, *self._trailer_outlines(q)]

    def constraint_residual(self, t, q):
        """Lateral velocity of every axle midpoint (car first), then the front wheels'
        constraint theta' - v tan(steer) / L, (T-1, ..., N+2)."""
        lateral = super().constraint_residual(t, q)
        dq, mid = self._chords(np.asarray(t, dtype=float), np.asarray(q, dtype=float))
        front = front_wheel_residual(dq, mid, self.wheelbase)
        return np.concatenate([lateral, front[..., None]], axis=-1)

    def describe(self) -> dict:
        return {**super().describe(), "wheelbase": self.wheelbase}


def flat_output_chart(train: _Train) -> Chart:
    """The chart z_1 = x_N, z_n = y_N, z_k = L_X^{n-k} y_N of docs/mathematics.md section 7.

    Written in the relative configuration (the train seen from the reference frame), so the
    generic chart mechanism derives g0 and the input map. z_{n-1} = tan(theta_N - theta_r)
    is the heading of the tracked body.
    """
    q = train.symbols()
    B = train.symbolic_B()
    g1 = B[:, 0]
    th = train._headings(q)
    xN = q[0] - sum(d * sp.cos(th[i + 1]) for i, d in enumerate(train.hitches))
    yN = q[1] - sum(d * sp.sin(th[i + 1]) for i, d in enumerate(train.hitches))
    # Each z_k is named in a straight-line program and differentiated through it (forward
    # mode): as plain trees the repeated Lie derivatives grow geometrically.
    program = Program(q)
    along_g1 = dict(zip(q, g1, strict=True))

    def lie(f):
        return program.derivative(f, along_g1, "g1")

    Lx = program.let(lie(xN))
    n = train.n_trailers + (3 if train._tractor_steer is None else 4)
    z = [None] * n
    z[n - 1] = program.let(yN)
    for k in range(n - 2, 0, -1):
        z[k] = program.let(lie(z[k + 1]) / Lx)
    z[0] = xN
    domain = [(th[-1], f"theta_{train.n_trailers} - theta_r")]
    domain += [(th[i] - th[i + 1], f"beta_{i + 1}") for i in range(train.n_trailers)]
    if train._tractor_steer is not None:
        domain.append((q[train._tractor_steer], "steer"))
    # tan(beta_N) = d_N cos^3(theta_N) z_{n-2}: the last hitch angle bounds like a steer.
    limits = {"beta": (n - 3, 1 / train.hitches[-1])}
    return Chart(train, z, "flat", position=(0, n - 1), heading=(n - 2, "tan"),
                 domain=domain, limits=limits, program=program)
