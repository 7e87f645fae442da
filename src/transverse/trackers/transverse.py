"""What the transverse trackers share: a transverse function with two dilations whose tube
lives in time (:class:`~transverse.functions.tube.Tube`), a gain, and initial angles of least
initial error.
"""

from __future__ import annotations

import math
from abc import abstractmethod
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .. import _components as comp
from .._validate import positive
from ..errors import ParameterError
from ..functions.base import TransverseFunction
from ..functions.torus import batched_argmin
from ..functions.tube import Tube
from . import lookahead
from .base import Tracker
from .bounded import Rows, bounded_controls, scale_interval, toward

__all__ = ["BoundedStep", "TransverseTracker", "angle_bound", "check_fraction"]

#: default largest angle step per control sample, rad: the held angle rate then moves the
#: tube's point by a small arc per hold (16 samples per oscillation at the bound)
MAX_ANGLE_STEP = 0.4

#: largest feedback scale a sampled step may use to keep the accelerations' limits (more
#: feedback than the gain asks, for a sample, rather than a command the limits forbid)
MAX_SCALE = 2.0

#: default design control rate, Hz: a real robot's loop
DEFAULT_RATE = 100.0


@dataclass(frozen=True)
class BoundedStep:
    """The law's output at one time, as :meth:`TransverseTracker.bounded` designs it.

    Attributes
    ----------
    controls : (..., m) array
        The vehicle's controls, within its limits.
    alpha_dot : (..., n_angles) array
        The angles' rates, within ``max_angle_step * rate``.
    scale : (...) array
        The feedback's scale s in [0, 1]: z' = s K z holds exactly where s >= 0. Where the
        reference's motion alone breaks a limit it is -sigma, the factor by which the
        whole law was shrunk.
    feedforward, feedback : (..., m + n_angles) arrays
        The two parts of the unbounded law u_ff and u_fb (u = u_ff + u_fb).
    """

    controls: np.ndarray
    alpha_dot: np.ndarray
    scale: np.ndarray
    feedforward: np.ndarray
    feedback: np.ndarray

#: coarse grid of the initial angles' search, points per axis by number of angles; a
#: compass search polishes each robot's two best grid minima
INITIAL_GRID = {1: 64, 2: 16, 3: 8}


class TransverseTracker(Tracker):
    """Base of the transverse-function trackers (chart and SE(2)).

    Attributes
    ----------
    f : TransverseFunction
        The target tube's function (dilations eps, eta).
    tube : Tube
        The tube in time: the dilations in force at each time, and the target's bounds.
    eps, eta : float
        The target tube's dilations (a, b) = (eps, eps eta).
    gain : float
        The convergence rate of the error z.
    tube_fraction : float
        The share of the precision given to the tube's radius.
    """

    f: TransverseFunction
    tube: Tube
    eps: float
    eta: float
    gain: float
    tube_fraction: float
    rate: float
    max_angle_step: float

    def _design(self, rate, max_angle_step) -> None:
        """Set the sampled loop's design inputs (both positive)."""
        self.rate = positive(DEFAULT_RATE if rate is None else rate, "rate")
        self.max_angle_step = positive(MAX_ANGLE_STEP if max_angle_step is None
                                       else max_angle_step, "max_angle_step")

    # --- the law within the limits -------------------------------------------------------
    def split(self, t, q, alpha, pose, twist) -> tuple[np.ndarray, np.ndarray]:
        """The unbounded law's two parts (u_ff, u_fb), each (..., m + n_angles) =
        (controls, angle rates): u_ff carries the reference's and the tube's motion, u_fb
        the feedback (docs/mathematics.md section 19). No input checks."""
        return self.split_sized(self.tube.size(t), q, alpha, pose, twist)

    @abstractmethod
    def split_sized(self, size, q, alpha, pose, twist) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`split` for a tube of the given size (a, b, a'/a, b'/b)."""

    @abstractmethod
    def on_tube(self, alpha, size, guess=None) -> np.ndarray:
        """The configuration relative to the reference (..., dim) at which z = 0 for the
        angles alpha (..., n_angles) and a fixed tube of dilations ``size[:2]`` (``guess``:
        a nearby one, for a solver that needs a start)."""

    def sizing(self, radius: float) -> tuple[float, float]:
        """The dilations (a, b) of this tracker's tube of position radius ``radius``."""
        A, B = self.tube.sizing(radius)
        return math.exp(A), math.exp(B)

    def evaluate(self, t, q, alpha, pose, twist):
        """The law within the vehicle's limits (:meth:`bounded`): controls and angle rates.

        Within a sampled loop's step the accelerations' limits join the rows, measured from
        the command being held: the feedback's scale s keeps them too wherever the
        feedforward alone does, so the command sent is the designed one and z' = s K z
        holds across samples. Where it cannot, :meth:`Tracker.deliverable` moves towards it.
        """
        ff, fb = self.split(t, q, alpha, pose, twist)
        # the angle limits from the sample's measured state: a midpoint's predicted state
        # would let a bounded angle pass its limit over the period actually held
        rows = self.limit_rows(q if self._previous is None else self._previous[2])
        m = self.vehicle.n_controls
        if self._previous is not None and self._previous[1]:
            prev, period, _ = self._previous
            veh = self.vehicle
            Ca, ba = veh.limits.rate_rows(veh.control_names)
            if len(ba):
                C = np.concatenate([Ca, np.zeros((len(ba), self.n_angles))], axis=-1)
                change = prev @ Ca.T
                both = rows + Rows(C, change - ba * period, change + ba * period, ())
                # the largest scale up to 1 in the interval the rows allow; a scale above
                # 1 only where less feedback would brake harder than the limits allow
                lo, hi = scale_interval(ff, fb, both)
                s = np.clip(1.0, np.maximum(lo, 0.0), np.minimum(hi, MAX_SCALE))
                if np.all((lo <= hi) & (hi >= 0) & (lo <= MAX_SCALE)):
                    u = ff + s[..., None] * fb
                    return u[..., :m], u[..., m:]
                # the reference's motion alone asks for a faster change (a start from rest,
                # a jump of the reference): from the held command and angle rate, slowed as
                # much as the accelerations allow, towards the design as far as they allow;
                # both move together, which for a still reference is a slowing of time
                design, _ = bounded_controls(ff, fb, rows)
                # a control with no rate limit (a steering rate) and the angle rates may
                # stop at once: the start is then inside every row (a bounded angle's too)
                rate = (np.zeros(self.n_angles) if self._alpha_dot is None
                        else self._alpha_dot)
                batch = np.broadcast_shapes(prev.shape[:-1], rate.shape[:-1])
                held = np.concatenate([np.broadcast_to(prev, (*batch, m)),
                                       np.broadcast_to(rate, (*batch, self.n_angles))], -1)
                limited = np.concatenate([np.any(Ca != 0, axis=0), np.zeros(self.n_angles,
                                                                           dtype=bool)])
                with np.errstate(divide="ignore"):
                    slow = np.minimum(1.0, np.min(ba * period / np.abs(change), axis=-1,
                                                  initial=np.inf))
                u = toward(np.where(limited, (1.0 - slow)[..., None] * held, 0.0), design,
                           both)
                return u[..., :m], u[..., m:]
        u, _ = bounded_controls(ff, fb, rows)
        return u[..., :m], u[..., m:]

    def bounded(self, t, q, alpha, ref) -> BoundedStep:
        """The law's output with the feedback's scale: u = u_ff + s u_fb with the largest
        s <= 1 that keeps the vehicle's limits (:func:`~.bounded.bounded_controls`)."""
        from .sampling import reference_arrays

        pose, twist = reference_arrays(ref)
        q = np.asarray(q, dtype=float)
        ff, fb = self.split(np.asarray(t, dtype=float), q, np.asarray(alpha, dtype=float),
                            pose, twist)
        u, s = bounded_controls(ff, fb, self.limit_rows(q))
        m = self.vehicle.n_controls
        return BoundedStep(u[..., :m], u[..., m:], s, ff, fb)

    @cached_property
    def _fixed_rows(self) -> Rows:
        """The limits that do not depend on the state: the controls' polytope and the angle
        rates' bound, as rows on u = (controls, angle rates)."""
        veh = self.vehicle
        m, k = veh.n_controls, self.n_angles
        C, b = veh.limits.control_rows(veh.control_names)
        top = self.max_angle_step * self.rate
        rows = np.zeros((len(b) + k, m + k))
        rows[:len(b), :m] = C
        rows[len(b):, m:] = np.eye(k)
        bound = np.concatenate([b, np.full(k, top)])
        names = (*(f"controls {i}" for i in range(len(b))),
                 *(f"alpha_dot_{i + 1}" for i in range(k)))
        return Rows(rows, -bound, bound, names)

    def limit_rows(self, q) -> Rows:
        """Every limit at configuration q as rows on u = (controls, angle rates).

        The controls' polytope and the angle rates' bound, and the vehicle's bounded angles
        (steering, hitches) over one control period 1 / rate: |beta + h beta'| <= max,
        with beta' = H B(q) w (a barrier: an angle nears its bound at most geometrically,
        never past it). Rows hold at u = 0 wherever the angles are within their bounds.
        """
        H, bound, names = self.vehicle.angle_limits()
        fixed = self._fixed_rows
        if not len(bound):
            return fixed
        q = np.asarray(q, dtype=float)
        h = 1.0 / self.rate
        rates = self.vehicle.angle_rates(q)  # (..., r, m)
        k = self.n_angles
        C = np.concatenate([h * rates, np.zeros((*rates.shape[:-1], k))], axis=-1)
        beta = comp.wrap_angle(q @ H.T)
        lo = np.minimum(-bound - beta, 0.0)
        hi = np.maximum(bound - beta, 0.0)
        return fixed + Rows(C, lo, hi, names)

    def start(self, t, q, ref_pose) -> None:
        """Begin a run: the tube's first size fits the initial position error (its funnel,
        see :meth:`Tube.start`)."""
        e0, _ = self.errors(np.asarray(q, dtype=float), np.asarray(ref_pose, dtype=float))
        self.tube.start(float(t), e0)

    def reset(self, alpha=None) -> None:
        super().reset(alpha)
        self.tube.reset()

    def feasibility(self, reference, *, duration: float | None = None,
                    t0: float | None = None):
        """The precision this tracker can hold within its vehicle's limits at each time of
        ``reference``, stated before running
        (:func:`~transverse.trackers.feasibility.feasibility`)."""
        from .feasibility import feasibility

        return feasibility(self, reference, duration=duration, t0=t0)

    # --- the initial angles --------------------------------------------------------------
    def initial_alpha(self, q, ref_pose) -> np.ndarray:
        """Angles that make the initial error small: each robot's least |z|^2 over the torus
        (a coarse grid, then a compass search from its two best grid minima), for the tube
        in force at the run's start (:meth:`start`)."""
        q = np.asarray(q, dtype=float)
        batch = q.shape[:-1]
        pose = np.broadcast_to(np.asarray(ref_pose, dtype=float), (*batch, 3))
        data = self._cost_data(q.reshape(-1, q.shape[-1]), pose.reshape(-1, 3))
        k = self.n_angles
        best = batched_argmin(lambda index, alpha: self._alpha_cost(data, index, alpha),
                              int(np.prod(batch, dtype=int)), k,
                              points_per_axis=INITIAL_GRID.get(k, 6))
        return best.reshape(*batch, k)

    def initial_alpha_for(self, reference, q, t0: float | None = None, *,
                          horizon: float = 2.0, period: float = 0.02,
                          spread: float = 1e-3) -> np.ndarray:
        """Angles to start one robot on ``reference`` from q, chosen among the torus's
        candidates by a short look-ahead of the tracker's own kinematic loop
        (:func:`~transverse.trackers.lookahead.initial_alpha_for`). Calls :meth:`start`."""
        return lookahead.initial_alpha_for(self, reference, q, t0, horizon=horizon,
                                           period=period, spread=spread)

    @abstractmethod
    def _cost_data(self, q: np.ndarray, ref_pose: np.ndarray) -> tuple:
        """What the initial error of robots q (N, dim) against f(alpha) needs, per robot."""

    @abstractmethod
    def _alpha_cost(self, data: tuple, index: np.ndarray, alpha: np.ndarray) -> np.ndarray:
        """|z|^2 (R, G) at the run's start for the robots ``index`` (R,) at ``alpha``
        (R, G, n_angles), from :meth:`_cost_data`."""

    # --- the theory's coordinates --------------------------------------------------------
    @abstractmethod
    def z(self, t, q, alpha, ref_pose) -> np.ndarray:
        """The error coordinates in which the law is exactly linear (z' = K z)."""


def angle_bound(value, name: str) -> float:
    """An angle bound in (0, pi/2) rad; None means the default pi/4."""
    v = positive(np.pi / 4 if value is None else value, name)
    if v >= np.pi / 2:
        raise ParameterError(f"{name} must be in (0, pi/2) rad, got {value!r}")
    return v


def check_fraction(value) -> float:
    """The share of the precision given to the tube, in (0, 1)."""
    v = positive(value, "tube_fraction")
    if v >= 1:
        raise ParameterError(f"tube_fraction must be in (0, 1), got {value!r}")
    return v
