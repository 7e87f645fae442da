"""What ties a MuJoCo model to a kinematic vehicle: pose in, controls out, slip.

A robot adapter reads the configuration q of the kinematic vehicle from the simulator
(the chassis body's origin is the axle midpoint, its yaw the heading; a car's steering
angle is its steering joint), turns the vehicle's controls (v, omega) or (v, steer_rate)
into actuator setpoints, maps setpoints back (what the actuators were asked once their
own ranges clamped them), and measures wheel slip. Element names are the contract with
the MJCF file (see ``models/*.xml``).

During a run only :meth:`Robot.measure` and :meth:`Robot.setpoints` are called per
control step; everything else works afterwards on the recorded ``qpos`` / ``qvel`` rows,
as arrays. Both are read from ``qpos`` / ``qvel``, which ``mj_step`` leaves at the end of
the step, not from ``xpos`` / ``xquat``, which it leaves at the step's start.
"""

from __future__ import annotations

import math
from os import PathLike
from pathlib import Path

import mujoco
import numpy as np

from ..errors import InputFileError, ParameterError
from ..vehicles import Limits
from .model import element_id, load_model, model_path, symmetric_range, wheel_radius

__all__ = ["ACCEL_FRACTION", "CarRobot", "DiffDriveRobot", "Robot", "model_limits",
           "robot_for", "vehicle_for"]

ACCEL_FRACTION = 0.9
"""The share of the stall-torque acceleration (torque / (radius x mass)) taken as the
acceleration limit: a velocity servo at its torque limit has nothing left to hold the speed
with, so a tracker that plans for all of it saturates the motors at every speed change."""

_BODY, _JOINT = mujoco.mjtObj.mjOBJ_BODY, mujoco.mjtObj.mjOBJ_JOINT
_ACT = mujoco.mjtObj.mjOBJ_ACTUATOR
# The model's dimensions must be the tracker's vehicle's to this tolerance (metres).
_DIMENSION_TOL = 1e-6


def _rotations(quat: np.ndarray) -> np.ndarray:
    """Rotation matrices (T, 3, 3) of unit quaternions (T, 4) in MuJoCo's (w, x, y, z)."""
    w, x, y, z = np.moveaxis(quat, -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
    ], -2)


class Robot:
    """Base of the adapters; see :func:`robot_for`.

    Attributes
    ----------
    model : MjModel
    path : Path
        The MJCF file.
    radius : float
        Driven wheels' radius, m.
    top_speed : float
        Largest forward speed the drive can be asked for (no-load wheel speed x radius).
    limits : Limits
        The robot's limits as the kinematic vehicle's, read from the MJCF's actuators (see
        each subclass): the limits the tracker's vehicle must carry on this robot.
    slip_names, lateral_slip_names : tuple of str
        Columns of :meth:`motion`'s slip results.
    """

    slip_names: tuple[str, ...]
    lateral_slip_names: tuple[str, ...]
    radius: float
    top_speed: float
    limits: Limits

    def __init__(self, model: mujoco.MjModel, path: Path) -> None:
        self.model, self.path = model, path
        self.chassis = element_id(model, path, _BODY, "chassis", "body")
        root = model.body_jntadr[self.chassis]
        if root < 0 or int(model.jnt_type[root]) != int(mujoco.mjtJoint.mjJNT_FREE):
            raise InputFileError(f"{path}: body 'chassis' needs a free joint (its pose is the "
                                 f"vehicle's)")
        self._qpos = int(model.jnt_qposadr[root])
        self._qvel = int(model.jnt_dofadr[root])
        self._height = float(model.qpos0[self._qpos + 2])
        limited = model.actuator_ctrllimited.astype(bool)
        self._lo = np.where(limited, model.actuator_ctrlrange[:, 0], -np.inf)
        self._hi = np.where(limited, model.actuator_ctrlrange[:, 1], np.inf)
        self._force = np.where(model.actuator_forcelimited.astype(bool),
                               np.abs(model.actuator_forcerange[:, 1]), np.inf)
        self._wheels: list[int] = []  # dof of each driven wheel
        self._offsets: list[np.ndarray] = []  # its centre in the chassis frame

    def _joint(self, name: str) -> tuple[int, int, int]:
        """(id, qpos address, dof address) of a named joint."""
        j = element_id(self.model, self.path, _JOINT, name, "joint")
        return j, int(self.model.jnt_qposadr[j]), int(self.model.jnt_dofadr[j])

    def _driven(self, names) -> None:
        """Record the driven wheels' joints, their positions, and the wheels' radius."""
        for name in names:
            j, _, dof = self._joint(name)
            self._wheels.append(dof)
            self._offsets.append(self._offset(int(self.model.jnt_bodyid[j])))
        self.radius = wheel_radius(self.model, self.path,
                                   int(self.model.jnt_bodyid[self._joint(names[0])[0]]))

    def _offset(self, body: int) -> np.ndarray:
        """Position of ``body``'s frame in the chassis frame (through its parents)."""
        m, p = self.model, np.zeros(3)
        while body != self.chassis:
            if body <= 0:
                raise InputFileError(f"{self.path}: body {m.body(body).name!r} is not part "
                                     f"of the chassis")
            parent = int(m.body_parentid[body])
            p = _rotations(m.body_quat[body]) @ p + m.body_pos[body]
            body = parent
        return p

    # --- state ---------------------------------------------------------------------------
    def place(self, data: mujoco.MjData, q) -> None:
        """Put the chassis at (x, y, yaw) of ``q`` on its wheels, at rest."""
        x, y, th = (float(v) for v in q[:3])
        data.qpos[self._qpos:self._qpos + 3] = (x, y, self._height)
        data.qpos[self._qpos + 3:self._qpos + 7] = (math.cos(th / 2), 0.0, 0.0,
                                                    math.sin(th / 2))
        data.qvel[:] = 0.0

    def measure(self, data: mujoco.MjData, heading: float) -> np.ndarray:
        """q now; the yaw unwrapped to within pi of ``heading``."""
        qp, i = data.qpos, self._qpos
        w, x, y, z = qp[i + 3], qp[i + 4], qp[i + 5], qp[i + 6]
        yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
        th = heading + math.remainder(yaw - heading, 2 * math.pi)
        return np.array([qp[i], qp[i + 1], th, *self._shape(qp)])

    def configurations(self, qpos: np.ndarray, heading: float) -> np.ndarray:
        """q (T, dim) of recorded ``qpos`` rows, the yaw continuous from near ``heading``."""
        i = self._qpos
        w, x, y, z = (qpos[:, i + k] for k in range(3, 7))
        yaw = np.unwrap(np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)))
        yaw += 2 * np.pi * np.round((heading - yaw[0]) / (2 * np.pi))
        return np.column_stack([qpos[:, i], qpos[:, i + 1], yaw, *self._shape(qpos.T)])

    def _shape(self, qpos) -> tuple:
        """Shape variables (a steering angle) from qpos, or from its transpose (nq, T)."""
        return ()

    def _twist(self, qpos, qvel) -> tuple[np.ndarray, np.ndarray]:
        """Chassis origin velocity and angular velocity, both in the chassis frame, (T, 3)."""
        R = _rotations(qpos[:, self._qpos + 3:self._qpos + 7])
        v_world = qvel[:, self._qvel:self._qvel + 3]
        return np.einsum("tji,tj->ti", R, v_world), qvel[:, self._qvel + 3:self._qvel + 6]

    def _rim_slip(self, qvel, v, om) -> np.ndarray:
        """Per driven wheel: rim speed minus the ground speed of its bottom, (T, k).

        In the chassis frame, so that a pitching chassis does not count as slip: the rim
        speed is r times the wheel joint's rate (its spin relative to the chassis), the
        ground speed that of the chassis point at the wheel's contact, along the heading.
        """
        r = self.radius
        out = []
        for dof, (_, py, pz) in zip(self._wheels, self._offsets, strict=True):
            along = v[:, 0] + om[:, 1] * (pz - r) - om[:, 2] * py
            out.append(r * qvel[:, dof] - along)
        return np.column_stack(out)

    def motion(self, qpos, qvel) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """From recorded rows: achieved controls (T, m), wheel slip (T, k), axle lateral
        slip (T, j), all m/s (or rad/s)."""
        raise NotImplementedError

    # --- controls ------------------------------------------------------------------------
    def setpoints(self, w) -> np.ndarray:
        """Actuator controls for the vehicle's controls ``w`` (before the actuators' ranges)."""
        raise NotImplementedError

    def delivered(self, ctrl: np.ndarray) -> np.ndarray:
        """The vehicle's controls (T, m) that setpoints (T, nu) amount to once MuJoCo has
        clamped them to the actuators' ``ctrlrange``."""
        raise NotImplementedError

    def clamped(self, ctrl: np.ndarray) -> np.ndarray:
        """Per actuator: whether its ctrlrange clamps ``ctrl`` (..., nu)."""
        return (ctrl < self._lo) | (ctrl > self._hi)

    def at_torque_limit(self, force: np.ndarray) -> np.ndarray:
        """Per actuator: whether ``actuator_force`` (..., nu) is at its forcerange."""
        return np.abs(force) >= self._force * (1 - 1e-9)

    def check_reference(self, name: str, t: np.ndarray, speed: np.ndarray,
                        turn_rate: np.ndarray) -> float:
        """Raise ParameterError if the reference is faster than the motors allow.

        ``speed`` is the reference point's speed, ``turn_rate`` its heading rate, at times
        ``t``. Returns the peak demand as a fraction of the limit.
        """
        raise NotImplementedError

    def demand(self, q: np.ndarray, w: np.ndarray) -> dict[str, np.ndarray]:
        """What the vehicle's motion q (T, dim) with controls w (T, m) asks of the actuators,
        as fractions of their limits (1 = at the limit), by actuator quantity."""
        raise NotImplementedError

    def demand_text(self, peaks: dict[str, float]) -> str:
        """The peaks of :meth:`demand` (fractions) in words and units, against the limits."""
        raise NotImplementedError

    @property
    def mass(self) -> float:
        """The whole robot's mass, kg (the chassis body's subtree)."""
        return float(self.model.body_subtreemass[self.chassis])

    def _stall_accel(self, actuators) -> float | None:
        """ACCEL_FRACTION x the acceleration the actuators' torque limits give the robot at
        the rim of its driven wheels, m/s^2; None if one of them has no torque limit."""
        if not all(self.model.actuator_forcelimited[a] for a in actuators):
            return None
        torque = sum(symmetric_range(self.model, self.path, a, "forcerange")
                     for a in actuators)
        return ACCEL_FRACTION * torque / (self.radius * self.mass)

    def check_vehicle(self, vehicle) -> None:
        """Raise ParameterError if ``vehicle`` (the tracker's) allows more than this robot:
        each of :attr:`limits` must be set on it and be no larger (``wheel_track`` equal).

        A tracker keeps its commands within its vehicle's limits by design; on a robot
        whose actuators give less, that design would be for the wrong machine.
        """
        own = vehicle.limits
        for name, value in self.limits.as_dict().items():
            theirs = getattr(own, name)
            if name == "wheel_track":
                ok = theirs is not None and abs(theirs - value) <= _DIMENSION_TOL
            else:
                ok = theirs is not None and theirs <= value * (1 + 1e-9)
            if not ok:
                given = "none" if theirs is None else f"{theirs:g}"
                raise ParameterError(
                    f"the tracker's {vehicle.kind} has {name} {given} but {self.path.name} "
                    f"gives {value:.4g}: build the tracker on the model's vehicle, "
                    f"physics.vehicle_for({vehicle.kind!r}) (its limits are read from the "
                    f"MJCF), tightening them if you wish")

    def describe(self) -> dict:
        """Model parameters, for ``metrics.json``."""
        m = self.model
        return {"file": str(self.path), "mass": self.mass,
                "wheel_radius": self.radius, "top_speed": self.top_speed,
                "timestep": float(m.opt.timestep),
                "integrator": mujoco.mjtIntegrator(m.opt.integrator).name[len("mjINT_"):],
                "friction": float(np.max(m.geom_friction[:, 0]))}


class DiffDriveRobot(Robot):
    """Two driven wheels on one axle: joints ``left_wheel`` / ``right_wheel`` driven by the
    velocity actuators ``left_motor`` / ``right_motor`` (setpoints in rad/s).

    omega_l,r = (v -/+ omega track / 2) / r, the track being the wheels' distance.

    Its :attr:`limits`: each wheel's rim speed ``max_wheel_speed`` = the motors' ctrlrange x
    the wheel radius, on the ``wheel_track`` between the wheel bodies; ``max_speed`` the
    same (both wheels at full speed) and ``max_turn_rate`` = max_wheel_speed / (track / 2)
    (turning on the spot); ``max_wheel_accel`` = :data:`ACCEL_FRACTION` x both motors'
    stall torque (forcerange) / (radius x the robot's mass).
    """

    slip_names = ("left", "right")
    lateral_slip_names = ("axle",)

    def __init__(self, model, path, vehicle=None) -> None:
        super().__init__(model, path)
        self._driven(("left_wheel", "right_wheel"))
        self.track = float(self._offsets[0][1] - self._offsets[1][1])
        if vehicle is not None and abs(self.track - vehicle.width) > _DIMENSION_TOL:
            raise ParameterError(f"{path}: track {self.track:g} m differs from the unicycle's "
                                 f"width {vehicle.width:g} m")
        self._act = [element_id(model, path, _ACT, f"{side}_motor", "actuator")
                     for side in ("left", "right")]
        self._wmax = min(symmetric_range(model, path, a, "ctrlrange") for a in self._act)
        self.top_speed = self._wmax * self.radius
        self.limits = Limits(max_speed=self.top_speed,
                             max_turn_rate=self.top_speed / (self.track / 2),
                             max_wheel_speed=self.top_speed,
                             max_wheel_accel=self._stall_accel(self._act),
                             wheel_track=self.track)

    def setpoints(self, w) -> np.ndarray:
        v, half = float(w[0]), float(w[1]) * self.track / 2
        ctrl = np.zeros(self.model.nu)
        ctrl[self._act[0]] = (v - half) / self.radius
        ctrl[self._act[1]] = (v + half) / self.radius
        return ctrl

    def delivered(self, ctrl) -> np.ndarray:
        c = np.clip(ctrl, self._lo, self._hi) * self.radius
        left, right = c[:, self._act[0]], c[:, self._act[1]]
        return np.column_stack([(left + right) / 2, (right - left) / self.track])

    def motion(self, qpos, qvel):
        v, om = self._twist(qpos, qvel)
        return (np.column_stack([v[:, 0], om[:, 2]]), self._rim_slip(qvel, v, om),
                v[:, 1:2].copy())

    def check_reference(self, name, t, speed, turn_rate):
        need = speed + np.abs(turn_rate) * self.track / 2
        k = int(np.argmax(need))
        if need[k] > self.top_speed:
            raise ParameterError(
                f"reference {name!r} is too fast for {self.path.name}: at t = {t[k]:.3g} s it "
                f"needs a wheel rim speed of {need[k]:.3g} m/s (speed {speed[k]:.3g} m/s, turn "
                f"rate {turn_rate[k]:.3g} rad/s) but the motors top out at "
                f"{self.top_speed:.3g} m/s ({self._wmax:g} rad/s x {self.radius:g} m)")
        return float(need[k] / self.top_speed)

    def demand(self, q, w):
        rim = np.abs(w[:, 0]) + np.abs(w[:, 1]) * self.track / 2
        return {"wheel rim speed": rim / self.top_speed}

    def demand_text(self, peaks):
        return (f"a wheel rim speed of {peaks['wheel rim speed'] * self.top_speed:.3g} m/s "
                f"(the motors give {self.top_speed:.3g} m/s)")

    def describe(self):
        m = self.model
        return {**super().describe(), "type": "diffdrive", "track": self.track,
                "max_wheel_speed": self._wmax,
                "max_wheel_torque": float(self._force[self._act[0]]),
                "velocity_gain": float(m.actuator_gainprm[self._act[0], 0])}


class CarRobot(Robot):
    """Rear-wheel drive and one steering joint.

    Joints ``rear_left_wheel`` / ``rear_right_wheel`` (driven), ``steer`` (the front axle's
    angle: the kinematic car's steer), a body ``front_axle`` whose x offset is the
    wheelbase; actuators ``drive`` (velocity servo on the rear wheels' mean angular speed,
    setpoint v / r) and ``steering`` (an ``intvelocity`` servo: its setpoint is the
    steering rate, which MuJoCo integrates into a position target clamped to its
    actrange, followed by a position loop of finite torque).

    Its :attr:`limits`: ``max_speed`` = the drive's ctrlrange x the wheel radius,
    ``max_accel`` = :data:`ACCEL_FRACTION` x its forcerange / (radius x the robot's mass),
    ``max_steer`` the steering servo's actrange, ``max_steer_rate`` its ctrlrange.
    """

    slip_names = ("rear_left", "rear_right")
    lateral_slip_names = ("rear_axle", "front_axle")

    def __init__(self, model, path, vehicle=None) -> None:
        super().__init__(model, path)
        self._driven(("rear_left_wheel", "rear_right_wheel"))
        _, self._steer_q, self._steer_v = self._joint("steer")
        front = element_id(model, path, _BODY, "front_axle", "body")
        self.wheelbase = float(self._offset(front)[0])
        if vehicle is not None and abs(self.wheelbase - vehicle.wheelbase) > _DIMENSION_TOL:
            raise ParameterError(f"{path}: wheelbase {self.wheelbase:g} m differs from the "
                                 f"car's {vehicle.wheelbase:g} m")
        self._drive = element_id(model, path, _ACT, "drive", "actuator")
        self._steering = element_id(model, path, _ACT, "steering", "actuator")
        if int(model.actuator_dyntype[self._steering]) != int(mujoco.mjtDyn.mjDYN_INTEGRATOR):
            raise InputFileError(f"{path}: actuator 'steering' must be an intvelocity servo "
                                 f"(its control is the steering rate)")
        self._act_index = int(model.actuator_actadr[self._steering])
        self._wmax = symmetric_range(model, path, self._drive, "ctrlrange")
        self.max_steer_rate = symmetric_range(model, path, self._steering, "ctrlrange")
        lo, hi = (float(v) for v in model.actuator_actrange[self._steering])
        if not (model.actuator_actlimited[self._steering] and 0 < hi < math.pi / 2
                and abs(lo + hi) <= 1e-9 * hi):
            raise InputFileError(f"{path}: actuator 'steering' needs a symmetric actrange "
                                 f"(-b b) with 0 < b < pi/2 (the steering angle's limit); "
                                 f"it has [{lo:g}, {hi:g}]")
        self.max_steer = hi
        self.top_speed = self._wmax * self.radius
        self.limits = Limits(max_speed=self.top_speed,
                             max_accel=self._stall_accel([self._drive]),
                             max_steer=self.max_steer, max_steer_rate=self.max_steer_rate)

    def place(self, data, q):
        super().place(data, q)
        steer = float(q[3])
        if abs(steer) > self.max_steer:
            raise ParameterError(f"initial steer {steer:.3g} rad is beyond the steering's "
                                 f"range +-{self.max_steer:.3g} rad")
        data.qpos[self._steer_q] = steer
        data.act[self._act_index] = steer  # the servo's target starts where the wheels are

    def _shape(self, qpos):
        return (qpos[self._steer_q],)

    def setpoints(self, w) -> np.ndarray:
        ctrl = np.zeros(self.model.nu)
        ctrl[self._drive] = float(w[0]) / self.radius
        ctrl[self._steering] = float(w[1])
        return ctrl

    def delivered(self, ctrl) -> np.ndarray:
        c = np.clip(ctrl, self._lo, self._hi)
        return np.column_stack([c[:, self._drive] * self.radius, c[:, self._steering]])

    def motion(self, qpos, qvel):
        v, om = self._twist(qpos, qvel)
        steer = qpos[:, self._steer_q]
        # the front axle midpoint's velocity, seen in the steered axle's frame
        front = -np.sin(steer) * v[:, 0] + np.cos(steer) * (v[:, 1] + om[:, 2] * self.wheelbase)
        return (np.column_stack([v[:, 0], qvel[:, self._steer_v]]),
                self._rim_slip(qvel, v, om), np.column_stack([v[:, 1], front]))

    def check_reference(self, name, t, speed, turn_rate):
        k = int(np.argmax(speed))
        if speed[k] > self.top_speed:
            raise ParameterError(
                f"reference {name!r} is too fast for {self.path.name}: at t = {t[k]:.3g} s it "
                f"moves at {speed[k]:.3g} m/s but the drive tops out at {self.top_speed:.3g} "
                f"m/s ({self._wmax:g} rad/s x {self.radius:g} m)")
        return float(speed[k] / self.top_speed)

    def demand(self, q, w):
        return {"speed": np.abs(w[:, 0]) / self.top_speed,
                "steering rate": np.abs(w[:, 1]) / self.max_steer_rate,
                "steering angle": np.abs(q[:, 3]) / self.max_steer}

    def demand_text(self, peaks):
        return (f"{peaks['speed'] * self.top_speed:.3g} m/s, "
                f"{peaks['steering rate'] * self.max_steer_rate:.3g} rad/s of steering rate "
                f"and {peaks['steering angle'] * self.max_steer:.3g} rad of steering (the "
                f"model gives {self.top_speed:.3g} m/s, {self.max_steer_rate:g} rad/s and "
                f"{self.max_steer:g} rad)")

    def describe(self):
        m = self.model
        return {**super().describe(), "type": "car", "wheelbase": self.wheelbase,
                "max_wheel_speed": self._wmax,
                "max_drive_torque": float(self._force[self._drive]),
                "drive_gain": float(m.actuator_gainprm[self._drive, 0]),
                "max_steer": self.max_steer, "max_steer_rate": self.max_steer_rate,
                "steering_stiffness": float(m.actuator_gainprm[self._steering, 0]),
                "max_steering_torque": float(self._force[self._steering])}


def robot_for(vehicle, model: mujoco.MjModel, path: Path) -> Robot:
    """The adapter for ``vehicle``'s kind (checks the model's names, and the vehicle's
    dimensions against the model's); ``vehicle`` may be a kind's name ("unicycle", "car"),
    which checks no dimensions."""
    kind = vehicle if isinstance(vehicle, str) else vehicle.kind
    given = None if isinstance(vehicle, str) else vehicle
    if kind == "unicycle":
        return DiffDriveRobot(model, path, given)
    if kind == "car":
        return CarRobot(model, path, given)
    raise ParameterError(f"the physics loop drives a unicycle or a car, not a {kind}")


def _model_robot(kind: str, model) -> Robot:
    path = model_path(model, kind)
    return robot_for(kind, load_model(path, timestep=None), path)


def model_limits(kind: str = "unicycle", model: str | PathLike = "auto") -> Limits:
    """The limits of the MuJoCo robot for ``kind``, read from its MJCF (:attr:`Robot.limits`).

    Parameters
    ----------
    kind : {"unicycle", "car"}
    model : str or path-like
        ``"auto"`` (the shipped model), a shipped model's name, or an MJCF file (see
        :func:`~transverse.physics.model_path`).
    """
    return _model_robot(kind, model).limits


def vehicle_for(kind: str = "unicycle", model: str | PathLike = "auto", **params):
    """The kinematic vehicle of a MuJoCo robot: its dimensions (the unicycle's width is the
    wheel track, the car's wheelbase the axles' distance) and its limits read from the
    MJCF, never typed twice. The vehicle to build the tracker of a physics run on.

    Parameters
    ----------
    kind : {"unicycle", "car"}
    model : str or path-like
        As :func:`model_limits`.
    **params
        The vehicle constructor's other arguments (``length``, ``width`` of a car); a
        limit given here (``max_speed=1.0``) replaces the model's, to ask the tracker for
        less than the robot can do.
    """
    from ..vehicles import make_vehicle

    if "limits" in params:
        raise ParameterError("vehicle_for takes its limits from the model; give single "
                             "limits (max_speed=...) to tighten them")
    robot = _model_robot(kind, model)
    if kind == "unicycle":
        params.setdefault("width", robot.track)
    else:
        params.setdefault("wheelbase", robot.wheelbase)
    return make_vehicle(kind, limits=robot.limits, **params)
