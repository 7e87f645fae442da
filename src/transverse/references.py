"""Reference motions: a moving frame (x, y, theta) in the plane, as a function of time.

A reference is a point P_r = (x, y) with a heading theta whose velocities (x', y', theta')
are **independent**: it need not be admissible for any vehicle, so it may slide sideways,
turn on the spot or stand still (``notes/math.md``, reference frame B_r). Every evaluation
broadcasts over times of any shape.

Sources of references:

- built-ins with analytic poses and exact analytic velocities (:meth:`Reference.builtin`);
- a body-frame twist profile, integrated once (:meth:`Reference.from_body_twist`), of which
  the built-in ``tour`` is one instance;
- a CSV file in the format of ``design.md`` (:meth:`Reference.from_csv`).
"""

from __future__ import annotations

import inspect
import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import NoReturn

import numpy as np
from scipy.interpolate import BSpline, CubicHermiteSpline, make_smoothing_spline

from . import _components as comp
from ._validate import check_finite, positive
from .errors import InputFileError, ParameterError, ShapeError

__all__ = ["BUILTIN_REFERENCES", "Reference", "ReferenceState", "body_twist", "reference"]

Evaluator = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]

_POSE_COLUMNS = ("t", "x", "y", "theta")
_VELOCITY_COLUMNS = ("vx", "vy", "omega")
_CSV_HEADER = ",".join(_POSE_COLUMNS + _VELOCITY_COLUMNS)
# make_smoothing_spline needs at least 5 points; a Hermite spline needs 2.
_MIN_ROWS_WITH_VELOCITY = 2
_MIN_ROWS_WITHOUT_VELOCITY = 5
# Enough Gauss-Legendre nodes that quadrature over a smooth piece of at most
# _MAX_QUADRATURE_STEP seconds is exact to rounding for the gentle twists references use.
_GAUSS_NODES, _GAUSS_WEIGHTS = np.polynomial.legendre.leggauss(8)
_MAX_QUADRATURE_STEP = 0.5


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


class Reference:
    """A reference motion: pose and velocity as functions of time.

    Usually made with :meth:`builtin`, :meth:`from_body_twist` or :meth:`from_csv`.

    Parameters
    ----------
    evaluate : callable
        ``evaluate(t) -> (pose, velocity)`` for a float array ``t`` of any shape inside the
        time range, each result of shape ``t.shape + (3,)``; the velocity must be the time
        derivative of the pose.
    name : str
        Name shown in messages and plots.
    t0 : float
        Start time.
    t_end : float or None
        End time of a finite reference; ``None`` for one defined for all t >= t0.

    Attributes
    ----------
    name : str
    t0 : float
    t_end : float or None
    duration : float or None
        ``t_end - t0``, or ``None`` for an unending reference.
    """

    def __init__(
        self, evaluate: Evaluator, *, name: str, t0: float = 0.0, t_end: float | None = None
    ) -> None:
        if t_end is not None and not t_end > t0:
            raise ParameterError(f"reference {name!r}: t_end = {t_end} must exceed t0 = {t0}")
        self._evaluate = evaluate
        self.name = name
        self.t0 = float(t0)
        self.t_end = None if t_end is None else float(t_end)

    @property
    def duration(self) -> float | None:
        return None if self.t_end is None else self.t_end - self.t0

    def __repr__(self) -> str:
        return f"Reference({self.name!r}, t0={self.t0:g}, duration={self.duration})"

    def at(self, t) -> ReferenceState:
        """Pose and velocity at time(s) ``t``.

        Parameters
        ----------
        t : float or array_like, shape (...)
            Times in [t0, t_end] (or t >= t0 for an unending reference). Times within a few
            rounding units of an end are taken as that end, so that ``t0 + duration`` is
            always accepted.

        Returns
        -------
        ReferenceState
            ``pose`` and ``velocity`` of shape ``t.shape + (3,)``.

        Raises
        ------
        ParameterError
            If a time is outside the range; nothing is extrapolated.
        """
        times = self._checked_times(t)
        pose, velocity = self._evaluate(times)
        return ReferenceState(pose=pose, velocity=velocity)

    def pose(self, t) -> np.ndarray:
        """x, y, theta at time(s) ``t``, shape ``t.shape + (3,)``; see :meth:`at`."""
        return self.at(t).pose

    def velocity(self, t) -> np.ndarray:
        """vx, vy, omega at time(s) ``t``, shape ``t.shape + (3,)``; see :meth:`at`."""
        return self.at(t).velocity

    def _checked_times(self, t) -> np.ndarray:
        times = np.asarray(t, dtype=float)
        check_finite(times, "time t")
        ends = [abs(self.t0)] + ([] if self.t_end is None else [abs(self.t_end)])
        slack = 8.0 * np.finfo(float).eps * max(1.0, *ends)
        if np.any(times < self.t0 - slack):
            raise ParameterError(
                f"t = {times.min():g} is before the start of reference {self.name!r}, "
                f"defined on {self._range_text()}"
            )
        if self.t_end is not None and np.any(times > self.t_end + slack):
            raise ParameterError(
                f"t = {times.max():g} is after the end of reference {self.name!r}, "
                f"defined on {self._range_text()}"
            )
        return np.clip(times, self.t0, self.t_end)

    def _range_text(self) -> str:
        if self.t_end is None:
            return f"t >= {self.t0:g}"
        return f"[{self.t0:g}, {self.t_end:g}]"

    @classmethod
    def builtin(cls, name: str, **params) -> Reference:
        """A built-in reference by name; see :data:`BUILTIN_REFERENCES`.

        Parameters
        ----------
        name : str
            One of ``still, line, circle, figure8, sideways, spin, stop-and-go, reverse,
            zigzag, tour``.
        **params
            Keyword parameters of that reference (metres, seconds, radians):

            - ``still(x=0, y=0, theta=0)``: a fixed pose.
            - ``line(speed=0.5, heading=0)``: straight line from the origin.
            - ``circle(radius=2, speed=0.5)``: counterclockwise from (0, 0) heading 0,
              centre (0, radius), heading tangent.
            - ``figure8(a=2, b=2, period=40)``: x = a sin(w t), y = (b/2) sin(2 w t),
              w = 2 pi / period, heading tangent.
            - ``sideways(speed=0.3)``: heading 0 while moving along +y.
            - ``spin(omega=0.5, x=0, y=0)``: turning on the spot, theta = omega t.
            - ``stop-and-go(distance=1, move_time=3, stop_time=3)``: along +x, a quintic
              smoothstep of ``distance`` in ``move_time``, then stopped for ``stop_time``,
              repeated forever (peak speed 1.875 distance / move_time).
            - ``reverse(speed=0.3)``: heading 0 while moving along -x.
            - ``zigzag(speed=0.4, amplitude=1, wavelength=4, rounding=0.05)``: x = speed t,
              y a triangle wave of x with corners rounded (smaller ``rounding``, sharper
              corners), heading tangent.
            - ``tour()``: 40 s; still, line, stop, sideways, spin, loop, stop.

        Raises
        ------
        ParameterError
            For an unknown name (listing the valid ones), an unknown parameter or a value
            out of its domain.
        """
        factory = _BUILTINS.get(name)
        if factory is None:
            raise ParameterError(
                f"unknown reference {name!r}; built-in references are "
                + ", ".join(BUILTIN_REFERENCES)
            )
        accepted = tuple(inspect.signature(factory).parameters)
        unknown = sorted(set(params) - set(accepted))
        if unknown:
            raise ParameterError(
                f"reference {name!r} has no parameter {', '.join(unknown)}; its parameters "
                f"are {', '.join(accepted) or '(none)'}"
            )
        return factory(**params)

    @classmethod
    def from_body_twist(
        cls,
        segments: Sequence[Sequence[float]],
        blend: float = 1.0,
        *,
        start: Sequence[float] = (0.0, 0.0, 0.0),
        name: str = "body-twist",
    ) -> Reference:
        """A finite reference driven by a piecewise-constant body twist, smoothly blended.

        Segment i holds the body twist (v_forward, v_lateral, omega) for its duration; at
        each boundary the twist moves to the next segment's by a quintic smoothstep over
        ``blend`` seconds centred on the boundary, so the twist is C^2 in time. Because the
        smoothstep is antisymmetric about its midpoint, each blend has the same integral as
        the sharp step: a segment turns by exactly omega * duration when its neighbours do
        not turn. The motion is theta' = omega, p' = R(theta) (v_forward, v_lateral).

        theta is integrated in closed form. The position is integrated once, at
        construction, by Gauss-Legendre quadrature between knots that include every blend
        end (so each piece is smooth); each evaluation then adds a quadrature from the
        nearest knot, so the pose is accurate to rounding and the velocity, R(theta) times
        the body twist, is exact.

        Parameters
        ----------
        segments : sequence of (duration, v_forward, v_lateral, omega)
            Durations in seconds, each at least ``blend``; speeds in m/s, rad/s.
        blend : float
            Length of each blend, seconds (> 0).
        start : (x, y, theta)
            Pose at t = 0.
        name : str
            Name of the reference.

        Returns
        -------
        Reference
            Defined on [0, sum of durations].
        """
        profile = _TwistProfile(segments, blend, start)
        return cls(profile.evaluate, name=name, t0=0.0, t_end=profile.t_end)

    @classmethod
    def from_csv(cls, path: str | os.PathLike) -> Reference:
        """Read a reference from a CSV file (format in ``design.md``).

        The header is ``t,x,y,theta`` with optionally all of ``vx,vy,omega`` (world-frame
        velocity of the reference point and heading rate); SI units, radians, ``t``
        strictly increasing, ``#`` lines are comments. theta is unwrapped first, so a
        heading wrapped to (-pi, pi] is read as a continuous one.

        With velocity columns the pose is the cubic Hermite spline through the samples with
        the given velocities as derivatives, and the velocity is that spline's derivative.
        Without them, each of x, y and theta is a cubic smoothing spline of the samples with
        its smoothing chosen by generalised cross-validation (``make_smoothing_spline``
        with ``lam=None``): nearly interpolating for clean samples, smoothing for noisy
        ones. Pose and velocity are that spline and its derivative, so they agree. Near the
        ends the spline's natural boundary condition makes velocities less accurate.

        Parameters
        ----------
        path : str or path-like
            The CSV file.

        Returns
        -------
        Reference
            Defined on [first t, last t].

        Raises
        ------
        InputFileError
            With one line naming the file, the line and the problem, for a missing or empty
            file, missing, unknown or repeated columns, only some of vx, vy, omega, a
            non-number or non-finite value, t not strictly increasing, or too few rows (2
            with velocity columns, 5 without).
        """
        path = Path(path)
        columns, data = _read_reference_csv(path)
        t = data[:, columns.index("t")]
        pose = data[:, [columns.index(c) for c in _POSE_COLUMNS[1:]]]
        pose[:, 2] = np.unwrap(pose[:, 2])
        if "vx" in columns:
            velocity = data[:, [columns.index(c) for c in _VELOCITY_COLUMNS]]
            pose_fn = CubicHermiteSpline(t, pose, velocity, axis=0, extrapolate=False)
        else:
            # One smoothing parameter per coordinate: x, y and theta differ in scale.
            parts = [make_smoothing_spline(t, pose[:, i]) for i in range(3)]
            # Their knots depend on t alone, so the three share them and form one spline.
            coefficients = np.stack([p.c for p in parts], axis=-1)
            pose_fn = BSpline(parts[0].t, coefficients, parts[0].k, extrapolate=False)
        velocity_fn = pose_fn.derivative()

        def evaluate(times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            return pose_fn(times), velocity_fn(times)

        return cls(evaluate, name=path.stem, t0=float(t[0]), t_end=float(t[-1]))

    def to_csv(self, path: str | os.PathLike, t) -> None:
        """Write ``t,x,y,theta,vx,vy,omega`` rows at times ``t``.

        Values are written with 17 significant digits, so :meth:`from_csv` reads back the
        same numbers and reproduces pose and velocity at these times to rounding.

        Parameters
        ----------
        path : str or path-like
            Output file; nothing is written if ``t`` is refused.
        t : array_like, shape (n,)
            Strictly increasing times inside the reference's range.
        """
        times = np.asarray(t, dtype=float)
        if times.ndim != 1 or times.size == 0:
            raise ShapeError(f"t must be a non-empty 1-D array of times, got shape {times.shape}")
        if np.any(np.diff(times) <= 0):
            raise ParameterError("t must be strictly increasing to be written to a CSV")
        rows = np.column_stack([times, self.at(times).as_array()])
        np.savetxt(
            path,
            rows,
            fmt="%.17g",
            delimiter=",",
            header=f"# reference {self.name}\n{_CSV_HEADER}",
            comments="",
        )

    def plot(self, t=None, ax=None):
        """Plot the path in the plane, with heading arrows at regular times.

        Parameters
        ----------
        t : array_like, optional
            Times to draw; default 400 times over the range (the first 30 s of an unending
            reference).
        ax : matplotlib Axes, optional
            Axes to draw on; a new figure by default.

        Returns
        -------
        matplotlib.axes.Axes
        """
        if t is None:
            end = self.t0 + 30.0 if self.t_end is None else self.t_end
            t = np.linspace(self.t0, end, 400)
        pose = self.pose(np.ravel(t))
        if ax is None:
            import matplotlib.pyplot as plt

            _, ax = plt.subplots()
        ax.plot(pose[:, 0], pose[:, 1], lw=1.5, label=self.name)
        arrows = pose[:: max(1, len(pose) // 16)]
        extent = np.ptp(pose[:, :2], axis=0).max()
        # A still or spinning reference has no extent; its arrows still need a length.
        length = max(0.06 * extent, 0.1)
        heading = length * np.stack([np.cos(arrows[:, 2]), np.sin(arrows[:, 2])], axis=-1)
        ax.quiver(
            arrows[:, 0],
            arrows[:, 1],
            heading[:, 0],
            heading[:, 1],
            angles="xy",
            scale_units="xy",
            scale=1.0,
            color=ax.lines[-1].get_color(),
        )
        # quiver does not autoscale to its arrows' tips, which matter when the path is short.
        ax.update_datalim(arrows[:, :2] + heading)
        ax.autoscale_view()
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_title(f"reference {self.name}")
        return ax


def reference(name_or_path: str | os.PathLike, **params) -> Reference:
    """A built-in reference by name, or one read from a path ending in ``.csv``.

    See :meth:`Reference.builtin` and :meth:`Reference.from_csv`.
    """
    if isinstance(name_or_path, os.PathLike) or str(name_or_path).lower().endswith(".csv"):
        if params:
            raise ParameterError(
                f"a CSV reference takes no parameters, got {', '.join(sorted(params))}"
            )
        return Reference.from_csv(name_or_path)
    return Reference.builtin(name_or_path, **params)


# --- smoothstep -----------------------------------------------------------------------------


def _smoothstep(s: np.ndarray) -> np.ndarray:
    """Quintic 10 s^3 - 15 s^4 + 6 s^5, 0 before s = 0 and 1 after s = 1; C^2."""
    c = np.clip(s, 0.0, 1.0)
    return c**3 * (10.0 - 15.0 * c + 6.0 * c**2)


def _smoothstep_rate(s: np.ndarray) -> np.ndarray:
    """Derivative of :func:`_smoothstep` with respect to s."""
    c = np.clip(s, 0.0, 1.0)
    return 30.0 * c**2 * (1.0 - c) ** 2


def _smoothstep_integral(s: np.ndarray) -> np.ndarray:
    """Integral of :func:`_smoothstep` from -inf to s."""
    c = np.clip(s, 0.0, 1.0)
    return c**4 * (2.5 - 3.0 * c + c**2) + np.maximum(s - 1.0, 0.0)


# --- body-twist profile ---------------------------------------------------------------------


class _TwistProfile:
    """Blended piecewise-constant body twist and the motion it drives (from_body_twist)."""

    def __init__(self, segments, blend, start) -> None:
        table = np.asarray(segments, dtype=float)
        if table.ndim != 2 or table.shape[1] != 4 or len(table) == 0:
            raise ShapeError(
                "segments must be a non-empty sequence of (duration, v_forward, v_lateral, "
                f"omega), got shape {table.shape}"
            )
        check_finite(table, "segments")
        self.blend = positive(blend, "blend")
        short = np.flatnonzero(table[:, 0] < self.blend)
        if short.size:
            raise ParameterError(
                f"segment {short[0]} lasts {table[short[0], 0]:g} s, shorter than the blend "
                f"{self.blend:g} s"
            )
        self.start = np.asarray(start, dtype=float)
        if self.start.shape != (3,):
            raise ShapeError(f"start must be (x, y, theta), got shape {self.start.shape}")
        check_finite(self.start, "start")
        ends = np.cumsum(table[:, 0])
        self.t_end = float(ends[-1])
        self.first = table[0, 1:]
        self.boundaries = ends[:-1]
        self.jumps = np.diff(table[:, 1:], axis=0)
        self.knots, self.knot_positions = self._integrate_knots()

    def _phase(self, t: np.ndarray) -> np.ndarray:
        """Progress through each blend, (..., n_boundaries): 0 before, 1 after."""
        return (t[..., None] - self.boundaries) / self.blend + 0.5

    def twist(self, t: np.ndarray) -> np.ndarray:
        """Body twist (v_forward, v_lateral, omega), (..., 3)."""
        return self.first + _smoothstep(self._phase(t)) @ self.jumps

    def heading(self, t: np.ndarray) -> np.ndarray:
        """theta(t) in closed form: the integral of omega."""
        turned = self.blend * _smoothstep_integral(self._phase(t)) @ self.jumps[:, 2]
        return self.start[2] + self.first[2] * t + turned

    def world_velocity(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """theta and (vx, vy, omega) at t."""
        theta = self.heading(t)
        twist = self.twist(t)
        c, s = np.cos(theta), np.sin(theta)
        vx = c * twist[..., 0] - s * twist[..., 1]
        vy = s * twist[..., 0] + c * twist[..., 1]
        return theta, np.stack([vx, vy, twist[..., 2]], axis=-1)

    def _displacement(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Integral of (vx, vy) from a to b, (..., 2); exact to rounding on a smooth piece."""
        half = 0.5 * (b - a)
        nodes = (a + half)[..., None] + half[..., None] * _GAUSS_NODES
        _, velocity = self.world_velocity(nodes)
        return half[..., None] * np.einsum("...nk,n->...k", velocity[..., :2], _GAUSS_WEIGHTS)

    def _integrate_knots(self) -> tuple[np.ndarray, np.ndarray]:
        # Blend ends are where the twist stops being analytic: quadrature must not cross them.
        half = self.blend / 2
        breaks = np.unique(
            np.concatenate([[0.0, self.t_end], self.boundaries - half, self.boundaries + half])
        )
        pieces = np.ceil(np.diff(breaks) / _MAX_QUADRATURE_STEP).astype(int)
        knots = np.concatenate(
            [
                np.linspace(a, b, n, endpoint=False)
                for a, b, n in zip(breaks[:-1], breaks[1:], pieces, strict=True)
            ]
            + [[self.t_end]]
        )
        steps = self._displacement(knots[:-1], knots[1:])
        positions = self.start[:2] + np.concatenate([[[0.0, 0.0]], np.cumsum(steps, axis=0)])
        return knots, positions

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        k = np.clip(np.searchsorted(self.knots, t, side="right") - 1, 0, len(self.knots) - 2)
        position = self.knot_positions[k] + self._displacement(self.knots[k], t)
        theta, velocity = self.world_velocity(t)
        return np.concatenate([position, theta[..., None]], axis=-1), velocity


# --- built-ins ------------------------------------------------------------------------------


def _finite(value, name: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a finite number, got {value!r}") from None
    if not math.isfinite(v):
        raise ParameterError(f"{name} must be a finite number, got {value!r}")
    return v


def _stack(t: np.ndarray, *components) -> np.ndarray:
    """Stack scalar or array components into (..., k), broadcast to t's shape."""
    return np.stack(np.broadcast_arrays(t, *components)[1:], axis=-1)


def _still(x: float = 0.0, y: float = 0.0, theta: float = 0.0) -> Reference:
    x, y, theta = _finite(x, "x"), _finite(y, "y"), _finite(theta, "theta")
    return Reference(lambda t: (_stack(t, x, y, theta), _stack(t, 0.0, 0.0, 0.0)), name="still")


def _uniform(name: str, vx: float, vy: float, heading: float) -> Reference:
    """Constant velocity from the origin with a constant heading."""
    return Reference(
        lambda t: (_stack(t, vx * t, vy * t, heading), _stack(t, vx, vy, 0.0)), name=name
    )


def _line(speed: float = 0.5, heading: float = 0.0) -> Reference:
    speed, heading = positive(speed, "speed"), _finite(heading, "heading")
    return _uniform("line", speed * math.cos(heading), speed * math.sin(heading), heading)


def _sideways(speed: float = 0.3) -> Reference:
    return _uniform("sideways", 0.0, positive(speed, "speed"), 0.0)


def _reverse(speed: float = 0.3) -> Reference:
    return _uniform("reverse", -positive(speed, "speed"), 0.0, 0.0)


def _circle(radius: float = 2.0, speed: float = 0.5) -> Reference:
    radius, speed = positive(radius, "radius"), positive(speed, "speed")
    rate = speed / radius

    def evaluate(t):
        theta = rate * t
        c, s = np.cos(theta), np.sin(theta)
        pose = _stack(t, radius * s, radius * (1.0 - c), theta)
        return pose, _stack(t, speed * c, speed * s, rate)

    return Reference(evaluate, name="circle")


def _figure8(a: float = 2.0, b: float = 2.0, period: float = 40.0) -> Reference:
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

    return Reference(evaluate, name="figure8")


def _spin(omega: float = 0.5, x: float = 0.0, y: float = 0.0) -> Reference:
    omega, x, y = _finite(omega, "omega"), _finite(x, "x"), _finite(y, "y")
    if omega == 0.0:
        raise ParameterError("spin needs a non-zero omega; use 'still' for a fixed pose")
    return Reference(
        lambda t: (_stack(t, x, y, omega * t), _stack(t, 0.0, 0.0, omega)), name="spin"
    )


def _stop_and_go(
    distance: float = 1.0, move_time: float = 3.0, stop_time: float = 3.0
) -> Reference:
    distance = positive(distance, "distance")
    move_time, stop_time = positive(move_time, "move_time"), positive(stop_time, "stop_time")

    def evaluate(t):
        # divmod keeps the phase in [0, period) even where t / period rounds badly.
        cycles, phase = np.divmod(t, move_time + stop_time)
        s = phase / move_time
        x = distance * (cycles + _smoothstep(s))
        vx = distance / move_time * _smoothstep_rate(s)
        return _stack(t, x, 0.0, 0.0), _stack(t, vx, 0.0, 0.0)

    return Reference(evaluate, name="stop-and-go")


def _zigzag(
    speed: float = 0.4, amplitude: float = 1.0, wavelength: float = 4.0, rounding: float = 0.05
) -> Reference:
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

    return Reference(evaluate, name="zigzag")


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


def _tour() -> Reference:
    return Reference.from_body_twist(_TOUR, blend=1.0, name="tour")


_BUILTINS: dict[str, Callable[..., Reference]] = {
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

BUILTIN_REFERENCES: tuple[str, ...] = tuple(_BUILTINS)
"""Names accepted by :meth:`Reference.builtin`."""


# --- CSV ------------------------------------------------------------------------------------


def _read_reference_csv(path: Path) -> tuple[list[str], np.ndarray]:
    """Parse and check a reference CSV; return its column names and data, (rows, columns)."""

    def fail(problem: str, line: int | None = None) -> NoReturn:
        where = f"{path}: " if line is None else f"{path}: line {line}: "
        raise InputFileError(where + problem)

    try:
        text = path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        fail("file not found")
    except (OSError, UnicodeDecodeError) as exc:
        fail(f"cannot read the file ({exc})")

    lines = [
        (number, line.strip())
        for number, line in enumerate(text.splitlines(), start=1)
        if line.strip() and not line.lstrip().startswith("#")
    ]
    if not lines:
        fail("no header: the file is empty or has only comments")
    header_line, header = lines[0]
    columns = [name.strip() for name in header.split(",")]
    _check_columns(columns, lambda problem: fail(problem, header_line))

    rows = []
    for number, line in lines[1:]:
        fields = line.split(",")
        if len(fields) != len(columns):
            fail(f"expected {len(columns)} values ({','.join(columns)}), got {len(fields)}", number)
        row = []
        for column, field in zip(columns, fields, strict=True):
            try:
                value = float(field)
            except ValueError:
                fail(f"column {column!r}: {field.strip()!r} is not a number", number)
            if not math.isfinite(value):
                fail(f"column {column!r}: {field.strip()!r} is not finite", number)
            row.append(value)
        rows.append(row)

    needed = _MIN_ROWS_WITH_VELOCITY if "vx" in columns else _MIN_ROWS_WITHOUT_VELOCITY
    if len(rows) < needed:
        fail(
            f"{len(rows)} data rows; at least {needed} are needed "
            f"({_MIN_ROWS_WITH_VELOCITY} with velocity columns, "
            f"{_MIN_ROWS_WITHOUT_VELOCITY} without)"
        )
    data = np.array(rows)
    t = data[:, columns.index("t")]
    bad = np.flatnonzero(np.diff(t) <= 0)
    if bad.size:
        i = bad[0] + 1
        fail(
            f"t = {t[i]:.17g} does not increase from the previous row's t = {t[i - 1]:.17g} "
            "(t must be strictly increasing)",
            lines[1 + i][0],
        )
    return columns, data


def _check_columns(columns: list[str], fail: Callable[[str], NoReturn]) -> None:
    allowed = _POSE_COLUMNS + _VELOCITY_COLUMNS
    repeated = sorted({c for c in columns if columns.count(c) > 1})
    if repeated:
        fail(f"column(s) {', '.join(repeated)} appear more than once")
    unknown = [c for c in columns if c not in allowed]
    if unknown:
        fail(
            f"unknown column(s) {', '.join(repr(c) for c in unknown)}; "
            f"allowed: {', '.join(allowed)}"
        )
    missing = [c for c in _POSE_COLUMNS if c not in columns]
    if missing:
        fail(f"missing required column(s) {', '.join(missing)} (header must have t,x,y,theta)")
    given = [c for c in _VELOCITY_COLUMNS if c in columns]
    if given and len(given) < len(_VELOCITY_COLUMNS):
        absent = [c for c in _VELOCITY_COLUMNS if c not in columns]
        fail(
            f"velocity columns must be all of vx, vy, omega or none; "
            f"has {', '.join(given)} but not {', '.join(absent)}"
        )
