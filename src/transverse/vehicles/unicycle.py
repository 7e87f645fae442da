"""The unicycle (differential-drive robot): q = (x, y, theta), controls (v, omega)."""

from __future__ import annotations

import numpy as np
import sympy as sp

from .. import _components as comp
from .._validate import positive
from ..errors import ParameterError
from .base import Vehicle, rectangle
from .chart import Chart
from .limits import Limits

__all__ = ["ROBOT_LIMITS", "UNICYCLE_LIMITS", "Unicycle"]

UNICYCLE_LIMITS = ("max_speed", "max_accel", "max_turn_rate", "max_turn_accel",
                   "max_wheel_speed", "max_wheel_accel", "wheel_track")

#: the shipped MuJoCo robot's (physics/models/diffdrive.xml; tests/test_limits.py reads
#: them back from the model): no-load wheel speed 30 rad/s x radius 0.065 m, stall torque
#: 1 N m per wheel at the rim of 6.9 kg (4.46 m/s^2, here 90 % of it, what the servo
#: delivers while it also holds the speed), on a 0.4 m track
ROBOT_LIMITS = Limits(max_speed=1.95, max_turn_rate=9.75, max_wheel_speed=1.95,
                      max_wheel_accel=4.0, wheel_track=0.4)


class Unicycle(Vehicle):
    """x' = v cos theta, y' = v sin theta, theta' = omega (section 5.1).

    (x, y) is the midpoint of the wheel axle, the point whose velocity is along the heading.

    Parameters
    ----------
    max_speed, max_accel, max_turn_rate, max_turn_accel : float, optional
        Limits on |v| (m/s), |v'| (m/s^2), |omega| (rad/s) and |omega'| (rad/s^2),
        replacing those of ``limits``.
    limits : Limits, optional
        Default :meth:`default_limits`, the shipped MuJoCo robot's; ``Limits.unlimited()``
        for the kinematic model of the theory.
    width, length : float
        Body dimensions in metres, for drawing and collision checks.
    """

    kind = "unicycle"
    config_names = ("x", "y", "theta")
    control_names = ("v", "omega")
    heading_indices = (2,)
    limit_names = UNICYCLE_LIMITS

    def __init__(self, max_speed: float | None = None, max_turn_rate: float | None = None,
                 width: float = 0.4, length: float = 0.5, *, max_accel: float | None = None,
                 max_turn_accel: float | None = None, limits: Limits | None = None) -> None:
        super().__init__(limits, max_speed=max_speed, max_accel=max_accel,
                         max_turn_rate=max_turn_rate, max_turn_accel=max_turn_accel)
        self.width = positive(width, "width")
        self.length = positive(length, "length")

    @classmethod
    def default_limits(cls) -> Limits:
        """The shipped MuJoCo differential-drive robot's (:data:`ROBOT_LIMITS`)."""
        return ROBOT_LIMITS

    def _rhs(self, q, w, xp=comp.ARRAY):
        _, _, th = q
        v, om = w
        return v * xp.cos(th), v * xp.sin(th), om

    def constraint_residual(self, t, q):
        """Lateral velocity -x' sin theta + y' cos theta of the axle midpoint, (T-1, ..., 1)."""
        dq, mid = self._chords(t, q)
        th = mid[..., 2]
        return (-dq[..., 0] * np.sin(th) + dq[..., 1] * np.cos(th))[..., None]

    def outlines(self, q):
        x, y, th = q[..., 0], q[..., 1], q[..., 2]
        c, s = np.cos(th), np.sin(th)
        body = rectangle(x + c * self.length * 0.2, y + s * self.length * 0.2, th,
                         self.length, self.width)
        wheels = [rectangle(x - s * side * self.width / 2, y + c * side * self.width / 2, th,
                            self.length * 0.4, self.width * 0.15) for side in (-1, 1)]
        return [body, *wheels]

    def describe(self) -> dict:
        return {**super().describe(), "width": self.width, "length": self.length}

    def chart(self, name: str = "local") -> Chart:
        """The local or global chart of section 5.1 (docs/mathematics.md section 4).

        ``"local"``: x = (x, tan theta, y) in the reference frame, valid while the heading
        error is below pi/2. ``"global"``: x = (-theta, xb, yb) with (xb, yb) the reference
        point's offset seen from the robot's own frame, no restriction on the heading.
        """
        x, y, th = self.symbols()
        if name == "local":
            return Chart(self, [x, sp.tan(th), y], "local", position=(0, 2),
                         heading=(1, "tan"),
                         domain=[(th, "theta - theta_r")])
        if name == "global":
            xb = x * sp.cos(th) + y * sp.sin(th)
            yb = -x * sp.sin(th) + y * sp.cos(th)
            return Chart(self, [-th, xb, yb], "global", position=(1, 2),
                         heading=(0, "minus"))
        raise ParameterError(f"unknown unicycle chart {name!r}; charts are local, global")
