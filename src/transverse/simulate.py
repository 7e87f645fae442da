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

from ._validate import as_batch, positive
from .errors import DomainError, NonFiniteError, ParameterError, TransverseError
from .judge import (
    LIMIT_TOLERANCE,
    RunFigures,
    control_rates,
    limit_checks,
    predicted_transient,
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
                                             self.reference.pose, self.alpha, self.bound()))

    def _arrays(self, what: str) -> None:
        if self.streamed_to is not None:
            raise ParameterError(f"this run was streamed to {self.streamed_to} and keeps no "
                                 f"arrays to {what}: read the CSV, or record every k-th "
                                 f"sample instead (record=k)")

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


def trajectory_header(tracker: Tracker, batch: bool = False) -> list[str]:
    """The columns of ``trajectory.csv`` (docs/formats.md) for ``tracker``'s runs."""
    veh = tracker.vehicle
    header = ["t", *veh.config_names, *veh.control_names, "track_x", "track_y",
              "track_theta", "ref_x", "ref_y", "ref_theta",
              *(f"alpha_{i + 1}" for i in range(tracker.n_angles)), "bound"]
    return ["robot", *header] if batch else header


def trajectory_rows(t, q, controls, tracked, ref_pose, alpha, bound):
    """The rows of ``trajectory.csv`` as lists of text (17 significant digits): per robot
    (a batch's robot first), then per time."""
    T = len(t)
    lead = (*q.shape[:-1], 1)

    def per_row(values):  # (T,) -> (T, [N,] 1): the same value for every robot
        return np.broadcast_to(np.asarray(values).reshape(T, *[1] * (q.ndim - 2), 1), lead)

    ref = np.broadcast_to(np.asarray(ref_pose).reshape(T, *[1] * (q.ndim - 2), 3),
                          (*q.shape[:-1], 3))
    table = np.concatenate([per_row(t), q, controls, tracked, ref, alpha, per_row(bound)],
                           axis=-1)
    if q.ndim == 3:
        robot = np.broadcast_to(np.arange(q.shape[1])[None, :, None], lead)
        table = np.concatenate([robot, table], axis=-1).swapaxes(0, 1).reshape(
            -1, table.shape[-1] + 1)
    return ([f"{v:.17g}" for v in row] for row in table.tolist())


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
    from .references import Reference

    if isinstance(reference, str):
        reference = Reference.builtin(reference)
    veh = tracker.vehicle
    q0 = as_batch(q0, veh.dim, "initial configuration q0")
    if q0.ndim > 2:
        raise ParameterError(f"q0 must be (dim,) or (N, dim), got shape {q0.shape}")
    robots = q0.shape[0] if q0.ndim == 2 else 1
    start = float(reference.t0 if t0 is None else t0)
    if duration is None:
        duration = (20.0 if reference.duration is None
                    else reference.t0 + reference.duration - start)
    duration = positive(duration, "duration")
    every, stream = _record(record, rate, robots)
    if transient is not None:
        transient = float(transient)
        if not 0 <= transient < duration:
            raise ParameterError(f"transient must be in [0, duration = {duration:g}) s, got "
                                 f"{transient!r}")
    if rate is not None:
        rate = positive(rate, "rate")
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
    predicted = predicted_transient(tracker, tracker.errors(q0, pose0)[0])
    window = transient if transient is not None else predicted
    alpha0 = (tracker.initial_alpha(q0, pose0) if alpha0 is None
              else np.broadcast_to(as_batch(alpha0, tracker.n_angles, "alpha0"),
                                   (*q0.shape[:-1], tracker.n_angles)).copy())
    # the judged window's start: as given or predicted, else the second half of the run
    figures = RunFigures(veh, start + (duration / 2 if window is None else window))
    sink = _Sink(tracker, every, stream, figures if every > 1 or stream else None, rate)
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
    result = sink.result(reference, rate, wall, control_time, start,
                         message="continuous closed loop" if rate is None
                         else f"sampled-data loop at {rate:g} Hz")
    result.transient, result.predicted_transient = transient, predicted
    if sink.error is not None:
        error = sink.error
        error.result = result
        raise error
    return result


def _record(record, rate, robots) -> tuple[int, Path | None]:
    """``record`` as (keep every k-th sample, the CSV to stream to or None)."""
    if record is None:
        return 1, None
    if rate is None:
        raise ParameterError("record applies to the sampled-data loop (give a rate): the "
                             "continuous loop keeps its output rows")
    if isinstance(record, str | os.PathLike):
        path = Path(record)
        if path.suffix.lower() != ".csv":
            raise ParameterError(f"record={str(record)!r}: a streamed record is a .csv file "
                                 f"(trajectory.csv's rows)")
        if robots > 1:
            raise ParameterError("record=PATH streams one robot's run; for a batch keep "
                                 "every k-th sample (record=k)")
        return 1, path
    if isinstance(record, bool) or not isinstance(record, int | np.integer) or record < 1:
        raise ParameterError(f"record must be a whole number of samples >= 1 or a .csv "
                             f"path, got {record!r}")
    return int(record), None


class _Sink:
    """Takes the loop's chunks of samples: checks each sample's domain (the first
    failure stops the run there), judges them online, and keeps every k-th sample, or
    all, or streams them to a CSV file."""

    def __init__(self, tracker, every: int, stream: Path | None,
                 figures: RunFigures | None, rate: float | None) -> None:
        self.tracker = tracker
        self.every = every
        self.figures = figures
        self.rate = rate
        self.parts: list[tuple] = []
        self.total: int | None = None  # keeping every sample: the run's, preallocated
        self.n = 0  # samples taken
        self.error: TransverseError | None = None
        self.failure_time = None
        self.stream = stream
        self._file = None
        self.last = None

    def take(self, t, q, alpha, controls, commanded, pose) -> bool:
        """Take a chunk (arrays of consecutive samples, which the loop may reuse); False
        once the run failed (the chunk is kept up to and including the failing sample)."""
        tr = self.tracker
        n = _first_failure(self, tr, t, q, pose)
        chunk = tuple(a[:n] for a in (t, q, alpha, controls, commanded))
        pose = pose[:n]
        if n and self.figures is None:
            if self.total is None:  # one chunk: the arrays themselves
                self.parts.append(tuple(a.copy() for a in chunk))
            else:
                if not self.parts:
                    self.parts.append(tuple(np.empty((self.total, *a.shape[1:]))
                                            for a in chunk))
                for whole, a in zip(self.parts[0], chunk, strict=True):
                    whole[self.n:self.n + n] = a
        elif n:
            t, q, alpha, controls, commanded = chunk
            shape = (n, *[1] * (q.ndim - 2), 3)
            pos, head = tr.errors(q, pose.reshape(shape))
            bound = np.broadcast_to(np.asarray(tr.bound(t), dtype=float), t.shape)
            self.figures.add(t, q, controls, commanded, pos, head, bound)
            if self.stream is not None:
                self._write(t, q, controls, pose, alpha, bound)
                self.last = tuple(a[-1:].copy() for a in chunk)
            else:
                pick = (self.n + np.arange(n)) % self.every == 0
                if self.error is not None:
                    pick[-1] = True  # the failure's sample: the evidence
                self.parts.append(tuple(a[pick].copy() for a in chunk))
        self.n += n
        return self.error is None

    def close(self) -> None:
        """Close the stream's file, if any."""
        if self._file is not None:
            self._file.close()
            self._file = None

    def _write(self, t, q, controls, pose, alpha, bound) -> None:
        tr = self.tracker
        if self._file is None:
            self.stream.parent.mkdir(parents=True, exist_ok=True)
            self._file = open(self.stream, "w", newline="")
            self._csv = csv.writer(self._file)
            self._csv.writerow(trajectory_header(tr))
        self._csv.writerows(trajectory_rows(t, q, controls, tr.vehicle.tracked_pose(q), pose,
                                            alpha, bound))

    def result(self, reference, rate, wall, control_time, start, message) -> Result:
        tr = self.tracker
        self.close()
        parts = [self.last] if self.stream is not None and self.last else self.parts
        if not parts:
            raise NonFiniteError(f"the closed loop blew up at its first sample, t = "
                                 f"{start:.4g} s")
        if self.figures is None and self.total is not None:
            parts = [tuple(a[:self.n] for a in parts[0])]
        t, q, alpha, controls, commanded = (
            a[0] if len(parts) == 1 else np.concatenate(a) for a in zip(*parts, strict=True))
        ref = reference.at(t)
        shape = (len(t), *[1] * (q.ndim - 2), 3)
        pos_err, head_err = tr.errors(q, ref.pose.reshape(shape))
        return Result(t=t, q=q, controls=controls, reference=ref, alpha=alpha,
                      errors=TrackingErrors(pos_err, head_err),
                      tracked=tr.vehicle.tracked_pose(q), tracker=tr, rate=rate,
                      commanded=commanded, wall_time=wall, control_time=control_time,
                      message=message, failure=None if self.error is None
                      else self.error.fact, failure_time=self.failure_time,
                      record=self.every, streamed_to=self.stream, start_time=start,
                      _figures=self.figures)


def _first_failure(sink, tracker, t, q, pose) -> int:
    """How many samples of the chunk to keep: all, or up to the first that is outside the
    vehicle's or the tracker's domain (kept, as the evidence), or before the first that is
    not finite; sets ``sink.error`` for a failure."""
    veh = tracker.vehicle
    n = len(t)
    rate = sink.rate
    finite = np.all(np.isfinite(q.reshape(n, -1)), axis=1)
    bad_finite = n if finite.all() else int(np.argmin(finite))
    check = slice(0, bad_finite)
    qs = q[check]
    outside_model = veh.domain_violation(qs).reshape(len(qs), -1).any(axis=1)
    pose_t = pose[check].reshape(len(qs), *[1] * (q.ndim - 2), 3)
    outside_chart = ~tracker.in_domain(qs, pose_t).reshape(len(qs), -1).all(axis=1)
    candidates = [(bad_finite, "finite")]
    if outside_model.any():
        candidates.append((int(np.argmax(outside_model)), "model"))
    if outside_chart.any():
        candidates.append((int(np.argmax(outside_chart)), "chart"))
    bad, kind = min(candidates)
    if bad == n:
        return n
    sink.failure_time = float(t[bad])
    if kind == "finite":
        fact = (f"the closed loop blew up at t = {t[bad]:.4g} s; the vehicle probably left "
                f"the chart's domain")
        sink.error = NonFiniteError(f"{fact} ({_advice(rate)})")
    else:
        if kind == "model":
            first = q[bad].reshape(-1, veh.dim)[veh.domain_violation(q[bad]).reshape(-1)][0]
            where = ", ".join(f"{name} = {v:.3g}" for name, v in zip(veh.config_names, first,
                                                                     strict=True))
            fact = f"the {veh.kind} left its model's domain at t = {t[bad]:.4g} s ({where})"
            advice = _advice(rate)
        else:
            fact = (f"the {veh.kind} left the {tracker.name} chart's domain at t = "
                    f"{t[bad]:.4g} s (a heading error of pi/2 or more)")
            advice = f"{_advice(rate)}, or use a global tracker"
        sink.error = DomainError(f"{fact}; {advice}")
    # what happened, without the advice: a command line names its own flags instead
    sink.error.fact = fact
    return bad if kind == "finite" else bad + 1


def _advice(rate) -> str:
    """What to change, in words (the command line names its own flags, cli.py)."""
    if rate is None:
        return "try a larger precision, a smaller initial error or a lower gain"
    return (f"the controls are too fast for {rate:g} Hz: try a higher rate, the midpoint "
            f"hold, a lower gain, a larger precision or a smaller initial error")


def _continuous(tracker, reference, q0, alpha0, start, duration, rtol, atol, progress,
                sink) -> None:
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
    t, q, alpha = sol.t, y[..., :d], y[..., d:]
    pose, twist = reference_arrays(reference.at(t))
    shape = (len(t), *[1] * (q.ndim - 2))
    commanded, _ = tracker.evaluate(t.reshape(shape), q, alpha, pose.reshape(*shape, 3),
                                    twist.reshape(*shape, 3))
    sink.take(t, q, alpha, veh.saturate(commanded), commanded, pose)
    _end_line(bar, sink)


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
    _end_line(bar, sink)
    return spent / max(done, 1)


def _end_line(bar, sink) -> None:
    """After a failure, end the line a progress bar was shown on (tqdm clears it but
    leaves the cursor there), so that the error that follows is on a line of its own."""
    if sink.error is not None and not bar.disable and bar.last_print_t >= bar.start_t + \
            bar.delay:
        bar.fp.write("\n")
        bar.fp.flush()
