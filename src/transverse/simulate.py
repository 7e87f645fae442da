"""Closed-loop runs of a tracker and its vehicle in the world frame, and their Result.

The vehicle is integrated with its own kinematics q' = B(q) w; the chart or group the
tracker uses lives inside the controller only. Two loops:

* continuous (``rate=None``): the closed loop (q, alpha)' is integrated by ``solve_ivp``;
* sampled-data (``rate`` in Hz): at each sample the tracker computes the controls and the
  angle rate, both held until the next sample (:meth:`Tracker.sample`, the rule of
  :meth:`Tracker.step`; with ``midpoint=True`` those of the hold's midpoint); the plant is
  integrated between samples by RK4 with held controls.

A batch of initial configurations (N, dim) runs as arrays, all robots together.
"""

from __future__ import annotations

import csv
import time
from dataclasses import dataclass, field
from math import ceil

import numpy as np
from scipy.integrate import solve_ivp
from tqdm import tqdm

from ._validate import as_batch, positive
from ._validate import finite as finite_number
from .errors import DomainError, NonFiniteError, ParameterError, ShapeError
from .trackers import Tracker, TransverseTracker, reference_arrays

__all__ = ["LIMIT_TOLERANCE", "Result", "TrackingErrors", "control_rates", "limit_checks",
           "simulate"]

OUTPUT_RATE = 1000.0  # Hz, rows of a continuous run's output (chords for the constraint check)


@dataclass(frozen=True)
class TrackingErrors:
    """Errors of the tracked body: ``position`` (m) and ``heading`` (rad, wrapped)."""

    position: np.ndarray
    heading: np.ndarray


@dataclass
class Result:
    """A closed-loop run, like ``solve_ivp``'s result: named fields and a message.

    Attributes
    ----------
    t : (T,) array
        Times. Sampled-data runs: the sample times; the controls on row k are held on
        [t_k, t_{k+1}).
    q : (T, [N,] dim) array
        The vehicle's configuration in the world frame.
    controls : (T, [N,] m) array
        The controls the vehicle received (after its actuator limits).
    reference : ReferenceState
        The reference at ``t``.
    alpha : (T, [N,] n_angles) array
        The tracker's torus angles.
    errors : TrackingErrors
        Position and heading error of the tracked body, (T, [N]).
    tracked : (T, [N,] 3) array
        Pose of the tracked body.
    tracker : Tracker
    rate : float or None
        Control rate in Hz, None for the continuous loop.
    commanded : (T, [N,] m) array
        The controls the tracker asked for (before actuator limits).
    wall_time : float
        Seconds spent integrating.
    control_time : float or None
        Sampled-data loop: mean seconds the tracker took per control step (its share of
        ``wall_time``); None for the continuous loop.
    message : str
    """

    t: np.ndarray
    q: np.ndarray
    controls: np.ndarray
    reference: object
    alpha: np.ndarray
    errors: TrackingErrors
    tracked: np.ndarray
    tracker: Tracker
    rate: float | None
    commanded: np.ndarray
    wall_time: float
    message: str = ""
    control_time: float | None = None
    _metrics: dict = field(default_factory=dict, repr=False)

    @property
    def vehicle(self):
        return self.tracker.vehicle

    @property
    def batch(self) -> bool:
        """Whether several robots ran together (q has shape (T, N, dim))."""
        return self.q.ndim == 3

    def bound(self) -> np.ndarray:
        """The position-error bound in force at each time, (T,) m: :meth:`Tracker.bound`
        (the precision, or wider where the tube grows), what ``holds`` is judged against."""
        return np.broadcast_to(np.asarray(self.tracker.bound(self.t), dtype=float),
                               self.t.shape)

    def metrics(self, transient: float | None = None) -> dict:
        """Summary figures, JSON-ready (the content of ``metrics.json``).

        Parameters
        ----------
        transient : float, optional
            Seconds after the start from which the after-transient figures are taken.
            Default: the settling time, the first time after which the position error stays
            within the bound (:meth:`bound`) until the end (per robot; the latest for a
            batch). With that default ``holds`` says only that the error settled; pass
            ``transient`` to ask whether the bound held from a time of your choosing.

        Notes
        -----
        ``holds`` says whether the position error stayed within the bound in force at each
        time (:meth:`Tracker.bound`) from the transient to the end. If the error never
        settles, ``settling_time`` is None, ``holds`` is False and the after-transient
        figures are taken over the second half of the run.

        ``status`` is ``"held"``, ``"not held"`` (the error left the bound after the
        transient) or ``"failed"`` (a command beyond the vehicle's limits: the tracker
        broke its design; a classical law clipped by the plant's saturation does), with
        ``status_reason`` saying which and when (None when held). ``limit_violations``
        counts, per limit, the samples whose commanded control, commanded rate of change
        (by differences between samples) or configuration angle exceeds it by more than
        :data:`LIMIT_TOLERANCE` relative; it is a check, zero for this library's trackers.
        """
        key = transient
        if key in self._metrics:
            return self._metrics[key]
        tr = self.tracker
        t = self.t
        pos, head = self.errors.position, self.errors.heading
        pos2 = pos.reshape(len(t), -1)
        bound = self.bound()
        above = pos2 > bound[:, None]
        last_above = np.where(above.any(axis=0),
                              len(t) - 1 - np.argmax(above[::-1], axis=0), -1)
        settled = last_above < len(t) - 1
        settle_idx = np.minimum(last_above + 1, len(t) - 1)
        settling = float(t[settle_idx].max()) - t[0] if settled.all() else None
        if transient is not None:
            start = t[0] + float(transient)
        elif settling is not None:
            start = t[0] + settling
        else:
            start = t[0] + (t[-1] - t[0]) / 2
        after = t >= start
        if not after.any():
            raise ParameterError(f"transient {transient} s is longer than the run "
                                 f"({t[-1] - t[0]:g} s)")
        pa, ha = pos[after], head[after]
        dt = np.diff(t)
        w = self.controls
        effort = np.sum(np.sum(w[:-1] ** 2, axis=-1) * dt.reshape(-1, *[1] * (w.ndim - 2)),
                        axis=0)
        residual = self.vehicle.constraint_residual(t, self.q)
        veh = self.vehicle
        names = veh.control_names
        rates = control_rates(t, self.commanded)
        checks = limit_checks(veh, t, self.commanded, self.q)
        violations = {name: int(np.count_nonzero(value > limit * (1 + LIMIT_TOLERANCE)))
                      for name, (value, limit) in checks.items()}
        holds = bool(np.all(pa <= bound[after].reshape(-1, *[1] * (pa.ndim - 1))))
        status, reason = _status(t, pos2, bound, after, holds, checks, violations, veh)
        angles = {}
        if "steer" in veh.config_names:
            angles["max_abs_steer"] = float(np.abs(self.q[..., veh.config_names.index("steer")]
                                                   ).max())
        if veh.hitches and hasattr(veh, "hitch_angles"):
            angles["max_abs_hitch"] = float(np.abs(veh.hitch_angles(self.q)).max())
        out = {
            "precision": tr.precision,
            "eps": tr.describe().get("eps"),
            "status": status,
            "status_reason": reason,
            "holds": holds,
            "settling_time": settling,
            "transient_time": float(start - t[0]),
            "max_position_error": float(pa.max()),
            "rms_position_error": float(np.sqrt(np.mean(pa**2))),
            "max_heading_error": float(np.abs(ha).max()),
            "rms_heading_error": float(np.sqrt(np.mean(ha**2))),
            "max_bound_after_transient": float(bound[after].max()),
            **{f"max_abs_{c}": float(np.abs(w[..., i]).max()) for i, c in enumerate(names)},
            **{f"max_abs_{c}_after_transient": float(np.abs(w[after][..., i]).max())
               for i, c in enumerate(names)},
            **{f"max_abs_{c}_rate": (float(np.abs(rates[..., i]).max()) if len(rates)
                                     else None) for i, c in enumerate(names)},
            **angles,
            "limits": veh.limits.as_dict(),
            "limit_violations": violations,
            "control_effort": float(np.max(effort)),
            "saturated_fraction": float(np.mean(np.any(self.commanded != w, axis=-1))),
            "max_constraint_residual": float(np.abs(residual).max()),
            "duration": float(t[-1] - t[0]),
            "rate": self.rate,
            "robots": int(self.q.shape[1]) if self.batch else 1,
            "wall_time": self.wall_time,
            "control_time_per_step": self.control_time,
            "vehicle": veh.describe(),
            "controller": tr.describe(),
            **({"feasibility": tr.feasibility_result.describe()}
               if isinstance(tr, TransverseTracker) and tr.feasibility_result is not None
               else {}),
        }
        self._metrics[key] = out
        return out

    def to_csv(self, path) -> None:
        """Write ``trajectory.csv`` (docs/formats.md): one row per time (and robot)."""
        veh = self.vehicle
        k = self.alpha.shape[-1]
        header = ["t", *veh.config_names, *veh.control_names, "track_x", "track_y",
                  "track_theta", "ref_x", "ref_y", "ref_theta",
                  *(f"alpha_{i + 1}" for i in range(k)), "bound"]
        T = len(self.t)
        lead = (*self.q.shape[:-1], 1)

        def per_row(values):  # (T,) -> (T, [N,] 1): the same value for every robot
            return np.broadcast_to(values.reshape(T, *[1] * (self.q.ndim - 2), 1), lead)

        ref = np.broadcast_to(self.reference.pose.reshape(T, *[1] * (self.q.ndim - 2), 3),
                              (*self.q.shape[:-1], 3))
        table = np.concatenate([per_row(self.t), self.q, self.controls, self.tracked, ref,
                                self.alpha, per_row(self.bound())], axis=-1)
        if self.batch:
            robot = np.broadcast_to(np.arange(self.q.shape[1])[None, :, None], lead)
            table = np.concatenate([robot, table], axis=-1).swapaxes(0, 1).reshape(
                -1, table.shape[-1] + 1)
            header = ["robot", *header]
        with open(path, "w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(header)
            writer.writerows([f"{v:.17g}" for v in row] for row in table)

    def to_mcap(self, path) -> None:
        """Write ``run.mcap``, a recording Foxglove opens: the poses, controls, errors, tube
        and frames of every sample as ROS 2 messages (channels in docs/formats.md; see
        :func:`transverse.mcap_recording.write_mcap`)."""
        from .mcap_recording import write_mcap

        write_mcap(self, path)

    def plot(self, path=None, **kwargs):
        """Paths with vehicle outlines, errors against time, controls (see plotting)."""
        from .plotting import plot_result

        return plot_result(self, path, **kwargs)

    def animate(self, path, **kwargs):
        """Write an animated GIF of the run (see plotting)."""
        from .plotting import animate_result

        return animate_result(self, path, **kwargs)


#: relative excess over a limit that counts as a violation in ``limit_violations``: what
#: floating point leaves of a command the law put exactly on its limit
LIMIT_TOLERANCE = 1e-9


def control_rates(t: np.ndarray, w: np.ndarray) -> np.ndarray:
    """dw/dt by differences between samples, (T-1, [N,] m): the rate of change of held
    controls from one sample to the next (what an actuator's acceleration limit bounds)."""
    dt = np.diff(t).reshape(-1, *[1] * (w.ndim - 1))
    return np.diff(w, axis=0) / dt


def limit_checks(vehicle, t: np.ndarray, commanded: np.ndarray, q: np.ndarray
                 ) -> dict[str, tuple[np.ndarray, float]]:
    """Per limit the vehicle has: (the absolute quantity it bounds, per sample or per
    interval between samples, and the limit).

    Controls and their rates are the commanded ones (what a tracker asked for, before any
    saturation: a check of the tracker, not of the plant); the steering and hitch angles
    come from the configuration q. ``wheel_track`` is a dimension, not a limit.
    """
    lim = vehicle.limits
    names = vehicle.control_names
    w = np.asarray(commanded, dtype=float)
    rates = control_rates(t, w)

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


def _status(t, pos, bound, after, holds, checks, violations, vehicle):
    """("held" | "not held" | "failed", the reason or None) of a run's metrics."""
    from .vehicles.limits import LIMIT_UNITS

    broken = [name for name, count in violations.items() if count]
    if broken:
        name = broken[0]
        value, limit = checks[name]
        flat = value.reshape(len(value), -1)
        k = int(np.argmax(np.any(flat > limit * (1 + LIMIT_TOLERANCE), axis=1)))
        # a rate is measured over the interval that ends at sample k + 1
        when = t[k + 1] if len(value) < len(t) else t[k]
        unit = LIMIT_UNITS[name]
        more = f" (and {', '.join(broken[1:])})" if len(broken) > 1 else ""
        return "failed", (f"{name} {limit:g} {unit} exceeded at {violations[name]} "
                          f"sample(s), first at t = {when:.4g} s, peak {value.max():.4g} "
                          f"{unit}{more}")
    if holds:
        return "held", None
    over = (pos > bound[:, None]) & after[:, None]
    k = int(np.argmax(over.any(axis=1)))
    return "not held", (f"position error {pos[k].max():.4g} m above the bound "
                        f"{bound[k]:.4g} m at t = {t[k]:.4g} s, after the transient "
                        f"(t >= {t[after][0]:.4g} s)")


#: robot-steps a sampled-data run may record (about 1 GB of arrays for a unicycle)
MAX_SAMPLES = 2e7


def simulate(tracker: Tracker, reference, q0, duration: float | None = None,
             rate: float | None = None, *, t0: float | None = None, alpha0=None,
             progress: bool = False, rtol: float = 1e-8, atol: float = 1e-10,
             max_substep: float = 1e-3, midpoint: bool = False) -> Result:
    """Run the closed loop of ``tracker`` and its vehicle following ``reference``.

    Parameters
    ----------
    tracker : Tracker
    reference : Reference or str
        The reference motion, or a built-in reference's name.
    q0 : (dim,) or (N, dim) array
        Initial configuration(s) in the world frame.
    duration : float, optional
        Seconds; default the reference's duration if finite, else 20.
    rate : float, optional
        Control rate in Hz for the sampled-data loop; None for the continuous loop.
    t0 : float, optional
        Start time; default the reference's start.
    alpha0 : array, optional
        Initial angles; default :meth:`Tracker.initial_alpha`.
    progress : bool
        Show a progress bar (only once the run has taken more than a second).
    rtol, atol : float
        Tolerances of the continuous loop's solver.
    max_substep : float
        Largest RK4 step between samples of the sampled-data loop, seconds.
    midpoint : bool
        Sampled-data loop: compute each sample's controls for the middle of its hold
        (``Tracker.step(..., hold=1 / rate)``, the explicit midpoint rule) rather than for
        the sample's time. Second order in the period: a car's tracker keeps to its
        continuous loop at 100 Hz. Costs two evaluations of the law per sample.
    """
    reference = _check_arguments(tracker, reference, rtol=rtol, atol=atol,
                                 max_substep=max_substep)
    veh = tracker.vehicle
    q0 = as_batch(q0, veh.dim, "initial configuration q0")
    if q0.ndim > 2:
        raise ParameterError(f"q0 must be (dim,) or (N, dim), got shape {q0.shape}")
    if q0.size == 0:
        raise ShapeError(f"q0 holds no configuration (shape {q0.shape}): give (dim,) or "
                         f"(N, dim) with N >= 1")
    start = finite_number(reference.t0 if t0 is None else t0, "t0")
    if duration is None:
        duration = (20.0 if reference.duration is None
                    else reference.t0 + reference.duration - start)
    duration = positive(duration, "duration")
    if rate is not None:
        rate = positive(rate, "rate")
        if duration * rate < 1:
            raise ParameterError(f"rate {rate:g} Hz for {duration:g} s gives "
                                 f"{duration * rate:.3g} control steps: a run needs at least "
                                 f"one (duration * rate >= 1)")
        if duration * rate * max(1, q0.shape[0] if q0.ndim == 2 else 1) > MAX_SAMPLES:
            raise ParameterError(f"rate {rate:g} Hz for {duration:g} s is "
                                 f"{duration * rate:.3g} control steps per robot: more than "
                                 f"this run can hold ({MAX_SAMPLES:.0e} robot-steps)")
    elif tracker.sampled_only:
        raise ParameterError(f"the {tracker.name} tracker runs only in a sampled-data loop: "
                             f"give a control rate")
    if reference.duration is not None:
        end = reference.t0 + reference.duration
        if start + duration > end + 1e-9:
            raise ParameterError(f"duration {duration:g} s from t0 = {start:g} runs past the "
                                 f"reference's end at t = {end:g}")
    ref0 = reference.at(start)
    pose0, _ = reference_arrays(ref0)
    tracker.check_initial(q0, pose0)
    tracker.reset()
    tracker.start(start, q0, pose0)
    alpha0 = (tracker.initial_alpha(q0, pose0) if alpha0 is None
              else np.broadcast_to(as_batch(alpha0, tracker.n_angles, "alpha0"),
                                   (*q0.shape[:-1], tracker.n_angles)).copy())
    tic = time.perf_counter()
    # A run that blows up is detected and reported below; numpy's warnings would only
    # duplicate that as noise.
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        t, q, alpha, ref, controls, commanded, control_time = _run(
            tracker, reference, q0, alpha0, start, duration, rate, rtol, atol, max_substep,
            progress, midpoint)
    wall = time.perf_counter() - tic
    finite = np.all(np.isfinite(q.reshape(len(t), -1)), axis=1)
    if not finite.all():
        bad = int(np.argmin(finite))
        raise NonFiniteError(f"the closed loop blew up at t = {t[bad]:.4g} s; the vehicle "
                             f"probably left the chart's domain ({_advice(rate)})")
    outside = veh.domain_violation(q).reshape(len(t), -1).any(axis=1)
    if outside.any():
        bad = int(np.argmax(outside))
        first = q[bad].reshape(-1, veh.dim)[veh.domain_violation(q[bad]).reshape(-1)][0]
        where = ", ".join(f"{n} = {v:.3g}" for n, v in zip(veh.config_names, first,
                                                            strict=True))
        raise DomainError(f"the {veh.kind} left its model's domain at t = {t[bad]:.4g} s "
                          f"({where}); {_advice(rate)}")
    pose_t = ref.pose.reshape(len(t), *[1] * (q.ndim - 2), 3)
    outside = ~tracker.in_domain(q, pose_t).reshape(len(t), -1).all(axis=1)
    if outside.any():
        bad = int(np.argmax(outside))
        raise DomainError(f"the {veh.kind} left the {tracker.name} chart's domain at "
                          f"t = {t[bad]:.4g} s (a heading error of pi/2 or more); "
                          f"{_advice(rate)}, or use a global tracker")
    shape = (len(t), *[1] * (q.ndim - 2), 3)
    pos_err, head_err = tracker.errors(q, ref.pose.reshape(shape))
    return Result(t=t, q=q, controls=controls, reference=ref, alpha=alpha,
                  errors=TrackingErrors(pos_err, head_err),
                  tracked=veh.tracked_pose(q), tracker=tracker, rate=rate,
                  commanded=commanded, wall_time=wall, control_time=control_time,
                  message="continuous closed loop" if rate is None
                  else f"sampled-data loop at {rate:g} Hz")


def _check_arguments(tracker, reference, **tolerances):
    """:func:`simulate`'s tracker, reference (a name becomes the built-in) and positive
    tolerances, each refused by name before anything runs; returns the reference."""
    from .references import Reference

    if not isinstance(tracker, Tracker):
        raise ParameterError(f"tracker must be a Tracker (Tracker.for_vehicle(...)), got "
                             f"{tracker!r}")
    if isinstance(reference, str):
        reference = Reference.builtin(reference)
    if not isinstance(reference, Reference):
        raise ParameterError(f"reference must be a Reference or a built-in reference's "
                             f"name, got {reference!r}")
    for name, value in tolerances.items():
        positive(value, name)
    return reference


def _run(tracker, reference, q0, alpha0, start, duration, rate, rtol, atol, max_substep,
         progress, midpoint=False):
    veh = tracker.vehicle
    if rate is None:
        t, q, alpha = _continuous(tracker, reference, q0, alpha0, start, duration, rtol, atol,
                                  progress)
        ref = reference.at(t)
        pose, twist = reference_arrays(ref)
        shape = (len(t), *[1] * (q.ndim - 2))
        commanded, _ = tracker.evaluate(t.reshape(shape), q, alpha, pose.reshape(*shape, 3),
                                        twist.reshape(*shape, 3))
        controls = veh.saturate(commanded)
        control_time = None
    else:
        t, q, alpha, controls, commanded, control_time = _sampled(
            tracker, reference, q0, alpha0, start, duration, rate, max_substep, progress,
            midpoint)
        ref = reference.at(t)
    return t, q, alpha, ref, controls, commanded, control_time


def _advice(rate) -> str:
    if rate is None:
        return "try a larger precision, a smaller initial error or a lower gain"
    return (f"the controls are too fast for {rate:g} Hz: try a higher rate, the midpoint "
            f"hold, a lower gain, a larger precision or a smaller initial error")


def _continuous(tracker, reference, q0, alpha0, start, duration, rtol, atol, progress):
    veh = tracker.vehicle
    batch = q0.shape[:-1]
    d, k = veh.dim, tracker.n_angles
    y0 = np.concatenate([q0, alpha0], axis=-1).ravel()
    bar = tqdm(total=round(duration, 3), unit="s", delay=1.0, disable=not progress,
               leave=False, bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} s")

    def rhs(t, y):
        yb = y.reshape(*batch, d + k)
        q, alpha = yb[..., :d], yb[..., d:]
        pose, twist = reference_arrays(reference.at(t))
        w, alpha_dot = tracker.evaluate(t, q, alpha, pose, twist)
        if progress:
            bar.update(max(0.0, round(t - start, 3) - bar.n))
        return np.concatenate([veh.rhs(q, veh.saturate(w)),
                               np.broadcast_to(alpha_dot, (*batch, k))], axis=-1).ravel()

    t_eval = start + np.arange(0, int(np.floor(duration * OUTPUT_RATE + 1e-9)) + 1) / OUTPUT_RATE
    sol = solve_ivp(rhs, (start, start + duration), y0, t_eval=t_eval, rtol=rtol, atol=atol)
    bar.close()
    if sol.status != 0:
        raise NonFiniteError(f"the closed loop could not be integrated: {sol.message}")
    y = np.moveaxis(sol.y, -1, 0).reshape(len(sol.t), *batch, d + k)
    return sol.t, y[..., :d], y[..., d:]


def _sampled(tracker, reference, q0, alpha0, start, duration, rate, max_substep, progress,
             midpoint=False):
    veh = tracker.vehicle
    # never past the duration asked (nor the reference's end): whole periods only
    steps = int(np.floor(duration * rate + 1e-9))
    dt = 1.0 / rate
    t = start + np.arange(steps + 1) * dt
    pose, twist = reference_arrays(reference.at(t))
    substeps = max(1, ceil(dt / max_substep - 1e-9))
    h = dt / substeps
    hold = dt if midpoint else None
    Q = np.empty((steps + 1, *q0.shape))
    A = np.empty((steps + 1, *alpha0.shape))
    W = np.empty((steps + 1, *q0.shape[:-1], veh.n_controls))
    Wc = np.empty_like(W)
    q = q0.copy()
    tracker.reset(alpha0)  # the first sample starts the run (the tube) from q0
    chunk = max(1, steps // 100)
    clock = time.perf_counter
    spent = 0.0
    with tqdm(total=steps, unit="step", delay=1.0, disable=not progress, leave=False) as bar:
        for i in range(steps + 1):
            tic = clock()
            commanded = tracker.sample(float(t[i]), q, pose[i], twist[i], hold)
            spent += clock() - tic
            w = veh.saturate(commanded)
            Q[i], A[i], W[i], Wc[i] = q, tracker.alpha, w, commanded
            if i == steps:
                break
            q = veh.advance(q, w, h, substeps)
            if progress and i % chunk == 0:
                bar.update(chunk)
    return t, Q, A, W, Wc, spent / (steps + 1)
