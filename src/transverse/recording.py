"""What a run keeps: the sampled loop's chunks, each checked (the first sample outside the
vehicle's or the tracker's domain stops the run), judged online
(:class:`~transverse.judge.RunFigures`) and kept whole, every k-th, or streamed to a CSV
file as ``trajectory.csv``'s rows (docs/formats.md); and those rows.
"""

from __future__ import annotations

import csv
import os
from pathlib import Path

import numpy as np

from .errors import DomainError, NonFiniteError, ParameterError, TransverseError
from .judge import RunFigures

__all__ = ["Recorder", "advice", "end_line", "first_failure", "record_option",
           "state_columns", "state_names", "trajectory_header", "trajectory_rows"]


def trajectory_header(tracker, batch: bool = False) -> list[str]:
    """The columns of ``trajectory.csv`` (docs/formats.md) for ``tracker``'s runs."""
    veh = tracker.vehicle
    header = ["t", *veh.config_names, *veh.control_names, "track_x", "track_y",
              "track_theta", "ref_x", "ref_y", "ref_theta",
              *state_names(tracker), "bound"]
    return ["robot", *header] if batch else header


def state_names(tracker) -> list[str]:
    """The controller state's columns: the angles, and an adaptive tube's radius."""
    return [*(f"alpha_{i + 1}" for i in range(tracker.n_angles)),
            *(["tube"] if tracker.adaptive else [])]


def state_columns(tracker, alpha: np.ndarray) -> np.ndarray:
    """The controller's states (..., n_states) as trajectory.csv's columns: an adaptive
    tube's log size as its radius in metres."""
    if not tracker.adaptive:
        return alpha
    return np.concatenate([alpha[..., :tracker.n_angles],
                           tracker.tube_radius(alpha)[..., None]], axis=-1)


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


def record_option(record, rate, robots) -> tuple[int, Path | None]:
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


class Recorder:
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
        n = first_failure(self, tr, t, q, pose)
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
                                            state_columns(tr, alpha), bound))

    def arrays(self, start: float) -> tuple[np.ndarray, ...]:
        """(t, q, alpha, controls, commanded) of the samples kept."""
        self.close()
        parts = [self.last] if self.stream is not None and self.last else self.parts
        if not parts:
            raise NonFiniteError(f"the closed loop blew up at its first sample, t = "
                                 f"{start:.4g} s")
        if self.figures is None and self.total is not None:
            parts = [tuple(a[:self.n] for a in parts[0])]
        return tuple(a[0] if len(parts) == 1 else np.concatenate(a)
                     for a in zip(*parts, strict=True))


def first_failure(sink, tracker, t, q, pose) -> int:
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
        sink.error = NonFiniteError(f"{fact} ({advice(rate)})")
    else:
        if kind == "model":
            first = q[bad].reshape(-1, veh.dim)[veh.domain_violation(q[bad]).reshape(-1)][0]
            where = ", ".join(f"{name} = {v:.3g}" for name, v in zip(veh.config_names, first,
                                                                     strict=True))
            fact = f"the {veh.kind} left its model's domain at t = {t[bad]:.4g} s ({where})"
            hint = advice(rate)
        else:
            fact = (f"the {veh.kind} left the {tracker.name} chart's domain at t = "
                    f"{t[bad]:.4g} s (a heading error of pi/2 or more)")
            hint = f"{advice(rate)}, or use a global tracker"
        sink.error = DomainError(f"{fact}; {hint}")
    # what happened, without the advice: a command line names its own flags instead
    sink.error.fact = fact
    return bad if kind == "finite" else bad + 1


def advice(rate) -> str:
    """What to change, in words (the command line names its own flags, cli.py)."""
    if rate is None:
        return "try a larger precision, a smaller initial error or a lower gain"
    return (f"the controls are too fast for {rate:g} Hz: try a higher rate, the midpoint "
            f"hold, a lower gain, a larger precision or a smaller initial error")


def end_line(bar, sink) -> None:
    """After a failure, end the line a progress bar was shown on (tqdm clears it but
    leaves the cursor there), so that the error that follows is on a line of its own."""
    if sink.error is not None and not bar.disable and bar.last_print_t >= bar.start_t + \
            bar.delay:
        bar.fp.write("\n")
        bar.fp.flush()
