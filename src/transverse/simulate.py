"""Closed-loop runs of a tracker and its vehicle in the world frame, and their Result.

The vehicle is integrated with its own kinematics q' = B(q) w; the chart or group the
tracker uses lives inside the controller only. Two loops:

* continuous (``rate=None``): the closed loop (q, alpha)' is integrated by ``solve_ivp``;
* sampled-data (``rate`` in Hz): at each sample the tracker computes the controls and the
  angle rate, both held until the next sample (:meth:`Tracker.sample`, the rule of
  :meth:`Tracker.step`; with ``midpoint=True`` those of the hold's midpoint); the plant is
  integrated between samples by RK4 with held controls.

A batch of initial configurations (N, dim) runs as arrays, all robots together. The
sampled loop runs in chunks of samples, each checked as it comes (a run that leaves its
domain stops there, and the error carries the run up to that point) and judged online
(:class:`~transverse.judge.RunFigures`), so a long run may keep only every k-th sample, or
stream every sample to a CSV file, in memory independent of its length (``record``).
"""

from __future__ import annotations

import csv
import math
import os
import shutil
import time
from dataclasses import dataclass, field
from math import ceil
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp
from tqdm import tqdm

from ._validate import as_batch, check_steps, positive
from ._validate import finite as finite_number
from .errors import NonFiniteError, ParameterError, ShapeError
from .judge import (
    LIMIT_TOLERANCE,
    RunFigures,
    control_rates,
    limit_checks,
    predicted_transient,
)
from .recording import (
    Recorder,
    end_line,
    record_option,
    state_columns,
    trajectory_header,
    trajectory_rows,
)
from .trackers import Tracker, TransverseTracker, reference_arrays

__all__ = ["LIMIT_TOLERANCE", "Result", "TrackingErrors", "control_rates", "limit_checks",
           "simulate"]

OUTPUT_RATE = 1000.0  # Hz, rows of a continuous run's output (chords for the constraint check)

#: samples per chunk of the sampled loop: each is checked, judged and recorded at once
CHUNK = 2048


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
        [t_k, t_{k+1}). A run recorded every k-th sample (``record``) has those samples.
    q : (T, [N,] dim) array
        The vehicle's configuration in the world frame.
    controls : (T, [N,] m) array
        The controls the vehicle received (after its actuator limits).
    reference : ReferenceState
        The reference at ``t``.
    alpha : (T, [N,] n_states) array
        The controller's states: its torus angles, and last an adaptive tube's log size
        (:attr:`Tracker.n_states`).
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
    transient : float or None
        The transient (s) given to :func:`simulate`: the run is judged after it, else
        after ``predicted_transient``.
    predicted_transient : float or None
        The transient predicted from the tracker's gain and tube and the initial error
        (:func:`~transverse.judge.predicted_transient`); None for a classical tracker.
    failure : str or None
        Why the run stopped before its end (it left a domain or blew up), None if it ran
        to the end; the arrays then end at the failure, at ``failure_time``.
    failure_time : float or None
    record : int
        Every ``record``-th sample was kept (1: all).
    streamed_to : Path or None
        The CSV every sample was streamed to (``record=PATH``); the arrays then hold only
        the last sample.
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
    transient: float | None = None
    predicted_transient: float | None = None
    failure: str | None = None
    failure_time: float | None = None
    record: int = 1
    streamed_to: Path | None = None
    start_time: float | None = None
    _figures: RunFigures | None = field(default=None, repr=False)
    _metrics: dict = field(default_factory=dict, repr=False)

    @property
    def vehicle(self):
        return self.tracker.vehicle

    @property
    def batch(self) -> bool:
        """Whether several robots ran together (q has shape (T, N, dim))."""
        return self.q.ndim == 3

    @property
    def t0(self) -> float:
        """The run's start time."""
        return float(self.t[0] if self.start_time is None else self.start_time)

    def bound(self) -> np.ndarray:
        """The position-error bound in force at each time, (T,) m: :meth:`Tracker.bound`
        (the precision, or wider where the tube grows), what ``holds`` is judged against."""
        return np.broadcast_to(np.asarray(self.tracker.bound(self.t), dtype=float),
                               self.t.shape)

    def window_start(self, transient: float | None = None) -> tuple[float, str]:
        """(The time judging starts, how it was chosen): t0 + ``transient`` ("given"),
        else t0 + :attr:`transient` (the run's own: "given" to :func:`simulate` or
        "predicted"), else the second half of the run ("half the run": a classical
        tracker without a prediction)."""
        t0 = self.t0
        if transient is not None:
            return t0 + float(transient), "given"
        if self.transient is not None:
            return t0 + self.transient, "given"
        if self.predicted_transient is not None:
            return t0 + self.predicted_transient, "predicted"
        if self._figures is not None:  # judged as it ran: half the duration asked
            return self._figures.start, "half the run"
        return t0 + (float(self.t[-1]) - t0) / 2, "half the run"

    def metrics(self, transient: float | None = None) -> dict:
        """Summary figures, JSON-ready (the content of ``metrics.json``).

        Parameters
        ----------
        transient : float, optional
            Seconds after the start from which the run is judged. Default the run's own
            window, fixed before it ran (:meth:`window_start`): the transient given to
            :func:`simulate`, else the one predicted from the tracker's gain and tube
            (:func:`~transverse.judge.predicted_transient`), else the second half.

        Notes
        -----
        ``holds`` says whether the position error stayed within the bound in force at each
        time (:meth:`Tracker.bound`) from the transient to the end; False if the run ended
        before the transient (nothing was judged: the after-transient figures are None).
        ``settling_time`` (the first time after which the error stays within the bound,
        None if it never does) is reported, not judged by.

        ``status`` is ``"held"``, ``"not held"`` (the error left the bound after the
        transient, or the run ended before it) or ``"failed"`` (the run stopped at a
        failure, :attr:`failure`; or a command beyond the vehicle's limits: the tracker
        broke its design; a classical law clipped by the plant's saturation does), with
        ``status_reason`` saying which and when (None when held). ``limit_violations``
        counts, per limit, the samples whose commanded control, commanded rate of change
        (by differences between samples) or configuration angle exceeds it by more than
        :data:`LIMIT_TOLERANCE` relative; it is a check, zero for this library's trackers.

        A run recorded every k-th sample or streamed (``record``) was judged online over
        every sample, for its own window only: another ``transient`` is refused.
        """
        key = transient
        if key in self._metrics:
            return self._metrics[key]
        tr, veh = self.tracker, self.vehicle
        start, source = self.window_start(transient)
        if self._figures is not None:
            if not math.isclose(start, self._figures.start, rel_tol=0, abs_tol=1e-9):
                raise ParameterError(f"this run kept every {self.record}-th sample and was "
                                     f"judged as it ran, from t = {self._figures.start:.4g} "
                                     f"s; give the transient to simulate() to judge it "
                                     f"from another time")
            figures = self._figures
        else:
            if source == "given" and start > self.t[-1] and self.failure is None:
                raise ParameterError(f"transient {start - self.t0:g} s is longer than the "
                                     f"run ({self.t[-1] - self.t0:g} s)")
            figures = RunFigures(veh, start)
            figures.add(self.t, self.q, self.controls, self.commanded,
                        self.errors.position, self.errors.heading, self.bound())
        judged = figures.figures(self.failure)
        out = {
            "precision": tr.precision,
            "eps": tr.describe().get("eps"),
            **{k: judged.pop(k) for k in ("status", "status_reason", "holds",
                                          "settling_time", "transient_time")},
            "transient_source": source,
            "predicted_transient": self.predicted_transient,
            **judged,
            "failure_time": self.failure_time,
            "limits": veh.limits.as_dict(),
            "rate": self.rate,
            "record_every": self.record,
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
        """Write ``trajectory.csv`` (docs/formats.md): one row per time (and robot); a
        streamed run's file is copied."""
        if self.streamed_to is not None:
            if not (Path(path).exists() and Path(path).samefile(self.streamed_to)):
                shutil.copyfile(self.streamed_to, path)
            return
        with open(path, "w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(trajectory_header(self.tracker, self.batch))
            writer.writerows(trajectory_rows(self.t, self.q, self.controls, self.tracked,
                                             self.reference.pose,
                                             state_columns(self.tracker, self.alpha),
                                             self.bound()))

    def _arrays(self, what: str) -> None:
        if self.streamed_to is not None:
            raise ParameterError(f"this run was streamed to {self.streamed_to} and keeps no "
                                 f"arrays to {what}: read the CSV, or record every k-th "
                                 f"sample instead (record=k)")

    def to_mcap(self, path) -> None:
        """Write ``run.mcap``, a recording Foxglove opens: the poses, controls, errors, tube
        and frames of every sample as ROS 2 messages (channels in docs/formats.md; see
        :func:`transverse.mcap_recording.write_mcap`)."""
        from .mcap_recording import write_mcap

        write_mcap(self, path)

    def plot(self, path=None, **kwargs):
        """Paths with vehicle outlines, errors against time, controls (see plotting)."""
        from .plotting import plot_result

        self._arrays("plot")
        return plot_result(self, path, **kwargs)

    def animate(self, path, **kwargs):
        """Write an animated GIF of the run (see plotting)."""
        from .plotting import animate_result

        self._arrays("animate")
        return animate_result(self, path, **kwargs)


#: samples a run may keep in memory, over its robots (about 1 GB of arrays for a unicycle)
MAX_SAMPLES = 2e7


def simulate(tracker: Tracker, reference, q0, duration: float | None = None,
             rate: float | None = None, *, t0: float | None = None, alpha0=None,
             progress: bool = False, rtol: float = 1e-8, atol: float = 1e-10,
             max_substep: float = 1e-3, midpoint: bool = False,
             transient: float | None = None,
             record: int | str | os.PathLike | None = None) -> Result:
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
    transient : float, optional
        Seconds after t0 from which the run is judged (``Result.metrics``); default the
        transient predicted before the run from the tracker's gain and tube and the
        initial error (:func:`~transverse.judge.predicted_transient`).
    record : int or path, optional
        Sampled-data loop: None (default) keeps every sample; an int k keeps every k-th
        (t0, t0 + k / rate, ...; and the failure's sample, if any); a path (``.csv``)
        streams every sample to that file as ``trajectory.csv`` rows as the run goes (one
        robot) and keeps only the last. Either way the figures of ``Result.metrics`` are
        accumulated over every sample as the run goes, for its window (``transient``).

    Raises
    ------
    DomainError, NonFiniteError
        If the vehicle leaves its model's or the tracker's domain, or the loop blows up.
        The error's ``result`` attribute is the run up to the failure (its ``failure``
        set, its metrics' status ``"failed"``), for the evidence.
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
    robots = q0.shape[0] if q0.ndim == 2 else 1
    start = finite_number(reference.t0 if t0 is None else t0, "t0")
    if duration is None:
        duration = (20.0 if reference.duration is None
                    else reference.t0 + reference.duration - start)
    duration = positive(duration, "duration")
    every, stream = record_option(record, rate, robots)
    if transient is not None:
        transient = float(transient)
        if not 0 <= transient < duration:
            raise ParameterError(f"transient must be in [0, duration = {duration:g}) s, got "
                                 f"{transient!r}")
    if rate is not None:
        rate = positive(rate, "rate")
        check_steps(duration, rate, f"rate {rate:g} Hz for {duration:g} s")
        kept = duration * rate / every * robots
        if stream is None and kept > MAX_SAMPLES:
            raise ParameterError(f"rate {rate:g} Hz for {duration:g} s keeps "
                                 f"{duration * rate / every:.3g} samples per robot: more "
                                 f"than this run can hold ({MAX_SAMPLES:.0e} robot-samples);"
                                 f" keep every k-th (record=k) or stream them (record=PATH)")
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
    predicted = predicted_transient(tracker, tracker.errors(q0, pose0)[0],
                                    float(np.hypot(*np.asarray(ref0.velocity)[:2])))
    window = transient if transient is not None else predicted
    alpha0 = (tracker.initial_alpha(q0, pose0) if alpha0 is None
              else np.broadcast_to(as_batch(alpha0, tracker.n_states, "alpha0"),
                                   (*q0.shape[:-1], tracker.n_states)).copy())
    # the judged window's start: as given or predicted, else the second half of the run
    figures = RunFigures(veh, start + (duration / 2 if window is None else window))
    sink = Recorder(tracker, every, stream, figures if every > 1 or stream else None, rate)
    tic = time.perf_counter()
    # A run that blows up is detected and reported below; numpy's warnings would only
    # duplicate that as noise.
    try:
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            if rate is None:
                control_time = None
                _continuous(tracker, reference, q0, alpha0, start, duration, rtol, atol,
                            progress, sink)
            else:
                control_time = _sampled(tracker, reference, q0, alpha0, start, duration,
                                        rate, max_substep, progress, midpoint, sink)
    finally:
        sink.close()
    wall = time.perf_counter() - tic
    t, q, alpha, controls, commanded = sink.arrays(start)
    ref = reference.at(t)
    shape = (len(t), *[1] * (q.ndim - 2), 3)
    pos_err, head_err = tracker.errors(q, ref.pose.reshape(shape))
    result = Result(t=t, q=q, controls=controls, reference=ref, alpha=alpha,
                    errors=TrackingErrors(pos_err, head_err), tracked=veh.tracked_pose(q),
                    tracker=tracker, rate=rate, commanded=commanded, wall_time=wall,
                    control_time=control_time,
                    message="continuous closed loop" if rate is None
                    else f"sampled-data loop at {rate:g} Hz", transient=transient,
                    predicted_transient=predicted,
                    failure=None if sink.error is None else sink.error.fact,
                    failure_time=sink.failure_time, record=every, streamed_to=stream,
                    start_time=start, _figures=sink.figures)
    if sink.error is not None:
        error = sink.error
        error.result = result
        raise error
    return result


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


def _continuous(tracker, reference, q0, alpha0, start, duration, rtol, atol, progress,
                sink) -> None:
    veh = tracker.vehicle
    batch = q0.shape[:-1]
    d, k = veh.dim, tracker.n_states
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
    t, q, alpha = sol.t, y[..., :d], y[..., d:]
    pose, twist = reference_arrays(reference.at(t))
    shape = (len(t), *[1] * (q.ndim - 2))
    commanded, _ = tracker.evaluate(t.reshape(shape), q, alpha, pose.reshape(*shape, 3),
                                    twist.reshape(*shape, 3))
    sink.take(t, q, alpha, veh.saturate(commanded), commanded, pose)
    end_line(bar, sink)


def _sampled(tracker, reference, q0, alpha0, start, duration, rate, max_substep, progress,
             midpoint, sink) -> float:
    """The sampled-data loop, in chunks of :data:`CHUNK` samples handed to ``sink``;
    returns the tracker's mean seconds per step."""
    veh = tracker.vehicle
    # never past the duration asked (nor the reference's end): whole periods only
    steps = int(np.floor(duration * rate + 1e-9))
    dt = 1.0 / rate
    substeps = max(1, ceil(dt / max_substep - 1e-9))
    h = dt / substeps
    hold = dt if midpoint else None
    size = min(CHUNK, steps + 1)
    if sink.figures is None:
        sink.total = steps + 1
    Q = np.empty((size, *q0.shape))
    A = np.empty((size, *alpha0.shape))
    W = np.empty((size, *q0.shape[:-1], veh.n_controls))
    Wc = np.empty_like(W)
    q = q0.copy()
    tracker.reset(alpha0)  # the first sample starts the run (the tube) from q0
    clock = time.perf_counter
    spent = 0.0
    done = 0
    with tqdm(total=steps, unit="step", delay=1.0, disable=not progress, leave=False) as bar:
        for first in range(0, steps + 1, size):
            n = min(size, steps + 1 - first)
            # the times as one arange over the run would give them
            t = start + np.arange(first, first + n) * dt
            pose, twist = reference_arrays(reference.at(t))
            for j in range(n):
                tic = clock()
                commanded = tracker.sample(float(t[j]), q, pose[j], twist[j], hold)
                spent += clock() - tic
                w = veh.saturate(commanded)
                Q[j], A[j], W[j], Wc[j] = q, tracker.alpha, w, commanded
                if first + j < steps:
                    q = veh.advance(q, w, h, substeps)
            done += n
            bar.update(n - (1 if first == 0 else 0))
            if not sink.take(t, Q[:n], A[:n], W[:n], Wc[:n], pose):
                break
    end_line(bar, sink)
    return spent / max(done, 1)
