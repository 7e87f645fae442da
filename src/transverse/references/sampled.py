"""A motion from sampled poses: the interpolation every file reader shares.

:func:`motion_from_samples` is the one place where timed poses, from a reference CSV
(:mod:`.files`) or a ROS 2 bag (:mod:`.bags`), become a pose spline and its derivative, so
that every source of samples is interpolated and smoothed the same way.
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import BSpline, CubicHermiteSpline, make_smoothing_spline

from .state import Evaluator

__all__ = ["MIN_SAMPLES", "MIN_SAMPLES_WITH_VELOCITY", "motion_from_samples"]

#: poses needed without velocities: ``make_smoothing_spline`` needs at least 5 points
MIN_SAMPLES = 5
#: poses needed with velocities: a cubic Hermite spline needs 2
MIN_SAMPLES_WITH_VELOCITY = 2


def motion_from_samples(t: np.ndarray, pose: np.ndarray,
                        velocity: np.ndarray | None = None) -> Evaluator:
    """The pose spline through timed samples and its derivative.

    theta is unwrapped first (``numpy.unwrap``), so a heading wrapped to (-pi, pi] is read as
    a continuous one. With ``velocity`` the pose is the cubic Hermite spline through the
    samples with those derivatives. Without, each of x, y and theta is a cubic smoothing
    spline of the samples with its smoothing chosen by generalised cross-validation
    (``make_smoothing_spline`` with ``lam=None``): nearly interpolating for clean samples,
    smoothing for noisy ones. Either way the velocity is the pose spline's derivative, so
    the two agree; nothing is extrapolated.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Strictly increasing times (the caller checks, to name its file and line).
    pose : ndarray, shape (n, 3)
        x, y, theta at ``t``.
    velocity : ndarray, shape (n, 3), optional
        vx, vy, omega at ``t``.

    Returns
    -------
    evaluate : callable
        ``evaluate(times) -> (pose, velocity)``, each of shape ``times.shape + (3,)``.
    """
    pose = np.array(pose, dtype=float)
    pose[:, 2] = np.unwrap(pose[:, 2])
    if velocity is not None:
        pose_fn = CubicHermiteSpline(t, pose, velocity, axis=0, extrapolate=False)
    else:
        # One smoothing parameter per coordinate: x, y and theta differ in scale.
        parts = [make_smoothing_spline(t, pose[:, i]) for i in range(3)]
        # Their knots depend on t alone, so the three share them and form one spline.
        coefficients = np.stack([p.c for p in parts], axis=-1)
        pose_fn = BSpline(parts[0].t, coefficients, parts[0].k, extrapolate=False)
    velocity_fn = pose_fn.derivative()

    def evaluate(times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return pose_fn(times), velocity_fn(times)

    return evaluate
