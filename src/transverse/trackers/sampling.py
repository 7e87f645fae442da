"""What a sampled-data controller reads from a reference sample, and how it predicts it.

A reference state is handed to a tracker as its pose (x, y, theta) and its body twist
(a_r, b_r, omega_r): the velocity of the reference point in the reference's own frame, (19)
of the seed, and its turn rate.
"""

from __future__ import annotations

import math

import numpy as np

from .. import _components as comp
from .._validate import as_batch
from ..references import ReferenceState, body_twist

__all__ = ["predict_pose", "reference_arrays"]


def reference_arrays(ref) -> tuple[np.ndarray, np.ndarray]:
    """Pose (..., 3) and body twist (a_r, b_r, omega_r) (..., 3) of a reference state.

    ``ref`` is a :class:`~transverse.references.ReferenceState` or an array (..., 6) of
    (x, y, theta, vx, vy, omega) with the velocity of the reference point in the world frame.
    """
    if isinstance(ref, ReferenceState):
        pose = np.asarray(ref.pose, dtype=float)
        return pose, body_twist(pose, np.asarray(ref.velocity, dtype=float))
    if type(ref) is np.ndarray and ref.shape == (6,) and ref.dtype == np.float64:
        values = ref.tolist()  # one state, a control loop's sample: on plain floats
        if math.isfinite(sum(values)):  # else the full check below names the entry
            _, _, th, vx, vy, om = values
            c, s = math.cos(th), math.sin(th)
            return ref[:3], np.array((c * vx + s * vy, c * vy - s * vx, om))
    arr = as_batch(ref, 6, "reference state (x, y, theta, vx, vy, omega)")
    return arr[..., :3], body_twist(arr[..., :3], arr[..., 3:])


def predict_pose(pose, twist, h: float):
    """The pose (..., 3) reached from ``pose`` in h seconds with the body twist held.

    The exponential of SE(2): with (a, b, omega) the body twist, the displacement in the
    starting frame is (a S - b C, a C + b S), S = sin(omega h) / omega,
    C = (1 - cos(omega h)) / omega (their limits h and omega h^2 / 2 as omega -> 0).
    """
    pose = np.asarray(pose, dtype=float)
    twist = np.asarray(twist, dtype=float)
    if pose.ndim == 1 and twist.ndim == 1:  # one robot: plain floats
        (x, y, th), (a, b, om) = pose.tolist(), twist.tolist()
        wh = om * h
        if abs(wh) < 1e-4:
            S, C = h * (1 - wh * wh / 6), h * wh / 2 * (1 - wh * wh / 12)
        else:
            S, C = math.sin(wh) / om, (1 - math.cos(wh)) / om
        c, s = math.cos(th), math.sin(th)
        dx, dy = a * S - b * C, a * C + b * S
        return np.array((x + c * dx - s * dy, y + s * dx + c * dy, th + wh))
    x, y, th = comp.split(pose)
    a, b, om = comp.split(twist)
    wh = om * h
    small = np.abs(wh) < 1e-4
    safe = np.where(small, 1.0, om)
    S = np.where(small, h * (1 - wh * wh / 6), np.sin(wh) / safe)
    C = np.where(small, h * wh / 2 * (1 - wh * wh / 12), (1 - np.cos(wh)) / safe)
    c, s = np.cos(th), np.sin(th)
    dx, dy = a * S - b * C, a * C + b * S
    return comp.join((x + c * dx - s * dy, y + s * dx + c * dy, th + wh))
