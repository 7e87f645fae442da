"""Initial angles chosen by a short look-ahead of the tracker's own kinematic loop.

:meth:`~transverse.trackers.transverse.TransverseTracker.initial_alpha` takes the angles of
least initial error; on a symmetric start (the robot on the reference) several tie, and they
differ in what follows. The angles of the closed loop move on the torus towards a stable
state of the reference's motion (a car driving forward settles behind the reference point,
as a trailer would), and from some starts they first travel far and fast: a car's kinematic
tracker can ask for 10 times the steering rate it needs from another start of the same
initial error (docs/mathematics.md section 17).
"""

from __future__ import annotations

import numpy as np

from ..functions.torus import default_points_per_axis, grid_minima, torus_grid
from .sampling import predict_pose, reference_arrays

__all__ = ["initial_alpha_for"]


def initial_alpha_for(tracker, reference, q, t0: float | None = None, *,
                      horizon: float = 2.0, period: float = 0.02,
                      spread: float = 1e-3) -> np.ndarray:
    """Angles to start one robot on ``reference`` from q, chosen by a short look-ahead.

    The candidates are the local minima of the initial error on a torus grid (its eight
    best); from each, and from it moved by +-``spread`` on each angle (so that an unstable
    state shows), the tracker's own kinematic closed loop runs for ``horizon`` seconds on
    the reference (midpoint rule, ``period``); the candidate whose largest angle rate is
    smallest wins, the one with least initial error among those within 10 % of it.

    Starts the run (:meth:`Tracker.start_on`: the tube's funnel) at t0. For a robot's
    physics run, where the controller may start in any state: the error bound after the
    transient is the same for every start.

    Parameters
    ----------
    tracker : TransverseTracker
        (Not annotated: that module calls this one.)
    reference : Reference
    q : (dim,) array
        The robot's configuration at t0.
    t0 : float, optional
        Default the reference's start.
    horizon, period, spread : float
        Look-ahead seconds, its control period, the perturbation (rad).

    Returns
    -------
    (n_angles,) array
    """
    q, t0, pose0 = tracker.start_on(reference, q, t0)
    k = tracker.n_angles
    per_axis = default_points_per_axis(k, 1024)
    grid = torus_grid(k, per_axis)
    data = tracker._cost_data(q[None, :], pose0[None, :])
    cost = tracker._alpha_cost(data, np.zeros(1, dtype=int), grid[None])[0]
    found = np.flatnonzero(grid_minima(cost, k, per_axis))
    found = found[np.argsort(cost[found], kind="stable")][:8]
    if len(found) == 1:
        return tracker.with_start_size(grid[found[0]])
    candidates = tracker.with_start_size(grid[found])
    k = candidates.shape[-1]  # the controller's state: the angles, and an adaptive size
    shifts = np.concatenate([np.zeros((1, k)), spread * np.eye(k), -spread * np.eye(k)])
    shifts[:, tracker.n_angles:] = 0.0  # the angles are spread, not the size
    alpha = (shifts[:, None, :] + candidates[None]).reshape(-1, k)
    batch = len(alpha)
    qb = np.broadcast_to(q, (batch, q.shape[-1])).copy()
    end = t0 + horizon
    if reference.duration is not None:
        end = min(end, float(reference.t_end))
    steps = max(1, int((end - t0) / period))
    times = t0 + np.arange(steps) * period
    pose, twist = reference_arrays(reference.at(times))
    veh = tracker.vehicle
    peak = np.zeros(batch)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        for i in range(steps):
            p = np.broadcast_to(pose[i], (batch, 3))
            tw = np.broadcast_to(twist[i], (batch, 3))
            w, rate = tracker.held_controls(times[i], qb, alpha, p, tw, period)
            qb = veh.advance(qb, veh.saturate(w), period / 2, 2)
            alpha = alpha + rate * period
            fast = np.max(np.abs(rate[..., :tracker.n_angles]), axis=-1)
            ok = (np.isfinite(fast) & np.all(np.isfinite(qb), axis=-1)
                  & tracker.in_domain(qb, predict_pose(p, tw, period)))
            peak = np.where(ok, np.maximum(peak, fast), np.inf)
    score = np.max(peak.reshape(len(shifts), len(found)), axis=0)
    best = int(np.argmax(score <= 1.1 * np.min(score))) if np.isfinite(
        np.min(score)) else 0
    return candidates[best].copy()
