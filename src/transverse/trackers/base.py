"""The interface every tracker implements, transverse and classical, and the one stepping
rule of a sampled-data loop.

A tracker is a feedback law with an internal state, the angles ``alpha`` (a transverse
tracker's torus angles, a classical tracker's oscillator, or nothing): at each sample it
reads the vehicle's configuration q in the world frame and the reference's pose and body
twist, and gives the vehicle's controls w and the rate of its angles. :meth:`Tracker.step`
(checked) and :meth:`Tracker.sample` (unchecked, what :func:`~transverse.simulate` and the
physics loop call) hold both until the next sample: the angles advance with the held rate,
which is exact for a held rate, and with ``hold`` the controls are those of the hold's
midpoint (docs/mathematics.md section 17).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable
from typing import ClassVar

import numpy as np

from .. import _components as comp
from .._validate import as_batch, check_finite, positive
from ..errors import DomainError, NonFiniteError, ParameterError, ShapeError
from ..vehicles import Vehicle
from .bounded import Rows, acceleration_rows, toward
from .sampling import predict_pose, reference_arrays

__all__ = ["Tracker"]


class Tracker(ABC):
    """A tracker: the stateless law :meth:`evaluate` and the sampled-data :meth:`step`.

    Attributes
    ----------
    vehicle : Vehicle
    precision : float
        The bound on the position error after the transient, metres. For a classical
        tracker (no tube) it is the tolerance its runs are judged by.
    name : str
        Short name, e.g. ``"car-local"``.
    n_angles : int
        Number of angles (the controller's own state).
    alpha : ndarray or None
        The angles held by :meth:`step`; None before the first step.
    sampled_only : bool
        Whether the tracker runs only in a sampled-data loop (an MPC needs the reference
        ahead of time and cannot run inside an ODE solver).
    """

    vehicle: Vehicle
    precision: float
    name: str
    n_angles: int
    sampled_only: ClassVar[bool] = False
    #: the control rate the tracker is designed for (Hz), None if it has none
    rate: float | None = None
    #: the factory behind :meth:`for_vehicle`, registered by ``trackers/factory.py``: it
    #: knows which tracker fits which vehicle, the interface does not
    _factory: ClassVar[Callable[..., Tracker] | None] = None

    def __init__(self) -> None:
        self.reset()

    @property
    def n_states(self) -> int:
        """The size of the controller's state ``alpha``: its angles (a transverse tracker
        with an adaptive tube adds its log size)."""
        return self.n_angles

    @classmethod
    def for_vehicle(cls, vehicle: str | Vehicle = "unicycle", precision: float = 0.2,
                    **options) -> Tracker:
        """The transverse tracker for a vehicle, given the precision wanted.

        See :func:`transverse.trackers.factory.tracker_for_vehicle` for the options
        (``chart``, ``gain``, ``tube_fraction``, ``heading_bound``, ``steer_bound``,
        ``funnel_rate``, ``first_tube`` and the vehicle's parameters).
        """
        return Tracker._factory(vehicle, precision, **options)

    # --- the law -------------------------------------------------------------------------
    @abstractmethod
    def evaluate(self, t, q, alpha, pose, twist) -> tuple[np.ndarray, np.ndarray]:
        """The controls w (..., m) and angle rates (..., n_angles), without input checks.

        The hot path of every loop. ``q`` (..., dim) in the world frame, ``alpha``
        (..., n_angles), ``pose`` and ``twist`` (..., 3) the reference's pose and body twist
        at t (see :func:`~transverse.trackers.sampling.reference_arrays`), all float
        arrays that broadcast together.
        """

    def controls(self, t, q, alpha, ref) -> tuple[np.ndarray, np.ndarray]:
        """The vehicle's controls w (..., m) and the angle rates alpha_dot (..., n_angles).

        Stateless but for the run's tube (set by :meth:`start`, which :meth:`step` and
        :func:`~transverse.simulate` call first). ``ref`` is a reference state at time t
        (see :func:`~transverse.trackers.sampling.reference_arrays`).
        """
        q = as_batch(q, self.vehicle.dim, "configuration q")
        alpha = as_batch(alpha, self.n_states, "alpha")
        check_finite(np.asarray(t, dtype=float), "time t")
        pose, twist = reference_arrays(ref)
        return self.evaluate(np.asarray(t, dtype=float), q, alpha, pose, twist)

    # --- the stepping rule ---------------------------------------------------------------
    def step(self, t: float, q, ref, hold: float | None = None) -> np.ndarray:
        """One sampled-data control step: the controls to hold until the next call.

        The angles alpha are the controller's state: they advance with the rate computed at
        the previous call, over the time elapsed since it (exact for a held rate). The first
        call starts the run (:meth:`start`) and chooses them by :meth:`initial_alpha`
        (unless :meth:`reset` set them).

        Parameters
        ----------
        t : float
            Time of the sample.
        q : array (..., dim)
            The measured configuration.
        ref : ReferenceState or array (..., 6)
            The reference at t (see :func:`~transverse.trackers.sampling.reference_arrays`).
        hold : float, optional
            Seconds the controls will be held. Given, the controls and the angle rate are
            those of the hold's midpoint (:meth:`held_controls`: explicit midpoint rule,
            second order in the period); None, those of time t (first order).
        """
        try:
            t = float(t)
        except (TypeError, ValueError):
            raise ParameterError(f"step time t must be a number, got {t!r}") from None
        if not math.isfinite(t):
            raise NonFiniteError(f"step time t must be finite, got {t!r}")
        if not (type(q) is np.ndarray and q.shape == (self.vehicle.dim,)
                and q.dtype == np.float64 and math.isfinite(sum(q.tolist()))):
            q = as_batch(q, self.vehicle.dim, "configuration q")  # the full check
        pose, twist = reference_arrays(ref)
        inside = np.asarray(self.in_domain(q, pose)).reshape(-1)
        if not inside.all():
            bad = q.reshape(-1, self.vehicle.dim)[~inside][0]
            raise DomainError(f"configuration q = {bad.tolist()} is outside the {self.name} "
                              f"tracker's domain relative to the reference (a heading error "
                              f"of pi/2 or more for a chart)")
        w = self.sample(t, q, pose, twist, None if hold is None else positive(hold, "hold"))
        if not math.isfinite(sum(w.reshape(-1).tolist())):
            raise NonFiniteError(f"the law gave non-finite controls {w.tolist()} at t = {t}")
        return w

    def sample(self, t: float, q: np.ndarray, pose: np.ndarray, twist: np.ndarray,
               hold: float | None = None) -> np.ndarray:
        """:meth:`step` without input checks, for loops that checked their inputs once.

        ``t`` a float, ``q`` (..., dim), ``pose`` and ``twist`` (..., 3) float arrays.
        """
        if self._last_t is None:
            self.start(t, q, pose)
            if self.alpha is None:
                self.alpha = self.initial_alpha(q, pose)
        else:
            dt = t - self._last_t
            if dt < 0:
                raise ParameterError(f"step time t = {t!r} is before the previous step's "
                                     f"{self._last_t!r}: time must not go back")
            self.alpha = self.alpha + self._alpha_dot * dt
        period = (dt if self._last_t is not None and dt > 0
                  else hold or (1.0 / self.rate if self.rate else None))
        if (q.ndim > 1 or self.alpha.ndim > 1) and self.alpha.shape[:-1] != q.shape[:-1]:
            raise ShapeError(f"q has batch shape {q.shape[:-1]} but the tracker's alpha has "
                             f"{self.alpha.shape[:-1]}; call reset() between runs")
        # the command being held, the time it will have been held and the measured state:
        # what this sample's change and its bounded angles are measured against (a law may
        # keep its accelerations and angle limits by design, also from a predicted midpoint)
        self._previous = (self._last_w if self._last_w is not None
                          else np.zeros(self.vehicle.n_controls), period, q)
        if hold is None:
            w, self._alpha_dot = self.evaluate(t, q, self.alpha, pose, twist)
        else:
            w, self._alpha_dot = self.held_controls(t, q, self.alpha, pose, twist, hold)
        self._previous = None
        w = self.deliverable(w, period)
        self._last_t = t
        self._last_w = w
        return w

    def deliverable(self, w: np.ndarray, period: float | None) -> np.ndarray:
        """The command to send: ``w`` within the controls' limits and, against the previous
        command (the vehicle at rest before the first), within the accelerations' limits
        over ``period`` seconds.

        A transverse tracker's ``w`` is within the controls' limits already (by design);
        a classical law's is clipped into them here (the plant's :meth:`Vehicle.saturate`).
        Where the change from the previous command is beyond an acceleration limit, the
        command moves from a point that keeps every limit (the previous command slowed as
        much as the accelerations allow) towards ``w`` as far as they allow
        (:func:`~.bounded.toward`).
        """
        veh = self.vehicle
        w = veh.saturate(w)
        Ca, ba = veh.limits.rate_rows(veh.control_names)
        if not len(ba) or period is None:
            return w
        prev = self._last_w if self._last_w is not None else np.zeros_like(w)
        C, b = veh.limits.control_rows(veh.control_names)
        accel, safe = acceleration_rows(Ca, ba, prev, period)
        rows = Rows(C, -b, b, ()) + accel
        if np.all(rows.holds(w)):
            return w
        return toward(safe, w, rows)

    def held_controls(self, t, q, alpha, pose, twist, hold: float):
        """Controls to hold over [t, t + hold] and the angle rate to advance alpha with.

        The explicit midpoint rule on the closed loop: the controls of time t predict the
        vehicle (an Euler step of its own kinematics, from the configuration q in the world
        frame, with the command :meth:`deliverable` would send), the angles and the reference (its
        body twist held) half a period ahead, and the controls and angle rate there are the
        ones returned. The sampled loop then follows the continuous one to second order in
        the period instead of first, which is what keeps a car's fast angles on track at
        100 Hz. No input checks (the hot path); arguments as :meth:`evaluate`.
        """
        w0, rate0 = self.evaluate(t, q, alpha, pose, twist)
        h = 0.5 * hold
        veh = self.vehicle
        q_mid = q + h * veh.rhs(q, self.deliverable(w0, hold))
        return self.evaluate(t + h, q_mid, alpha + rate0 * h, predict_pose(pose, twist, h),
                             twist)

    def reset(self, alpha=None) -> None:
        """Forget the controller's state; the next :meth:`step` starts from ``alpha``."""
        self.alpha = None if alpha is None else as_batch(alpha, self.n_states, "alpha").copy()
        self._last_t = None
        self._last_w = None
        self._previous = None
        self._alpha_dot = None

    def start(self, t: float, q, ref_pose) -> None:  # noqa: B027 (a hook: most need none)
        """Begin a run at time t from q (a transverse tracker sizes its first tube)."""

    # --- the initial angles --------------------------------------------------------------
    @abstractmethod
    def initial_alpha(self, q, ref_pose) -> np.ndarray:
        """The angles (..., n_angles) to start from q with the reference at ``ref_pose``."""

    def initial_alpha_for(self, reference, q, t0: float | None = None, **look_ahead
                          ) -> np.ndarray:
        """Angles to start one robot on ``reference`` from q, for a run of its own (the
        physics loop): :meth:`initial_alpha` after :meth:`start_on`. A transverse tracker
        chooses among the torus's candidates by a look-ahead of its kinematic loop
        (``look_ahead``: its horizon, period, spread)."""
        q, _, pose0 = self.start_on(reference, q, t0)
        return self.initial_alpha(q, pose0)

    def start_on(self, reference, q, t0: float | None = None
                 ) -> tuple[np.ndarray, float, np.ndarray]:
        """Begin one robot's run on ``reference`` from q at t0 (default the reference's
        start): :meth:`start`. Returns the checked q (dim,), t0 and the reference's pose."""
        q = as_batch(q, self.vehicle.dim, "configuration q")
        if q.ndim != 1:
            raise ShapeError(f"one robot's run: q must be ({self.vehicle.dim},), got shape "
                             f"{q.shape}")
        t0 = float(reference.t0 if t0 is None else t0)
        pose0, _ = reference_arrays(reference.at(t0))
        self.start(t0, q, pose0)
        return q, t0, pose0

    # --- errors and domain ---------------------------------------------------------------
    def bound(self, t) -> np.ndarray:
        """The position-error bound in force at times t (m), what a run is judged against
        after its transient (``trajectory.csv``'s ``bound``): the precision, or a wider
        bound where the tracker's tube grows because the reference demands it."""
        return np.full(np.shape(t), self.precision)

    def errors(self, q, ref_pose) -> tuple[np.ndarray, np.ndarray]:
        """Position error (m) and heading error (rad, wrapped) of the tracked body."""
        tracked = self.vehicle.tracked_pose(np.asarray(q, dtype=float))
        ref_pose = np.asarray(ref_pose, dtype=float)
        d = tracked[..., :2] - ref_pose[..., :2]
        return np.hypot(d[..., 0], d[..., 1]), comp.wrap_angle(tracked[..., 2] - ref_pose[..., 2])

    def check_initial(self, q, ref_pose) -> None:
        """Raise DomainError if q is outside the vehicle's or the controller's domain."""
        self.vehicle.check_domain(q)

    def in_domain(self, q, ref_pose) -> np.ndarray:
        """Boolean (...): whether the controller's coordinates are valid at q (always, for
        a global tracker)."""
        return np.ones(np.shape(q)[:-1], dtype=bool)

    @abstractmethod
    def describe(self) -> dict:
        """Controller parameters, as recorded in ``metrics.json``."""
