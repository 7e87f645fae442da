"""Trackers: a vehicle, a transverse function and a feedback law, for real control loops.

``Tracker.for_vehicle("car", precision=0.2)`` builds everything from the one number a user
cares about: the bound on the position error after the transient. The tracker picks the
dilation eps so that the tube of the transverse function has radius
``tube_fraction * precision`` around the reference point; the remaining fraction absorbs the
exponentially decaying error, whose end is the transient.

Two kinds:

* :class:`ChartTracker`: a chart puts the tracking error in (2, n) chain form (section 5)
  and Prop. 3's law (17) drives it, g0 being the chart's image of the reference's motion.
* :class:`SE2Tracker`: the unicycle on the group SE(2) (math.md section 6), global.

Both give the vehicle's own controls; the chart or group lives inside the controller only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache

import numpy as np
import sympy as sp
from scipy.optimize import brentq

from . import _components as comp
from ._validate import as_batch, check_finite, positive
from .errors import ParameterError, ShapeError
from .feedback.chain import ChainLaw, apply_exp_shift
from .functions.chain import ChainTransverseFunction, chain_transverse_function
from .functions.se2 import SE2TransverseFunction
from .functions.torus import default_points_per_axis, torus_grid, torus_minimum
from .references import body_twist
from .vehicles import Vehicle, make_vehicle
from .vehicles.chart import Chart

__all__ = ["ChartTracker", "SE2Tracker", "Tracker", "predict_pose", "reference_arrays"]


def reference_arrays(ref) -> tuple[np.ndarray, np.ndarray]:
    """Pose (..., 3) and body twist (a_r, b_r, omega_r) (..., 3) of a reference state.

    ``ref`` is a :class:`~transverse.references.ReferenceState` or an array (..., 6) of
    (x, y, theta, vx, vy, omega) with the velocity of the reference point in the world frame.
    The body twist is that velocity in the reference's own frame, (19) of the seed.
    """
    if hasattr(ref, "pose") and hasattr(ref, "velocity"):
        pose, vel = np.asarray(ref.pose, dtype=float), np.asarray(ref.velocity, dtype=float)
    else:
        arr = as_batch(ref, 6, "reference state (x, y, theta, vx, vy, omega)")
        if arr.ndim == 1:  # one state (a control loop's sample): plain floats
            _, _, th, vx, vy, om = arr.tolist()
            c, s = math.cos(th), math.sin(th)
            return arr[:3], np.array((c * vx + s * vy, c * vy - s * vx, om))
        pose, vel = arr[..., :3], arr[..., 3:]
    return pose, body_twist(pose, vel)


def predict_pose(pose, twist, h: float):
    """The pose (..., 3) reached from ``pose`` in h seconds with the body twist held.

    The exponential of SE(2): with (a, b, omega) the body twist, the displacement in the
    starting frame is (a S - b C, a C + b S), S = sin(omega h) / omega,
    C = (1 - cos(omega h)) / omega (their limits h and omega h^2 / 2 as omega -> 0).
    """
    pose = np.asarray(pose, dtype=float)
    twist = np.asarray(twist, dtype=float)
    if pose.ndim == 1 and twist.ndim == 1:  # one robot: plain floats
        (x, y, th), (a, b, om) = pose.tolist(), twist.tolist()
        wh = om * h
        if abs(wh) < 1e-4:
            S, C = h * (1 - wh * wh / 6), h * wh / 2 * (1 - wh * wh / 12)
        else:
            S, C = math.sin(wh) / om, (1 - math.cos(wh)) / om
        c, s = math.cos(th), math.sin(th)
        dx, dy = a * S - b * C, a * C + b * S
        return np.array((x + c * dx - s * dy, y + s * dx + c * dy, th + wh))
    x, y, th = comp.split(pose)
    a, b, om = comp.split(twist)
    wh = om * h
    small = np.abs(wh) < 1e-4
    safe = np.where(small, 1.0, om)
    S = np.where(small, h * (1 - wh * wh / 6), np.sin(wh) / safe)
    C = np.where(small, h * wh / 2 * (1 - wh * wh / 12), (1 - np.cos(wh)) / safe)
    c, s = np.cos(th), np.sin(th)
    dx, dy = a * S - b * C, a * C + b * S
    return comp.join((x + c * dx - s * dy, y + s * dx + c * dy, th + wh))


@dataclass(frozen=True)
class Tube:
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


class Tracker:
    """Base: the stateless :meth:`controls` and the sampled-data :meth:`step`.

    Attributes
    ----------
    vehicle : Vehicle
    precision : float
        The guaranteed bound on the position error after the transient, metres.
    eps : float
        The dilation used.
    tube : Tube
        Its position radius and heading bound.
    n_angles : int
        Number of torus angles (the controller's own state).
    alpha : ndarray or None
        The angles held by :meth:`step`; None before the first step.
    """

    vehicle: Vehicle
    precision: float
    eps: float
    tube: Tube
    n_angles: int
    name: str  # e.g. "car-local", set by each subclass

    def __init__(self) -> None:
        self.reset()

    # --- construction --------------------------------------------------------------------
    @classmethod
    def for_vehicle(cls, vehicle: str | Vehicle = "unicycle", precision: float = 0.2, *,
                    chart: str | None = None, gain: float = 1.0, tube_fraction: float = 0.9,
                    heading_bound: float = np.pi / 4, steer_bound: float | None = None,
                    funnel_rate: float | None = 0.5, first_tube: float | None = None,
                    **vehicle_params) -> Tracker:
        """The tracker for a vehicle, given the precision wanted.

        Parameters
        ----------
        vehicle : str or Vehicle
            "unicycle", "car", or a vehicle object. Extra keyword arguments are passed to
            the vehicle's constructor when a name is given (``wheelbase=0.4``).
        precision : float
            Bound on the tracked point's position error after the transient, metres.
        chart : str, optional
            Unicycle: "se2" (default, global), "local", "global". Car: "local".
        gain : float
            Convergence rate of the error (K = -gain I, or k1 = k2 = gain on SE(2)).
        tube_fraction : float
            Fraction of ``precision`` given to the tube's radius, in (0, 1).
        heading_bound : float
            The largest heading error in the tube, radians in (0, pi/2) (default pi/4).
            Smaller means less heading oscillation and more speed; it sets the second
            dilation eta of the transverse function.
        steer_bound : float, optional
            Car only: the largest steering angle in the tube (default pi/4).
        funnel_rate : float or None
            Chart trackers: the first tube is sized to the initial error and shrinks to
            the precision at this rate (1/s), which keeps the transient's controls near
            those of the steady state; None for a fixed tube (see
            :meth:`ChartTracker.start`).
        first_tube : float, optional
            Chart trackers: the first tube's radius is at least this many times the target
            one, even from a start inside it. Default 1 for n <= 4 and 3 for n >= 5, where
            the transverse function's control gain is ~30x larger: the angles then find
            their steady state in a wide tube, where the reference's motion costs less
            (measured on a unicycle with 2 trailers: the 1 kHz loop holds from 12 of 12
            starts, against 5 with 1).
        """
        if isinstance(vehicle, str):
            vehicle = make_vehicle(vehicle, **vehicle_params)
        elif vehicle_params:
            raise ParameterError(f"vehicle parameters {sorted(vehicle_params)} given with a "
                                 f"vehicle object; set them on the object")
        if not isinstance(vehicle, Vehicle):
            raise ParameterError(f"vehicle must be a name or a Vehicle, got {vehicle!r}")
        if chart is None:
            chart = "se2" if vehicle.kind == "unicycle" else "local"
        if chart == "se2":
            if vehicle.kind != "unicycle":
                raise ParameterError(f"the se2 tracker is for the unicycle, not a {vehicle.kind}")
            if first_tube is not None:
                raise ParameterError("first_tube applies to chart trackers (the se2 one has "
                                     "no funnel)")
            if steer_bound is not None:
                raise ParameterError("steer_bound applies to a car")
            return SE2Tracker(vehicle, precision, gain=gain, tube_fraction=tube_fraction,
                              heading_bound=heading_bound)
        return ChartTracker(vehicle, vehicle.chart(chart), precision, gain=gain,
                            tube_fraction=tube_fraction, heading_bound=heading_bound,
                            steer_bound=steer_bound, funnel_rate=funnel_rate,
                            first_tube=first_tube)

    # --- the control law -----------------------------------------------------------------
    def controls(self, t, q, alpha, ref) -> tuple[np.ndarray, np.ndarray]:
        """The vehicle's controls w (..., m) and the angle rates alpha_dot (..., n_angles).

        Stateless but for the run's funnel (set by :meth:`start`, which :meth:`step` and
        :func:`simulate` call first). ``q`` (..., dim) is the vehicle's configuration in
        the world frame, ``alpha`` (..., n_angles), ``ref`` the reference state at time t
        (see :func:`reference_arrays`).
        """
        q = as_batch(q, self.vehicle.dim, "configuration q")
        alpha = as_batch(alpha, self.n_angles, "alpha")
        check_finite(np.asarray(t, dtype=float), "time t")
        pose, twist = reference_arrays(ref)
        return self._controls(np.asarray(t, dtype=float), q, alpha, pose, twist)

    def _controls(self, t, q, alpha, pose, twist):
        raise NotImplementedError

    def step(self, t: float, q, ref, hold: float | None = None) -> np.ndarray:
        """One sampled-data control step: the controls to hold until the next call.

        The angles alpha are the controller's state: they advance with the rate computed at
        the previous call, over the time elapsed since it (exact for a held rate). The first
        call chooses them by :meth:`initial_alpha` (unless :meth:`reset` set them).

        Parameters
        ----------
        t : float
            Time of the sample.
        q : array (..., dim)
            The measured configuration.
        ref : ReferenceState or array (..., 6)
            The reference at t (see :func:`reference_arrays`).
        hold : float, optional
            Seconds the controls will be held. Given, the controls and the angle rate are
            those of the hold's midpoint (:meth:`held_controls`: explicit midpoint rule, second
            order in the period); None, those of time t (first order).
        """
        q = as_batch(q, self.vehicle.dim, "configuration q")
        pose, twist = reference_arrays(ref)
        if self._last_t is None:
            self.start(float(t), q, pose)
            if self.alpha is None:
                self.alpha = self.initial_alpha(q, pose)
        else:
            dt = float(t) - self._last_t
            if dt < 0:
                raise ParameterError(f"step time {t} is before the previous step's "
                                     f"{self._last_t}")
            self.alpha = self.alpha + self._alpha_dot * dt
        if self.alpha.shape[:-1] != q.shape[:-1]:
            raise ShapeError(f"q has batch shape {q.shape[:-1]} but the tracker's alpha has "
                             f"{self.alpha.shape[:-1]}; call reset() between runs")
        if hold is None:
            w, self._alpha_dot = self._controls(float(t), q, self.alpha, pose, twist)
        else:
            w, self._alpha_dot = self.held_controls(float(t), q, self.alpha, pose, twist,
                                                    positive(hold, "hold"))
        self._last_t = float(t)
        return w

    def held_controls(self, t, q, alpha, pose, twist, hold: float):
        """Controls to hold over [t, t + hold] and the angle rate to advance alpha with.

        The explicit midpoint rule on the closed loop: the controls of time t predict the
        vehicle (an Euler step of its own kinematics, from the configuration q in the world
        frame), the angles and the reference (its body twist held) half a period ahead, and the
        controls and angle rate there are the ones returned. The sampled loop then follows
        the continuous one to second order in the period instead of first, which is what
        keeps a car's fast angles on track at 100 Hz. No input checks (the hot path).

        Parameters
        ----------
        t : float
        q : (..., dim) array
        alpha : (..., n_angles) array
        pose, twist : (..., 3) arrays
            The reference's pose and body twist at t (:func:`reference_arrays`).
        hold : float
            The period, seconds.
        """
        w0, rate0 = self._controls(t, q, alpha, pose, twist)
        h = 0.5 * hold
        veh = self.vehicle
        w0 = veh.saturate(w0)
        if q.ndim == 1:  # the midpoint rule's Euler half step (one robot: on floats)
            q_mid = q + h * np.array(veh._rhs(tuple(q.tolist()), tuple(w0.tolist())),
                                     dtype=float)
        else:
            q_mid = q + h * veh.rhs(q, w0)
        return self._controls(t + h, q_mid, alpha + rate0 * h, predict_pose(pose, twist, h),
                              twist)

    def reset(self, alpha=None) -> None:
        """Forget the controller's state; the next :meth:`step` starts from ``alpha``."""
        self.alpha = None if alpha is None else as_batch(alpha, self.n_angles, "alpha").copy()
        self._last_t = None
        self._alpha_dot = None

    def start(self, t: float, q, ref_pose) -> None:
        """Begin a run at time t from q: a tracker with a funnel sizes its first tube."""

    def initial_alpha(self, q, ref_pose) -> np.ndarray:
        """Angles that make the initial error small: the best of a grid on the torus."""
        q = np.asarray(q, dtype=float)
        grid = torus_grid(self.n_angles, default_points_per_axis(self.n_angles, 1024))
        batch = q.shape[:-1]
        qf = q.reshape(-1, q.shape[-1])
        pose = np.broadcast_to(ref_pose, (*batch, 3)).reshape(-1, 3)
        best = np.empty((len(qf), self.n_angles))
        chunk = max(1, 2_000_000 // len(grid))
        for i in range(0, len(qf), chunk):  # bounds memory; not a loop over robots
            err = self._alpha_cost(qf[i:i + chunk, None, :], pose[i:i + chunk, None, :],
                                   grid[None], slice(i, i + chunk))
            best[i:i + chunk] = grid[np.argmin(err, axis=1)]
        return best.reshape(*batch, self.n_angles)

    def initial_alpha_for(self, reference, q, t0: float | None = None, *,
                          horizon: float = 2.0, period: float = 0.02,
                          spread: float = 1e-3) -> np.ndarray:
        """Angles to start one robot on ``reference`` from q, chosen by a short look-ahead.

        :meth:`initial_alpha` takes the grid point of least initial error; on a symmetric
        start (the robot on the reference) several points tie, and they differ in what
        follows. The angles of the closed loop move on the torus towards a stable state of
        the reference's motion (a car driving forward settles behind the reference point,
        as a trailer would), and from some starts they first travel far and fast: a car's
        kinematic tracker can ask for 10 times the steering rate it needs from another
        start of the same initial error. Here the
        candidates are the grid's local minima of the initial error; from each, and from
        it moved by +-``spread`` on each angle (so that an unstable state shows), the
        tracker's own kinematic closed loop runs for ``horizon`` seconds on the reference
        (midpoint rule, ``period``); the candidate whose largest angle rate is smallest
        wins, the one with least initial error among those within 10 % of it.

        Calls :meth:`start` (the funnel) at t0. For a robot's physics run, where the
        controller may start in any state: the error bound after the transient is the same
        for every start.

        Parameters
        ----------
        reference : Reference
        q : (dim,) array
            The robot's configuration at t0.
        t0 : float, optional
            Default the reference's start.
        horizon, period, spread : float
            Look-ahead seconds, its control period, the perturbation (rad).

        Returns
        -------
        (n_angles,) array
        """
        q = as_batch(q, self.vehicle.dim, "configuration q")
        if q.ndim != 1:
            raise ShapeError(f"initial_alpha_for chooses for one robot: q must be "
                             f"({self.vehicle.dim},), got shape {q.shape}")
        t0 = float(reference.t0 if t0 is None else t0)
        pose0, _ = reference_arrays(reference.at(t0))
        self.start(t0, q, pose0)
        k = self.n_angles
        if k == 0:
            return self.initial_alpha(q, pose0)
        per_axis = default_points_per_axis(k, 1024)
        grid = torus_grid(k, per_axis)
        cost = self._alpha_cost(q[None, None, :], pose0[None, None, :], grid[None],
                                slice(0, 1))[0]
        table = cost.reshape((per_axis,) * k)
        minimum = np.ones(table.shape, dtype=bool)
        for axis in range(k):
            minimum &= (table <= np.roll(table, 1, axis)) & (table <= np.roll(table, -1, axis))
        found = np.flatnonzero(minimum.reshape(-1))
        found = found[np.argsort(cost[found], kind="stable")][:8]
        if len(found) == 1:
            return grid[found[0]].copy()
        candidates = grid[found]
        shifts = np.concatenate([np.zeros((1, k)), spread * np.eye(k), -spread * np.eye(k)])
        alpha = (shifts[:, None, :] + candidates[None]).reshape(-1, k)
        batch = len(alpha)
        qb = np.broadcast_to(q, (batch, q.shape[-1])).copy()
        end = t0 + horizon
        if reference.duration is not None:
            end = min(end, float(reference.t_end))
        steps = max(1, int((end - t0) / period))
        times = t0 + np.arange(steps) * period
        pose, twist = reference_arrays(reference.at(times))
        peak = np.zeros(batch)
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            for i in range(steps):
                p = np.broadcast_to(pose[i], (batch, 3))
                tw = np.broadcast_to(twist[i], (batch, 3))
                w, rate = self.held_controls(times[i], qb, alpha, p, tw, period)
                qb = self.vehicle.advance(qb, self.vehicle.saturate(w), period / 2, 2)
                alpha = alpha + rate * period
                fast = np.max(np.abs(rate), axis=-1)
                ok = (np.isfinite(fast) & np.all(np.isfinite(qb), axis=-1)
                      & self.in_domain(qb, predict_pose(p, tw, period)))
                peak = np.where(ok, np.maximum(peak, fast), np.inf)
        score = np.max(peak.reshape(len(shifts), len(found)), axis=0)
        best = int(np.argmax(score <= 1.1 * np.min(score))) if np.isfinite(
            np.min(score)) else 0
        return candidates[best].copy()

    def _alpha_cost(self, q, pose, alpha, rows):
        """Squared initial error for the robots ``rows`` of the flattened batch."""
        raise NotImplementedError

    # --- errors --------------------------------------------------------------------------
    def errors(self, q, ref_pose) -> tuple[np.ndarray, np.ndarray]:
        """Position error (m) and heading error (rad, wrapped) of the tracked body."""
        tracked = self.vehicle.tracked_pose(np.asarray(q, dtype=float))
        ref_pose = np.asarray(ref_pose, dtype=float)
        d = tracked[..., :2] - ref_pose[..., :2]
        return np.hypot(d[..., 0], d[..., 1]), comp.wrap_angle(tracked[..., 2] - ref_pose[..., 2])

    def check_initial(self, q, ref_pose) -> None:
        """Raise DomainError if q is outside the vehicle's or the chart's domain."""
        self.vehicle.check_domain(q)

    def in_domain(self, q, ref_pose) -> np.ndarray:
        """Boolean (...): whether the controller's coordinates are valid at q (always, for
        a global tracker)."""
        return np.ones(np.shape(q)[:-1], dtype=bool)

    def describe(self) -> dict:
        """Controller parameters, as recorded in ``metrics.json``."""
        raise NotImplementedError


class ChartTracker(Tracker):
    """Prop. 3's law (17) in a vehicle's chart: the controller of sections 5.1-5.2.

    Parameters
    ----------
    vehicle : Vehicle
    chart : Chart
        From the vehicle's configuration relative to the reference to a (2, n) chain.
    precision, gain, tube_fraction, heading_bound, steer_bound, funnel_rate, first_tube
        See :meth:`Tracker.for_vehicle`. The function is Prop. 2's with both chain
        dilations (eps, eta) chosen so that the tube's position radius is
        ``tube_fraction * precision`` and it is as wide as the angle bounds allow.
    """

    def __init__(self, vehicle: Vehicle, chart: Chart, precision: float, *, gain: float = 1.0,
                 tube_fraction: float = 0.9, heading_bound: float = np.pi / 4,
                 steer_bound: float | None = None, funnel_rate: float | None = 0.5,
                 first_tube: float | None = None) -> None:
        self.vehicle = vehicle
        self.chart = chart
        self.name = f"{vehicle.kind}-{chart.name}"
        self.precision = positive(precision, "precision")
        self.gain = positive(gain, "gain")
        self.tube_fraction = _fraction(tube_fraction)
        self.bounds = {"heading": _angle_bound(heading_bound, "heading_bound")}
        if steer_bound is not None and "steer" not in chart.limits:
            raise ParameterError(f"steer_bound applies to a car, not a {vehicle.kind}")
        for name in chart.limits:  # the steering of a car, the last hitch of a train
            self.bounds[name] = _angle_bound(steer_bound if name == "steer" else None,
                                             f"{name}_bound")
        unit = chain_transverse_function(chart.n, 1.0)
        limits = tuple(chart.limit_component(name, b) for name, b in self.bounds.items())
        self.eps, self.eta = _chain_dilation(unit, chart.position, limits,
                                             self.tube_fraction * self.precision)
        self.f = unit.with_eps(self.eps, self.eta)
        self.law = ChainLaw(self.f, K=-self.gain)
        self.n_angles = self.f.n_angles
        self.tube = _chain_tube(self.f, chart, self.vehicle)
        self.funnel_rate = None if funnel_rate is None else positive(funnel_rate, "funnel_rate")
        if first_tube is not None and self.funnel_rate is None:
            raise ParameterError("first_tube sizes the funnel's first tube; it needs a "
                                 "funnel_rate")
        if first_tube is None:
            first_tube = 1.0 if chart.n <= 4 else 3.0
        self.first_tube = positive(first_tube, "first_tube")
        if self.first_tube < 1:
            raise ParameterError(f"first_tube must be >= 1 (a multiple of the target tube), "
                                 f"got {first_tube!r}")
        self._unit = unit
        self._limits = limits
        self._exponents = _chain_exponents(chart.n)
        self._exponent_pairs = list(zip(*(e.tolist() for e in self._exponents), strict=True))
        self._log_target = tuple(np.log([self.eps, self.eps * self.eta]).tolist())
        self.funnel = None
        self._float_path = None  # built on first use: (unit f on floats, headings) or False
        super().__init__()

    def start(self, t, q, ref_pose):
        """Size the first tube to the initial position error (the funnel, see Notes).

        With ``funnel_rate`` lambda the dilations move log-linearly from those of a tube
        of radius max(first_tube * tube_fraction * precision, e0), e0 the robot's initial
        position error, to the target ones:
        log a(t) = log a_inf + (log a_0 - log a_inf) e^{-lambda (t - t0)}, and likewise b.
        The law compensates the known rate df/dt, so z' = K z still holds exactly; the tube
        reaches the precision after ln(ln(a_0 / a_inf) / ln(1 / tube_fraction)) / lambda
        seconds or so. In a batch each robot has its own first tube, interpolated in log
        radius between dilations solved at radii a factor 1.5 apart, so robots in one batch
        do not affect each other.
        """
        self.funnel = None
        if self.funnel_rate is None:
            return
        e0, _ = self.errors(np.asarray(q, dtype=float), np.asarray(ref_pose, dtype=float))
        target = self.tube_fraction * self.precision
        e0 = np.maximum(e0, self.first_tube * target)
        if float(np.max(e0)) <= target:
            return
        if np.ndim(e0) == 0:
            eps0, eta0 = _chain_dilation(self._unit, self.chart.position, self._limits,
                                         float(f"{float(e0):.3g}"))
            start_log = np.log([eps0, eps0 * eta0])
            self.funnel = (float(t), tuple((start_log - self._log_target).tolist()))
            return
        steps = int(np.ceil(np.log(np.max(e0) / target) / np.log(1.5))) + 1
        radii = target * 1.5 ** np.arange(steps + 1)
        table = np.array([np.log(_chain_dilation(self._unit, self.chart.position,
                                                 self._limits, float(f"{r:.6g}")))
                          for r in radii])  # a few radii, not a loop over robots
        log_e = np.log(e0)
        log_eps = np.interp(log_e, np.log(radii), table[:, 0])
        log_b = np.interp(log_e, np.log(radii), table[:, 0] + table[:, 1])
        self.funnel = (float(t), (log_eps - self._log_target[0],
                                  log_b - self._log_target[1]))

    def reset(self, alpha=None):
        super().reset(alpha)
        self.funnel = None

    def dilation(self, t):
        """Per-component scale of f at time t and its logarithmic rate, (n,) or (..., n)."""
        p, q = self._exponents
        if self.funnel is None:
            return self.f._scale, None
        t0, (dA, dB) = self.funnel
        phi = np.exp(-self.funnel_rate * np.maximum(np.asarray(t, dtype=float) - t0, 0.0))
        A = self._log_target[0] + dA * phi
        B = self._log_target[1] + dB * phi
        rate = -self.funnel_rate * phi
        log_scale = np.multiply.outer(A, p) + np.multiply.outer(B, q)
        return np.exp(log_scale), np.multiply.outer(rate * dA, p) + np.multiply.outer(
            rate * dB, q)

    def _funnel_closed(self, t) -> bool:
        """Whether the tube is the target one to rounding at time(s) t (then f is fixed)."""
        t0, (dA, dB) = self.funnel
        elapsed = (float(t) if np.ndim(t) == 0 else float(np.min(t))) - t0
        spread = max(float(np.max(np.abs(dA))), float(np.max(np.abs(dB))))
        return elapsed > 0 and math.exp(-self.funnel_rate * elapsed) * spread < 1e-15

    def transverse_value(self, t, alpha):
        """f_t(alpha) of the (possibly shrinking) tube at time t, (..., n)."""
        scale, _ = self.dilation(t)
        return self._unit.value(alpha) * scale

    def _law(self, t, x, alpha, g0):
        if self.funnel is None or self._funnel_closed(t):
            return self.law.components(x, alpha, g0)
        t0, (dA, dB) = self.funnel
        if np.ndim(t) == 0 and np.ndim(dA) == 0:  # one robot, one time: plain floats
            phi = math.exp(-self.funnel_rate * max(float(t) - t0, 0.0))
            A, B = self._log_target[0] + dA * phi, self._log_target[1] + dB * phi
            rA, rB = -self.funnel_rate * phi * dA, -self.funnel_rate * phi * dB
            scale = [math.exp(pk * A + qk * B) for pk, qk in self._exponent_pairs]
            log_rate = [pk * rA + qk * rB for pk, qk in self._exponent_pairs]
        else:
            scale, log_rate = self.dilation(t)
            scale, log_rate = comp.split(scale), comp.split(log_rate)
        value, jac = self._unit.components(alpha)
        value = [v * c for v, c in zip(value, scale, strict=True)]
        jac = [[d * c for d in row] for row, c in zip(jac, scale, strict=True)]
        f_dot = [v * r for v, r in zip(value, log_rate, strict=True)]
        return self.law.components_for(value, jac, x, g0, f_dot)

    def _controls(self, t, q, alpha, pose, twist):
        if (q.ndim == 1 and alpha.ndim == 1 and pose.ndim == 1 and twist.ndim == 1
                and np.ndim(t) == 0 and self._float_path is not False):
            out = self._controls_floats(float(t), q, alpha, pose, twist)
            if out is not None:
                return out
        q_rel = self.vehicle.relative_components(comp.split(q), comp.split(pose))
        x, N, g0 = self.chart.terms(q_rel, comp.split(twist))
        u1, u2, *alpha_dot = self._law(t, x, comp.split(alpha), g0)
        n11, n12, n21, n22 = N
        det = n11 * n22 - n12 * n21
        w = comp.join(((n22 * u1 - n12 * u2) / det, (n11 * u2 - n21 * u1) / det))
        return w, comp.join(alpha_dot)

    def _controls_floats(self, t, q, alpha, pose, twist):
        """:meth:`_controls` for one robot on Python floats: the chart, f and law (17) in
        one pass, the same arithmetic as the array path up to rounding, ~5x cheaper (the
        hot path of a control loop). For K = -gain I, e^{A x1} K e^{-A x1} = K, so (17)'s
        bracket is -gain x~ + g0_1 A x~ - g0 (+ df/dt). None where it does not apply (a
        float overflow or division by zero, which the array path turns into inf/nan; more
        than two angles), and the array path runs instead.
        """
        if self._float_path is None:
            self._float_path = self._float_kernel()
            if self._float_path is False:
                return None
        unit_fn, heading_indices = self._float_path
        n, k = self.chart.n, self.n_angles
        qf, (xr, yr, thr) = q.tolist(), pose.tolist()
        c, s = math.cos(thr), math.sin(thr)
        dx, dy = qf[0] - xr, qf[1] - yr
        qf[0], qf[1] = c * dx + s * dy, c * dy - s * dx
        for i in heading_indices:
            qf[i] = (qf[i] - thr + math.pi) % (2 * math.pi) - math.pi
        try:
            terms = self.chart.terms_floats(qf, twist.tolist())
            if terms is None:
                self._float_path = False
                return None
            x, (n11, n12, n21, n22), g0 = terms
            flat = unit_fn(*alpha.tolist())
            scale, f_dot, shrinking = self.f._scale_list, None, False
            if self.funnel is not None:
                t0, (dA, dB) = self.funnel
                if not (isinstance(dA, float) and isinstance(dB, float)):
                    return None  # a batch's funnel
                phi = math.exp(-self.funnel_rate * max(t - t0, 0.0))
                # as _funnel_closed: once the tube is the target one to rounding, f is fixed
                shrinking = not (t > t0 and phi * max(abs(dA), abs(dB)) < 1e-15)
            if shrinking:
                A, B = self._log_target[0] + dA * phi, self._log_target[1] + dB * phi
                rA, rB = -self.funnel_rate * phi * dA, -self.funnel_rate * phi * dB
                scale = [math.exp(pk * A + qk * B) for pk, qk in self._exponent_pairs]
                f_dot = [flat[i] * scale[i] * (pk * rA + qk * rB)
                         for i, (pk, qk) in enumerate(self._exponent_pairs)]
            value = [flat[i] * scale[i] for i in range(n)]
            g = self._gain
            xt = [x[i] - value[i] for i in range(n)]
            rhs = [-g * xt[0] - g0[0], -g * xt[1] - g0[1]]
            rhs += [-g * xt[i] - g0[i] + g0[0] * xt[i - 1] for i in range(2, n)]
            if f_dot is not None:
                rhs = [r + d for r, d in zip(rhs, f_dot, strict=True)]
            # solve_chain_components, unrolled for one or two angles: rows 3..n of H give
            # the angle rates, rows 1 and 2 then u1 and u2 (J the rows of df/dalpha)
            v1, r0 = value[1], rhs[0]
            if k == 1:
                J0, J1, J2 = (flat[n + i] * scale[i] for i in range(3))
                ad = ((rhs[2] - v1 * r0) / (v1 * J0 - J2),)
                u1, u2 = r0 + J0 * ad[0], rhs[1] + J1 * ad[0]
            else:
                J00, J01, J10, J11, J20, J21, J30, J31 = (
                    flat[n + 2 * i + j] * scale[i] for i in range(4) for j in range(2))
                v2 = value[2]
                M00, M01 = v1 * J00 - J20, v1 * J01 - J21
                M10, M11 = v2 * J00 - J30, v2 * J01 - J31
                b0, b1 = rhs[2] - v1 * r0, rhs[3] - v2 * r0
                det = M00 * M11 - M01 * M10
                ad = ((M11 * b0 - M01 * b1) / det, (M00 * b1 - M10 * b0) / det)
                u1 = r0 + J00 * ad[0] + J01 * ad[1]
                u2 = rhs[1] + J10 * ad[0] + J11 * ad[1]
            det = n11 * n22 - n12 * n21
            w = ((n22 * u1 - n12 * u2) / det, (n11 * u2 - n21 * u1) / det)
        except (ArithmeticError, ValueError):
            return None
        return np.array(w), np.array(ad)

    def _float_kernel(self):
        """(f's float function, heading indices) for :meth:`_controls_floats`, or False."""
        K = self.law.K
        if self.n_angles not in (1, 2) or not np.array_equal(K, K[0, 0] * np.eye(len(K))):
            return False
        if self.chart._terms_math is None:
            return False
        fn = _unit_float_fn(self._unit)
        self._gain = -float(K[0, 0])
        return fn, tuple(self.vehicle.heading_indices)

    def _alpha_cost(self, q, pose, alpha, rows):
        x = self.chart.phi(self.vehicle.relative(q, pose))
        if self.funnel is None:
            f0 = self.f.value(alpha)
        else:
            scale, _ = self.dilation(self.funnel[0])
            if scale.ndim > 1:  # one first tube per robot
                scale = scale.reshape(-1, scale.shape[-1])[rows, None, :]
            f0 = self._unit.value(alpha) * scale
        return np.sum((x - f0) ** 2, axis=-1)

    def z(self, t, q, alpha, ref_pose) -> np.ndarray:
        """z = e^{-A x1} (Phi(q_rel) - f_t(alpha)), in which Prop. 3 gives z' = K z."""
        x = self.chart.phi(self.vehicle.relative(np.asarray(q, dtype=float),
                                                 np.asarray(ref_pose, dtype=float)))
        t = np.asarray(t, dtype=float).reshape(-1, *[1] * (x.ndim - 2)) if x.ndim > 1 else t
        return apply_exp_shift(-x[..., 0], x - self.transverse_value(t, alpha))

    def in_domain(self, q, ref_pose):
        return self.chart.in_domain(self.vehicle.relative(np.asarray(q, dtype=float),
                                                          np.asarray(ref_pose, dtype=float)))

    def check_initial(self, q, ref_pose):
        super().check_initial(q, ref_pose)
        self.chart.check_domain(self.vehicle.relative(np.asarray(q, dtype=float),
                                                      np.asarray(ref_pose, dtype=float)),
                                "the initial configuration relative to the reference")

    def describe(self):
        return {"controller": "transverse", "law": "Prop. 3 (17)", "chart": self.chart.name,
                "n": self.chart.n, "eps": self.eps, "eta": self.eta,
                "construction": self.f.construction, "mu": list(self.f.mu),
                **({"nu": list(self.f.nu)} if self.f.nu else {}),
                "K": -self.gain, "funnel_rate": self.funnel_rate,
                "first_tube": self.first_tube,
                "tube_radius": self.tube.position_radius,
                "tube_heading_bound": self.tube.heading_bound,
                **({"tube_steer_bound": self.tube.steer_bound} if self.tube.steer_bound
                   else {}),
                "tube_fraction": self.tube_fraction}


class SE2Tracker(Tracker):
    """The unicycle tracker on SE(2) (math.md section 6): global, no pi/2 limit.

    With g~ = g_r^-1 g the pose of the robot in the reference frame and z = g~ f(alpha)^-1,

        A(alpha) (v, omega, alpha_dot) = Ad_{g~^-1}(xi_r + lambda(z))

    gives z_p' = -k1 z_p and z_theta' = -k2 z_theta exactly, for any reference twist xi_r.

    Parameters
    ----------
    vehicle : Unicycle
    precision, gain, tube_fraction, heading_bound : float
        See :meth:`Tracker.for_vehicle`; eta = tan(heading_bound) / eps, and eps is set
        from the position radius of f.
    """

    def __init__(self, vehicle: Vehicle, precision: float, *, gain: float = 1.0,
                 tube_fraction: float = 0.9, heading_bound: float = np.pi / 4) -> None:
        self.vehicle = vehicle
        self.name = "unicycle-se2"
        self.precision = positive(precision, "precision")
        self.gain = positive(gain, "gain")
        self.tube_fraction = _fraction(tube_fraction)
        self.heading_bound = _angle_bound(heading_bound, "heading_bound")
        c = float(np.tan(self.heading_bound))
        self.eps = self.tube_fraction * self.precision / _se2_radius(c)
        self.eta = c / self.eps
        self.f = SE2TransverseFunction(self.eps, self.eta)
        self.n_angles = 1
        self.tube = Tube(self.tube_fraction * self.precision, self.heading_bound)
        super().__init__()

    def z(self, t, q, alpha, ref_pose) -> np.ndarray:
        """z = g~ f(alpha)^-1 as (..., 3): (z_x, z_y, z_theta), z_theta wrapped.

        The law gives z_p' = -k1 z_p and z_theta' = -k2 z_theta (t is unused: the function
        does not move in time).
        """
        return comp.join(self._z_parts(np.asarray(q, dtype=float), np.asarray(alpha, dtype=float),
                                       np.asarray(ref_pose, dtype=float))[0])

    def _z_parts(self, q, alpha, ref_pose):
        """z's components, with the robot's pose in the reference frame and f's parts."""
        x, y, th = comp.split(q)
        xr, yr, thr = comp.split(ref_pose)
        a = alpha[..., 0] if alpha.ndim > 1 else alpha[0]
        c, s = np.cos(thr), np.sin(thr)
        dx, dy = x - xr, y - yr
        px, py, pth = c * dx + s * dy, c * dy - s * dx, th - thr
        fx, fy, fth, dfx, dfy, dfth = self.f.components(a)
        rel = pth - fth
        cr, sr = np.cos(rel), np.sin(rel)
        zx, zy = px - (cr * fx - sr * fy), py - (sr * fx + cr * fy)
        return (zx, zy, comp.wrap_angle(rel)), (px, py, pth), (fth, dfx, dfy, dfth)

    def _controls(self, t, q, alpha, pose, twist):
        (zx, zy, zth), (px, py, pth), (fth, dfx, dfy, dfth) = self._z_parts(q, alpha, pose)
        k = self.gain
        a_r, b_r, om_r = comp.split(twist)
        # xi_r + lambda(z), lambda = (-k1 z_p + k2 z_theta J z_p, -k2 z_theta)
        ux = a_r - k * zx - k * zth * zy
        uy = b_r - k * zy + k * zth * zx
        om = om_r - k * zth
        # Ad_{g~^-1}(u, om) = (R(pth)^T (u + om J p), om)
        ux, uy = ux - om * py, uy + om * px
        cp, sp_ = np.cos(pth), np.sin(pth)
        r1, r2 = cp * ux + sp_ * uy, cp * uy - sp_ * ux
        # A(alpha) = [[1, 0, -w1], [0, 0, -w2], [0, 1, -w3]], w = f^-1 df/dalpha
        cf, sf = np.cos(fth), np.sin(fth)
        w1, w2 = cf * dfx + sf * dfy, cf * dfy - sf * dfx
        alpha_dot = -r2 / w2
        w = comp.join((r1 + w1 * alpha_dot, om + dfth * alpha_dot))
        return w, comp.join((alpha_dot,))

    def _alpha_cost(self, q, pose, alpha, rows):
        shape = np.broadcast_shapes(q.shape[:-1], alpha.shape[:-1])
        (zx, zy, zth), _, _ = self._z_parts(np.broadcast_to(q, (*shape, 3)),
                                            np.broadcast_to(alpha, (*shape, 1)), pose)
        return zx**2 + zy**2 + zth**2

    def describe(self):
        return {"controller": "transverse", "law": "SE(2) (math.md section 6)",
                "chart": "se2", "eps": self.eps, "eta": self.eta, "k1": self.gain,
                "k2": self.gain, "tube_radius": self.tube.position_radius,
                "tube_heading_bound": self.tube.heading_bound,
                "tube_fraction": self.tube_fraction}


@cache
def _unit_float_fn(unit: ChainTransverseFunction):
    """The unit chain function's value and Jacobian on Python floats.

    ``fn(a_3..a_n) -> [f_1..f_n, df_1/da_3, ...]`` (Jacobian row-major), lambdified with
    ``math`` from the function's exact symbolic form, common subexpressions shared.
    """
    f, angles = unit.symbolic()
    jac = f.jacobian(sp.Matrix(angles))
    return sp.lambdify(list(angles), [*f, *jac], modules="math", cse=True)


def _angle_bound(value, name: str) -> float:
    v = positive(np.pi / 4 if value is None else value, name)
    if v >= np.pi / 2:
        raise ParameterError(f"{name} must be in (0, pi/2) rad, got {value!r}")
    return v


def _fraction(value) -> float:
    v = positive(value, "tube_fraction")
    if v >= 1:
        raise ParameterError(f"tube_fraction must be in (0, 1), got {value!r}")
    return v


@cache
def _se2_radius(c: float) -> float:
    """max over alpha of |f_p| / eps = sqrt(sin^2 a + (c/4)^2 sin^2 2a)."""
    res = torus_minimum(lambda a: -np.hypot(np.sin(a[..., 0]), c / 4 * np.sin(2 * a[..., 0])),
                        1, points_per_axis=4096)
    return -res.value


def _chain_exponents(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Component k of f scales as a^p_k b^q_k under the chain's two dilations (a, b)."""
    p = np.array([1, 0, *range(1, n - 1)], dtype=float)
    q = np.array([0, *[1] * (n - 1)], dtype=float)
    return p, q


@cache
def _chain_dilation(unit: ChainTransverseFunction, position: tuple[int, int],
                    limits: tuple[tuple[int, float], ...], radius: float) -> tuple[float, float]:
    """(eps, eta): tube position radius ``radius``, and max |x_i| <= c for each (i, c).

    Component i scales as a^p_i b^q_i, a = eps, b = eps eta, so in (log a, log b) each
    limit is a half-plane. The tube is made as wide as the limits allow: one limit is
    active, which fixes a line along which the position radius is monotone and is solved
    for; the feasible solution is kept. The grid maximum is then checked by refinement
    and the radius target lowered until the true radius does not exceed ``radius``.
    """
    n = unit.n
    values = _unit_grid_values(unit)
    peak = np.max(np.abs(values), axis=0)
    p, q = _chain_exponents(n)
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
        eps, eta = float(np.exp(A)), float(np.exp(B - A))
        true = _position_radius(unit.with_eps(eps, eta), position)
        if true <= radius * (1 + 1e-9):
            break
        target -= 1.5 * (np.log(true) - np.log(radius))
    return eps, eta


@cache
def _unit_grid_values(unit: ChainTransverseFunction) -> np.ndarray:
    """The unit function on a torus grid, shared by every dilation solved for it."""
    k = unit.n_angles
    return unit.value(torus_grid(k, default_points_per_axis(k, 50_000)))


def _position_radius(f, position) -> float:
    i, j = position
    res = torus_minimum(lambda a: -np.hypot(*np.moveaxis(f.value(a)[..., [i, j]], -1, 0)),
                        f.n_angles, points_per_axis=default_points_per_axis(f.n_angles, 50_000))
    return -res.value


def _chain_tube(f, chart: Chart, vehicle: Vehicle) -> Tube:
    pts = default_points_per_axis(f.n_angles, 50_000)
    heading = torus_minimum(lambda a: -np.abs(chart.heading_error(f.value(a))), f.n_angles,
                            points_per_axis=pts)
    steer = None
    if "steer" in chart.limits:
        i, scale = chart.limits["steer"]
        steer = -torus_minimum(lambda a: -np.arctan(np.abs(f.value(a)[..., i]) / scale),
                               f.n_angles, points_per_axis=pts).value
    return Tube(_position_radius(f, chart.position), -heading.value, steer)
