"""The physics run's result: a :class:`~transverse.simulate.Result` plus what only a
simulator can tell (the pose the tracker saw, the velocities achieved, wheel slip)."""

from __future__ import annotations

import csv
from dataclasses import dataclass, field

import numpy as np

from ..simulate import Result

__all__ = ["PhysicsResult"]


@dataclass
class PhysicsResult(Result):
    """A closed loop run in MuJoCo: every :class:`Result` field, plus the physics.

    The inherited fields mean what they mean for a kinematic run, read from the simulator
    at the control samples: ``q`` is the true configuration (the chassis's axle midpoint
    and yaw, unwrapped; a car's steering joint angle), ``errors`` and ``tracked`` are
    those of the true ``q``, ``commanded`` is what the tracker returned at ``t``, and
    ``controls`` is what the actuators were set to on ``[t_k, t_k+1)``, after the control
    delay and the actuators' own ranges, in the vehicle's controls (so with a delay
    ``controls`` lags ``commanded``). Torque limits act inside MuJoCo: see ``achieved``.

    Attributes
    ----------
    measured : (T, dim) array
        The configuration the tracker was given at ``t`` (noisy and delayed).
    achieved : (T, m) array
        The robot's actual motion as the vehicle's controls: forward speed of the axle
        midpoint and yaw rate (diff drive) or steering joint rate (car).
    slip : (T, k) array
        Longitudinal slip of each driven wheel, m/s: its rim speed (radius x the wheel
        joint's rate) minus the ground speed of the chassis point at its contact, along
        the heading; positive when the wheel spins faster than the robot moves. Columns
        ``slip_names``.
    lateral_slip : (T, j) array
        Sideways velocity of each axle's midpoint in its wheels' frame, m/s (zero for a
        kinematic vehicle). Columns ``lateral_slip_names``.
    saturated : (T, n_actuators) bool array
        Whether each actuator was at its torque limit (at the last physics step before
        ``t``) or had its setpoint clamped by its range.
    physics : dict
        Model parameters and the run's physics settings.
    """

    measured: np.ndarray | None = None
    achieved: np.ndarray | None = None
    slip: np.ndarray | None = None
    lateral_slip: np.ndarray | None = None
    saturated: np.ndarray | None = None
    slip_names: tuple[str, ...] = ()
    lateral_slip_names: tuple[str, ...] = ()
    physics: dict = field(default_factory=dict)

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall-clock second."""
        return float((self.t[-1] - self.t[0]) / self.wall_time)

    def metrics(self, transient: float | None = None) -> dict:
        """:meth:`Result.metrics` plus slip and saturation figures and the physics settings.

        ``saturated_fraction`` is here the fraction of control samples at which any
        actuator was at its torque limit or had its setpoint clamped (the kinematic
        meaning, ``commanded != controls``, would count every delayed command).
        """
        out = super().metrics(transient)
        if "physics" in out:
            return out
        start = self.t[0] + out["transient_time"]
        after = self.t >= start
        out["saturated_fraction"] = float(np.mean(self.saturated.any(axis=1)))
        judged = bool(after.any())  # False for a run that ended before its transient
        out["saturated_fraction_after_transient"] = float(
            np.mean(self.saturated[after].any(axis=1))) if judged else None
        for name, values in (("slip", self.slip), ("lateral_slip", self.lateral_slip)):
            out[f"max_abs_{name}"] = float(np.abs(values).max())
            out[f"rms_{name}"] = float(np.sqrt(np.mean(values ** 2)))
            out[f"max_abs_{name}_after_transient"] = (float(np.abs(values[after]).max())
                                                      if judged else None)
        out["real_time_factor"] = self.real_time_factor
        out["physics"] = dict(self.physics)
        return out

    def to_csv(self, path) -> None:
        """``trajectory.csv`` as for a kinematic run, with the physics columns appended:
        the measured configuration (``meas_*``), the achieved controls (``achieved_*``),
        the wheels' longitudinal slip (``slip_*``) and the axles' lateral slip
        (``lateral_slip_*``)."""
        super().to_csv(path)
        veh = self.vehicle
        extra_header = [*(f"meas_{c}" for c in veh.config_names),
                        *(f"achieved_{c}" for c in veh.control_names),
                        *(f"slip_{c}" for c in self.slip_names),
                        *(f"lateral_slip_{c}" for c in self.lateral_slip_names)]
        extra = np.concatenate([self.measured, self.achieved, self.slip, self.lateral_slip],
                               axis=-1)
        with open(path, newline="") as fh:
            rows = list(csv.reader(fh))
        with open(path, "w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow([*rows[0], *extra_header])
            for row, more in zip(rows[1:], extra, strict=True):
                writer.writerow([*row, *(f"{v:.17g}" for v in more)])
