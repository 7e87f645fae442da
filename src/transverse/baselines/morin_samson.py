"""Morin and Samson's tracking law for a reference of the same kinematics (Handbook of
Robotics, 2008)."""

from __future__ import annotations

import numpy as np

from .. import _components as comp
from .._validate import positive
from ..errors import DomainError
from .base import RobotFrameTracker

__all__ = ["MorinSamsonTracker"]


class MorinSamsonTracker(RobotFrameTracker):
    """The Lyapunov tracking law on errors in the reference's frame.

    With the robot's pose relative to the reference, in the reference's frame,

        (x~, y~) = R(-theta_r) (p - p_r),    theta~ = theta - theta_r,

    the law is (docs/mathematics.md section 8)

        v = (v_r - k1 |v_r| (x~ + y~ tan theta~)) / cos theta~,
        omega = omega_r - (k2 v_r y~ + k3 |v_r| tan theta~) cos^2 theta~.

    P. Morin, C. Samson, "Motion control of wheeled mobile robots", ch. 34 of the Springer
    Handbook of Robotics, B. Siciliano, O. Khatib (eds.), 2008, section 34.4 (trajectory
    tracking for a reference vehicle of the same kinematics). The handbook itself was not at
    hand: the law is the one in docs/mathematics.md, and the sign conventions above are the ones for
    which its Lyapunov argument closes, derived here (Notes) and checked by simulation in
    ``tests/test_baselines.py``.

    Parameters
    ----------
    vehicle, precision
        See :class:`~transverse.baselines.base.BaselineTracker`.
    k1 : float
        Along-track gain, 1/m; default 2.
    k2 : float
        Lateral gain, 1/m^2; default 4.
    k3 : float
        Heading gain, 1/m; default 4.

    Notes
    -----
    The errors obey

        x~' = omega_r y~ + v cos theta~ - v_r,
        y~' = -omega_r x~ + v sin theta~,
        (tan theta~)' = (omega - omega_r) / cos^2 theta~,

    so along the closed loop V = (x~^2 + y~^2) / 2 + tan^2 theta~ / (2 k2) has

        V' = -k1 |v_r| (x~ + y~ tan theta~)^2 - (k3 / k2) |v_r| tan^2 theta~ <= 0,

    the cross term v_r y~ tan theta~ of the position part being cancelled by k2 v_r y~ in
    omega; this holds for either sign of v_r. Convergence to zero follows (Barbalat) when
    |v_r| does not tend to zero. Every rate is proportional to |v_r|: the gains are per
    metre travelled. Linearised about zero error, lateral and heading errors obey
    y~'' + k3 |v_r| y~' + k2 v_r^2 y~ = 0, critically damped for k3 = 2 sqrt(k2): the
    defaults put a double pole at 2 per metre travelled (1 /s at 0.5 m/s), with k1 = 2 to
    match, the same damping as Kanayama's gains at a quarter of their rate (our tests need
    convergence from 0.3 m within about 15 s at 0.5 m/s, not Kanayama's stiffness).

    The law needs |theta~| < pi/2 (it divides by cos theta~): :meth:`check_initial` refuses
    an initial heading error of pi/2 or more, and :meth:`in_domain` reports leaving that
    domain, which :func:`~transverse.simulate` turns into a DomainError. With v_r = 0 all
    feedback vanishes: the law does not regulate to a fixed pose.
    """

    name = "morin-samson"
    citation = "Morin and Samson, Springer Handbook of Robotics 2008, ch. 34"

    def __init__(self, vehicle=None, precision: float = 0.2, *, k1: float = 2.0,
                 k2: float = 4.0, k3: float = 4.0) -> None:
        self.gains = {"k1": positive(k1, "k1"), "k2": positive(k2, "k2"),
                      "k3": positive(k3, "k3")}
        super().__init__(vehicle, precision)

    def _law(self, t, e, v_r, om_r, state):
        ex, ey, eth = e
        g = self.gains
        # (x~, y~) = -R(-e_theta) (e_x, e_y): base.py hands us the reference seen from the
        # robot; this law wants the robot seen from the reference.
        c, s = np.cos(eth), np.sin(eth)
        xt = -(c * ex + s * ey)
        yt = s * ex - c * ey
        tan = -s / c  # tan theta~, theta~ = -e_theta
        speed = np.abs(v_r)
        v = (v_r - g["k1"] * speed * (xt + yt * tan)) / c
        om = om_r - (g["k2"] * v_r * yt + g["k3"] * speed * tan) * c**2
        return v, om

    def in_domain(self, q, ref_pose) -> np.ndarray:
        return np.cos(self._heading_error(q, ref_pose)) > 0

    def check_initial(self, q, ref_pose) -> None:
        super().check_initial(q, ref_pose)
        err = self._heading_error(q, ref_pose)
        # |err| < pi/2 itself, not cos(err) > 0: cos(pi/2) rounds to 6e-17 > 0
        if np.any(np.abs(err) >= np.pi / 2):
            worst = float(np.max(np.abs(err)))
            raise DomainError(f"the {self.name} law needs a heading error below pi/2; the "
                              f"initial one is {worst:.3g} rad")

    @staticmethod
    def _heading_error(q, ref_pose):
        q, ref_pose = np.asarray(q, dtype=float), np.asarray(ref_pose, dtype=float)
        return comp.wrap_angle(q[..., 2] - ref_pose[..., 2])
