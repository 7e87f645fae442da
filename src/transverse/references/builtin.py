"""The built-in reference motions, with analytic poses and exact analytic velocities.

Each factory checks its parameters and returns the motion, not a
:class:`~transverse.references.Reference`: :meth:`~transverse.references.Reference.builtin`
(which documents the parameters) looks the factories up here and wraps their motion, so this
module does not depend on the class.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from .._validate import finite, positive
from ..errors import ParameterError
from .profiles import TwistProfile, smoothstep, smoothstep_rate
from .state import Evaluator

__all__ = ["BUILTINS", "BUILTIN_REFERENCES", "Motion"]

Motion = tuple[Evaluator, float | None]
"""A built-in's evaluator and its end time (None: unending); every built-in starts at 0."""


def _stack(t: np.ndarray, *components) -> np.ndarray:
    """Stack scalar or array components into (..., k), broadcast to t's shape."""
    return np.stack(np.broadcast_arrays(t, *components)[1:], axis=-1)


def _still(x: float = 0.0, y: float = 0.0, theta: float = 0.0) -> Motion:
    x, y, theta = finite(x, "x"), finite(y, "y"), finite(theta, "theta")
    return (lambda t: (_stack(t, x, y, theta), _stack(t, 0.0, 0.0, 0.0))), None


def _uniform(vx: float, vy: float, heading: float) -> Motion:
    """Constant velocity from the origin with a constant heading."""
    return (lambda t: (_stack(t, vx * t, vy * t, heading), _stack(t, vx, vy, 0.0))), None


def _line(speed: float = 0.5, heading: float = 0.0) -> Motion:
    speed, heading = positive(speed, "speed"), finite(heading, "heading")
    return _uniform(speed * math.cos(heading), speed * math.sin(heading), heading)


def _sideways(speed: float = 0.3) -> Motion:
    return _uniform(0.0, positive(speed, "speed"), 0.0)


def _reverse(speed: float = 0.3) -> Motion:
    return _uniform(-positive(speed, "speed"), 0.0, 0.0)


def _circle(radius: float = 2.0, speed: float = 0.5) -> Motion:
    radius, speed = positive(radius, "radius"), positive(speed, "speed")
    rate = speed / radius

    def evaluate(t):
        theta = rate * t
        c, s = np.cos(theta), np.sin(theta)
        pose = _stack(t, radius * s, radius * (1.0 - c), theta)
        return pose, _stack(t, speed * c, speed * s, rate)

    return evaluate, None


def _figure8(a: float = 2.0, b: float = 2.0, period: float = 40.0) -> Motion:
    a, b, period = positive(a, "a"), positive(b, "b"), positive(period, "period")
    w = 2.0 * np.pi / period

    def evaluate(t):
        s = w * t
        dx, dy = a * w * np.cos(s), b * w * np.cos(2.0 * s)
        ddx, ddy = -a * w**2 * np.sin(s), -2.0 * b * w**2 * np.sin(2.0 * s)
        # dx = 0 forces cos 2s = -1, so the velocity never points along +y: rotating it by
        # +pi/2 keeps atan2 away from its cut, giving a continuous heading in (-3pi/2, pi/2].
        # The speed never vanishes, for the same reason.
        theta = np.arctan2(dx, -dy) - np.pi / 2
        omega = (dx * ddy - dy * ddx) / (dx**2 + dy**2)
        pose = _stack(t, a * np.sin(s), 0.5 * b * np.sin(2.0 * s), theta)
        return pose, _stack(t, dx, dy, omega)

    return evaluate, None


def _spin(omega: float = 0.5, x: float = 0.0, y: float = 0.0) -> Motion:
    omega, x, y = finite(omega, "omega"), finite(x, "x"), finite(y, "y")
    if omega == 0.0:
        raise ParameterError("spin needs a non-zero omega; use 'still' for a fixed pose")
    return (lambda t: (_stack(t, x, y, omega * t), _stack(t, 0.0, 0.0, omega))), None


def _stop_and_go(distance: float = 1.0, move_time: float = 3.0, stop_time: float = 3.0) -> Motion:
    distance = positive(distance, "distance")
    move_time, stop_time = positive(move_time, "move_time"), positive(stop_time, "stop_time")

    def evaluate(t):
        # divmod keeps the phase in [0, period) even where t / period rounds badly.
        cycles, phase = np.divmod(t, move_time + stop_time)
        s = phase / move_time
        x = distance * (cycles + smoothstep(s))
        vx = distance / move_time * smoothstep_rate(s)
        return _stack(t, x, 0.0, 0.0), _stack(t, vx, 0.0, 0.0)

    return evaluate, None


def _zigzag(
    speed: float = 0.4, amplitude: float = 1.0, wavelength: float = 4.0, rounding: float = 0.05
) -> Motion:
    speed, amplitude = positive(speed, "speed"), positive(amplitude, "amplitude")
    wavelength, rounding = positive(wavelength, "wavelength"), positive(rounding, "rounding")
    if rounding >= 1.0:
        raise ParameterError(f"rounding must be in (0, 1), got {rounding!r}")
    # y = A arcsin(c sin(k x)) / arcsin(c): a triangle wave as c -> 1, smooth for c < 1,
    # normalised so the peaks are exactly +-A.
    c = 1.0 - rounding
    k = 2.0 * np.pi / wavelength
    gain = amplitude / np.arcsin(c)

    def evaluate(t):
        x = speed * t
        sin, cos = np.sin(k * x), np.cos(k * x)
        root = np.sqrt(1.0 - (c * sin) ** 2)
        slope = gain * c * k * cos / root
        bend = -gain * c * k**2 * (1.0 - c**2) * sin / root**3
        # x' = speed > 0, so the tangent heading is arctan(dy/dx), continuous.
        omega = speed * bend / (1.0 + slope**2)
        pose = _stack(t, x, gain * np.arcsin(c * sin), np.arctan(slope))
        return pose, _stack(t, speed, speed * slope, omega)

    return evaluate, None


# The demo's tour: (duration s, v_forward m/s, v_lateral m/s, omega rad/s) per phase.
_TOUR = (
    (3.0, 0.0, 0.0, 0.0),  # stand still
    (7.0, 0.4, 0.0, 0.0),  # straight line
    (3.0, 0.0, 0.0, 0.0),  # stop
    (6.0, 0.0, 0.3, 0.0),  # slide sideways (to the left)
    (6.0, 0.0, 0.0, np.pi / 6),  # half a turn on the spot
    (12.0, 0.4, 0.0, np.pi / 6),  # a full loop of radius 0.76 m
    (3.0, 0.0, 0.0, 0.0),  # stop
)


def _tour() -> Motion:
    profile = TwistProfile(_TOUR, 1.0, (0.0, 0.0, 0.0))
    return profile.evaluate, profile.t_end


BUILTINS: dict[str, Callable[..., Motion]] = {
    "still": _still,
    "line": _line,
    "circle": _circle,
    "figure8": _figure8,
    "sideways": _sideways,
    "spin": _spin,
    "stop-and-go": _stop_and_go,
    "reverse": _reverse,
    "zigzag": _zigzag,
    "tour": _tour,
}
"""Factory of each built-in, by name; a factory's keyword parameters are the built-in's."""

BUILTIN_REFERENCES: tuple[str, ...] = tuple(BUILTINS)
"""Names accepted by :meth:`~transverse.references.Reference.builtin`."""
