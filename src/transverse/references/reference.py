"""The :class:`Reference` class: a reference motion, evaluated, checked, plotted and saved.

The motions come from :mod:`.builtin` (analytic built-ins), :mod:`.profiles` (body-twist
profiles), :mod:`.files` (CSV files) and :mod:`.bags` (ROS 2 bags); :func:`reference` picks a
built-in or a CSV file by name.
"""

from __future__ import annotations

import inspect
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .._validate import as_floats, check_finite
from ..errors import ParameterError
from .builtin import BUILTIN_REFERENCES, BUILTINS
from .files import read_csv, write_csv
from .profiles import TwistProfile
from .state import Evaluator, ReferenceState

__all__ = ["Reference", "reference"]


class Reference:
    """A reference motion: pose and velocity as functions of time.

    Usually made with :meth:`builtin`, :meth:`from_body_twist`, :meth:`from_csv` or
    :meth:`from_bag`.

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
        times = as_floats(t, "time t")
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
        factory = BUILTINS.get(name)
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
        evaluate, t_end = factory(**params)
        return cls(evaluate, name=name, t_end=t_end)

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
        profile = TwistProfile(segments, blend, start)
        return cls(profile.evaluate, name=name, t0=0.0, t_end=profile.t_end)

    @classmethod
    def from_csv(cls, path: str | os.PathLike) -> Reference:
        """Read a reference from a CSV file (format in docs/formats.md).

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
        if not isinstance(path, str | os.PathLike):
            raise ParameterError(f"path must be the path of a CSV file, got {path!r}")
        path = Path(path)
        evaluate, t0, t_end = read_csv(path)
        return cls(evaluate, name=path.stem, t0=t0, t_end=t_end)

    @classmethod
    def from_bag(cls, path: str | os.PathLike, topic: str, *, frame: str | None = None
                 ) -> Reference:
        """Read a reference from a topic of a ROS 2 bag (format in docs/formats.md).

        The bag is a rosbag2 folder (sqlite3 or MCAP storage), or its ``.db3`` or ``.mcap``
        file, read with ``rosbags``: no ROS installation is needed. The topic's type says
        where the poses are:

        - ``nav_msgs/msg/Path``: the poses of the topic's last message (a planner that
          replans publishes many; the last is the one in force), each timed by its own
          header stamp;
        - ``nav_msgs/msg/Odometry``: ``pose.pose`` of each message (the twist is not used);
        - ``geometry_msgs/msg/PoseStamped``: ``pose`` of each message;
        - ``tf2_msgs/msg/TFMessage``: every transform whose ``child_frame_id`` is ``frame``
          (required for this type, and only for it), the child frame's pose in its parent.

        Times are the header stamps (not the bag's record times), shifted so that t = 0 at
        the first pose: unlike a CSV's t, which :meth:`from_csv` keeps, a stamp is a clock
        time (seconds since 1970), too large for the controller's arithmetic. x, y are the
        position, theta the yaw of the quaternion (z and the roll and pitch are ignored).
        The poses then make the reference as a CSV without velocity columns does (the same
        code): theta unwrapped, a smoothing spline per coordinate chosen by generalised
        cross-validation, the velocity its derivative (Odometry's measured twist is not
        used, so that pose and velocity agree).

        Parameters
        ----------
        path : str or path-like
            The bag.
        topic : str
            The topic, e.g. ``"/odom"``.
        frame : str, optional
            The child frame of a ``tf2_msgs/msg/TFMessage`` topic, e.g. ``"base_link"``.

        Returns
        -------
        Reference
            Named ``BAG:TOPIC`` (``BAG:TOPIC:FRAME``), defined on [0, last stamp - first].

        Raises
        ------
        InputFileError
            With one line naming the bag, for a missing path, a file or folder that is not
            a readable ROS 2 bag (a truncated or damaged one too), and poses that do not
            make a reference: fewer than 5, stamps all zero (an untimed Path) or not
            strictly increasing, in several frames, not finite, or a zero quaternion.
        ParameterError
            Naming the topic or frame, for a topic not in the bag (listing its topics), of
            a type that is not one of the four (naming it and the supported ones), a
            transform topic without ``frame``, a ``frame`` on no transform of the topic
            (listing its child frames), or a ``frame`` for another type.
        """
        from .bags import read_bag

        evaluate, t_end, name = read_bag(path, topic, frame=frame)
        return cls(evaluate, name=name, t0=0.0, t_end=t_end)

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
        write_csv(path, t, self.at, self.name)

    def offset(self, dx: float, dy: float) -> Reference:
        """The frame carried at (dx, dy) in this reference's own frame: what to track to
        follow it at a distance (``dx = -D``: D metres behind a walking person).

        The offset frame keeps the heading theta; its point is p + R(theta) (dx, dy), so
        its velocity is that of a point of a rigid body, v + omega x r with
        r = R(theta) (dx, dy):

            vx' = vx - omega r_y,   vy' = vy + omega r_x,   omega' = omega.

        Parameters
        ----------
        dx, dy : float
            Forward and leftward offsets in metres (finite).

        Returns
        -------
        Reference
            Defined on the same time range, named ``"NAME offset (dx, dy)"``.
        """
        from .._validate import finite

        dx, dy = finite(dx, "dx"), finite(dy, "dy")
        inner = self._evaluate

        def evaluate(t):
            pose, velocity = inner(t)
            c, s = np.cos(pose[..., 2]), np.sin(pose[..., 2])
            rx, ry = c * dx - s * dy, s * dx + c * dy
            omega = velocity[..., 2]
            return (np.stack([pose[..., 0] + rx, pose[..., 1] + ry, pose[..., 2]], axis=-1),
                    np.stack([velocity[..., 0] - omega * ry, velocity[..., 1] + omega * rx,
                              omega], axis=-1))

        return Reference(evaluate, name=f"{self.name} offset ({dx:g}, {dy:g})", t0=self.t0,
                         t_end=self.t_end)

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
