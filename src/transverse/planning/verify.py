"""Check a recorded motion against the raw map, independently of the planner and the tracker.

The vehicle's footprint (its rectangles: bodies and wheels, from its dimensions, at the
recorded configurations) is tested against the raw obstacles, not the inflated ones the
planner used, and against the map's boundary. The check is exact at the checked samples
(shapely distances) and conservative in between. A point of a rigid convex polygon is a
fixed convex combination of its vertices, so its speed is at most the fastest vertex's;
summing, over sub-steps, the largest corner travel bounds how far any point of the
footprint moves from one checked sample to the next, and the motion is certified
collision-free when at every checked sample the clearance exceeds that travel. Between two
recorded rows of a sampled-data run the held controls are re-integrated (see
:func:`verify_motion`), so a fast turn within one control period is seen.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

from ..errors import ParameterError

__all__ = ["Verification", "footprint_clearance", "verify_motion"]

CHECK_SPACING = 0.02  # metres of corner travel between checked samples


#: an interval whose angles change by more than this (rad, summed) is re-integrated
REFINE_TURN = 0.05


def _arc_factor(turn):
    """Arc over chord for a circular arc turning by ``turn`` (>= 1), capped at a half turn."""
    half = np.minimum(np.abs(turn) / 2, np.pi / 2)
    return np.where(half > 1e-12, half / np.where(half > 1e-12, np.sin(half), 1.0), 1.0)


def _corner_travel(vehicle, t0, t1, q0, q1, controls, substeps):
    """Largest corner travel over each interval [t0, t1] (k,), the controls held: RK4 of
    the vehicle's own kinematics in ``substeps`` steps, all intervals at once."""
    h = (t1 - t0) / substeps
    x = q0
    corners = np.stack(vehicle.outlines(x), axis=1)
    travel = np.zeros(len(t0))
    for i in range(substeps):  # a few sub-steps, each over every interval at once
        nxt = vehicle.advance(x, controls, h, 1)
        if i == substeps - 1:
            nxt = q1  # the recorded end (RK4 of the run itself)
        after = np.stack(vehicle.outlines(nxt), axis=1)
        chord = np.linalg.norm(after - corners, axis=-1).max(axis=(-2, -1))
        travel += chord * _arc_factor(np.abs(nxt[:, 2:] - x[:, 2:]).sum(axis=-1))
        x, corners = nxt, after
    return travel


@dataclass(frozen=True)
class Verification:
    """The independent check of a motion.

    Attributes
    ----------
    collision_free : bool
        Certified: every footprint rectangle stays clear of the raw obstacles and inside the
        map's bounds, at the checked samples and (by the corner-travel bound) in between.
    min_clearance : float
        Smallest distance from the footprint to an obstacle or the boundary at the checked
        samples, metres (0 when touching or overlapping).
    worst_time : float
        When that smallest clearance happened.
    travel_between_checks : float
        The largest corner travel between consecutive checked samples (the margin the
        certificate needs).
    checked_samples : int
    max_constraint_residual : float
        The vehicle's no-slip constraints recomputed from the recorded motion.
    """

    collision_free: bool
    min_clearance: float
    worst_time: float
    travel_between_checks: float
    checked_samples: int
    max_constraint_residual: float


def footprint_clearance(vehicle, q, obstacles, bounds) -> np.ndarray:
    """Distance from the footprint at each configuration to the obstacles or the boundary.

    Parameters
    ----------
    vehicle : Vehicle
    q : (..., dim) array
    obstacles : shapely geometry or None
    bounds : (xmin, ymin, xmax, ymax)

    Returns
    -------
    (...) array
        0 where any polygon of the footprint touches or overlaps an obstacle or is not
        strictly inside the bounds.
    """
    q = np.asarray(q, dtype=float)
    outlines = vehicle.outlines(q)
    polys = np.stack([shapely.polygons(p) for p in outlines], axis=-1)  # (..., bodies)
    box = shapely.box(*bounds)
    inside = shapely.contains_properly(box, polys)
    dist = shapely.distance(polys, box.exterior)
    if obstacles is not None and not obstacles.is_empty:
        shapely.prepare(obstacles)
        dist = np.minimum(dist, shapely.distance(polys, obstacles))  # 0 when touching
    return np.where(inside, dist, 0.0).min(axis=-1)


def verify_motion(vehicle, t, q, obstacles, bounds, controls=None,
                  substeps: int = 8) -> Verification:
    """Check the motion (t, q) of ``vehicle`` against raw ``obstacles`` inside ``bounds``.

    Parameters
    ----------
    vehicle : Vehicle
    t : (T,) array
    q : (T, dim) array
        Recorded configurations, in the world frame.
    obstacles : shapely geometry
        The raw (not inflated) obstacles.
    bounds : (xmin, ymin, xmax, ymax)
    controls : (T, m) array, optional
        The controls held from each row to the next (a sampled-data run). An interval in
        which the angles change by more than ``REFINE_TURN`` is then re-integrated with
        the vehicle's own kinematics in ``substeps`` RK4 steps and the corners' travel
        summed over those, so a fast turn between two rows is not mistaken for a short
        chord. Without it the rows are taken as dense.

    Notes
    -----
    Under held controls a unicycle's points move on circular arcs, and a chord of an arc
    turning by d is shorter than the arc by the factor sin(d/2)/(d/2); each chord is divided
    by that factor, d being the sum of the changes of the angles over the (sub-)interval
    (for the car and trains, whose motion under held controls is not exactly an arc, the
    same factor is a second-order correction over intervals turning by at most
    ``REFINE_TURN``).
    """
    t = np.asarray(t, dtype=float)
    q = np.asarray(q, dtype=float)
    if len(t) < 2:
        raise ParameterError("a motion to verify needs at least two samples")
    corners = np.stack(vehicle.outlines(q), axis=1)  # (T, bodies, k, 2)
    chord = np.linalg.norm(np.diff(corners, axis=0), axis=-1).max(axis=(1, 2))  # (T-1,)
    # every coordinate after (x, y) is an angle; a body turns by at most their changes' sum
    turn = np.abs(np.diff(q[:, 2:], axis=0)).sum(axis=-1)
    step = chord * _arc_factor(turn)
    if controls is not None:
        fast = np.flatnonzero(turn > REFINE_TURN)
        if fast.size:
            step[fast] = _corner_travel(vehicle, t[fast], t[fast + 1], q[fast], q[fast + 1],
                                        np.asarray(controls, dtype=float)[fast], substeps)
    travel = np.concatenate([[0.0], np.cumsum(step)])
    # checked samples: about every CHECK_SPACING of corner travel, and the last one
    marks = np.unique(np.searchsorted(travel, np.arange(0.0, travel[-1], CHECK_SPACING)))
    marks = np.union1d(marks, [len(t) - 1])
    gaps = np.diff(travel[marks])  # travel from each checked sample to the next
    dist = footprint_clearance(vehicle, q[marks], obstacles, bounds)
    worst = int(np.argmin(dist))
    margin = dist[:-1] - gaps
    certified = bool(np.all(margin > 0) and dist[-1] > 0)
    residual = vehicle.constraint_residual(t, q)
    return Verification(
        collision_free=certified,
        min_clearance=float(dist[worst]),
        worst_time=float(t[marks[worst]]),
        travel_between_checks=float(gaps.max()) if len(gaps) else 0.0,
        checked_samples=len(marks),
        max_constraint_residual=float(np.abs(residual).max()),
    )
