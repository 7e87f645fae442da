"""From a collision-free path to a timed reference motion (the plan of section 6), within a
vehicle's limits. The path's curves (rounded corners, Dubins paths): :mod:`.curves`.

**The timing.** The usual forward-backward pass over arc length: the speed is at most
``speed``, it starts and ends at rest, and each grid cell has its own speed cap and
acceleration bound, from ``lateral_accel`` and, given a vehicle, from ``share`` of each of
its limits (:class:`PlanLimits`): its speed and acceleration; a unicycle's turn rate
|kappa| v and turn acceleration |kappa' v^2 + kappa a|; a differential drive's wheels
v (1 + |kappa| track / 2) and their accelerations; a car's steering rate
L |kappa'| v / (1 + (L kappa)^2). The rest of each limit is the tracker's: its tube moves
the vehicle about the reference, and its feedback needs room. Between grid points v^2 is
linear in s (constant acceleration), so s(t) is piecewise quadratic and the velocity is the
exact derivative of the pose.

The heading is the tangent (``heading="tangent"``) or any fixed angle: a reference need not
be admissible for the vehicle, and the transverse tracker follows it anyway (within its
limits, only where the tube can carry it: :meth:`TransverseTracker.feasibility`). The
reference first turns on the spot from the start heading to its travelling heading and, at
the goal, to the goal heading (quintic smoothsteps within the turn-rate and turn-acceleration
shares), then holds still so the tracker can settle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._validate import positive
from ..errors import ParameterError
from ..references import Reference
from .curves import TRANSITION, RoundedPath, round_corners

__all__ = ["LIMIT_SHARE", "PlanLimits", "time_path", "timed_reference"]

_GRID = 0.01  # m: arc-length step of the speed profile


#: share of each of the vehicle's limits the timed plan itself may use; the tracker's tube
#: and feedback have the rest
LIMIT_SHARE = 0.5

#: a car's plan steers at most this share of ``share`` of its steering rate: on a turn's
#: entry and exit the tube's angles swing to a new rest, and the faster the curvature
#: changes the further the car strays (measured on the maze's Dubins plan at 1 m/s and
#: 100 Hz, the car's largest error after 5 s: 0.194 m at 0.5 rad/s, 0.199 m at 1 rad/s, off
#: its chart at 2 rad/s)
STEER_RATE_SHARE = 0.5




#: quintic smoothstep: peak rate and peak second derivative over the mean rate
_SMOOTHSTEP_RATE, _SMOOTHSTEP_ACCEL = 1.875, 10 / math.sqrt(3)

@dataclass(frozen=True)
class PlanLimits:
    """What the timed plan may ask of a vehicle (None: no such limit): each a ``share`` of
    the vehicle's limit (:meth:`from_vehicle`).

    Attributes
    ----------
    speed, accel : float
        |v| (m/s) and |v'| (m/s^2).
    turn_rate, turn_accel : float
        |omega| (rad/s), |omega'| (rad/s^2) of a unicycle.
    wheel_speed, wheel_accel, half_track : float
        A differential drive's |v +- omega half_track| (m/s) and its rate (m/s^2).
    steer_rate, wheelbase : float
        A car's |steer'| (rad/s; STEER_RATE_SHARE of the share) and wheelbase L (m).
    turns_on_the_spot : bool
        Whether the vehicle can carry a turn on the spot (a unicycle; a car cannot).
    """

    speed: float | None = None
    accel: float | None = None
    turn_rate: float | None = None
    turn_accel: float | None = None
    wheel_speed: float | None = None
    wheel_accel: float | None = None
    half_track: float | None = None
    steer_rate: float | None = None
    wheelbase: float | None = None
    turns_on_the_spot: bool = True

    @classmethod
    def from_vehicle(cls, vehicle, share: float = LIMIT_SHARE) -> PlanLimits:
        """``share`` of the vehicle's limits (its tractor's: a train's tracked body moves
        slower than its tractor on a turn)."""
        share = positive(share, "share")
        lim = vehicle.limits

        def part(value):
            return None if value is None else share * value

        steers = "steer" in vehicle.config_names
        return cls(speed=part(lim.max_speed), accel=part(lim.max_accel),
                   turn_rate=part(lim.max_turn_rate), turn_accel=part(lim.max_turn_accel),
                   wheel_speed=part(lim.max_wheel_speed),
                   wheel_accel=part(lim.max_wheel_accel),
                   half_track=None if lim.wheel_track is None else lim.wheel_track / 2,
                   steer_rate=(STEER_RATE_SHARE * part(lim.max_steer_rate)
                               if steers and lim.max_steer_rate is not None else None),
                   wheelbase=getattr(vehicle, "wheelbase", None) if steers else None,
                   turns_on_the_spot=not steers)


def _cell_caps(kmax, krate, speed, accel, lateral_accel, limits: PlanLimits | None):
    """Per grid cell: the largest speed and acceleration within the limits, given the
    cell's largest |kappa| and its |kappa'|. A limit on a rate that involves both v^2 kappa'
    and a kappa (turn and wheel accelerations) gives half of itself to each."""
    vcap = np.full(kmax.shape, float(speed))
    acap = np.full(kmax.shape, float(accel))
    with np.errstate(divide="ignore"):
        vcap = np.minimum(vcap, np.sqrt(lateral_accel / kmax))
        if limits is None:
            return vcap, acap
        if limits.speed is not None:
            vcap = np.minimum(vcap, limits.speed)
        if limits.accel is not None:
            acap = np.minimum(acap, limits.accel)
        if limits.turn_rate is not None:
            vcap = np.minimum(vcap, limits.turn_rate / kmax)
        if limits.turn_accel is not None:
            vcap = np.minimum(vcap, np.sqrt(0.5 * limits.turn_accel / krate))
            acap = np.minimum(acap, 0.5 * limits.turn_accel / kmax)
        if limits.wheel_speed is not None:
            vcap = np.minimum(vcap, limits.wheel_speed / (1 + kmax * limits.half_track))
        if limits.wheel_accel is not None:
            d = limits.half_track
            vcap = np.minimum(vcap, np.sqrt(0.5 * limits.wheel_accel / (krate * d)))
            acap = np.minimum(acap, 0.5 * limits.wheel_accel / (1 + kmax * d))
        if limits.steer_rate is not None and limits.wheelbase is not None:
            # steer = atan(L kappa): steer' = L kappa' v / (1 + (L kappa)^2) <= L kappa' v
            vcap = np.minimum(vcap, limits.steer_rate / (limits.wheelbase * krate))
    return vcap, acap


def _speed_profile(path: RoundedPath, speed, accel, lateral_accel, limits=None):
    """Grid s_i and speeds v_i: the largest profile within the limits, at rest at both ends.

    The grid includes every piece's ends, so each cell lies in one piece and gets that
    piece's caps, taken at the cell's largest |kappa|; v^2 is linear over a cell, so capping
    both its ends caps the whole cell.
    """
    n = max(3, math.ceil(path.length / _GRID) + 1)
    ends = np.clip(np.concatenate([path.starts, path.starts + path.lengths]), 0, path.length)
    s = np.unique(np.concatenate([np.linspace(0.0, path.length, n), ends]))
    mid = (s[1:] + s[:-1]) / 2
    i = path.piece(mid)
    k0, k1 = path.curvatures[i], path.curvature_rates[i]
    ka = np.abs(k0 + k1 * (s[:-1] - path.starts[i]))
    kb = np.abs(k0 + k1 * (s[1:] - path.starts[i]))
    vcap, acap = _cell_caps(np.maximum(ka, kb), np.abs(k1), speed, accel, lateral_accel,
                            limits)
    cap2 = np.minimum(np.r_[np.inf, vcap], np.r_[vcap, np.inf]) ** 2
    cap2[0] = cap2[-1] = 0.0
    # a corner left sharp is passed at rest (the tangent turns there at once)
    sharp = _sharp_corners(path)
    cap2[np.clip(np.searchsorted(s, sharp), 0, len(s) - 1)] = 0.0
    # With R_i = sum_{j<i} 2 a_j ds_j, the forward pass v2_i = min(cap2_i, v2_{i-1} +
    # R_i - R_{i-1}) is R_i + min_{j<=i} (cap2_j - R_j), a running minimum; the backward
    # pass likewise.
    ramp = np.concatenate([[0.0], np.cumsum(2 * acap * np.diff(s))])
    forward = ramp + np.minimum.accumulate(cap2 - ramp)
    v2 = -ramp + np.minimum.accumulate((forward + ramp)[::-1])[::-1]
    return s, np.sqrt(np.maximum(v2, 0.0))


def _sharp_corners(path: RoundedPath) -> np.ndarray:
    """Arc lengths where the tangent jumps (a corner kept sharp)."""
    if len(path.starts) < 2:
        return np.zeros(0)
    end_heading = (path.headings[:-1] + path.curvatures[:-1] * path.lengths[:-1]
                   + 0.5 * path.curvature_rates[:-1] * path.lengths[:-1] ** 2)
    jump = np.abs(path.headings[1:] - end_heading) > 1e-9
    return path.starts[1:][jump]


def _smoothstep(u):
    """Quintic 0 -> 1 on [0, 1] with zero first and second derivatives at the ends."""
    u = np.clip(u, 0.0, 1.0)
    return u**3 * (10 - 15 * u + 6 * u**2), 30 * u**2 * (1 - u) ** 2


def _turn_time(angle: float, turn_rate: float, limits: PlanLimits | None) -> float:
    """Seconds a quintic smoothstep turn on the spot by ``angle`` takes within the limits."""
    angle = abs(angle)
    if angle <= 1e-12:
        return 0.0
    rate, accel = turn_rate, math.inf
    if limits is not None:
        if limits.turn_rate is not None:
            rate = min(rate, limits.turn_rate)
        if limits.wheel_speed is not None:
            rate = min(rate, limits.wheel_speed / limits.half_track)
        if limits.turn_accel is not None:
            accel = min(accel, limits.turn_accel)
        if limits.wheel_accel is not None:
            accel = min(accel, limits.wheel_accel / limits.half_track)
    return max(_SMOOTHSTEP_RATE * angle / rate, math.sqrt(_SMOOTHSTEP_ACCEL * angle / accel))


def time_path(path: RoundedPath, *, speed: float = 0.5, accel: float = 0.5,
              lateral_accel: float = 0.5, turn_rate: float = 0.8,
              start_heading: float | None = None, goal_heading: float | None = None,
              heading="tangent", hold: float = 3.0, limits: PlanLimits | None = None,
              name: str = "plan") -> Reference:
    """A finite reference along ``path``: turn, travel, turn, hold (see the module's notes).

    Parameters are those of :func:`timed_reference`; ``limits`` (a :class:`PlanLimits`)
    adds the vehicle's.
    """
    speed = positive(speed, "speed")
    accel = positive(accel, "accel")
    lateral_accel = positive(lateral_accel, "lateral_accel")
    turn_rate = positive(turn_rate, "turn_rate")
    if not (hold >= 0 and math.isfinite(hold)):
        raise ParameterError(f"hold must be a non-negative number of seconds, got {hold!r}")
    if isinstance(heading, str):
        if heading != "tangent":
            raise ParameterError(f"heading must be 'tangent' or an angle, got {heading!r}")
        fixed = None
    else:
        fixed = float(heading)
        if not math.isfinite(fixed):
            raise ParameterError(f"heading must be finite, got {heading!r}")
        fixed = (fixed + math.pi) % (2 * math.pi) - math.pi
    for label, value in (("start_heading", start_heading), ("goal_heading", goal_heading)):
        if value is not None and not math.isfinite(float(value)):
            raise ParameterError(f"{label} must be finite, got {value!r}")
    s_grid, v_grid = _speed_profile(path, speed, accel, lateral_accel, limits)
    # time at each grid point: v^2 linear in s on each cell, so dt = 2 ds / (v_i + v_{i+1})
    dt = 2 * np.diff(s_grid) / np.maximum(v_grid[:-1] + v_grid[1:], 1e-300)
    t_grid = np.concatenate([[0.0], np.cumsum(dt)])
    a_grid = np.diff(v_grid) / np.maximum(dt, 1e-300)

    _, h_end, _ = path.evaluate(np.array([0.0, path.length]))
    travel_start = float(h_end[0]) if fixed is None else fixed
    travel_end = float(h_end[1]) if fixed is None else fixed
    th0 = travel_start if start_heading is None else _near(float(start_heading), travel_start)
    th1 = travel_end if goal_heading is None else _near(float(goal_heading), travel_end)
    turn_in = _turn_time(travel_start - th0, turn_rate, limits)
    turn_out = _turn_time(th1 - travel_end, turn_rate, limits)
    t_travel = float(t_grid[-1])
    T1, T2 = turn_in, turn_in + t_travel
    T3 = T2 + turn_out
    start_point, _, _ = path.evaluate(0.0)
    goal_point, _, _ = path.evaluate(path.length)

    def evaluate(t):
        t = np.asarray(t, dtype=float)
        pose = np.empty((*t.shape, 3))
        vel = np.zeros((*t.shape, 3))
        # travelling: locate the grid cell and integrate its constant acceleration exactly
        tau_all = np.clip(t - T1, 0.0, t_travel)
        i = np.clip(np.searchsorted(t_grid, tau_all, side="right") - 1, 0, len(dt) - 1)
        tau = tau_all - t_grid[i]
        s = np.minimum(s_grid[i] + v_grid[i] * tau + 0.5 * a_grid[i] * tau**2, path.length)
        v = np.maximum(v_grid[i] + a_grid[i] * tau, 0.0)
        p, h, k = path.evaluate(s)
        moving = (t > T1) & (t < T2)
        pose[..., :2] = p
        vel[..., 0] = np.where(moving, v * np.cos(h), 0.0)
        vel[..., 1] = np.where(moving, v * np.sin(h), 0.0)
        if fixed is None:
            theta = h  # the path's headings are unwrapped along it
            vel[..., 2] = np.where(moving, k * v, 0.0)
        else:
            theta = np.full(t.shape, fixed)
        # the turns on the spot
        g_in, dg_in = _smoothstep(t / turn_in) if turn_in > 0 else (np.ones(t.shape), 0 * t)
        g_out, dg_out = (_smoothstep((t - T2) / turn_out) if turn_out > 0
                         else (np.zeros(t.shape), 0 * t))
        before, after = t <= T1, t >= T2
        theta = np.where(before, th0 + (travel_start - th0) * g_in, theta)
        theta = np.where(after, travel_end + (th1 - travel_end) * g_out, theta)
        if turn_in > 0:
            vel[..., 2] = np.where(before, (travel_start - th0) * dg_in / turn_in, vel[..., 2])
        if turn_out > 0:
            vel[..., 2] = np.where(after, (th1 - travel_end) * dg_out / turn_out, vel[..., 2])
        pose[..., :2] = np.where(before[..., None], start_point, pose[..., :2])
        pose[..., :2] = np.where(after[..., None], goal_point, pose[..., :2])
        pose[..., 2] = theta
        return pose, vel

    return Reference(evaluate, name=name, t0=0.0, t_end=T3 + hold)


def timed_reference(waypoints, *, speed: float = 0.5, accel: float = 0.5,
                    lateral_accel: float = 0.5, corner_radius: float = 0.5,
                    turn_rate: float = 0.8, start_heading: float | None = None,
                    goal_heading: float | None = None, heading="tangent", hold: float = 3.0,
                    free=None, transition: float = TRANSITION, vehicle=None,
                    share: float = LIMIT_SHARE, name: str = "plan"
                    ) -> tuple[Reference, RoundedPath]:
    """A finite reference along a polyline: turn, travel, turn, hold.

    Parameters
    ----------
    waypoints : (k, 2) array
        The collision-free polyline, start to goal.
    speed, accel, lateral_accel : float
        Limits of the travelling part: m/s, m/s^2, m/s^2.
    corner_radius : float
        Largest radius of the arcs the turns at the corners replace, metres.
    turn_rate : float
        Peak rate of the turns on the spot at the start and the goal, rad/s.
    start_heading, goal_heading : float, optional
        The headings at the ends (default: the travelling heading there, so no turn).
    heading : "tangent" or float
        The travelling heading: the path's tangent, or a fixed angle in radians.
    hold : float
        Seconds the reference stays still at the goal at the end.
    free : shapely geometry, optional
        Free space for the turns (see :func:`round_corners`).
    transition : float
        Share of each turn over which its curvature ramps (see :func:`round_corners`).
    vehicle : Vehicle, optional
        Also keep ``share`` of its limits (:class:`PlanLimits`).
    share : float
        See :data:`LIMIT_SHARE`.

    Returns
    -------
    reference : Reference
        Defined on [0, T].
    path : RoundedPath
        The rounded curve.
    """
    path = round_corners(waypoints, corner_radius, free, transition)
    limits = None if vehicle is None else PlanLimits.from_vehicle(vehicle, share)
    reference = time_path(path, speed=speed, accel=accel, lateral_accel=lateral_accel,
                          turn_rate=turn_rate, start_heading=start_heading,
                          goal_heading=goal_heading, heading=heading, hold=hold,
                          limits=limits, name=name)
    return reference, path


def _near(angle: float, target: float) -> float:
    """``angle`` plus a multiple of 2 pi, within pi of ``target`` (the shorter turn)."""
    return target + (angle - target + math.pi) % (2 * math.pi) - math.pi
