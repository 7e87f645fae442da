"""``transverse demo``: a unicycle and a car follow a reference that no classical tracker can.

The reference (the built-in ``tour``) stands still, drives a line, stops, slides sideways,
turns on the spot and drives a loop. Each vehicle starts off it and tracks it with the
default tracker for the precision asked, in the sampled-data loop of a real controller.
"""

from __future__ import annotations

from pathlib import Path

from .references import Reference
from .report import default_initial, summary_table, write_run
from .simulate import Result, simulate
from .trackers import Tracker

__all__ = ["run_demo"]

DEMO_VEHICLES = ("unicycle", "car")


def run_demo(out: str | Path = "transverse-demo", *, precision: float = 0.2,
             rate: float = 1000.0, animate: bool = True,
             progress: bool = False) -> tuple[list[tuple[str, Result]], str]:
    """Run the demo, write each vehicle's files to ``out/VEHICLE/``, return the summary.

    Returns
    -------
    runs : list of (label, Result)
    table : str
        The summary table printed by the command.
    """
    reference = Reference.builtin("tour")
    runs = []
    for kind in DEMO_VEHICLES:
        tracker = Tracker.for_vehicle(kind, precision)
        q0 = default_initial(tracker.vehicle, reference.at(reference.t0).pose)
        runs.append((f"{kind} ({tracker.name})",
                     simulate(tracker, reference, q0, rate=rate, progress=progress)))
    for (_, res), kind in zip(runs, DEMO_VEHICLES, strict=True):
        write_run(res, Path(out) / kind, animate=animate)
    return runs, summary_table(runs)
