"""What a sweep's task runs (on a Dask worker or in-process): cases in, table rows out.

A task is a group of kinematic cases that share everything but their seed (one tracker,
one vectorised :func:`~transverse.simulate` of their starts, q0 of shape (N, dim)), or one
MuJoCo case. Any exception becomes the row's ``error`` (``status = "error"``): a case that
fails is a row, not a lost sweep. A batch that fails as a whole (one robot blowing up stops
the run of all) is run again case by case, so that only the failing cases are errors.
"""

from __future__ import annotations

import time

import numpy as np

from .design import LIMIT_FACTORS, case_id
from .metrics import METRICS, robot_metrics

__all__ = ["group_key", "initial_configuration", "run_task"]


def group_key(case: dict) -> tuple:
    """Cases with equal keys can run as one batch: every factor but the seed (a physics
    case is a group of its own)."""
    if case["physics"]:
        return ("physics", case_id(case))
    return tuple((k, v) for k, v in case.items() if k != "seed")


def initial_configuration(vehicle, reference, case: dict) -> np.ndarray:
    """The case's start: the reference's initial pose moved by an offset drawn from its
    seed (along and aside within +-offset m, heading within +-heading_offset rad), the
    steering and trailers aligned."""
    from ..report import default_initial

    u = np.random.default_rng(case["seed"]).uniform(-1.0, 1.0, 3)
    offset = u * np.array([case["offset"], case["offset"], case["heading_offset"]])
    return default_initial(vehicle, reference.at(reference.t0).pose, tuple(offset))


def _limits(case: dict) -> dict:
    return {k: case[k] for k in LIMIT_FACTORS if case[k] is not None}


def _worker() -> str:
    """The Dask worker's address, or "serial" in-process."""
    import sys

    if "distributed" in sys.modules:
        from distributed import get_worker

        try:
            return get_worker().address
        except ValueError:  # not inside a worker's task
            pass
    return "serial"


def _clock() -> tuple[float, float]:
    """(wall, CPU) clocks at a task's start: a case's wall time over its CPU time says how
    much of it was spent waiting for a core (a loaded machine)."""
    return time.perf_counter(), time.process_time()


def _rows(cases, metrics, clock, batch):
    rows = []
    for i, case in enumerate(cases):
        row = {"case_id": case_id(case), **case, "error": None}
        for name, values in metrics.items():
            value = values[i]
            row[name] = value.item() if isinstance(value, np.generic) else value
        row.update(wall_time=(time.perf_counter() - clock[0]) / len(cases),
                   cpu_time=(time.process_time() - clock[1]) / len(cases), batch=batch,
                   worker=_worker())
        rows.append(row)
    return rows


def error_row(case: dict, exc: BaseException, clock: tuple[float, float] | None = None
              ) -> dict:
    """The row of a case that failed: its factors, ``status = "error"`` and the message."""
    text = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
    return {"case_id": case_id(case), **case, "status": "error",
            "error": f"{type(exc).__name__}: {text}" if text else type(exc).__name__,
            "holds": False, **{name: None if name == "binding_limit" else np.nan
                               for name in METRICS},
            "wall_time": np.nan if clock is None else time.perf_counter() - clock[0],
            "cpu_time": np.nan if clock is None else time.process_time() - clock[1],
            "batch": 1, "worker": _worker()}


def _kinematic(cases: list[dict]) -> list[dict]:
    from ..references import Reference
    from ..simulate import simulate
    from ..trackers.factory import tracker_for_vehicle
    from ..vehicles import make_vehicle

    clock = _clock()
    first = cases[0]
    reference = Reference.builtin(first["reference"])
    tracker = tracker_for_vehicle(make_vehicle(first["vehicle"], **_limits(first)),
                                  first["precision"], gain=first["gain"], rate=first["rate"])
    q0 = np.stack([initial_configuration(tracker.vehicle, reference, c) for c in cases])
    # one robot runs as (dim,): the tracker's path of Python floats, several times faster
    result = simulate(tracker, reference, q0 if len(cases) > 1 else q0[0],
                      first["duration"], rate=first["rate"], midpoint=True)
    metrics = robot_metrics(result, first["transient"])
    return _rows(cases, metrics, clock, len(cases))


def _physics(case: dict) -> list[dict]:
    from .. import physics
    from ..references import Reference
    from ..trackers.factory import tracker_for_vehicle

    clock = _clock()
    reference = Reference.builtin(case["reference"])
    vehicle = physics.vehicle_for(case["vehicle"], **_limits(case))
    tracker = tracker_for_vehicle(vehicle, case["precision"], gain=case["gain"],
                                  rate=case["rate"])
    q0 = initial_configuration(vehicle, reference, case)
    result = physics.run(tracker, reference, duration=case["duration"], rate=case["rate"],
                         noise=case["noise"], measurement_delay=case["delay"],
                         control_delay=case["control_delay"], friction=case["friction"],
                         seed=case["seed"], q0=q0)
    metrics = robot_metrics(result, case["transient"])
    return _rows([case], metrics, clock, 1)


def run_task(cases: list[dict]) -> list[dict]:
    """The rows of a task's cases (one physics case, or kinematic cases of one group)."""
    clock = _clock()
    try:
        with np.errstate(all="ignore"):  # a run that blows up is reported as its error
            return _physics(cases[0]) if cases[0]["physics"] else _kinematic(cases)
    except Exception as exc:  # any failure is the case's row, not the sweep's
        if len(cases) > 1:
            return [row for case in cases for row in run_task([case])]
        return [error_row(cases[0], exc, clock)]
