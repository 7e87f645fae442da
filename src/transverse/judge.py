"""How a run is judged: the window fixed before it, and its figures accumulated online.

A run's guarantee is "the position error stays within the bound from the end of the
transient on". Deciding the transient from the result (the settling time) would make
``holds`` true by construction whenever the last sample is inside the bound; so the window
is fixed before the run (:func:`predicted_transient`, or a transient the user gives), and
the figures of ``metrics.json`` are sums and extrema that :class:`RunFigures` accumulates
chunk by chunk: the same code judges a run kept in memory (one chunk) and a run of a day
streamed to disk (docs/formats.md, ``metrics.json``).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["LIMITED_SCALE", "LIMIT_TOLERANCE", "RunFigures", "control_rates", "limit_checks",
           "predicted_transient"]

#: relative excess over a limit that counts as a violation in ``limit_violations``: what
#: floating point leaves of a command the law put exactly on its limit
LIMIT_TOLERANCE = 1e-9

#: the feedback's mean scale s over the transient that the prediction assumes. Within the
#: limits the law gives z' = s K z with s in (0, 1] (docs/mathematics.md section 19), s < 1
#: while a limit binds; the transient of a start off the reference is where they bind most.
#: Measured on the command line's default start (0.5 m off): the unicycle settles by 3.3 s
#: on every built-in reference at gain 1 (predicted 9.7-10 s), the car by 11.4 s on
#: stop-and-go and 5.4 s on still (predicted 14.2 s); gain 0.1 on the circle takes 27 s
#: (predicted 100 s). At s = 1/2 the car's would be 11 s, short of its 11.4.
LIMITED_SCALE = 1.0 / 3.0


def predicted_transient(tracker, e0, speed: float = 0.0) -> float | None:
    """The transient (s) after which a run is judged, predicted before the run from the
    tracker's design, the initial position error(s) ``e0`` (m; the largest of a batch) and
    the reference's initial speed ``speed`` (m/s).

    A vehicle starts at rest: within an acceleration limit a (``max_accel``, else a
    differential drive's ``max_wheel_accel``) it reaches the reference's speed v0 after
    T_rest = v0 / a, having fallen behind by v0^2 / (2 a) at most; the error to bring
    within the bound is e = e0 + v0^2 / (2 a) (e0 without an acceleration limit).

    Then the tube's schedule: with a funnel of rate lambda from a first tube of radius
    r0 = max(first_tube r, e) to the target radius r = tube_fraction precision, the radius
    is r (r0 / r)^{e^{-lambda t}} (docs/mathematics.md section 14), within the precision p
    after

        T_tube = ln( ln(r0 / r) / ln(p / r) ) / lambda      (0 if r0 <= p or no funnel).

    And the error: z' = s K z with K = -gain brings e within the room the tube leaves,
    p - r, after

        T_error = ln( e / (p - r) ) / (s gain)               (0 if e <= p - r),

    with s = :data:`LIMITED_SCALE`, the feedback's mean scale assumed while the limits
    bind. The transient is T_rest + T_tube + T_error. None for a tracker without a gain
    and a tube (a classical law): its runs are judged over a window given, or the second
    half.
    """
    gain = getattr(tracker, "gain", None)
    tube = getattr(tracker, "tube", None)
    if gain is None or tube is None:
        return None
    p, r = float(tracker.precision), float(tube.radius)
    e = float(np.max(e0))
    if not (math.isfinite(e) and math.isfinite(speed)):
        return None
    limits = tracker.vehicle.limits
    accel = limits.max_accel or limits.max_wheel_accel
    t_rest = 0.0
    if accel and speed > 0:
        t_rest = speed / accel
        e += speed**2 / (2 * accel)
    t_tube = 0.0
    rate = getattr(tube, "funnel_rate", None)
    r0 = max(getattr(tube, "first_tube", 1.0) * r, e)
    if rate and r0 > p:
        t_tube = math.log(math.log(r0 / r) / math.log(p / r)) / rate
    room = p - r
    t_error = math.log(e / room) / (LIMITED_SCALE * gain) if e > room else 0.0
    return t_rest + t_tube + t_error


def control_rates(t: np.ndarray, w: np.ndarray) -> np.ndarray:
    """dw/dt by differences between samples, (T-1, [N,] m): the rate of change of held
    controls from one sample to the next (what an actuator's acceleration limit bounds)."""
    dt = np.diff(t).reshape(-1, *[1] * (w.ndim - 1))
    return np.diff(w, axis=0) / dt


#: the limits bounding a rate of change (measured per interval between samples)
_RATE_LIMITS = ("max_accel", "max_turn_accel", "max_wheel_accel")


def _quantities(vehicle, w: np.ndarray, rates: np.ndarray, q: np.ndarray
                ) -> dict[str, tuple[np.ndarray, float]]:
    """Per limit: (the absolute quantity it bounds, the limit): per sample from the
    commanded ``w`` and the configurations ``q``, per interval from ``rates``."""
    lim = vehicle.limits
    names = vehicle.control_names

    def part(a, name):
        return np.abs(a[..., names.index(name)])

    def wheels(a):  # the faster wheel's rim speed |v| + |omega| track / 2
        return part(a, "v") + part(a, "omega") * lim.wheel_track / 2

    quantities = {
        "max_speed": lambda: part(w, "v"),
        "max_turn_rate": lambda: part(w, "omega"),
        "max_steer_rate": lambda: part(w, "steer_rate"),
        "max_wheel_speed": lambda: wheels(w),
        "max_accel": lambda: part(rates, "v"),
        "max_turn_accel": lambda: part(rates, "omega"),
        "max_wheel_accel": lambda: wheels(rates),
        "max_steer": lambda: np.abs(q[..., vehicle.config_names.index("steer")]),
        "max_hitch": lambda: np.abs(vehicle.hitch_angles(q)).max(axis=-1),
    }
    return {name: (quantities[name](), limit) for name, limit in lim.as_dict().items()
            if name in quantities}


def limit_checks(vehicle, t: np.ndarray, commanded: np.ndarray, q: np.ndarray
                 ) -> dict[str, tuple[np.ndarray, float]]:
    """Per limit the vehicle has: (the absolute quantity it bounds, per sample or per
    interval between samples, and the limit).

    Controls and their rates are the commanded ones (what a tracker asked for, before any
    saturation: a check of the tracker, not of the plant); the steering and hitch angles
    come from the configuration q. ``wheel_track`` is a dimension, not a limit.
    """
    w = np.asarray(commanded, dtype=float)
    return _quantities(vehicle, w, control_rates(t, w), q)


class RunFigures:
    """The figures of ``metrics.json`` (:meth:`Result.metrics`), accumulated over chunks
    of consecutive samples in time order (:meth:`add`), in memory independent of the
    run's length.

    Parameters
    ----------
    vehicle : Vehicle
    start : float
        The time the judged window starts (t0 + the transient), fixed before the run.

    Every figure is a sum or an extremum over samples (or over the intervals between
    them: rates, effort, constraint residuals, for which the last sample of a chunk is
    kept to difference against the next), so one chunk of a whole run and many chunks of
    the same samples give the same figures, to the rounding of a sum's order (RMS, effort).
    """

    def __init__(self, vehicle, start: float) -> None:
        self.vehicle = vehicle
        self.start = float(start)
        self.n = 0
        self._last = None  # (t, q, controls, commanded) of the last sample

    def add(self, t, q, controls, commanded, position, heading, bound) -> None:
        """Take the next chunk: times t (n,), configurations q (n, [N,] dim), controls and
        commanded controls (n, [N,] m), position and heading errors (n, [N]) and the bound
        in force (n,)."""
        t = np.asarray(t, dtype=float)
        n = len(t)
        if not n:
            return
        veh = self.vehicle
        pos = np.asarray(position, dtype=float).reshape(n, -1)
        head = np.abs(np.asarray(heading, dtype=float)).reshape(n, -1)
        bound = np.asarray(bound, dtype=float).reshape(n)
        robots = pos.shape[1]
        if self.n == 0:
            self.t0 = float(t[0])
            self.robots = robots
            self.batch = q.ndim == 3
            m = len(veh.control_names)
            self.settle = np.full(robots, float(t[0]))
            self.pending = np.zeros(robots, dtype=bool)
            self.after = 0
            self.after_first = None
            self.sum_pos2 = self.sum_head2 = 0.0
            self.max_pos = self.max_head = self.max_bound = -math.inf
            self.over = None
            self.max_w = np.zeros(m)
            self.max_w_after = np.full(m, -math.inf)
            self.max_rate = np.full(m, -math.inf)
            self.effort = np.zeros(robots)
            self.saturated = 0
            self.residual = 0.0
            self.max_steer = self.max_hitch = 0.0
            self.violations: dict[str, list] = {}
        # settling: the first time after which the error stays within the bound, per robot
        self.settle[self.pending] = t[0]
        self.pending[:] = False
        above = pos > bound[:, None]
        hit = above.any(axis=0)
        last = n - 1 - np.argmax(above[::-1], axis=0)
        inside = hit & (last < n - 1)
        self.settle[inside] = t[np.minimum(last[inside] + 1, n - 1)]
        self.pending |= hit & (last == n - 1)
        # the judged window
        after = t >= self.start
        if after.any():
            pa, ha = pos[after], head[after]
            if self.after_first is None:
                self.after_first = float(t[after][0])
            self.after += pa.size
            self.sum_pos2 += float(np.sum(pa**2))
            self.sum_head2 += float(np.sum(ha**2))
            self.max_pos = max(self.max_pos, float(pa.max()))
            self.max_head = max(self.max_head, float(ha.max()))
            self.max_bound = max(self.max_bound, float(bound[after].max()))
            if self.over is None:
                over = (pos > bound[:, None]).any(axis=1) & after
                if over.any():
                    k = int(np.argmax(over))
                    self.over = (float(t[k]), float(pos[k].max()), float(bound[k]))
            wa = np.abs(controls[after]).reshape(-1, controls.shape[-1])
            self.max_w_after = np.maximum(self.max_w_after, wa.max(axis=0))
        self.max_w = np.maximum(self.max_w, np.abs(controls).reshape(-1, controls.shape[-1])
                                .max(axis=0))
        self.saturated += int(np.count_nonzero(np.any(commanded != controls, axis=-1)))
        # the intervals: this chunk's, and the one from the previous chunk's last sample
        if self._last is not None:
            lt, lq, lw, lc = self._last
            t_ext = np.concatenate([[lt], t])
            q_ext = np.concatenate([lq[None], q])
            w_ext = np.concatenate([lw[None], controls])
            c_ext = np.concatenate([lc[None], commanded])
        else:
            t_ext, q_ext, w_ext, c_ext = t, q, controls, commanded
        rates = control_rates(t_ext, c_ext)
        if len(rates):
            self.max_rate = np.maximum(self.max_rate, np.abs(rates).reshape(
                -1, rates.shape[-1]).max(axis=0))
            dt = np.diff(t_ext).reshape(-1, *[1] * (w_ext.ndim - 2))
            self.effort += np.sum(np.sum(w_ext[:-1] ** 2, axis=-1) * dt, axis=0).reshape(-1)
            self.residual = max(self.residual, float(np.abs(
                veh.constraint_residual(t_ext, q_ext)).max()))
        if "steer" in veh.config_names:
            self.max_steer = max(self.max_steer, float(np.abs(
                q[..., veh.config_names.index("steer")]).max()))
        if veh.hitches and hasattr(veh, "hitch_angles"):
            self.max_hitch = max(self.max_hitch, float(np.abs(veh.hitch_angles(q)).max()))
        for name, (value, limit) in _quantities(veh, commanded, rates, q).items():
            times = t_ext[1:] if name in _RATE_LIMITS else t
            record = self.violations.setdefault(name, [limit, 0, None, -math.inf])
            if not len(value):
                continue
            flat = value.reshape(len(value), -1)
            broken = np.any(flat > limit * (1 + LIMIT_TOLERANCE), axis=1)
            record[1] += int(np.count_nonzero(flat > limit * (1 + LIMIT_TOLERANCE)))
            if record[2] is None and broken.any():
                record[2] = float(times[int(np.argmax(broken))])
            record[3] = max(record[3], float(flat.max()))
        self._last = (float(t[-1]), q[-1].copy(), controls[-1].copy(), commanded[-1].copy())
        self.t_end = float(t[-1])
        self.n += n

    def figures(self, failure: str | None = None) -> dict:
        """The judged figures so far: ``status`` (and its reason), ``holds``, the window,
        the errors in it, the controls' peaks, the limit checks, effort, saturation and
        constraint residual. ``failure``: the reason a run stopped before its end (its
        status is then ``"failed"``)."""
        from .vehicles.limits import LIMIT_UNITS

        veh = self.vehicle
        names = veh.control_names
        nothing = self.after_first is None

        def after(value):
            return None if nothing else float(value)

        settled = not self.pending.any()
        violations = {name: rec[1] for name, rec in self.violations.items()}
        holds = not nothing and self.over is None and failure is None
        broken = [name for name, count in violations.items() if count]
        if failure is not None:
            status, reason = "failed", failure
        elif broken:
            name = broken[0]
            limit, count, when, peak = self.violations[name]
            unit = LIMIT_UNITS[name]
            more = f" (and {', '.join(broken[1:])})" if len(broken) > 1 else ""
            status, reason = "failed", (f"{name} {limit:g} {unit} exceeded at {count} "
                                        f"sample(s), first at t = {when:.4g} s, peak "
                                        f"{peak:.4g} {unit}{more}")
        elif nothing:
            status, reason = "not held", (f"the run ended at t = {self.t_end:.4g} s, before "
                                          f"the transient's end at t = {self.start:.4g} s: "
                                          f"nothing to judge")
        elif self.over is not None:
            k_t, k_pos, k_bound = self.over
            status, reason = "not held", (f"position error {k_pos:.4g} m above the bound "
                                          f"{k_bound:.4g} m at t = {k_t:.4g} s, after the "
                                          f"transient (t >= {self.after_first:.4g} s)")
        else:
            status, reason = "held", None
        count = max(self.after, 1)
        angles = {}
        if "steer" in veh.config_names:
            angles["max_abs_steer"] = self.max_steer
        if veh.hitches and hasattr(veh, "hitch_angles"):
            angles["max_abs_hitch"] = self.max_hitch
        has_rates = self.n > 1
        return {
            "status": status,
            "status_reason": reason,
            "holds": holds,
            "settling_time": float(self.settle.max()) - self.t0 if settled else None,
            "transient_time": self.start - self.t0,
            "judged_window": [self.start, self.t_end],
            "max_position_error": after(self.max_pos),
            "rms_position_error": after(math.sqrt(self.sum_pos2 / count)),
            "max_heading_error": after(self.max_head),
            "rms_heading_error": after(math.sqrt(self.sum_head2 / count)),
            "max_bound_after_transient": after(self.max_bound),
            **{f"max_abs_{c}": float(self.max_w[i]) for i, c in enumerate(names)},
            **{f"max_abs_{c}_after_transient": after(self.max_w_after[i])
               for i, c in enumerate(names)},
            **{f"max_abs_{c}_rate": float(self.max_rate[i]) if has_rates else None
               for i, c in enumerate(names)},
            **angles,
            "limit_violations": violations,
            "control_effort": float(np.max(self.effort)),
            "saturated_fraction": self.saturated / (self.n * self.robots),
            "max_constraint_residual": self.residual,
            "duration": self.t_end - self.t0,
            "robots": self.robots,
        }

