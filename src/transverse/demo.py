"""``transverse demo``: a unicycle and a car, each within its real limits, follow references.

The unicycle (the shipped MuJoCo robot's limits) follows the built-in ``tour``: it stands
still, drives a line, stops, slides sideways, turns on the spot and drives a loop. The car
(a small car's limits) follows ``stop-and-go``: within 2 m/s, 2 m/s^2 and 0.6 rad of
steering turned at 4 rad/s, Prop. 2's function for its chain cannot carry a sideways or
spinning reference at any precision (docs/mathematics.md section 19), and the tool says so
rather than command beyond the limits. Each starts off its reference, with the precision
it can hold there (stated before running) unless one is asked, in the sampled-data loop of
a real controller.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from .errors import DomainError, NonFiniteError, ParameterError
from .references import Reference
from .report import default_initial, summary_table, write_run
from .simulate import Result, simulate
from .trackers import tracker_for_reference

__all__ = ["run_demo"]

DEMO_VEHICLES = ("unicycle", "car")
#: the reference each vehicle follows
DEMO_REFERENCES = {"unicycle": "tour", "car": "stop-and-go"}


def run_demo(out: str | Path = "transverse-demo", *, precision: float | str = "auto",
             rate: float = 100.0, animate: bool = True, progress: bool = False,
             limits: Mapping[str, float] | None = None
             ) -> tuple[list[tuple[str, Result]], str]:
    """Run the demo, write each vehicle's files to ``out/VEHICLE/``, return the summary.

    Parameters
    ----------
    out : str or Path
        The output folder.
    precision : float or "auto"
        The trackers' precision, m; "auto" (default): the smallest each can hold within
        its limits on its reference (``tracker_for_reference``).
    rate : float
        Control rate of the sampled-data loop, Hz.
    animate : bool
        Also write a GIF per vehicle.
    progress : bool
        Show progress bars.
    limits : mapping, optional
        Limits (``Limits`` field -> value) replacing the vehicles' defaults; each applies
        to the demo's vehicles it is a limit of (``max_turn_rate`` to the unicycle,
        ``max_steer`` to the car, ``max_speed`` to both); one that is a limit of neither
        raises ParameterError.

    Returns
    -------
    runs : list of (label, Result)
        A run that failed part way is its Result up to the failure (``failure`` set;
        metrics' status ``"failed"``), written like the others.
    table : str
        The summary table printed by the command.
    """
    from .vehicles import VEHICLES

    limits = dict(limits or {})
    for name in limits:
        if not any(name in VEHICLES[k].limit_names for k in DEMO_VEHICLES):
            raise ParameterError(f"limit {name} applies to neither of the demo's vehicles "
                                 f"({', '.join(DEMO_VEHICLES)})")
    runs = []
    for kind in DEMO_VEHICLES:
        reference = Reference.builtin(DEMO_REFERENCES[kind])
        own = {k: v for k, v in limits.items() if k in VEHICLES[kind].limit_names}
        tracker, _ = tracker_for_reference(kind, reference, precision, rate=rate, **own)
        q0 = default_initial(tracker.vehicle, reference.at(reference.t0).pose)
        try:
            result = simulate(tracker, reference, q0, rate=rate, progress=progress,
                              midpoint=True)
        except (DomainError, NonFiniteError) as err:
            if getattr(err, "result", None) is None:
                raise
            result = err.result  # the run up to its failure: written, marked failed
        runs.append((f"{kind} ({tracker.name}) on {DEMO_REFERENCES[kind]}", result))
    for (_, res), kind in zip(runs, DEMO_VEHICLES, strict=True):
        write_run(res, Path(out) / kind, animate=animate)
    return runs, summary_table(runs)
