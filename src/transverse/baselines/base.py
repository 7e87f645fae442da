"""What every classical tracker shares: the :class:`~transverse.trackers.Tracker` interface.

A baseline is a unicycle tracker built for a reference that moves like a unicycle: it sees
the reference's forward speed v_r and turn rate omega_r, and its errors in the robot's frame
(docs/mathematics.md section 8),

    (e_x, e_y) = R(-theta) (p_r - p),    e_theta = theta_r - theta.

A reference that also slides sideways (body lateral speed b_r != 0) is beyond what such a law
can express: it is given v_r = a_r, the forward part, and the sideways part is lost. That is
the paper's point, and the comparison measures it rather than hiding it.

A baseline with an internal state (Dixon's oscillator, an MPC's warm start) keeps it in the
same place as the transverse trackers keep their angles: ``alpha`` of :meth:`step`, integrated
by :func:`~transverse.simulate`, written as the ``alpha_*`` columns of ``trajectory.csv``.
"""

from __future__ import annotations

from abc import abstractmethod

import numpy as np

from .. import _components as comp
from .._validate import positive
from ..errors import ParameterError
from ..trackers import Tracker
from ..vehicles import Unicycle, Vehicle

__all__ = ["BaselineTracker", "RobotFrameTracker", "robot_frame_errors"]


def robot_frame_errors(q, pose):
    """(e_x, e_y, e_theta): the reference's position in the robot's frame, and theta_r - theta.

    Component form: ``q`` and ``pose`` are tuples of 3 components (scalars or arrays).
    e_theta is wrapped to [-pi, pi).
    """
    x, y, th = q
    xr, yr, thr = pose
    c, s = np.cos(th), np.sin(th)
    dx, dy = xr - x, yr - y
    return c * dx + s * dy, c * dy - s * dx, comp.wrap_angle(thr - th)


class BaselineTracker(Tracker):
    """Base of the classical unicycle trackers compared against in ``transverse compare``.

    Parameters
    ----------
    vehicle : Unicycle, optional
        Default ``Unicycle()``.
    precision : float
        Not a property of the law (a classical tracker has no tube): the tolerance against
        which :meth:`~transverse.simulate.Result.metrics` judges whether the error "holds",
        so that a baseline and a transverse tracker are judged by one number.

    Attributes
    ----------
    name : str
        Short name, e.g. "kanayama".
    citation : str
        Where the law comes from.
    gains : dict
        The gains used.
    switches : bool
        Whether the law itself switches between modes (none of ours do).
    """

    name = "baseline"
    citation = ""
    switches = False
    n_angles = 0

    def __init__(self, vehicle: Vehicle | None = None, precision: float = 0.2) -> None:
        vehicle = Unicycle() if vehicle is None else vehicle
        if not isinstance(vehicle, Unicycle):
            raise ParameterError(f"the {self.name} tracker is for the unicycle, "
                                 f"not a {getattr(vehicle, 'kind', vehicle)!r}")
        self.vehicle = vehicle
        self.precision = positive(precision, "precision")
        super().__init__()

    def initial_alpha(self, q, ref_pose) -> np.ndarray:
        return np.zeros((*np.shape(q)[:-1], self.n_angles))

    def describe(self) -> dict:
        return {"controller": self.name, "law": self.citation, **self.gains}


class RobotFrameTracker(BaselineTracker):
    """A classical law of the robot-frame errors (e_x, e_y, e_theta) and the reference's
    forward speed and turn rate (v_r, omega_r): subclasses give :meth:`_law`."""

    def evaluate(self, t, q, alpha, pose, twist):
        e = robot_frame_errors(comp.split(q), comp.split(pose))
        a_r, _b_r, om_r = comp.split(twist)
        v, om, *state_dot = self._law(t, e, a_r, om_r, comp.split(alpha))
        return comp.join((v, om)), comp.join(tuple(state_dot))

    @abstractmethod
    def _law(self, t, e, v_r, om_r, state):
        """(v, omega, *state_dot) from the robot-frame errors and the reference's (v_r,
        omega_r), on components."""

