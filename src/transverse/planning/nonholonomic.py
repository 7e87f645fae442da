"""Baseline for section 6: plan directly in SE(2) with Reeds-Shepp or Dubins curves (OMPL).

The transverse-function approach plans for a point and lets the tracker handle the
nonholonomic constraint (:mod:`transverse.planning.geometric`). The classical alternative,
which this module provides for comparison, plans in the configuration space of the car itself:
OMPL's ``ReedsSheppStateSpace`` (forward and reverse, cusps allowed) or ``DubinsStateSpace``
(forward only) connects states by shortest curves of bounded curvature, so every planned path
is feasible for a car with that minimum turning radius. Collision checking uses the vehicle's
footprint, a polygon in the body frame moved to each checked pose, a disc, or the bare point.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou
from shapely.geometry import Polygon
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
    _run,
    plane_bounds,
    seed_ompl,
)

__all__ = [
    "DEFAULT_SE2_RESOLUTION",
    "KINDS",
    "NONHOLONOMIC_PLANNERS",
    "NonholonomicPlan",
    "count_cusps",
    "motion_directions",
    "plan_nonholonomic",
]

#: Curve families accepted by :func:`plan_nonholonomic`, with their OMPL state spaces.
KINDS: dict[str, Callable] = {
    "reeds-shepp": ob.ReedsSheppStateSpace,
    "dubins": ob.DubinsStateSpace,
}

#: Planners accepted by :func:`plan_nonholonomic`.
NONHOLONOMIC_PLANNERS = ("rrtstar", "rrtconnect")

#: Default spacing of the checked states along each curve, as a fraction of the space's
#: maximum extent (OMPL's convention; its own default, 1 %, skips 16 cm in a 10 m room).
DEFAULT_SE2_RESOLUTION = 5e-3

_REFINE = 4.0
_ATTEMPTS = 3
# Bisections to pin a cusp between two samples: step / 2**20 is far below any tolerance.
_MAX_BISECT = 20


@dataclass(frozen=True)
class NonholonomicPlan:
    """A curvature-bounded path in SE(2), from :func:`plan_nonholonomic`.

    Attributes
    ----------
    poses : numpy.ndarray
        ``(k, 3)`` poses ``(x, y, theta)`` sampled along the Reeds-Shepp or Dubins curves
        between the waypoints, about ``step`` apart in arc length, start and goal included.
    length : float
        Length of the path (sum of the curve lengths between waypoints, exact).
    planning_time : float
        Wall-clock seconds spent in the planner (all attempts).
    cusps : int
        Number of reversals of the direction of motion along ``poses`` (0 for Dubins).
    min_clearance : float
        Smallest distance from the footprint (or disc, or point) to the obstacles over
        ``poses``; ``inf`` without obstacles.
    solved : bool
        True: the path reaches the goal (failures raise).
    kind : str
        ``"reeds-shepp"`` or ``"dubins"``.
    turning_radius : float
        The minimum turning radius planned for.
    planner : str
        The planner's name.
    waypoints : numpy.ndarray
        ``(m, 3)`` poses returned by the planner (after simplification), joined by curves.
    simplify_time : float
        Wall-clock seconds spent simplifying.
    """

    poses: np.ndarray
    length: float
    planning_time: float
    cusps: int
    min_clearance: float
    solved: bool
    kind: str
    turning_radius: float
    planner: str
    waypoints: np.ndarray
    simplify_time: float


def motion_directions(poses: np.ndarray) -> np.ndarray:
    """Sign of the motion (+1 forward, -1 reverse, 0 undecided) between consecutive poses.

    The sign is that of the displacement projected on the heading halfway between the two
    poses. A pair straddling a cusp moves forward then back, so its projection may be near 0:
    those are reported 0 rather than given a sign that float noise decides.

    Parameters
    ----------
    poses
        ``(k, 3)`` poses ``(x, y, theta)``.

    Returns
    -------
    numpy.ndarray
        ``(k - 1,)`` integers in {-1, 0, 1}.
    """
    p = np.asarray(poses, dtype=float)
    d = np.diff(p[:, :2], axis=0)
    dth = np.angle(np.exp(1j * np.diff(p[:, 2])))
    mid = p[:-1, 2] + dth / 2
    along = np.cos(mid) * d[:, 0] + np.sin(mid) * d[:, 1]
    chord = np.hypot(d[:, 0], d[:, 1])
    scale = np.median(chord) if len(chord) else 0.0
    sign = np.sign(along).astype(int)
    sign[np.abs(along) <= 1e-6 * scale] = 0
    return sign


def count_cusps(poses: np.ndarray) -> int:
    """Number of direction reversals (cusps) along a densely sampled path.

    Parameters
    ----------
    poses
        ``(k, 3)`` poses ``(x, y, theta)`` sampled densely enough that no stretch between
        two cusps falls between consecutive samples.

    Returns
    -------
    int
        The number of sign changes of :func:`motion_directions`, undecided pairs skipped.
    """
    s = motion_directions(poses)
    s = s[s != 0]
    return int(np.count_nonzero(s[1:] != s[:-1]))


def plan_nonholonomic(
    bounds: Sequence[float],
    obstacles: BaseGeometry | None,
    start_pose: Sequence[float],
    goal_pose: Sequence[float],
    *,
    kind: str = "reeds-shepp",
    turning_radius: float,
    planner: str = "rrtstar",
    time_limit: float = 1.0,
    seed: int | None = None,
    footprint: Polygon | None = None,
    radius: float = 0.0,
    resolution: float | None = None,
    step: float | None = None,
    simplify: bool = True,
    max_iterations: int | None = None,
) -> NonholonomicPlan:
    """Plan a feasible path for a car-like vehicle in SE(2) with bounded turning radius.

    Parameters
    ----------
    bounds
        ``(xmin, ymin, xmax, ymax)``; the whole footprint stays inside.
    obstacles
        A shapely geometry, or None. Not inflated when a footprint or radius is given: the
        vehicle's shape is accounted for here.
    start_pose, goal_pose
        ``(x, y, theta)``, collision-free.
    kind
        ``"reeds-shepp"`` (forward and reverse) or ``"dubins"`` (forward only).
    turning_radius
        Minimum turning radius, > 0.
    planner
        ``"rrtstar"`` or ``"rrtconnect"``.
    time_limit, seed, max_iterations
        As in :func:`transverse.planning.geometric.plan_path`.
    footprint
        The vehicle's outline, a shapely Polygon in the body frame (x forward, origin at the
        reference point whose pose is planned); holes are ignored. None for a disc of
        ``radius`` around the reference point (a bare point if ``radius`` is 0).
    radius
        Disc radius, used only when ``footprint`` is None.
    resolution
        Spacing of the states checked along each curve, as a fraction of the space's maximum
        extent (default :data:`DEFAULT_SE2_RESOLUTION`). The interpolated result is checked
        again at ``step`` spacing; a path that fails is re-planned with the spacing divided by
        4 (3 attempts in all).
    step
        Arc-length spacing of :attr:`NonholonomicPlan.poses` (default ``turning_radius / 20``).
    simplify
        Remove waypoints with OMPL's PathSimplifier (vertex reduction), keeping validity.

    Returns
    -------
    NonholonomicPlan

    Raises
    ------
    ParameterError
        For bad bounds, kind, planner, radius, footprint or step, a start or goal pose outside
        the bounds or in collision, or no path within the time limit.
    """
    box = _check_bounds(bounds)
    geom = _check_obstacles(obstacles)
    if kind not in KINDS:
        raise ParameterError(f"unknown kind {kind!r}; valid kinds: {', '.join(KINDS)}")
    if planner not in NONHOLONOMIC_PLANNERS:
        valid = ", ".join(NONHOLONOMIC_PLANNERS)
        raise ParameterError(f"unknown planner {planner!r}; valid planners: {valid}")
    rho = positive(turning_radius, "turning_radius")
    time_limit = positive(time_limit, "time_limit")
    fraction = DEFAULT_SE2_RESOLUTION if resolution is None else _fraction(resolution)
    step = rho / 20.0 if step is None else positive(step, "step")
    max_iterations = _iterations(max_iterations, planner)
    body = _body(footprint, radius)
    free = _pose_checker(box, geom, body)
    q0 = _check_pose(start_pose, "start pose", free)
    q1 = _check_pose(goal_pose, "goal pose", free)
    given0, given1 = _fmt(start_pose), _fmt(goal_pose)  # as the caller wrote them

    planning_time = 0.0
    for attempt in range(_ATTEMPTS):
        seed_ompl(seed)
        found = _solve_se2(
            KINDS[kind], rho, box, free, q0, q1, PLANNERS[planner],
            fraction / _REFINE**attempt, time_limit, max_iterations, simplify, step,
        )
        planning_time += found["planning_time"]
        if found["poses"] is None:
            raise ParameterError(
                f"no {kind} path found from start pose {given0} to goal pose {given1} "
                f"by {planner} within {_budget(time_limit, max_iterations)}"
            )
        clearance = _clearance(found["poses"], box, geom, body)
        if clearance > 0:
            break
    else:
        raise ParameterError(
            f"every {kind} path found by {planner} collides between its checked states, even "
            f"at resolution {fraction / _REFINE ** (_ATTEMPTS - 1):g}"
        )
    return NonholonomicPlan(
        poses=found["poses"],
        length=found["length"],
        planning_time=planning_time,
        cusps=count_cusps(found["poses"]) if kind == "reeds-shepp" else 0,
        min_clearance=clearance if geom is not None else math.inf,
        solved=True,
        kind=kind,
        turning_radius=rho,
        planner=planner,
        waypoints=found["waypoints"],
        simplify_time=found["simplify_time"],
    )


# --- vehicle body ---------------------------------------------------------------------------


@dataclass(frozen=True)
class _Body:
    outline: np.ndarray | None  # (n, 2) body-frame vertices, or None for a disc / point
    radius: float


def _body(footprint, radius) -> _Body:
    if footprint is not None:
        if not isinstance(footprint, Polygon) or footprint.is_empty or not footprint.is_valid:
            raise ParameterError(
                f"footprint must be a valid, non-empty shapely Polygon, got {footprint!r}"
            )
        return _Body(np.asarray(footprint.exterior.coords, dtype=float)[:-1], 0.0)
    r = float(radius)
    if not math.isfinite(r) or r < 0:
        raise ParameterError(f"radius must be a finite number >= 0, got {radius!r}")
    return _Body(None, r)


def _outline_at(body: _Body, x: float, y: float, th: float) -> np.ndarray:
    c, s = math.cos(th), math.sin(th)
    bx, by = body.outline[:, 0], body.outline[:, 1]
    return np.column_stack((x + c * bx - s * by, y + s * bx + c * by))


def _pose_checker(box, geom, body: _Body) -> Callable[[float, float, float], bool]:
    xmin, ymin, xmax, ymax = box
    if body.outline is not None:

        def free(x: float, y: float, th: float) -> bool:
            pts = _outline_at(body, x, y, th)
            # The box is convex, so the polygon is inside once its vertices are.
            if pts[:, 0].min() < xmin or pts[:, 0].max() > xmax:
                return False
            if pts[:, 1].min() < ymin or pts[:, 1].max() > ymax:
                return False
            return geom is None or not geom.intersects(shapely.polygons(pts))

        return free

    r = body.radius

    def free_disc(x: float, y: float, th: float) -> bool:
        if not (xmin + r <= x <= xmax - r and ymin + r <= y <= ymax - r):
            return False
        if geom is None:
            return True
        if r == 0:
            return not shapely.intersects_xy(geom, x, y)
        # dwithin is exact for the disc (distance <= r), unlike a buffered polygon, which
        # is inscribed in the true offset and so lets the disc graze a corner.
        return not shapely.dwithin(geom, shapely.Point(x, y), r)

    return free_disc


def _clearance(poses: np.ndarray, box, geom, body: _Body) -> float:
    """Smallest distance to the obstacles over ``poses``; <= 0 if any collides or leaves."""
    xmin, ymin, xmax, ymax = box
    if body.outline is not None:
        shapes = shapely.polygons(np.stack([_outline_at(body, *q) for q in poses]))
        lo = shapely.bounds(shapes)
        if lo[:, 0].min() < xmin or lo[:, 1].min() < ymin:
            return -math.inf
        if lo[:, 2].max() > xmax or lo[:, 3].max() > ymax:
            return -math.inf
        if geom is None:
            return math.inf
        return float(shapely.distance(geom, shapes).min())
    r = body.radius
    x, y = poses[:, 0], poses[:, 1]
    if (x - r < xmin).any() or (x + r > xmax).any() or (y - r < ymin).any() or (y + r > ymax).any():
        return -math.inf
    if geom is None:
        return math.inf
    return float(shapely.distance(geom, shapely.points(poses[:, :2])).min()) - r


def _check_pose(pose, name: str, free) -> np.ndarray:
    q = np.asarray(pose, dtype=float)
    if q.shape != (3,) or not np.isfinite(q).all():
        raise ParameterError(f"{name} must be a finite (x, y, theta), got {pose!r}")
    # OMPL's SO(2) bounds are [-pi, pi): atan2 would return +pi for a heading of pi.
    q[2] = (q[2] + math.pi) % (2 * math.pi) - math.pi
    if not free(*q):
        raise ParameterError(
            f"{name} {_fmt(pose)} collides with an obstacle or leaves the bounds "
            "(with the vehicle's footprint)"
        )
    return q


# --- OMPL -----------------------------------------------------------------------------------


def _solve_se2(
    make_space, rho, box, free, q0, q1, make_planner, fraction, time_limit, max_iterations,
    simplify, step,
) -> dict:
    space = make_space(rho)
    space.setBounds(plane_bounds(box))
    ss = og.SimpleSetup(space)
    # SimpleSetup installs the space's own motion validator (ReedsShepp/DubinsMotionValidator),
    # which walks the curve, not the straight line between the two states.
    ss.setStateValidityChecker(lambda s: free(s.getX(), s.getY(), s.getYaw()))
    si = ss.getSpaceInformation()
    si.setStateValidityCheckingResolution(fraction)
    a, g = si.allocState(), si.allocState()
    _set(a, q0)
    _set(g, q1)
    ss.setStartAndGoalStates(a, g)
    # RRT* warns that Dubins curves are asymmetric. Its parent choice and rewiring both check
    # the motion parent -> child, so its paths stay feasible (only the optimality argument
    # needs symmetry); the warning would only clutter the CLI.
    quiet = ou.LogLevel.LOG_ERROR if make_space is ob.DubinsStateSpace else None
    found, exact, elapsed = _run(ss, make_planner, time_limit, max_iterations, quiet)
    out = {"planning_time": elapsed, "poses": None, "simplify_time": 0.0}
    if not (found and exact):
        return out
    path = ss.getSolutionPath()
    t0 = time.perf_counter()
    if simplify and path.getStateCount() > 2:
        og.PathSimplifier(si).reduceVertices(path)
    out["simplify_time"] = time.perf_counter() - t0
    states = path.getStates()
    waypoints = np.array([_get(s) for s in states])
    waypoints[0], waypoints[-1] = q0, q1
    out["waypoints"] = waypoints
    out["length"] = float(sum(space.distance(u, v) for u, v in itertools.pairwise(states)))
    out["poses"] = _densify(space, si, states, step, rho, q0, q1)
    return out


def _densify(space, si, states, step, rho, q0, q1) -> np.ndarray:
    scratch = si.allocState()
    poses = [_get(states[0])]

    def at(u, v, t):
        # interpolate follows the same Reeds-Shepp/Dubins curve the motion validator checked,
        # uniformly in arc length.
        space.interpolate(u, v, t, scratch)
        return _get(scratch)

    def refine(u, v, length, t0, p0, t1, p1, depth):
        # A curve of curvature <= 1/rho and length s has its chord >= 2 rho sin(s / 2 rho)
        # (Schur). A shorter chord means the car reversed in between: bisect until the cusp is
        # pinned, so that a reversal shorter than one step is still sampled and counted.
        s = (t1 - t0) * length
        chord = math.hypot(p1[0] - p0[0], p1[1] - p0[1])
        if depth >= _MAX_BISECT or chord >= 2 * rho * math.sin(s / (2 * rho)) * (1 - 1e-9):
            return
        tm = (t0 + t1) / 2
        pm = at(u, v, tm)
        refine(u, v, length, t0, p0, tm, pm, depth + 1)
        poses.append(pm)
        refine(u, v, length, tm, pm, t1, p1, depth + 1)

    for u, v in itertools.pairwise(states):
        length = space.distance(u, v)
        n = max(1, math.ceil(length / step))
        t_prev, p_prev = 0.0, _get(u)
        for j in range(1, n + 1):
            t = j / n
            p = at(u, v, t)
            refine(u, v, length, t_prev, p_prev, t, p, 0)
            poses.append(p)
            t_prev, p_prev = t, p
    out = np.array(poses)
    out[0], out[-1] = q0, q1
    return out


def _set(state, q) -> None:
    state.setXY(float(q[0]), float(q[1]))
    state.setYaw(float(q[2]))


def _get(state) -> tuple[float, float, float]:
    return (state.getX(), state.getY(), state.getYaw())
