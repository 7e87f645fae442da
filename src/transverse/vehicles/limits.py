"""A vehicle's physical limits: speeds, accelerations, turn and steering limits.

Every limit is a bound on an absolute value. The controls' limits form a polytope
``|C w| <= b`` (a box, and for a differential drive the diamond of its wheels' rim speed
|v| + |omega| track / 2); the accelerations' another, on the change of the controls per
second; the steering angle and the hitch angles bound the configuration. A tracker keeps
its commands inside them by construction (docs/mathematics.md section 19); the plant's
:meth:`~transverse.vehicles.Vehicle.saturate` only models what an actuator does with a
command beyond them, which a tracker of this library never sends.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import numpy as np

from ..errors import ParameterError

__all__ = ["LIMIT_UNITS", "Limits"]

#: each limit's unit, as the command line and the figures print it
LIMIT_UNITS = {"max_speed": "m/s", "max_accel": "m/s^2", "max_turn_rate": "rad/s",
               "max_turn_accel": "rad/s^2", "max_steer": "rad", "max_steer_rate": "rad/s",
               "max_hitch": "rad", "max_wheel_speed": "m/s", "max_wheel_accel": "m/s^2",
               "wheel_track": "m"}

#: limits that bound an angle of the configuration, which the model needs below pi/2
_ANGLES = ("max_steer", "max_hitch")


@dataclass(frozen=True)
class Limits:
    """Bounds on a vehicle's controls, their rates and its shape angles (None: no limit).

    Parameters
    ----------
    max_speed : float
        |v|, m/s, of the tracked body (the rear axle of a car, the tractor of a train).
    max_accel : float
        |v'|, m/s^2.
    max_turn_rate, max_turn_accel : float
        |omega| (rad/s) and |omega'| (rad/s^2) of a unicycle tractor.
    max_steer, max_steer_rate : float
        |steer| (rad, below pi/2) and |steer'| (rad/s) of a car tractor.
    max_hitch : float
        |beta_i| (rad, below pi/2) of every trailer's hitch angle.
    max_wheel_speed, max_wheel_accel, wheel_track : float
        A differential drive: each wheel's rim speed |v +- omega track / 2| (m/s) and its
        rate (m/s^2), for the given track (m) between the wheels.
    """

    max_speed: float | None = None
    max_accel: float | None = None
    max_turn_rate: float | None = None
    max_turn_accel: float | None = None
    max_steer: float | None = None
    max_steer_rate: float | None = None
    max_hitch: float | None = None
    max_wheel_speed: float | None = None
    max_wheel_accel: float | None = None
    wheel_track: float | None = None

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if value is None:
                continue
            try:
                v = float(value)
            except (TypeError, ValueError):
                raise ParameterError(f"{f.name} must be a positive number, got {value!r}"
                                     ) from None
            if not math.isfinite(v) or v <= 0:
                raise ParameterError(f"{f.name} must be a positive finite number "
                                     f"({LIMIT_UNITS[f.name]}), got {value!r}")
            if f.name in _ANGLES and v >= math.pi / 2:
                raise ParameterError(f"{f.name} must be below pi/2 rad (the model's "
                                     f"domain), got {v:g}")
            object.__setattr__(self, f.name, v)
        wheels = (self.max_wheel_speed, self.max_wheel_accel)
        if any(w is not None for w in wheels) and self.wheel_track is None:
            raise ParameterError("max_wheel_speed and max_wheel_accel need wheel_track")

    @classmethod
    def unlimited(cls) -> Limits:
        """No limit at all: the kinematic model of the theory (controls unbounded)."""
        return cls()

    def replace(self, **changes) -> Limits:
        """These limits with some replaced (None removes one); unknown names raise."""
        known = {f.name for f in fields(self)}
        for name in changes:
            if name not in known:
                raise ParameterError(f"unknown limit {name!r}; limits are "
                                     f"{', '.join(sorted(known))}")
        return replace(self, **changes)

    def as_dict(self) -> dict[str, float]:
        """The limits that are set, by name (what ``metrics.json`` records)."""
        return {f.name: getattr(self, f.name) for f in fields(self)
                if getattr(self, f.name) is not None}

    def describe(self) -> str:
        """One line, e.g. ``max_speed 2 m/s, max_steer 0.6 rad``."""
        return ", ".join(f"{k} {v:g} {LIMIT_UNITS[k]}" for k, v in self.as_dict().items()
                         ) or "no limits"

    def stopping_times(self, control_names: tuple[str, ...]) -> np.ndarray:
        """Per control, the time its accelerations' limit needs to bring it from its limit
        to 0 (0 where it has no rate limit or no limit: it can stop at once), (m,)."""
        top = {"v": self.max_speed or self.max_wheel_speed,
               "omega": self.max_turn_rate or (self.max_wheel_speed and
                                               self.max_wheel_speed / (self.wheel_track / 2)),
               "steer_rate": self.max_steer_rate}
        rate = {"v": self.max_accel or self.max_wheel_accel,
                "omega": self.max_turn_accel or (self.max_wheel_accel and
                                                 self.max_wheel_accel / (self.wheel_track / 2))}
        return np.array([top[c] / rate[c] if top.get(c) and rate.get(c) else 0.0
                         for c in control_names])

    # --- the polytopes ---------------------------------------------------------------------
    def control_rows(self, control_names: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
        """(C, b), C of shape (r, m): the controls are within the limits iff |C w| <= b."""
        return self._rows(control_names, {"v": self.max_speed, "omega": self.max_turn_rate,
                                          "steer_rate": self.max_steer_rate},
                          self.max_wheel_speed)

    def rate_rows(self, control_names: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
        """(C, b): the controls' rates are within the limits iff |C w'| <= b."""
        return self._rows(control_names, {"v": self.max_accel, "omega": self.max_turn_accel},
                          self.max_wheel_accel)

    def _rows(self, names, bounds, wheel):
        m = len(names)
        rows, rhs = [], []
        for i, name in enumerate(names):
            if bounds.get(name) is not None:
                rows.append(np.eye(m)[i])
                rhs.append(bounds[name])
        if wheel is not None and "omega" in names:
            iv, io = names.index("v"), names.index("omega")
            for side in (1.0, -1.0):
                row = np.zeros(m)
                row[iv], row[io] = 1.0, side * self.wheel_track / 2
                rows.append(row)
                rhs.append(wheel)
        return np.array(rows, dtype=float).reshape(-1, m), np.array(rhs, dtype=float)
