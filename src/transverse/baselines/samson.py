"""Samson's tracking law with speed-scheduled gains (Canudas de Wit, Khennouf, Samson and
Sordalen, 1993)."""

from __future__ import annotations

import numpy as np

from .._validate import positive
from .base import RobotFrameTracker

__all__ = ["SamsonTracker"]


class SamsonTracker(RobotFrameTracker):
    """v = v_r cos e_theta + k1 e_x,
    omega = omega_r + b v_r (sin e_theta / e_theta) e_y + k3 e_theta,
    k1 = k3 = 2 zeta sqrt(omega_r^2 + b v_r^2).

    C. Canudas de Wit, H. Khennouf, C. Samson, O. J. Sordalen, "Nonlinear control design
    for mobile robots", in *Recent Trends in Mobile Robots*, Y. F. Zheng (ed.), World
    Scientific, 1993, ch. 5, section on trajectory tracking (the law is Samson's;
    docs/mathematics.md section 8; equation numbers not checked against the book, which we
    could not consult).
    It is also WPILib's "RAMSETE" controller.

    Linearised about zero error with constant (v_r, omega_r) the closed loop has the
    characteristic polynomial (s + 2 zeta a)(s^2 + 2 zeta a s + a^2), a = sqrt(omega_r^2 +
    b v_r^2): the gains place the poles of a damped second-order system of natural
    frequency a and damping zeta, whatever the reference's speed. The lateral feedback
    b v_r e_y vanishes with v_r, and so does the whole feedback when the reference stands
    still (a = 0): the law does not regulate to a fixed pose.

    Parameters
    ----------
    vehicle, precision
        See :class:`~transverse.baselines.base.BaselineTracker`.
    zeta : float
        Damping ratio, in (0, 1) in the source; default 0.7.
    b : float
        Weight of the lateral error, 1/m^2 (rad^2/m^2); default 2. Both defaults are the
        values WPILib ships for this law in SI units ("tested repeatedly to produce
        desirable results when all units were in meters", WPILib docs, Ramsete
        Controller); b = 2 puts the poles of a reference at 0.5 m/s at a = 0.71 rad/s.
    """

    name = "samson"
    citation = "Canudas de Wit, Khennouf, Samson and Sordalen 1993"

    def __init__(self, vehicle=None, precision: float = 0.2, *, zeta: float = 0.7,
                 b: float = 2.0) -> None:
        self.gains = {"zeta": positive(zeta, "zeta"), "b": positive(b, "b")}
        super().__init__(vehicle, precision)

    def _law(self, t, e, v_r, om_r, state):
        ex, ey, eth = e
        zeta, b = self.gains["zeta"], self.gains["b"]
        k = 2 * zeta * np.sqrt(om_r**2 + b * v_r**2)
        v = v_r * np.cos(eth) + k * ex
        # numpy's sinc is sin(pi x)/(pi x); it is also the removable singularity's cure
        om = om_r + b * v_r * np.sinc(eth / np.pi) * ey + k * eth
        return v, om
