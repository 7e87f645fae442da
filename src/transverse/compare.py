"""The paper's claim, measured: transverse trackers against classical trackers and MPC.

Section 7 of the seed: the classical trackers "break down when the reference vehicle is
motionless", and others are ill-suited when it keeps moving, so practice switched between
controllers; the transverse approach needs no switch and follows any trajectory with the
chosen precision. :func:`compare` runs every controller on every scenario from the same
start, in the same sampled-data loop, and measures the errors, the controls and the
computing time, so that the claim is a table rather than a sentence.

A classical law is judged by the precision given to the transverse trackers: "held" means
that its position error stayed below that precision from the end of the common transient
to the end of the run.

Every controller drives the same vehicle, with the same limits: the transverse trackers keep
within them by design, the MPC has them as constraints, and a classical law's commands are
clipped to them by the plant (:meth:`~transverse.vehicles.Vehicle.saturate`).
"""

from __future__ import annotations

import csv
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ._validate import check_precision, check_steps, positive
from .errors import ParameterError, TransverseError
from .references import Reference
from .report import default_initial
from .simulate import Result, simulate
from .vehicles import Limits, Unicycle

__all__ = ["CONTROLLERS", "QUICK_SCENARIOS", "SCENARIOS", "Comparison", "Scenario",
           "compare"]


@dataclass(frozen=True)
class Scenario:
    """A reference and a start off it, the same for every controller.

    Attributes
    ----------
    name : str
    reference : str
        A built-in reference's name.
    offset : (dx, dy, dtheta)
        The start in the reference's frame at t0: metres, metres, radians.
    description : str
    """

    name: str
    reference: str
    offset: tuple[float, float, float]
    description: str

    def start(self, vehicle) -> tuple[Reference, np.ndarray]:
        """The reference and the vehicle's start configuration."""
        ref = Reference.builtin(self.reference)
        return ref, default_initial(vehicle, ref.at(ref.t0).pose, self.offset)


#: The start of every scenario but the pure lateral one, in the reference's frame.
DEFAULT_OFFSET = (-0.4, 0.3, 0.4)

SCENARIOS: tuple[Scenario, ...] = (
    Scenario("still", "still", DEFAULT_OFFSET, "motionless reference, start off it"),
    Scenario("still-lateral", "still", (0.0, 0.5, 0.0),
             "motionless reference, start 0.5 m beside it with the same heading"),
    Scenario("line", "line", DEFAULT_OFFSET, "straight line at 0.5 m/s"),
    Scenario("circle", "circle", DEFAULT_OFFSET, "circle of radius 2 m at 0.5 m/s"),
    Scenario("figure8", "figure8", DEFAULT_OFFSET, "figure of eight, 40 s period"),
    Scenario("reverse", "reverse", DEFAULT_OFFSET, "driving backwards at 0.3 m/s"),
    Scenario("stop-and-go", "stop-and-go", DEFAULT_OFFSET, "1 m in 3 s, 3 s stopped, ..."),
    Scenario("sideways", "sideways", DEFAULT_OFFSET,
             "sliding perpendicular to its heading at 0.3 m/s (not admissible)"),
    Scenario("spin", "spin", DEFAULT_OFFSET, "turning on the spot at 0.5 rad/s"),
    Scenario("turn-around", "line", (-0.4, 0.3, 2.8),
             "straight line, the robot starting almost backwards (160 degrees off)"),
)

#: the scenarios of ``transverse compare --quick``: a still reference from a pure lateral
#: offset, an admissible one, and a non-admissible one
QUICK_SCENARIOS = ("still-lateral", "circle", "sideways")


def _transverse(chart: str) -> Callable:
    def make(reference, precision, vehicle):
        from .trackers import Tracker

        return Tracker.for_vehicle(vehicle, precision, chart=chart)

    return make


def _baseline(class_name: str, needs_reference: bool = False) -> Callable:
    def make(reference, precision, vehicle):
        from . import baselines

        cls = getattr(baselines, class_name)
        if needs_reference:
            return cls(reference, vehicle, precision)
        return cls(vehicle, precision)

    return make


#: name -> (factory(reference, precision, vehicle) -> tracker, kind, one-line description)
CONTROLLERS: dict[str, tuple[Callable, str, str]] = {
    "transverse-se2": (_transverse("se2"), "transverse",
                       "SE(2) transverse function (docs/mathematics.md section 6), global"),
    "transverse-local": (_transverse("local"), "transverse",
                         "Prop. 3 in the seed's local chart (section 5.1)"),
    "transverse-global": (_transverse("global"), "transverse",
                          "Prop. 3 in the chart of the robot's frame"),
    "kanayama": (_baseline("KanayamaTracker"), "classical", "Kanayama et al. 1990"),
    "samson": (_baseline("SamsonTracker"), "classical", "Samson / Canudas de Wit 1993"),
    "morin-samson": (_baseline("MorinSamsonTracker"), "classical",
                     "Morin & Samson, Handbook of Robotics 2008"),
    "dixon": (_baseline("DixonTracker"), "classical",
              "Dixon et al. 2000 (the seed's [1])"),
    "mpc": (_baseline("MPCTracker", needs_reference=True), "mpc",
            "nonlinear MPC (CasADi), input bounds, reference preview"),
}

#: the figures of one run, in the order of comparison.csv's columns
_RUN_FIELDS = ("max_position_error", "rms_position_error", "max_heading_error",
               "rms_heading_error", "max_abs_v", "max_abs_omega", "control_effort",
               "control_time_per_step", "settling_time", "held")


@dataclass
class Comparison:
    """The grid of runs of :func:`compare`.

    Attributes
    ----------
    rows : list of dict
        One per (controller, scenario): the figures of ``_RUN_FIELDS``, ``status`` ("ok" or
        the error that stopped the run) and the run's setting.
    results : dict
        (controller, scenario) -> :class:`~transverse.simulate.Result` for the runs that
        finished.
    precision, rate, duration, transient : float
        The common setting.
    limits : dict
        The limits of the unicycle every controller drove (``Limits.as_dict``).
    commit : str or None
        The git commit of the source that ran, when the caller of :func:`compare` gave it.
    """

    rows: list[dict]
    results: dict[tuple[str, str], Result]
    precision: float
    rate: float
    duration: float
    transient: float
    commit: str | None = None
    controllers: list[str] = field(default_factory=list)
    scenarios: list[str] = field(default_factory=list)
    limits: dict = field(default_factory=dict)

    def row(self, controller: str, scenario: str) -> dict:
        """The figures of one run."""
        for r in self.rows:
            if r["controller"] == controller and r["scenario"] == scenario:
                return r
        raise ParameterError(f"no run of {controller!r} on {scenario!r} in this comparison")

    def summary(self) -> list[dict]:
        """Per controller: scenarios held, worst controls, mean time per step, and whether
        covering every scenario would need switching to another controller."""
        out = []
        for c in self.controllers:
            rows = [r for r in self.rows if r["controller"] == c]
            failed = [r["scenario"] for r in rows if not r["held"]]
            finite = [r for r in rows if r["status"] == "ok"]
            out.append({
                "controller": c,
                "held": len(rows) - len(failed),
                "scenarios": len(rows),
                "not_held": failed,
                "needs_switch": bool(failed),
                "max_abs_v": max((r["max_abs_v"] for r in finite), default=math.nan),
                "max_abs_omega": max((r["max_abs_omega"] for r in finite), default=math.nan),
                "control_time_per_step": (float(np.mean([r["control_time_per_step"]
                                                         for r in finite]))
                                          if finite else math.nan),
            })
        return out

    def to_csv(self, path) -> None:
        """``comparison.csv``: one row per controller and scenario."""
        header = ["controller", "scenario", "status", *_RUN_FIELDS, "precision", "rate",
                  "duration", "transient"]
        with open(path, "w", newline="") as fh:
            writer = csv.DictWriter(fh, header, extrasaction="ignore")
            writer.writeheader()
            for r in self.rows:
                writer.writerow({k: _csv_value(r[k]) for k in header})

    def to_markdown(self) -> str:
        """Tables: position and heading errors after the transient per scenario, and a
        summary per controller."""
        head = (f"Precision {self.precision:g} m, sampled-data loop at {self.rate:g} Hz, "
                f"{self.duration:g} s runs, errors after t = {self.transient:g} s; "
                f"same start for every controller"
                + (f"; commit {self.commit}" if self.commit else "") + ".")
        limits = Limits(**self.limits).describe()
        lines = [head, "", f"Every controller drives the same unicycle, limits: {limits} "
                 "(the MPC as constraints, the classical laws clipped).", "",
                 "Max position error after the transient (m); "
                 "**bold**: within the precision; `fail`: the run stopped (below).", ""]
        lines += self._grid("max_position_error", bold_held=True)
        lines += ["", "Max heading error after the transient (rad): the transverse "
                  "trackers trade heading for position inside their tube (its bound is "
                  "pi/4 = 0.785; a sampled loop can exceed it slightly).", ""]
        lines += self._grid("max_heading_error")
        stopped = [r for r in self.rows if r["status"] != "ok"]
        if stopped:
            lines += ["", "Runs that stopped:", ""]
            lines += [f"- {r['controller']} on {r['scenario']}: {r['status']}" for r in stopped]
        lines += ["", "| controller | held | needs a switch | max \\|v\\| (m/s) | "
                  "max \\|omega\\| (rad/s) | µs per step |", "|---|---:|---|---:|---:|---:|"]
        for s in self.summary():
            switch = ("no" if not s["needs_switch"]
                      else "yes: " + ", ".join(s["not_held"]))
            lines.append(f"| {s['controller']} | {s['held']}/{s['scenarios']} | {switch} | "
                         f"{s['max_abs_v']:.3g} | {s['max_abs_omega']:.3g} | "
                         f"{1e6 * s['control_time_per_step']:.3g} |")
        return "\n".join(lines)

    def _grid(self, key: str, bold_held: bool = False) -> list[str]:
        lines = ["| controller | " + " | ".join(self.scenarios) + " |",
                 "|---|" + "---:|" * len(self.scenarios)]
        for c in self.controllers:
            cells = []
            for s in self.scenarios:
                r = self.row(c, s)
                if r["status"] != "ok":
                    cells.append("`fail`")
                    continue
                v = f"{r[key]:.3g}"
                cells.append(f"**{v}**" if bold_held and r["held"] else v)
            lines.append(f"| {c} | " + " | ".join(cells) + " |")
        return lines

    def plot(self, path=None, **kwargs):
        """Per scenario: the paths, and the position error against time (see plotting)."""
        from .compare_plot import plot_comparison

        return plot_comparison(self, path, **kwargs)

    def write(self, directory) -> list[Path]:
        """``comparison.csv``, ``comparison.md`` and ``comparison.png`` in ``directory``."""
        from .report import write_files

        return write_files(directory, {
            "comparison.csv": self.to_csv,
            "comparison.md": lambda p: Path(p).write_text(self.to_markdown() + "\n"),
            "comparison.png": self.plot,
        })


def _csv_value(v):
    if isinstance(v, float):
        return "" if math.isnan(v) else f"{v:.6g}"
    if v is None:
        return ""
    return v


def compare(controllers: Sequence[str] | None = None,
            scenarios: Sequence[str | Scenario] | None = None, *, precision: float = 0.2,
            rate: float = 100.0, duration: float = 20.0, transient: float | None = None,
            progress: Callable[[str], None] | None = None,
            commit: str | None = None, limits: Limits | None = None) -> Comparison:
    """Run every controller on every scenario, from the same starts, at one control rate.

    Parameters
    ----------
    controllers : list of str, optional
        Names from :data:`CONTROLLERS`; default all.
    scenarios : list of str or Scenario, optional
        Names from :data:`SCENARIOS` (or your own); default all.
    precision : float
        The transverse trackers' precision, and the bound every controller is judged by.
    rate : float
        Control rate (Hz) of the common sampled-data loop.
    duration, transient : float
        Seconds of each run, and the time after which the errors are taken (default half
        the duration).
    progress : callable, optional
        Called with a one-line message before each run.
    commit : str, optional
        The git commit of the source, recorded in :attr:`Comparison.commit` and the
        markdown's header. The library does not run git; a script that knows its checkout
        passes it (``benchmarks/bench_compare.py`` does).
    limits : Limits, optional
        The limits of the unicycle every controller drives (default
        ``Unicycle.default_limits()``, the shipped MuJoCo robot's): the transverse
        trackers keep within them, the MPC takes them as constraints, the classical laws'
        commands are clipped to them.

    Returns
    -------
    Comparison
        A run that stops (blow-up, leaving a chart's domain) is a row whose ``status`` is
        the error, not an exception: a failure is a result of the comparison.
    """
    precision = check_precision(precision)
    rate = positive(rate, "rate")
    duration = positive(duration, "duration")
    check_steps(duration, rate)
    transient = duration / 2 if transient is None else positive(transient, "transient")
    if transient >= duration:
        raise ParameterError(f"transient {transient:g} s must be shorter than the duration "
                             f"{duration:g} s")
    names = list(CONTROLLERS) if controllers is None else list(controllers)
    for c in names:
        if c not in CONTROLLERS:
            raise ParameterError(f"unknown controller {c!r}; controllers are "
                                 + ", ".join(CONTROLLERS))
    known = {s.name: s for s in SCENARIOS}
    chosen = []
    for s in SCENARIOS if scenarios is None else scenarios:
        if isinstance(s, str):
            if s not in known:
                raise ParameterError(f"unknown scenario {s!r}; scenarios are "
                                     + ", ".join(known))
            s = known[s]
        chosen.append(s)
    if limits is not None and not isinstance(limits, Limits):
        raise ParameterError(f"limits must be a Limits object, got {limits!r}")
    vehicle = Unicycle(limits=limits)
    rows, results = [], {}
    for scenario in chosen:
        reference, q0 = scenario.start(vehicle)
        for c in names:
            if progress is not None:
                progress(f"{c} on {scenario.name}")
            setting = {"controller": c, "scenario": scenario.name, "precision": precision,
                       "rate": rate, "duration": duration, "transient": transient}
            try:
                tracker = CONTROLLERS[c][0](reference, precision, vehicle)
                result = simulate(tracker, reference, q0, duration, rate=rate)
            except TransverseError as err:
                rows.append({**setting, "status": str(err), "held": False,
                             **{k: math.nan for k in _RUN_FIELDS if k != "held"}})
                continue
            m = result.metrics(transient=transient)
            rows.append({**setting, "status": "ok", "held": m["holds"],
                         **{k: m[k] for k in _RUN_FIELDS if k not in ("held",)}})
            results[c, scenario.name] = result
    return Comparison(rows, results, precision, rate, duration, transient, commit,
                      names, [s.name for s in chosen], vehicle.limits.as_dict())

