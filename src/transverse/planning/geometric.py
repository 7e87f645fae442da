"""Geometric path planning for a point among obstacles, with OMPL (section 6 of Morin & Samson).

The transverse-function approach splits motion planning in two: a planner for a point with no
nonholonomic constraint finds a collision-free path, and a transverse-function tracker then
follows it with the real vehicle, so the trajectory is feasible by construction. This module is
the first half: :func:`plan_path` plans in :math:`\\mathbb{R}^2` with OMPL and returns the
waypoints as a numpy array. The obstacles are a shapely geometry that the caller has already
inflated by the robot's radius plus the tracker's precision, so the point robot stands for the
whole vehicle.

Motions are checked exactly by default: a segment is valid iff shapely says it does not touch
the obstacles (a :class:`ompl.base.MotionValidator` written in Python). OMPL's own check,
which samples states along each segment, is available through ``resolution``; it can clip an
obstacle corner between samples, so its paths are checked exactly afterwards and re-planned
with exact checks if they fail. The simplifier always checks exactly: shortcutting pulls a
path taut against the corners it wraps around, exactly where sampling misses by up to half a
spacing, so a sampled check would make nearly every simplified path fail the exact test.

The OMPL plumbing it shares with :mod:`transverse.planning.nonholonomic`, and notes on the
OMPL 2.0 Python bindings, are in :mod:`transverse.planning._ompl`.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from ompl import base as ob
from ompl import geometric as og
from shapely.geometry import LineString
from shapely.geometry.base import BaseGeometry

from .._validate import positive
from ..errors import ParameterError
from ._ompl import (
    PLANNERS,
    _budget,
    _check_bounds,
    _check_obstacles,
    _fmt,
    _fraction,
    _iterations,
    _planner,
    _run,
    plane_bounds,
    quiet_ompl,
    seed_ompl,
)

__all__ = [
    "PLANNERS",
    "GeometricPlan",
    "path_is_free",
    "plan_path",
    "polyline_length",
    "quiet_ompl",
    "seed_ompl",
]


@dataclass(frozen=True)
class GeometricPlan:
    """A collision-free path for a point, from :func:`plan_path`.

    Attributes
    ----------
    path : numpy.ndarray
        ``(k, 2)`` waypoints from the start to the goal, simplified if asked; consecutive
        waypoints are joined by straight segments that do not touch the obstacles.
    length : float
        Euclidean length of ``path``.
    planning_time : float
        Wall-clock seconds spent in the planner (all attempts).
    simplify_time : float
        Wall-clock seconds spent simplifying (0 if not simplified).
    planner : str
        The planner's name, a key of :data:`PLANNERS`.
    solved : bool
        True: a path was found (always true for a returned plan; failures raise).
    exact : bool
        True if the path ends at the goal; False only for an approximate path accepted with
        ``allow_approximate=True``, which ends at the state closest to the goal.
    raw_path : numpy.ndarray
        ``(m, 2)`` waypoints as the planner returned them, before simplification.
    """

    path: np.ndarray
    length: float
    planning_time: float
    simplify_time: float
    planner: str
    solved: bool
    exact: bool
    raw_path: np.ndarray

    @property
    def raw_length(self) -> float:
        """Euclidean length of :attr:`raw_path`."""
        return polyline_length(self.raw_path)


def polyline_length(points: np.ndarray) -> float:
    """Sum of the Euclidean lengths of the segments of a ``(k, 2)`` polyline."""
    d = np.diff(np.asarray(points, dtype=float), axis=0)
    return float(np.hypot(d[:, 0], d[:, 1]).sum())


def path_is_free(
    path: np.ndarray, bounds: Sequence[float], obstacles: BaseGeometry | None
) -> bool:
    """Exact check that a polyline stays inside the bounds and does not touch the obstacles.

    Parameters
    ----------
    path
        ``(k, 2)`` waypoints joined by straight segments.
    bounds
        ``(xmin, ymin, xmax, ymax)``; the segments stay inside once the vertices do, since the
        box is convex.
    obstacles
        A shapely geometry, or None for none. Touching the boundary counts as a collision, as
        in the planner's own check.

    Returns
    -------
    bool
        True if the path is free.
    """
    pts = np.asarray(path, dtype=float)
    xmin, ymin, xmax, ymax = bounds
    inside = (
        (pts[:, 0] >= xmin) & (pts[:, 0] <= xmax) & (pts[:, 1] >= ymin) & (pts[:, 1] <= ymax)
    )
    if not inside.all():
        return False
    if obstacles is None or obstacles.is_empty:
        return True
    line = LineString(pts) if len(pts) > 1 else shapely.Point(pts[0])
    return not obstacles.intersects(line)


def plan_path(
    bounds: Sequence[float],
    obstacles: BaseGeometry | None,
    start: Sequence[float],
    goal: Sequence[float],
    *,
    planner: str = "rrtstar",
    time_limit: float = 1.0,
    seed: int | None = None,
    resolution: float | None = None,
    simplify: bool = True,
    max_iterations: int | None = None,
    allow_approximate: bool = False,
) -> GeometricPlan:
    """Plan a collision-free polyline for a point from ``start`` to ``goal``.

    Parameters
    ----------
    bounds
        ``(xmin, ymin, xmax, ymax)`` of the workspace; the path stays inside.
    obstacles
        A shapely geometry (polygons, usually a union), already inflated by the caller; None or
        an empty geometry for a free room. It is prepared in place for fast point queries.
    start, goal
        ``(x, y)`` points, inside the bounds and outside the obstacles.
    planner
        ``"rrtstar"`` (RRT*, asymptotically optimal, uses the whole time limit), ``"bitstar"``
        (BIT*, optimal, usually converges faster), ``"prmstar"`` (PRM*, optimal roadmap) or
        ``"rrtconnect"`` (RRT-Connect, not optimal, stops at its first solution: fastest).
    time_limit
        Seconds given to the planner per attempt. The optimal planners use all of it.
    seed
        Seed for OMPL's random numbers, or None for a random one. RRT-Connect then returns
        the same path on every run. RRT* and BIT* stop at the wall-clock limit, so how far they
        get depends on the machine's load: give ``max_iterations`` too for a reproducible run.
        PRM* checks for a solution in a second thread and is never reproducible.
    resolution
        None (default): check each motion exactly, as a segment against the obstacles with
        shapely. A number: use OMPL's sampled check instead, with states this fraction of the
        diagonal of the bounds apart. A segment all of whose sampled states are free can still
        cross an obstacle through a piece shorter than the spacing ``d``: it clips a convex
        corner of interior angle ``a`` by at most ``(d / 2) cot(a / 2)`` (``d / 2`` for a right
        angle) and can jump a wall thinner than ``d``. The raw path is then checked exactly
        and, if it fails, re-planned once with exact checks (so the time can double). With
        the checks in Python, sampling is also slower: RRT* takes ~20x longer per iteration
        at 0.002 than with exact checks.
    simplify
        Shorten the path with OMPL's PathSimplifier, checking motions exactly: rope
        shortcutting (deterministic, tries the farthest connections first), then vertex
        reduction. Skipped for a path of two points.
    max_iterations
        Stop the planner after this many iterations (polls of its termination condition), or
        at ``time_limit``, whichever comes first. With ``seed``, this makes RRT* and BIT*
        reproducible. Not available for PRM*, whose second thread also polls the condition.
    allow_approximate
        Return an approximate path (ending at the state closest to the goal, ``exact=False``)
        instead of raising when the planner does not reach the goal.

    Returns
    -------
    GeometricPlan
        The path and its statistics.

    Raises
    ------
    ParameterError
        For bad bounds, a start or goal outside the bounds or inside an obstacle, an unknown
        planner, a bad time limit, resolution, seed or iteration count, or no path within
        the time limit.
    """
    box = _check_bounds(bounds)
    geom = _check_obstacles(obstacles)
    p0 = _check_point(start, "start", box, geom)
    p1 = _check_point(goal, "goal", box, geom)
    make_planner = _planner(planner)
    time_limit = positive(time_limit, "time_limit")
    fraction = None if resolution is None else _fraction(resolution)
    max_iterations = _iterations(max_iterations, planner)

    free = _point_checker(box, geom)
    planning_time = 0.0
    raw = None
    # A sampled check (resolution given) may clip a corner; such a path is re-planned with
    # exact checks rather than a finer spacing, because an optimising planner pulls its path
    # taut against the corners and clips them again at any spacing.
    for spacing in (None,) if fraction is None else (fraction, None):
        seed_ompl(seed)
        found, exact, elapsed = _solve_point(
            box, geom, free, p0, p1, make_planner, spacing, time_limit, max_iterations
        )
        planning_time += elapsed
        if found is None or not (exact or allow_approximate):
            raise ParameterError(
                f"no path found from start {_fmt(p0)} to goal {_fmt(p1)} by {planner} within "
                f"{_budget(time_limit, max_iterations)}"
            )
        if path_is_free(found, box, geom):
            raw = found
            break
    if raw is None:  # exact checks make this unreachable; kept as a guard
        raise ParameterError(f"the path found by {planner} clips an obstacle")

    path = raw
    simplify_time = 0.0
    if simplify and len(raw) > 2:
        t0 = time.perf_counter()
        shorter = _simplify_point(box, geom, free, raw)
        # Exact by construction; checked anyway since a wrong path is worse than a long one.
        if path_is_free(shorter, box, geom):
            path = shorter
        simplify_time = time.perf_counter() - t0

    return GeometricPlan(
        path=path,
        length=polyline_length(path),
        planning_time=planning_time,
        simplify_time=simplify_time,
        planner=planner,
        solved=True,
        exact=bool(exact),
        raw_path=raw,
    )


# --- point robot ----------------------------------------------------------------------------


def _point_space(box: tuple[float, float, float, float]) -> ob.RealVectorStateSpace:
    space = ob.RealVectorStateSpace(2)
    space.setBounds(plane_bounds(box))
    return space


def _point_checker(
    box: tuple[float, float, float, float], geom: BaseGeometry | None
) -> Callable[[float, float], bool]:
    xmin, ymin, xmax, ymax = box
    if geom is None:
        return lambda x, y: xmin <= x <= xmax and ymin <= y <= ymax
    # intersects_xy rather than contains_xy: a point on an obstacle's boundary is in
    # collision, matching the exact LineString.intersects check of the final path.
    hit = shapely.intersects_xy

    def free(x: float, y: float) -> bool:
        return xmin <= x <= xmax and ymin <= y <= ymax and not hit(geom, x, y)

    return free


class _SegmentValidator(ob.MotionValidator):
    """Exact motion check for a point: the segment stays in the box and misses the obstacles."""

    def __init__(self, si: ob.SpaceInformation, box, geom: BaseGeometry | None) -> None:
        super().__init__(si)
        self._box = box
        self._geom = geom

    def checkMotion(self, s1: ob.State, s2: ob.State) -> bool:
        # OMPL's 2.0 bindings expose only this overload; none of the planners used here call
        # the one that reports the last valid state.
        x1, y1, x2, y2 = s1[0], s1[1], s2[0], s2[1]
        xmin, ymin, xmax, ymax = self._box
        if not (xmin <= x2 <= xmax and ymin <= y2 <= ymax):
            return False  # s1 is valid by contract; the box is convex
        if self._geom is None:
            return True
        return not self._geom.intersects(LineString(((x1, y1), (x2, y2))))


def _point_si(box, geom, free, spacing: float | None) -> tuple[ob.SpaceInformation, object]:
    """SpaceInformation for the point; also returns the validator, to keep it referenced."""
    si = ob.SpaceInformation(_point_space(box))
    si.setStateValidityChecker(lambda s: free(s[0], s[1]))
    validator = None
    if spacing is None:
        validator = _SegmentValidator(si, box, geom)
        si.setMotionValidator(validator)
    else:
        si.setStateValidityCheckingResolution(spacing)
    si.setup()
    return si, validator


def _solve_point(
    box, geom, free, p0, p1, make_planner, spacing, time_limit, max_iterations
) -> tuple[np.ndarray | None, bool, float]:
    si, validator = _point_si(box, geom, free, spacing)
    ss = og.SimpleSetup(si)
    a, b = si.allocState(), si.allocState()
    a[0], a[1] = p0
    b[0], b[1] = p1
    ss.setStartAndGoalStates(a, b)
    found, exact, elapsed = _run(ss, make_planner, time_limit, max_iterations)
    if not found:
        return None, False, elapsed
    xy = _xy(ss.getSolutionPath())
    del validator
    if exact:
        # The planners connect to the goal state itself; pin both ends so that float noise
        # from state copies cannot move them.
        xy[0], xy[-1] = p0, p1
    return xy, exact, elapsed


def _simplify_point(box, geom, free, raw: np.ndarray) -> np.ndarray:
    si, validator = _point_si(box, geom, free, None)
    path = og.PathGeometric(si)
    scratch = si.allocState()
    for x, y in raw:
        scratch[0], scratch[1] = x, y
        path.append(scratch)  # append copies the state
    simplifier = og.PathSimplifier(si)
    # Rope shortcutting walks the path in steps of delta, trying the farthest connection
    # first; 2 % of the length resolves the corners without thousands of checks.
    simplifier.ropeShortcutPath(path, max(polyline_length(raw) / 50.0, 1e-9))
    simplifier.reduceVertices(path)
    xy = _xy(path)
    del validator
    xy[0], xy[-1] = raw[0], raw[-1]
    return xy


def _xy(path: og.PathGeometric) -> np.ndarray:
    return np.array([(s[0], s[1]) for s in path.getStates()], dtype=float)


# --- input checks ---------------------------------------------------------------------------


def _check_point(point, name: str, box, geom) -> np.ndarray:
    p = np.asarray(point, dtype=float)
    if p.shape != (2,) or not np.isfinite(p).all():
        raise ParameterError(f"{name} must be a finite (x, y) point, got {point!r}")
    xmin, ymin, xmax, ymax = box
    if not (xmin <= p[0] <= xmax and ymin <= p[1] <= ymax):
        raise ParameterError(f"{name} {_fmt(p)} is outside the bounds {_fmt(box)}")
    if geom is not None and shapely.intersects_xy(geom, p[0], p[1]):
        raise ParameterError(f"{name} {_fmt(p)} is inside an obstacle")
    return p
