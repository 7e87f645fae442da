"""Section 6 of the seed: a holonomic plan made feasible by one closed-loop integration,
within the vehicle's limits.

1. Inflate the map's obstacles by the vehicle's footprint radius (about the tracked point),
   plus the precision (the tube the tracker guarantees), plus a margin.
2. Plan a path among the inflated obstacles (OMPL) and make it curvature-continuous inside
   their free space: for a point, with its corners rounded (the seed's section 6; the
   reference turns on the spot at the ends); for a car or a train, along Dubins curves of a
   radius its steering and hitches can follow with room for the tube (neither can carry a
   turn on the spot, or a corner tighter than those angles allow, at any precision within
   its limits).
   Time it within a share of the vehicle's limits (:mod:`.timing`).
3. Simulate the vehicle, in the world frame with its own kinematics, tracking that reference
   with the transverse tracker of the chosen precision at the control rate. The vehicle's
   integrated motion is the output: admissible by construction, within its limits by the
   tracker's design, and, where the run holds the precision (it is timed slower until it
   does), within the precision of the plan, which kept footprint + precision + margin away
   from every obstacle: collision-free.
4. Check it independently (:mod:`.verify`): the real footprint against the raw obstacles, and
   the no-slip constraints recomputed from the recorded motion.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import shapely

from .._validate import check_precision, positive
from ..errors import ParameterError, TransverseError
from ..references import Reference
from ..simulate import Result, simulate
from ..trackers import Tracker
from ..vehicles import Vehicle, make_vehicle
from .curves import TRANSITION, RoundedPath, dubins_path, round_corners
from .geometric import GeometricPlan, plan_path
from .maps import Map
from .nonholonomic import plan_nonholonomic
from .timing import LIMIT_SHARE, PlanLimits, time_path
from .verify import Verification, verify_motion

__all__ = ["PlanResult", "dubins_radius", "footprint_radius", "plan"]

REVERSAL_SPEED = 1e-3  # m/s: a sign change of v counts as a reversal only beyond this

#: a plan the tracker cannot carry at the precision is slowed by this factor ...
SLOWER = 0.7
#: the Dubins route plans among obstacles inflated by this share of its turning radius more
DUBINS_SLACK = 0.05
#: the plan is judged after this many seconds (the tube's point settles about the plan)
PLAN_TRANSIENT = 5.0
#: look-ahead of the initial angles' choice: seconds, and the perturbation (rad)
LOOK_AHEAD = 4.0
LOOK_AHEAD_SPREAD = 0.02
#: ... at most this many times
SLOWDOWNS = 4
#: the Dubins route's turns use these shares of the steering limit (the tube the rest),
#: the gentlest that finds a path
STEER_SHARES = (0.5, 0.7)


def footprint_radius(vehicle: Vehicle) -> float:
    """Radius of a disc about the tracked point that covers the vehicle in any configuration.

    A bound by the triangle inequality along the train: each polygon of the outline is rigid
    with respect to an anchor (an axle midpoint), and the anchor is at most the sum of the
    links between it and the tracked axle away from it; a car's steered wheel turns about
    its own centre, which is rigid with respect to the tractor's axle. The anchors are
    found, not assumed: distances that do not change with the vehicle's angles (checked on
    random configurations); of the valid anchors the one giving the smaller bound is used.
    """
    dim = vehicle.dim
    rng = np.random.default_rng(0)
    # configurations: straight, and random angles inside the domain (|angles| < pi/2)
    qs = np.zeros((9, dim))
    qs[1:, 2:] = rng.uniform(-1.4, 1.4, (8, dim - 2))
    axles = vehicle.axles(qs)
    hitches = list(vehicle.hitches)
    # chain distance from each axle (tractor first) to the tracked one (the last)
    reach = [float(sum(hitches[i:])) for i in range(len(axles))]
    anchors = list(zip(axles, reach, strict=True))
    radius = 0.0
    for poly in vehicle.outlines(qs):  # (9, k, 2) each: a few polygons
        best = np.inf
        # a polygon rigid with an axle, or turning about its own centre (a steered wheel)
        # while that centre is rigid with an axle
        centre = poly.mean(axis=1)
        spin = np.linalg.norm(poly - centre[:, None, :], axis=-1)
        for point, chain in anchors:
            d = np.linalg.norm(poly - point[:, None, :], axis=-1)  # (9, k)
            if np.allclose(d, d[0], atol=1e-9):
                best = min(best, chain + float(d[0].max()))
            c = np.linalg.norm(centre - point, axis=-1)
            if np.allclose(c, c[0], atol=1e-9) and np.allclose(spin, spin[0], atol=1e-9):
                best = min(best, chain + float(c[0]) + float(spin[0].max()))
        radius = max(radius, best)
    return radius


@dataclass
class PlanResult:
    """A planned and integrated motion, and its independent check.

    Attributes
    ----------
    map : Map
        The raw map.
    start, goal : (3,) arrays
        Poses (x, y, theta) of the tracked point.
    inflation : float
        Footprint radius + precision + margin: how far the plan keeps from the obstacles.
    geometric : GeometricPlan
        The planner's path: a point's polyline, or the Dubins curves' points.
    path : RoundedPath
        The curvature-continuous path the reference follows.
    margin : float
        The extra clearance asked for, metres.
    reference : Reference
        The timed plan.
    run : Result
        The vehicle's closed-loop motion (the output).
    verification : Verification
    timings : dict
        Seconds: ``plan``, ``feasibility`` (choosing the tube and speed), ``integrate``,
        ``verify``, ``total``.
    route : str
        "point" or "dubins" (see :func:`plan`).
    speed : float
        The top speed the plan was timed with (m/s): the one asked, or lower where the
        tracker could not carry that within the limits.
    attempts : list of dict
        Each timing tried, fastest first: its top ``speed`` and the run's
        ``max_error_after_transient`` and ``max_deviation_from_plan``, or ``failed`` (why).
    """

    map: Map
    start: np.ndarray
    goal: np.ndarray
    inflation: float
    margin: float
    geometric: GeometricPlan
    path: RoundedPath
    reference: Reference
    run: Result
    verification: Verification
    timings: dict = field(default_factory=dict)
    route: str = "point"
    speed: float | None = None
    attempts: list = field(default_factory=list)

    @property
    def vehicle(self) -> Vehicle:
        return self.run.vehicle

    def metrics(self) -> dict:
        """JSON-ready figures (``metrics.json`` of ``transverse plan``)."""
        run, ver = self.run, self.verification
        tracked = run.tracked
        step = np.hypot(*np.diff(tracked[:, :2], axis=0).T)
        v = run.controls[:, 0]
        moving = np.abs(v) > REVERSAL_SPEED
        signs = np.sign(v[moving])
        reversals = int(np.count_nonzero(signs[1:] != signs[:-1]))
        error, deviation = _judge(run, shapely.LineString(self.path.polyline()))
        end = tracked[-1]
        heading_err = (end[2] - self.goal[2] + math.pi) % (2 * math.pi) - math.pi
        goal_err = float(np.hypot(*(end[:2] - self.goal[:2])))
        tr = run.tracker
        tracked_run = run.metrics()
        return {
            "map": self.map.name,
            "start": self.start.tolist(),
            "goal": self.goal.tolist(),
            "precision": tr.precision,
            "margin": self.margin,
            "inflation": self.inflation,
            "time": float(run.t[-1] - run.t[0]),
            "length": float(step.sum()),
            "plan_length": self.path.length,
            "reversals": reversals,
            "min_clearance": ver.min_clearance,
            "collision_free": ver.collision_free,
            "max_deviation_from_plan": deviation,
            "max_tracking_error": float(run.errors.position.max()),
            "goal_position_error": goal_err,
            "goal_heading_error": float(abs(heading_err)),
            "goal_reached": goal_err <= tr.precision,
            "max_constraint_residual": ver.max_constraint_residual,
            "max_abs_controls": {c: float(np.abs(run.controls[:, i]).max())
                                 for i, c in enumerate(run.vehicle.control_names)},
            "limits": run.vehicle.limits.as_dict(),
            "limit_violations": tracked_run["limit_violations"],
            "planner": self.geometric.planner,
            "timings": dict(self.timings),
            "vehicle": run.vehicle.describe(),
            "controller": tr.describe(),
            "rate": run.rate,
            "route": self.route,
            "plan_speed": self.speed,
            "max_error_after_transient": error,
            "transient": PLAN_TRANSIENT,
            "held": error <= tr.precision,
            "attempts": list(self.attempts),
        }

    def to_csv(self, path) -> None:
        """``trajectory.csv``, as for ``transverse track``."""
        self.run.to_csv(path)

    def plot(self, path=None, **kwargs):
        """Map, plan, tube and the vehicle's outlines (see plotting.plot_plan)."""
        from ..plotting import plot_plan

        return plot_plan(self, path, **kwargs)

    def to_mcap(self, path) -> None:
        """The run as a recording Foxglove opens (:meth:`Result.to_mcap`), with the map on
        ``/map`` as an occupancy grid."""
        from ..mcap_recording import write_mcap

        write_mcap(self.run, path, world=self.map)

    def write(self, directory, *, mcap: bool = False) -> list[Path]:
        """``trajectory.csv``, ``metrics.json`` and ``plan.png`` (and ``run.mcap`` with
        ``mcap``), all or none."""
        from ..report import strict_json, write_files

        metrics = self.metrics()
        writers = {
            "trajectory.csv": self.to_csv,
            "metrics.json": lambda p: p.write_text(strict_json(metrics)),
            "plan.png": self.plot,
        }
        if mcap:
            writers["run.mcap"] = self.to_mcap
        return write_files(directory, writers)


def plan(world: Map, start, goal, vehicle: str | Vehicle = "unicycle", *,
         precision: float = 0.2, margin: float = 0.1, planner: str = "rrtstar",
         time_limit: float = 0.3, seed: int | None = 0, speed: float = 1.0,
         accel: float = 1.0, lateral_accel: float = 1.0, corner_radius: float = 1.0,
         heading="tangent", rate: float | None = 100.0, hold: float = 3.0,
         route: str | None = None, transition: float = TRANSITION,
         share: float = LIMIT_SHARE, **vehicle_params) -> PlanResult:
    """Plan for a point, then track the plan: a feasible motion from ``start`` to ``goal``,
    within the vehicle's limits.

    Parameters
    ----------
    world : Map
        The raw map.
    start, goal : (x, y, theta)
        Poses of the vehicle's tracked point (the last axle of a train).
    vehicle : str or Vehicle
        "unicycle", "car", "unicycle-trailers", ... (extra keywords go to its constructor).
    precision : float
        The tracker's bound on the position error after the transient; the plan keeps
        ``footprint radius + precision + margin`` from every obstacle.
    margin : float
        Extra clearance, metres (>= 0).
    planner, time_limit, seed
        The planner (see :func:`.geometric.plan_path`; the Dubins route uses OMPL's RRT*
        unless ``planner`` is "rrtconnect").
    speed, accel, lateral_accel, corner_radius, heading, hold, transition, share
        The timing of the plan (see :func:`.timing.timed_reference`): ``speed`` is the
        top speed asked; the plan keeps ``share`` of each of the vehicle's limits
        (:class:`.timing.PlanLimits`).
    rate : float or None
        Control rate of the sampled-data loop (Hz; the midpoint hold) and the tracker's
        design rate; None for the continuous loop (the tracker designed for 100 Hz).
    route : "point", "dubins" or None
        "point": OMPL plans for a point and the corners are rounded (the seed's section 6);
        the reference turns on the spot to the start and goal headings. "dubins": OMPL plans
        Dubins curves among the same inflated obstacles, of the largest turning radius of
        :data:`STEER_SHARES` that finds a path (:func:`dubins_radius`): the reference is
        then one a car can carry within its limits, which a point plan is not (a car cannot
        carry a turn on the spot at any precision, nor a corner tighter than its steering;
        nor can a train's last trailer, nor one tighter than its hitches allow). Default:
        "point" for a unicycle, "dubins" for the others.

    The tracker holds its precision by design only where its vehicle's limits leave room
    for its tube; the plan is therefore judged by the closed loop it integrates: if the
    vehicle's position error after PLAN_TRANSIENT s exceeds ``precision``, or its distance
    from the plan ever exceeds ``precision + margin`` (the clearance the plan kept), the
    plan is timed again with its top speed and its shares of the limits SLOWER times lower,
    at most SLOWDOWNS times, and the run that held (or else the one closest to holding:
    ``metrics()["held"]`` False) is the result. ``attempts`` records each.

    Raises
    ------
    ParameterError
        Start or goal outside the map, in collision with the inflated obstacles, or no path.
    DomainError, NonFiniteError
        The tracker could not follow the plan at any speed tried (the message says so).
    """
    tic = time.perf_counter()
    if isinstance(vehicle, str):
        vehicle = make_vehicle(vehicle, **vehicle_params)
    elif vehicle_params:
        raise ParameterError(f"vehicle parameters {sorted(vehicle_params)} given with a "
                             f"vehicle object")
    precision = check_precision(precision)
    speed = positive(speed, "speed")
    if not (margin >= 0 and math.isfinite(margin)):
        raise ParameterError(f"margin must be a non-negative length, got {margin!r}")
    if rate is not None:
        rate = positive(rate, "rate")
    if route is None:
        route = "point" if vehicle.kind == "unicycle" else "dubins"
    if route not in ("point", "dubins"):
        raise ParameterError(f"route must be 'point' or 'dubins', got {route!r}")
    if route == "dubins" and heading != "tangent":
        raise ParameterError("a fixed heading needs route='point' (a Dubins path is driven "
                             "along its tangent)")
    start, goal = _pose(start, "start"), _pose(goal, "goal")
    footprint = footprint_radius(vehicle)
    radius = footprint + precision + margin
    for name, pose in (("start", start), ("goal", goal)):
        xmin, ymin, xmax, ymax = world.bounds
        if not (xmin <= pose[0] <= xmax and ymin <= pose[1] <= ymax):
            raise ParameterError(f"{name} ({pose[0]:g}, {pose[1]:g}) is outside the map "
                                 f"{world.name}'s bounds {list(world.bounds)}")
        room = float(world.clearance(pose[:2]))
        if room <= radius:
            raise ParameterError(
                f"{name} ({pose[0]:g}, {pose[1]:g}) is {room:.3g} m from an obstacle or "
                f"the boundary; the {vehicle.kind} needs {radius:.3g} m (footprint radius "
                f"{footprint:.3g} + precision {precision:g} + margin {margin:g})")
    free = world.free_space(radius)
    pieces = shapely.get_parts(free)
    start_piece = pieces[shapely.intersects(pieces, shapely.Point(start[:2]))]
    if len(start_piece) and not shapely.intersects(start_piece[0], shapely.Point(goal[:2])):
        raise ParameterError(
            f"no path exists from ({start[0]:g}, {start[1]:g}) to ({goal[0]:g}, "
            f"{goal[1]:g}) on {world.name}: the free space for the {vehicle.kind} "
            f"(clearance {radius:.3g} m) separates them")
    inflated = world.inflated(radius)
    if route == "point":
        geometric = plan_path(inflated.bounds, inflated.union, start[:2], goal[:2],
                              planner=planner, time_limit=time_limit, seed=seed)
        path = round_corners(geometric.path, corner_radius, free, transition)
    else:
        geometric, path = _dubins_plan(world, radius, free, start, goal, vehicle, planner,
                                       time_limit, seed, transition)
    timing = {"accel": accel, "lateral_accel": lateral_accel, "start_heading": start[2],
              "goal_heading": goal[2], "heading": heading, "hold": hold,
              "name": f"plan on {world.name}"}
    planned = time.perf_counter()

    q0 = np.zeros(vehicle.dim)
    q0[:2] = start[:2]
    for i in vehicle.heading_indices:
        q0[i] = start[2]
    q0[:2] += q0[:2] - vehicle.tracked_pose(q0)[:2]  # a train: its last axle at the start
    plan_line = shapely.LineString(path.polyline())
    attempts, kept, failure = [], None, None
    for attempt in range(SLOWDOWNS + 1):
        # each attempt slower: the top speed and every share of the limits
        limits = PlanLimits.from_vehicle(vehicle, share * SLOWER**attempt)
        top = speed * SLOWER**attempt
        top = top if limits.speed is None else min(top, limits.speed)
        reference = time_path(path, speed=top, limits=limits, **timing)
        try:
            run = _track(vehicle, precision, rate, reference, q0)
        except TransverseError as err:
            attempts.append({"speed": top, "failed": str(err)})
            failure = err
            continue
        error, deviation = _judge(run, plan_line)
        attempts.append({"speed": top, "max_error_after_transient": error,
                         "max_deviation_from_plan": deviation})
        if kept is None or error < kept[1]:
            kept = (reference, error, top, run)
        if error <= precision and deviation <= precision + margin:
            break
    if kept is None:
        raise type(failure)(f"tracking the plan failed at every speed from "
                            f"{attempts[0]['speed']:.3g} down to {top:.3g} m/s; at the last: "
                            f"{failure}") from None
    reference, _, top, run = kept
    integrated = time.perf_counter()
    verification = verify_motion(vehicle, run.t, run.q, world.union, world.bounds,
                                 controls=None if run.rate is None else run.controls)
    done = time.perf_counter()
    timings = {"plan": planned - tic, "integrate": integrated - planned,
               "verify": done - integrated, "total": done - tic}
    return PlanResult(world, start, goal, radius, float(margin), geometric, path, reference,
                      run, verification, timings, route=route, speed=top, attempts=attempts)


def _track(vehicle, precision, rate, reference, q0) -> Result:
    """The vehicle's closed loop on the plan, from q0 on it."""
    tracker = Tracker.for_vehicle(vehicle, precision, rate=rate)
    # of the angles that tie for the least initial error, those whose transient is quiet:
    # a look-ahead of the kinematic loop long enough to see an unstable rest of the angles
    # leave it (from a 2 s one, a unicycle starting a plan rested on the reference's front
    # side and swung to the back at 6 s, 0.6 m off)
    alpha0 = tracker.initial_alpha_for(reference, q0, horizon=LOOK_AHEAD,
                                       spread=LOOK_AHEAD_SPREAD)
    try:
        return simulate(tracker, reference, q0, rate=rate, midpoint=rate is not None,
                        alpha0=alpha0)
    except TransverseError as err:
        raise type(err)(f"tracking the plan failed: {err}") from None


def _judge(run: Result, plan_line) -> tuple[float, float]:
    """The run's largest position error after PLAN_TRANSIENT and its largest distance from
    the plan (the safety argument's figure) over the whole run."""
    after = run.t >= run.t[0] + PLAN_TRANSIENT
    error = float(run.errors.position[after].max(initial=0.0))
    deviation = float(shapely.distance(shapely.points(run.tracked[:, :2]), plan_line).max())
    return error, deviation


def dubins_radius(vehicle: Vehicle, transition: float = TRANSITION,
                  steer_share: float = STEER_SHARES[-1]) -> float:
    """The Dubins route's turning radius for the tracked point: its turns then peak at the
    curvature of a steady turn that keeps every bounded angle within ``steer_share`` of its
    limit (:func:`.timing.dubins_path`: the peak is about 1 / ((1 - transition) radius)),
    which leaves the tracker's tube the rest.

    A car's steering angle (pi/4 if unlimited) asks of its rear axle a radius of at least
    L / tan(steer_share max_steer). On a steady turn a train's axles lie on circles, R_i^2 =
    R_{i-1}^2 - d_i^2 from the tractor's R_0, with hitch angles tan beta_i = d_i / R_i, so
    each hitch (max_hitch, pi/4 if unlimited) asks R_i >= d_i / tan(steer_share max_hitch);
    the tracked point is the last axle.
    """
    hitches = list(getattr(vehicle, "hitches", ()))
    lim = vehicle.limits
    need = 0.0  # the tracked point's radius, squared
    if "steer" in vehicle.config_names:
        steer = math.pi / 4 if lim.max_steer is None else lim.max_steer
        need = max(need, (vehicle.wheelbase / math.tan(steer_share * steer)) ** 2
                   - sum(d * d for d in hitches))
    if hitches:
        hitch = math.pi / 4 if lim.max_hitch is None else lim.max_hitch
        for i, d in enumerate(hitches):
            need = max(need, (d / math.tan(steer_share * hitch)) ** 2
                       - sum(e * e for e in hitches[i + 1:]))
    if need <= 0:
        raise ParameterError(f"a {vehicle.kind} has no turning radius to plan Dubins curves "
                             f"with: use route='point'")
    return math.sqrt(need) / (1.0 - transition)


def _dubins_plan(world: Map, radius: float, free, start, goal, vehicle, planner, time_limit,
                 seed, transition):
    """The Dubins route: OMPL's Dubins curves for the tracked point among the obstacles
    inflated by ``radius``, made curvature-continuous and checked again against that free
    space. The gentlest turns first (STEER_SHARES): a car's tracker holds the precision on
    turns at half its steering limit at 1 m/s, on turns at 0.7 of it only at about half that
    speed (measured on the example maps). Each is planned with DUBINS_SLACK x its radius of
    extra clearance first (the turns' transitions bend the curve off the arcs towards their
    corners, by up to ~5 % of the radius for a quarter turn), then without."""
    name = "rrtconnect" if planner == "rrtconnect" else "rrtstar"
    tries = [(share, slacked, time_limit) for share in STEER_SHARES
             for slacked in (True, False)]
    # where no radius found a path in time (a tight map on a busy machine: the budget is
    # wall-clock time), the tightest again with twice and four times the time
    tries += [(STEER_SHARES[-1], False, time_limit * 2**k) for k in (1, 2)]
    failure, found_one = None, False
    for share, slacked, budget in tries:
        if budget > time_limit and found_one:
            break  # a path was found but left the free space: more time will not help
        R = dubins_radius(vehicle, transition, share)
        inflated = world.inflated(radius + (DUBINS_SLACK * R if slacked else 0.0))
        try:
            found = plan_nonholonomic(inflated.bounds, inflated.union, start, goal,
                                      kind="dubins", turning_radius=R, planner=name,
                                      time_limit=budget, seed=seed)
        except ParameterError as err:
            failure = err
            continue
        found_one = True
        path = dubins_path(found.waypoints, R, transition, free)
        if free.covers(shapely.LineString(path.polyline(0.01))):
            geometric = GeometricPlan(path=found.poses[:, :2], length=found.length,
                                      planning_time=found.planning_time,
                                      simplify_time=found.simplify_time,
                                      planner=f"dubins {found.planner}", solved=True,
                                      exact=True, raw_path=found.waypoints[:, :2])
            return geometric, path
        failure = ParameterError(
            f"the Dubins path (turning radius {R:.3g} m) with its curvature transitions "
            f"leaves the free space of {world.name} inflated by {radius:.3g} m; try another "
            f"seed or a smaller margin")
    if not found_one:
        raise ParameterError(
            f"{failure}: the {vehicle.kind}'s plan drives forward along Dubins curves of "
            f"radius {dubins_radius(vehicle, transition, STEER_SHARES[-1]):.3g} m or more "
            f"(turns it can carry within its limits); a goal reachable only by reversing "
            f"is beyond this planner") from None
    raise failure


def _pose(value, name: str) -> np.ndarray:
    try:
        pose = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be x,y,theta, got {value!r}") from None
    if pose.shape != (3,) or not np.all(np.isfinite(pose)):
        raise ParameterError(f"{name} must be three finite numbers x,y,theta, got {value!r}")
    pose[2] = (pose[2] + math.pi) % (2 * math.pi) - math.pi  # any number of turns: the same
    return pose
