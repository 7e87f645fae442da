"""The state of a reference frame: its pose and velocity, and its velocity in its own frame."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .. import _components as comp
from ..errors import ShapeError

__all__ = ["Evaluator", "ReferenceState", "body_twist"]

Evaluator = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
"""``evaluate(t) -> (pose, velocity)``, each of shape ``t.shape + (3,)``."""


def body_twist(pose: np.ndarray, velocity: np.ndarray) -> np.ndarray:
    """The world-frame velocity (vx, vy, omega) seen in the frame of ``pose``, (..., 3).

    (R(-theta) (vx, vy), omega): forward speed, lateral (leftward) speed, turn rate; the
    (a_r, b_r) of the seed's (19). On components, so one state costs numpy scalars.
    """
    _, _, th = comp.split(np.asarray(pose, dtype=float))
    vx, vy, om = comp.split(np.asarray(velocity, dtype=float))
    c, s = np.cos(th), np.sin(th)
    return comp.join((c * vx + s * vy, c * vy - s * vx, om))


@dataclass(frozen=True)
class ReferenceState:
    """Pose and velocity of a reference frame at one or many times.

    Attributes
    ----------
    pose : ndarray, shape (..., 3)
        x, y, theta. theta is continuous in time, not wrapped to (-pi, pi].
    velocity : ndarray, shape (..., 3)
        vx, vy (world-frame velocity of the reference point) and omega = theta'.
    """

    pose: np.ndarray
    velocity: np.ndarray

    def __post_init__(self) -> None:
        pose, velocity = np.shape(self.pose), np.shape(self.velocity)
        if pose != velocity or not pose or pose[-1] != 3:
            raise ShapeError(
                f"pose and velocity must both have shape (..., 3), got {pose} and {velocity}"
            )

    @property
    def x(self) -> np.ndarray:
        return self.pose[..., 0]

    @property
    def y(self) -> np.ndarray:
        return self.pose[..., 1]

    @property
    def theta(self) -> np.ndarray:
        return self.pose[..., 2]

    @property
    def vx(self) -> np.ndarray:
        return self.velocity[..., 0]

    @property
    def vy(self) -> np.ndarray:
        return self.velocity[..., 1]

    @property
    def omega(self) -> np.ndarray:
        return self.velocity[..., 2]

    @property
    def body_velocity(self) -> np.ndarray:
        """Velocity in the reference's own frame, (..., 3): (R(-theta) (vx, vy), omega).

        Component 0 is the forward speed, 1 the lateral (leftward) speed, 2 the turn rate.
        """
        return body_twist(self.pose, self.velocity)

    def as_array(self) -> np.ndarray:
        """Return (..., 6): x, y, theta, vx, vy, omega."""
        return np.concatenate([self.pose, self.velocity], axis=-1)

    @classmethod
    def from_array(cls, a) -> ReferenceState:
        """Inverse of :meth:`as_array`: split a (..., 6) array into pose and velocity."""
        arr = np.asarray(a, dtype=float)
        if arr.ndim == 0 or arr.shape[-1] != 6:
            raise ShapeError(f"a reference state array must have shape (..., 6), got {arr.shape}")
        return cls(pose=arr[..., :3], velocity=arr[..., 3:])
