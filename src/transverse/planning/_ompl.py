"""OMPL plumbing shared by the point planner and the SE(2) planners.

:mod:`transverse.planning.geometric` (a point in the plane) and
:mod:`transverse.planning.nonholonomic` (a car in SE(2)) configure, seed and run OMPL in the
same way and take the same workspace arguments; this module holds what they share: the log
level, the seed, the planner registry, the termination condition, one solve, and the checks
of the bounds, obstacles, resolution and iteration count.

Notes on the OMPL 2.0 Python bindings (nanobind), used by both planners:

* a validity checker is any Python callable ``state -> bool`` given to
  ``SimpleSetup.setStateValidityChecker`` (``StateValidityCheckerFn`` is gone); the state it
  receives is already the concrete type (``RealVectorStateType`` indexed ``s[0]``,
  ``SE2StateType`` with ``getX()``...);
* ``ompl.util.RNG.setSeed(n)`` (``n > 0``) reseeds the generator that seeds every RNG created
  afterwards, so planners built after the call are reproducible; after the first draw it still
  works but logs an error, which :func:`seed_ompl` mutes;
* ``ompl.util.setLogLevel(ompl.util.LogLevel.LOG_WARN)``: the wheel logs at DEBUG by default;
* ``ompl.base.MotionValidator`` and ``StateValidityChecker`` can be subclassed in Python
  (call ``super().__init__(si)``, override ``checkMotion(s1, s2)`` / ``isValid(s)``) and
  installed with ``SpaceInformation.setMotionValidator``; only the two-state ``checkMotion``
  overload is bound;
* ``SimpleSetup.solve`` releases the GIL and re-acquires it for each Python callback. A
  ``PlannerTerminationCondition`` built from a Python callable hangs PRM*, which polls it
  from a second thread (seen every time in testing); time-only conditions are fine;
* a path is read with ``PathGeometric.getStates()`` (a list of concrete states);
* ``SpaceInformation.allocState()`` returns a state Python owns and frees: never pass it to
  ``freeState`` (double free, abort). ``StateSpace.allocState()`` returns one Python does not
  own (it leaks unless freed), so allocate through the SpaceInformation.
"""

from __future__ import annotations

import math
import secrets
import time
from collections.abc import Callable

import numpy as np
import shapely
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou
from shapely.geometry.base import BaseGeometry

from .._validate import positive
from ..errors import ParameterError

#: Planner names accepted by :func:`.geometric.plan_path`, with their OMPL classes.
PLANNERS: dict[str, Callable] = {
    "rrtstar": og.RRTstar,
    "bitstar": og.BITstar,
    "prmstar": og.PRMstar,
    "rrtconnect": og.RRTConnect,
}

# OMPL takes a uint32 seed and refuses 0, so seeds are shifted by one into [1, 2**32 - 1].
_MAX_SEED = 2**32 - 2


def quiet_ompl(level: ou.LogLevel = ou.LogLevel.LOG_WARN) -> None:
    """Set OMPL's console log level (the PyPI wheel starts at DEBUG, which floods the CLI).

    Parameters
    ----------
    level
        An ``ompl.util.LogLevel``; warnings and errors stay visible by default.
    """
    ou.setLogLevel(level)


quiet_ompl()


def seed_ompl(seed: int | None) -> None:
    """Seed OMPL's random numbers for the planners and simplifiers created afterwards.

    Parameters
    ----------
    seed
        An integer in ``[0, 2**32 - 2]``, or None for a fresh random seed. A fresh seed is
        drawn rather than leaving OMPL alone, because an earlier seeded call would otherwise
        make every later unseeded call repeat the same sequence.

    Raises
    ------
    ParameterError
        If ``seed`` is not an integer in range.
    """
    if seed is None:
        value = secrets.randbelow(_MAX_SEED) + 1
    else:
        if isinstance(seed, bool) or not isinstance(seed, int | np.integer):
            raise ParameterError(f"seed must be an integer or None, got {seed!r}")
        if not 0 <= seed <= _MAX_SEED:
            raise ParameterError(f"seed must be in [0, {_MAX_SEED}], got {seed}")
        value = int(seed) + 1
    # Reseeding after the first draw is what we want (objects built later are reproducible),
    # but OMPL logs it as an error; mute just that call.
    previous = ou.getLogLevel()
    ou.setLogLevel(ou.LogLevel.LOG_NONE)
    try:
        ou.RNG.setSeed(value)
    finally:
        ou.setLogLevel(previous)


# --- solving --------------------------------------------------------------------------------


def _planner(name: str) -> Callable:
    try:
        return PLANNERS[name]
    except (KeyError, TypeError):
        valid = ", ".join(PLANNERS)
        raise ParameterError(f"unknown planner {name!r}; valid planners: {valid}") from None


def _iterations(value: int | None, planner: str) -> int | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
        raise ParameterError(f"max_iterations must be a positive integer or None, got {value!r}")
    if planner == "prmstar":
        # PRM* polls the termination condition from a second thread too, and with a
        # condition written in Python it hangs (every time in testing).
        raise ParameterError("max_iterations is not supported for prmstar; use time_limit")
    return int(value)


def _termination(time_limit: float, max_iterations: int | None) -> ob.PlannerTerminationCondition:
    timed = ob.timedPlannerTerminationCondition(time_limit)
    if max_iterations is None:
        return timed
    count = [0]

    def enough() -> bool:
        count[0] += 1
        return count[0] > max_iterations

    return ob.plannerOrTerminationCondition(timed, ob.PlannerTerminationCondition(enough))


def _budget(time_limit: float, max_iterations: int | None) -> str:
    if max_iterations is None:
        return f"the time limit of {time_limit:g} s"
    return f"{max_iterations} iterations or {time_limit:g} s"


def _run(
    ss: og.SimpleSetup,
    make_planner: Callable,
    time_limit: float,
    max_iterations: int | None,
    log_level: ou.LogLevel | None = None,
) -> tuple[bool, bool, float]:
    """Solve ``ss`` with a fresh planner; return (has a path, exact, wall-clock seconds).

    ``log_level``, if given, applies for the duration of the solve only.
    """
    si = ss.getSpaceInformation()
    ss.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
    ss.setPlanner(make_planner(si))
    ptc = _termination(time_limit, max_iterations)
    previous = ou.getLogLevel()
    if log_level is not None:
        ou.setLogLevel(log_level)
    try:
        t0 = time.perf_counter()
        status = ss.solve(ptc)
        elapsed = time.perf_counter() - t0
    finally:
        ou.setLogLevel(previous)
    kind = status.getStatus()
    exact = kind == ob.PlannerStatus.PlannerStatusType.EXACT_SOLUTION
    approximate = kind == ob.PlannerStatus.PlannerStatusType.APPROXIMATE_SOLUTION
    return (exact or approximate) and ss.haveSolutionPath(), exact, elapsed


def plane_bounds(box: tuple[float, float, float, float]) -> ob.RealVectorBounds:
    """OMPL bounds of the (x, y) plane from (xmin, ymin, xmax, ymax)."""
    b = ob.RealVectorBounds(2)
    b.setLow(0, box[0])
    b.setLow(1, box[1])
    b.setHigh(0, box[2])
    b.setHigh(1, box[3])
    return b


# --- input checks ---------------------------------------------------------------------------


def _check_bounds(bounds) -> tuple[float, float, float, float]:
    try:
        vals = tuple(float(v) for v in bounds)
    except (TypeError, ValueError):
        raise ParameterError(
            f"bounds must be (xmin, ymin, xmax, ymax), got {bounds!r}"
        ) from None
    if len(vals) != 4 or not all(math.isfinite(v) for v in vals):
        raise ParameterError(
            f"bounds must be 4 finite numbers (xmin, ymin, xmax, ymax), got {bounds!r}"
        )
    xmin, ymin, xmax, ymax = vals
    if not (xmin < xmax and ymin < ymax):
        raise ParameterError(f"bounds must have xmin < xmax and ymin < ymax, got {vals}")
    return vals


def _check_obstacles(obstacles) -> BaseGeometry | None:
    if obstacles is None:
        return None
    if not isinstance(obstacles, BaseGeometry):
        raise ParameterError(
            f"obstacles must be a shapely geometry or None, got {type(obstacles).__name__}"
        )
    if obstacles.is_empty:
        return None
    shapely.prepare(obstacles)
    return obstacles


def _fraction(resolution) -> float:
    r = positive(resolution, "resolution")
    if r >= 1.0:
        raise ParameterError(
            f"resolution is a fraction of the space's extent, in (0, 1); got {resolution!r}"
        )
    return r


def _fmt(values) -> str:
    return "(" + ", ".join(f"{float(v):g}" for v in values) + ")"
