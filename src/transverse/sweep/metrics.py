"""Per-robot figures of a run, as arrays over its robots: a sweep's metric columns.

:meth:`Result.metrics <transverse.simulate.Result.metrics>` summarises a batch as one robot
(the worst); a sweep batches cases that differ only in their start, so each robot's figures
are needed. They are computed here the way ``Result.metrics`` computes them for one robot,
with the robots as the last axis of every array (no loop over robots).
"""

from __future__ import annotations

import numpy as np

from ..simulate import LIMIT_TOLERANCE, limit_checks

__all__ = ["METRICS", "robot_metrics"]

METRICS = {
    "max_position_error": "largest position error after the transient, m",
    "rms_position_error": "RMS position error after the transient, m",
    "max_heading_error": "largest |heading error| after the transient, rad",
    "settling_time": "time after which the error stays within the bound, s (NaN: never)",
    "control_effort": "integral of |w|^2 over the run (the delivered controls)",
    "max_abs_v": "largest |v| delivered, m/s",
    "max_abs_omega": "unicycle: largest |omega| delivered, rad/s",
    "max_abs_steer_rate": "car: largest |steer rate| delivered, rad/s",
    "max_limit_fraction": "largest commanded quantity over its limit, among the limits",
    "binding_limit": "the limit of max_limit_fraction",
    "limit_violations": "samples beyond a limit (summed over the limits)",
    "saturated_fraction": "physics: fraction of samples with an actuator saturated",
    "max_slip": "physics: largest wheel or axle slip after the transient, m/s",
}
"""The metric columns (besides ``status`` and ``holds``) and their meaning."""


def _robots(a: np.ndarray, batch: bool) -> np.ndarray:
    """(T, [N,] ...) as (T, N, ...): one robot as a batch of one."""
    return a if batch else a[:, None]


def robot_metrics(result, transient: float) -> dict[str, np.ndarray]:
    """Each robot's figures, judged after ``transient`` seconds.

    Parameters
    ----------
    result : Result
        A kinematic run of N robots (q of shape (T, N, dim)) or of one robot (a
        :class:`~transverse.physics.PhysicsResult` too).
    transient : float
        Seconds from the start after which the error is judged.

    Returns
    -------
    dict
        ``holds``, ``status`` ("held", "not held", "failed": a command beyond a limit, as
        in ``metrics.json``) and the :data:`METRICS`, each an array of shape (N,).
    """
    t = result.t
    batch = result.batch
    pos = _robots(result.errors.position, batch)            # (T, N)
    head = _robots(result.errors.heading, batch)
    w = _robots(result.controls, batch)                     # (T, N, m)
    commanded = _robots(result.commanded, batch)
    q = _robots(result.q, batch)
    n = pos.shape[1]
    bound = result.bound()
    after = t >= t[0] + float(transient)
    pa, ha = pos[after], head[after]
    holds = np.all(pa <= bound[after, None], axis=0)
    above = pos > bound[:, None]
    last_above = np.where(above.any(axis=0), len(t) - 1 - np.argmax(above[::-1], axis=0), -1)
    settled = last_above < len(t) - 1
    settling = np.where(settled, t[np.minimum(last_above + 1, len(t) - 1)] - t[0], np.nan)
    dt = np.diff(t)
    effort = np.sum(np.sum(w[:-1] ** 2, axis=-1) * dt[:, None], axis=0)
    veh = result.vehicle
    checks = limit_checks(veh, t, commanded, q)
    names = list(checks)
    if names:
        peaks = np.stack([value.reshape(len(value), n).max(axis=0) / limit
                          for value, limit in checks.values()])         # (L, N)
        violations = sum(np.count_nonzero(value.reshape(len(value), n)
                                          > limit * (1 + LIMIT_TOLERANCE), axis=0)
                         for value, limit in checks.values())
        fraction = peaks.max(axis=0)
        binding = np.array(names, dtype=object)[peaks.argmax(axis=0)]
    else:
        violations = np.zeros(n, dtype=int)
        fraction, binding = np.full(n, np.nan), np.full(n, None, dtype=object)
    status = np.where(violations > 0, "failed", np.where(holds, "held", "not held"))
    out = {
        "status": status.astype(object),
        "holds": holds,
        "max_position_error": pa.max(axis=0),
        "rms_position_error": np.sqrt(np.mean(pa ** 2, axis=0)),
        "max_heading_error": np.abs(ha).max(axis=0),
        "settling_time": settling,
        "control_effort": effort,
        "max_limit_fraction": fraction,
        "binding_limit": binding,
        "limit_violations": np.asarray(violations, dtype=float),
        "saturated_fraction": np.full(n, np.nan),
        "max_slip": np.full(n, np.nan),
    }
    for i, name in enumerate(veh.control_names):
        out[f"max_abs_{name}"] = np.abs(w[..., i]).max(axis=0)
    saturated = getattr(result, "saturated", None)
    if saturated is not None:  # a physics run: one robot
        out["saturated_fraction"] = np.array([np.mean(saturated.any(axis=1))])
        slips = [np.abs(s[after]).max() for s in (result.slip, result.lateral_slip)
                 if s is not None and s.size]
        out["max_slip"] = np.array([max(slips) if slips else np.nan])
    return out
