"""Which precision a vehicle can hold within its limits on a reference, per time, before
running (docs/mathematics.md section 19).

On the tube (z = 0) a transverse law's output is its feedforward alone, u_ff(alpha, xi_r),
and the angles move by their share of it: alpha' = alpha_dot_ff(alpha, xi_r(t)). Which
angles the robot visits depends on the reference: on an admissible one (a line) the angles
come to rest where the tube's point rides along, on a sideways one they cycle. So the
angles' own motion on the tube is integrated, at the tracker's control rate, from starts
spread over the torus, for a ladder of tube sizes; a tube can carry the reference at time t
if along every such motion u_ff keeps ``margin`` times each limit of the controls and of
the angle rate (max_angle_step x rate), and its rate of change ``margin`` times each
acceleration limit: the rest is the feedback's room. The smallest such tube's radius,
divided by the tracker's tube fraction, is the precision it can hold at t.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from ..functions.torus import torus_grid
from .sampling import reference_arrays

__all__ = ["Feasibility", "feasibility"]

#: share of each limit the reference's motion may take on the tube; the feedback has the rest
MARGIN = 0.8
#: candidate tube radii: from this fraction of a metre ...
SMALLEST_RADIUS = 0.02
#: ... to this many metres, a factor RADIUS_STEP apart
LARGEST_RADIUS = 20.0
RADIUS_STEP = 1.25
#: the smallest precision ``auto`` picks, m: a tube smaller than this leaves the feedback too
#: little of the limits to converge onto it from a start off the reference (measured: the
#: car on stop-and-go with the 0.04 m feasibility allows never settles; at 0.2 m it does at
#: 50 and 100 Hz), though the vehicle could hold it once there
AUTO_FLOOR = 0.2
#: seconds at the start the requirement does not judge (see Feasibility.transient)
TRANSIENT = 3.0


@dataclass(frozen=True)
class Feasibility:
    """The precision a tracker can hold within its vehicle's limits on a reference.

    Attributes
    ----------
    t : (T,) array
        Sample times of the reference (the tracker's control rate, at most STEP_RATE).
    precision : (T,) array
        The smallest precision (m) that can be held at each time (inf where no tube up to
        LARGEST_RADIUS can carry the reference).
    binding : tuple of str
        Per time, the limit that sets it.
    margin : float
        The share of each limit given to the reference's motion on the tube.
    transient : float
        Seconds from the start that :attr:`required` does not judge: the angles' own
        transient on the tube from an arbitrary start (and the first sample's jump from
        rest, where a reference starts moving at once).
    """

    t: np.ndarray
    precision: np.ndarray
    binding: tuple[str, ...]
    margin: float
    transient: float

    @property
    def judged(self) -> np.ndarray:
        """Which times :attr:`required` is judged over: those after the transient."""
        return self.t >= self.t[0] + self.transient

    @property
    def required(self) -> float:
        """The smallest precision that holds over the reference after the transient (m)."""
        return float(np.max(self.precision[self.judged]))

    def window(self) -> tuple[float, float]:
        """The times (first, last) after the transient during which the requirement is
        within 10 % of its peak."""
        hard = self.judged & (self.precision >= 0.9 * self.required)
        idx = np.flatnonzero(hard)
        return float(self.t[idx[0]]), float(self.t[idx[-1]])

    def check(self, precision: float, what: str = "this vehicle") -> None:
        """Raise ParameterError, with the figures, if ``precision`` is below the requirement."""
        need = self.required
        if not np.isfinite(need):
            bad = np.flatnonzero(self.judged & ~np.isfinite(self.precision))
            raise ParameterError(f"{what} cannot carry this reference within its limits at "
                                 f"any precision during t = {self.t[bad[0]]:.3g}-"
                                 f"{self.t[bad[-1]]:.3g} s (limit: "
                                 f"{self.binding[bad[0]]})")
        if precision < need:
            t0, t1 = self.window()
            k = int(np.argmax(self.precision))
            raise ParameterError(f"{what} can hold {need:.3g} m during t = {t0:.3g}-{t1:.3g} s "
                                 f"of this reference within its limits ({self.binding[k]} "
                                 f"binds); asked {precision:.3g} m: give --precision "
                                 f"{_round_up(need)} or more, or auto")

    def describe(self) -> dict:
        """The statement as ``metrics.json`` records it (``required`` null where no tube
        carries the reference)."""
        need = self.required
        finite = bool(np.isfinite(need))
        t0, t1 = self.window() if finite else (None, None)
        k = int(np.argmax(np.where(self.judged, self.precision, -np.inf)))
        return {"required_precision": need if finite else None,
                "window": [t0, t1] if finite else None,
                "binding": self.binding[k], "margin": self.margin,
                "judged_after": self.transient}

    def auto(self) -> float:
        """The precision ``--precision auto`` uses: the requirement rounded up, at least
        AUTO_FLOOR."""
        self.check(np.inf)
        return max(_round_up(self.required), AUTO_FLOOR)


def _round_up(value: float) -> float:
    """Up to two significant digits."""
    if value <= 0:
        return value
    scale = 10.0 ** (np.floor(np.log10(value)) - 1)
    return float(np.ceil(value / scale - 1e-9) * scale)


def feasibility(tracker, reference, *, duration: float | None = None, t0: float | None = None,
                margin: float = MARGIN, transient: float = TRANSIENT) -> Feasibility:
    """The precision ``tracker`` (a TransverseTracker) can hold within its vehicle's limits
    at each time of ``reference`` (see the module's notes).

    Raises ParameterError where the reference's own motion breaks a limit that no tube can
    relieve (its speed beyond max_speed, a unicycle's turn rate beyond max_turn_rate).
    """
    veh = tracker.vehicle
    start = float(reference.t0 if t0 is None else t0)
    if duration is None:
        duration = (20.0 if reference.duration is None
                    else reference.t0 + reference.duration - start)
    # the angles' motion at the control rate, or at STEP_RATE if that is slower: it moves
    # them by at most max_angle_step * rate / STEP_RATE per step, which the midpoint rule
    # follows closely
    h = 1.0 / min(tracker.rate, STEP_RATE)
    steps = max(1, int(np.ceil(duration / h)))
    # whole steps, the last on the run's end (never past a finite reference's)
    t = np.minimum(start + h * np.arange(steps + 1), start + float(duration))
    ref = reference.at(t)
    _, xi = reference_arrays(ref)
    _check_reference(veh, t, ref, xi)

    k = tracker.n_angles
    C, b = veh.limits.control_rows(veh.control_names)
    Ca, ba = veh.limits.rate_rows(veh.control_names)
    top = tracker.max_angle_step * tracker.rate
    names = [*(_row_name(veh, "controls", i) for i in range(len(b))),
             *(f"angle rate {top:.3g} rad/s" for _ in range(k)),
             *(_row_name(veh, "rates", i) for i in range(len(ba)))]
    radii = SMALLEST_RADIUS * RADIUS_STEP ** np.arange(
        int(np.ceil(np.log(LARGEST_RADIUS / SMALLEST_RADIUS) / np.log(RADIUS_STEP))) + 1)
    peak = np.full((steps + 1, len(radii), len(names)), np.inf)
    judged = t >= t[0] + min(float(transient), 0.5 * float(duration))
    # smallest tubes first, a few at a time: once every judged time has a tube that carries
    # it, the larger ones cannot lower the requirement
    for chunk in range(0, len(radii), RADII_PER_PASS):
        part = slice(chunk, chunk + RADII_PER_PASS)
        peak[:, part] = _peaks(tracker, radii[part], xi, h, margin, (C, b, Ca, ba, top))
        if np.all(np.any(np.all(peak[judged, :chunk + RADII_PER_PASS] <= 1, axis=-1),
                         axis=1)):
            break
    ok = np.all(peak <= 1, axis=-1)  # (T, R)
    first = np.where(ok.any(axis=1), np.argmax(ok, axis=1), -1)
    need = np.where(first >= 0, radii[np.maximum(first, 0)] / tracker.tube_fraction, np.inf)
    # the limit that stops the next smaller tube (the largest one if none carries it)
    below = np.where(first > 0, first - 1, np.where(first < 0, len(radii) - 1, 0))
    rows = np.argmax(peak[np.arange(len(t)), below], axis=-1)
    return Feasibility(t, need, tuple(names[r] for r in rows), margin,
                       min(float(transient), 0.5 * float(duration)))


#: starting angles per axis of the torus, by number of angles
STARTS = {1: 8, 2: 3, 3: 2}
#: the largest rate the angles' motion on the tube is integrated at, Hz
STEP_RATE = 50.0
#: tube sizes integrated together
RADII_PER_PASS = 8


def _peaks(tracker, radii, xi, h, margin, limits) -> np.ndarray:
    """The largest load of each limit row over the starts, per time and tube: (T, R, rows).

    The angles' motion on each tube of radius ``radii`` (R,), from STARTS per axis, with
    the reference's body twist ``xi`` (T, 3) sampled every h seconds.
    """
    C, b, Ca, ba, top = limits
    m, k = tracker.vehicle.n_controls, tracker.n_angles
    sizes = [tracker.sizing(r) for r in radii]
    a = np.array([s[0] for s in sizes])[:, None]  # (R, 1): one tube per row of the batch
    bb = np.array([s[1] for s in sizes])[:, None]
    size = (a, bb, 0.0, 0.0)
    starts = STARTS.get(k, 2)
    alpha = np.broadcast_to(torus_grid(k, starts), (len(radii), starts ** k, k)).copy()
    pose = np.zeros(3)
    # a tube that leaves the chart's domain somewhere carries nothing there: NaN loads
    q_rel = tracker.on_tube(alpha, size, strict=False)
    lost = ~np.all(np.isfinite(q_rel), axis=-1)  # (R, starts): left the chart, for good
    steps = len(xi) - 1
    peak = np.zeros((steps + 1, len(radii), len(b) + k + len(ba)))
    w_prev = None
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        for i in range(steps + 1):  # time steps: every tube and start at once
            u, _ = tracker.split_sized(size, q_rel, alpha, pose, xi[i])
            w, alpha_dot = u[..., :m], u[..., m:]
            rate = np.zeros_like(w) if w_prev is None else (w - w_prev) / h
            load = np.concatenate([np.abs(w @ C.T) / b, np.abs(alpha_dot) / top,
                                   np.abs(rate @ Ca.T) / ba], axis=-1) / margin
            load = np.where(np.isfinite(load) & ~lost[..., None], load, np.inf)
            peak[i] = np.max(load, axis=1)
            w_prev = w
            if i == steps:
                break
            # the angles' motion on the tube: the explicit midpoint rule, as the tracker's
            # sampled loop holds it
            lost |= ~np.all(np.isfinite(alpha_dot), axis=-1)
            mid = np.where(lost[..., None], 0.0, alpha + 0.5 * h * alpha_dot)
            q_mid = tracker.on_tube(mid, size, q_rel, strict=False)
            u_mid, _ = tracker.split_sized(size, q_mid, mid, pose, 0.5 * (xi[i] + xi[i + 1]))
            lost |= ~np.all(np.isfinite(u_mid[..., m:]), axis=-1)
            alpha = np.where(lost[..., None], 0.0, alpha + h * u_mid[..., m:])
            q_rel = tracker.on_tube(alpha, size, q_mid, strict=False)
            lost |= ~(np.all(np.isfinite(alpha), axis=-1) & np.all(np.isfinite(q_rel), axis=-1))
            # a lost start's angles are parked at 0 so the batch evaluates; its loads stay inf
            alpha = np.where(lost[..., None], 0.0, alpha)
            q_rel = np.where(lost[..., None], np.nan_to_num(q_rel), q_rel)
    return peak


def _row_name(veh, kind: str, i: int) -> str:
    """Which limit row i of the controls' (or rates') polytope is, in words."""
    lim = veh.limits
    names = veh.control_names
    box = ({"v": ("max_speed", lim.max_speed), "omega": ("max_turn_rate", lim.max_turn_rate),
            "steer_rate": ("max_steer_rate", lim.max_steer_rate)} if kind == "controls" else
           {"v": ("max_accel", lim.max_accel), "omega": ("max_turn_accel", lim.max_turn_accel)})
    listed = [box[c] for c in names if c in box and box[c][1] is not None]
    if i < len(listed):
        return f"{listed[i][0]} {listed[i][1]:g}"
    wheel = lim.max_wheel_speed if kind == "controls" else lim.max_wheel_accel
    return f"{'max_wheel_speed' if kind == 'controls' else 'max_wheel_accel'} {wheel:g}"


def _check_reference(veh, t, ref, xi) -> None:
    """Refuse a reference whose own motion breaks a limit no tube can relieve."""
    lim = veh.limits
    speed = np.hypot(xi[:, 0], xi[:, 1])
    if lim.max_speed is not None and np.max(speed) > lim.max_speed:
        k = int(np.argmax(speed))
        raise ParameterError(f"the reference moves at {speed[k]:.3g} m/s at t = {t[k]:.3g} s, "
                             f"beyond this {veh.kind}'s max_speed {lim.max_speed:g} m/s: no "
                             f"tube can help")
    if "omega" in veh.control_names and lim.max_turn_rate is not None:
        turn = np.abs(xi[:, 2])
        if np.max(turn) > lim.max_turn_rate:
            k = int(np.argmax(turn))
            raise ParameterError(f"the reference turns at {turn[k]:.3g} rad/s at t = "
                                 f"{t[k]:.3g} s, beyond this {veh.kind}'s max_turn_rate "
                                 f"{lim.max_turn_rate:g} rad/s: no tube can help")
