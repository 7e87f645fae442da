"""The robustness table: the steady error on MuJoCo robots against the kinematic guarantee.

For each vehicle and reference, the physics loop runs at nominal settings and then with one
factor changed at a time (noise, a delay, low friction); each row gives the largest
position error after the transient, as a multiple of the precision the tracker guarantees
for the kinematic model, next to the same figure for the kinematic simulation (the same
sampled-data loop: rate, midpoint rule and initial angles, on the vehicle's kinematics).
A reference the robot cannot follow within its actuators is refused once, for every
condition (see :func:`~transverse.physics.run`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError, TransverseError
from ..references import Reference
from ..simulate import simulate
from ..trackers import Tracker
from .loop import run
from .robots import vehicle_for

__all__ = ["CONDITIONS", "LOW_FRICTION", "Condition", "format_table", "robustness_table"]

LOW_FRICTION = (0.5, 0.25)
"""Friction scales of the "low" conditions: tyre friction 0.9 -> 0.45 (a dusty floor) and
0.225 (a wet, smooth one)."""


@dataclass(frozen=True)
class Condition:
    """One column of settings: a label and the keyword arguments of :func:`run`."""

    label: str
    settings: dict = field(default_factory=dict)


CONDITIONS = (
    Condition("nominal"),
    Condition("noise 1 cm", {"noise": 0.01}),
    Condition("noise 5 cm", {"noise": 0.05}),
    Condition("meas. delay 10 ms", {"measurement_delay": 0.01}),
    Condition("meas. delay 50 ms", {"measurement_delay": 0.05}),
    Condition("ctrl delay 10 ms", {"control_delay": 0.01}),
    Condition("ctrl delay 50 ms", {"control_delay": 0.05}),
    *(Condition(f"friction x{f:g}", {"friction": f}) for f in LOW_FRICTION),
)
"""Nominal, then one factor at a time: noise sigma (heading noise sigma / 0.5 m), a delay,
low friction."""


def robustness_table(vehicles: Sequence[tuple[str, float, float]] = (
                         ("unicycle", 0.2, 100.0), ("car", 0.3, 100.0)),
                     references: Sequence[str] = ("still", "circle", "sideways",
                                                  "stop-and-go"),
                     conditions: Sequence[Condition] = CONDITIONS, *,
                     duration: float = 30.0, transient: float = 15.0,
                     seed: int = 0) -> list[dict]:
    """Rows of the robustness table, one per (vehicle, reference, condition).

    Parameters
    ----------
    vehicles : sequence of (kind, precision, control rate Hz)
        Each tracker is built on the model's vehicle (:func:`vehicle_for`: its limits).
    references : sequence of str
        Built-in references; each run starts on the reference's initial pose (steer 0).
    conditions : sequence of Condition
    duration, transient : float
        Seconds run, and seconds after which the error is "steady".
    seed : int
        Noise seed.

    Returns
    -------
    list of dict
        ``vehicle, reference, condition, precision, rate, steady_error, ratio,
        kinematic_error, kinematic_ratio, holds, saturated, max_slip,
        real_time_factor, failure`` (the error message of a run that failed, else None;
        its error figures are then NaN; the kinematic figures are NaN where the kinematic
        loop failed).
    """
    rows = []
    for kind, precision, rate in vehicles:
        for ref in references:
            tracker = Tracker.for_vehicle(vehicle_for(kind), precision)
            q0 = _start(tracker, ref)
            try:
                kin = simulate(tracker, ref, q0, duration, rate=rate, midpoint=True,
                               alpha0=tracker.initial_alpha_for(Reference.builtin(ref), q0))
                kin_error = kin.metrics(transient)["max_position_error"]
            except TransverseError:  # the kinematic loop too can fail at a low rate
                kin_error = np.nan
            refused = None
            for i, cond in enumerate(conditions):
                tracker = Tracker.for_vehicle(vehicle_for(kind), precision)
                row = {"vehicle": kind, "reference": ref, "condition": cond.label,
                       "precision": precision, "rate": rate, "kinematic_error": kin_error,
                       "kinematic_ratio": kin_error / precision, "failure": None}
                try:
                    if refused:
                        raise ParameterError(refused)
                    # the demand check does not depend on the condition: once is enough
                    res = run(tracker, ref, duration=duration, rate=rate, seed=seed,
                              check_demand=i == 0, **cond.settings)
                except TransverseError as exc:
                    if i == 0 and isinstance(exc, ParameterError):
                        refused = str(exc)
                    rows.append({**row, "steady_error": np.nan, "ratio": np.nan,
                                 "holds": False, "saturated": np.nan, "max_slip": np.nan,
                                 "real_time_factor": np.nan, "failure": str(exc)})
                    continue
                m = res.metrics(transient)
                rows.append({**row, "steady_error": m["max_position_error"],
                             "ratio": m["max_position_error"] / precision,
                             "holds": m["holds"],
                             "saturated": m["saturated_fraction_after_transient"],
                             "max_slip": max(m["max_abs_slip_after_transient"],
                                             m["max_abs_lateral_slip_after_transient"]),
                             "real_time_factor": m["real_time_factor"]})
    return rows


def _start(tracker: Tracker, reference: str) -> np.ndarray:
    """The kinematic run's start: the reference's initial pose, as the physics loop's."""
    ref = Reference.builtin(reference)
    q0 = np.zeros(tracker.vehicle.dim)
    q0[:3] = ref.at(ref.t0).pose
    return q0


def format_table(rows: list[dict]) -> str:
    """The rows as a fixed-width text table (errors as multiples of the precision)."""
    head = (f"{'vehicle':9s} {'reference':12s} {'condition':18s} {'rate':>6s} "
            f"{'steady err':>10s} {'x prec':>7s} {'kin x':>6s} {'sat':>5s} {'slip':>6s}  "
            f"note")
    lines = [head, "-" * len(head)]
    for r in rows:
        if r["failure"]:
            note = "FAILS " + r["failure"][:70]
            err = f"{'-':>10s} {'-':>7s}"
            sat = slip = "-"
        else:
            note = "" if r["holds"] else "precision not held"
            err = f"{r['steady_error']:10.3f} {r['ratio']:7.2f}"
            sat, slip = f"{r['saturated']:.2f}", f"{r['max_slip']:.3f}"
        kin = "fails" if np.isnan(r["kinematic_ratio"]) else f"{r['kinematic_ratio']:.2f}"
        lines.append(f"{r['vehicle']:9s} {r['reference']:12s} {r['condition']:18s} "
                     f"{r['rate']:6.0f} {err} {kin:>6s} {sat:>5s} "
                     f"{slip:>6s}  {note}")
    return "\n".join(lines)
