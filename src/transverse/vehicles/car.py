"""The car (kinematic bicycle): q = (x, y, theta, steer), controls (v, steer_rate)."""

from __future__ import annotations

import numpy as np
import sympy as sp

from .. import _components as comp
from .._validate import positive
from ..errors import ParameterError
from .base import Vehicle, check_angles_below, rectangle
from .chart import Chart
from .limits import Limits

__all__ = ["CAR_LIMITS", "SMALL_CAR", "Car"]

CAR_LIMITS = ("max_speed", "max_accel", "max_steer", "max_steer_rate")

#: a real small car's (an electric RC or delivery car): 2 m/s, 2 m/s^2, 0.6 rad of
#: steering turned at up to 4 rad/s
SMALL_CAR = Limits(max_speed=2.0, max_accel=2.0, max_steer=0.6, max_steer_rate=4.0)


def front_wheel_residual(dq, mid, wheelbase: float):
    """theta' - v tan(steer) / L on chords of q = (x, y, theta, steer, ...): the front
    wheels' no-slip constraint, with v the rear axle's chord speed along its heading."""
    th, phi = mid[..., 2], mid[..., 3]
    v = dq[..., 0] * np.cos(th) + dq[..., 1] * np.sin(th)
    return dq[..., 2] - v * np.tan(phi) / wheelbase


class Car(Vehicle):
    """x' = v cos theta, y' = v sin theta, theta' = v tan(steer) / L, steer' = steer_rate.

    Section 5.2 of the seed; (x, y) is the rear-axle midpoint, L the wheelbase. The model
    needs |steer| < pi/2.

    Parameters
    ----------
    wheelbase : float
        L, metres.
    max_speed, max_accel, max_steer, max_steer_rate : float, optional
        Limits on |v| (m/s), |v'| (m/s^2), |steer| (rad, below pi/2) and |steer'|
        (rad/s), replacing those of ``limits``.
    limits : Limits, optional
        Default :data:`SMALL_CAR`; ``Limits.unlimited()`` for the kinematic model of the
        theory.
    width : float
        Track width for drawing and collision checks.
    """

    kind = "car"
    config_names = ("x", "y", "theta", "steer")
    control_names = ("v", "steer_rate")
    heading_indices = (2,)
    limit_names = CAR_LIMITS

    def __init__(self, wheelbase: float = 0.5, max_speed: float | None = None,
                 max_steer_rate: float | None = None, width: float = 0.35, *,
                 max_accel: float | None = None, max_steer: float | None = None,
                 limits: Limits | None = None) -> None:
        super().__init__(limits, max_speed=max_speed, max_accel=max_accel,
                         max_steer=max_steer, max_steer_rate=max_steer_rate)
        self.wheelbase = positive(wheelbase, "wheelbase")
        self.width = positive(width, "width")

    @classmethod
    def default_limits(cls) -> Limits:
        """A real small car's (:data:`SMALL_CAR`)."""
        return SMALL_CAR

    def _rhs(self, q, w, xp=comp.ARRAY):
        _, _, th, phi = q
        v, phi_dot = w
        return v * xp.cos(th), v * xp.sin(th), v * xp.tan(phi) / self.wheelbase, phi_dot

    def constraint_residual(self, t, q):
        """Lateral velocity of the rear axle and theta' - v tan(steer) / L, (T-1, ..., 2)."""
        dq, mid = self._chords(t, q)
        dx, dy, th = dq[..., 0], dq[..., 1], mid[..., 2]
        lateral = -dx * np.sin(th) + dy * np.cos(th)
        return np.stack([lateral, front_wheel_residual(dq, mid, self.wheelbase)], axis=-1)

    def check_domain(self, q, name="initial configuration"):
        check_angles_below(np.asarray(q, dtype=float), [3], ["steer"], name,
                           self.limits.max_steer)

    def domain_violation(self, q):
        return ~(np.abs(q[..., 3]) < np.pi / 2)

    def angle_limits(self):
        """The steering angle, |steer| <= max_steer (if the car has that limit)."""
        if self.limits.max_steer is None:
            return super().angle_limits()
        return np.eye(4)[3:], np.array([self.limits.max_steer]), ("max_steer",)

    def angle_rates(self, q):
        """steer' = steer_rate: the steering angle's rate per unit control, (..., 1, 2)."""
        if self.limits.max_steer is None:
            return super().angle_rates(q)
        return np.broadcast_to(np.array([[0.0, 1.0]]), (*np.shape(q)[:-1], 1, 2))

    def outlines(self, q):
        x, y, th, phi = (q[..., i] for i in range(4))
        L, W = self.wheelbase, self.width
        c, s = np.cos(th), np.sin(th)
        body = rectangle(x + c * L / 2, y + s * L / 2, th, L + 0.3 * L, W)
        wheel_len, wheel_w = 0.3 * L, 0.08 * L
        wheels = []
        for along, heading in ((0.0, th), (L, th + phi)):
            for side in (-1, 1):
                cx = x + c * along - s * side * W / 2
                cy = y + s * along + c * side * W / 2
                wheels.append(rectangle(cx, cy, heading, wheel_len, wheel_w))
        return [body, *wheels]

    def describe(self) -> dict:
        return {**super().describe(), "wheelbase": self.wheelbase, "width": self.width}

    def chart(self, name: str = "local") -> Chart:
        """The chart of section 5.2 (docs/mathematics.md section 5), a (2, 4) chain:
        x = (x, tan(steer) / (L cos^3 theta), tan theta, y) in the reference frame."""
        if name != "local":
            raise ParameterError(f"unknown car chart {name!r}; the car has the local chart")
        x, y, th, phi = self.symbols()
        L = self.wheelbase
        return Chart(self, [x, sp.tan(phi) / (L * sp.cos(th) ** 3), sp.tan(th), y], "local",
                     position=(0, 3), heading=(2, "tan"),
                     domain=[(th, "theta - theta_r"), (phi, "steer")],
                     # |tan(steer)| = L cos^3(theta) |x2| <= L |x2|
                     limits={"steer": (1, 1 / L)})
