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
from .adaptive import SizeLaw, admissibility, authority, on_tube_share, size_floor, size_rate
from .base import Tracker
from .bounded import (
    ANGLE_ROW,
    Rows,
    acceleration_rows,
    bounded_controls,
    sample_controls,
    sample_controls_floats,
    scale_interval,
    sparse,
    sparse_dot,
)

__all__ = ["BoundedStep", "TransverseTracker", "angle_bound", "check_fraction"]

#: default largest angle step per control sample, rad: the held angle rate then moves the
#: tube's point by a small arc per hold (16 samples per oscillation at the bound)
MAX_ANGLE_STEP = 0.4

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
    #: what :func:`~.factory.tracker_for_reference` found the vehicle can hold, if it
    #: built this tracker
    feasibility_result = None
    #: how the tube's size moves with the state (:mod:`.adaptive`), None for a tube that
    #: follows its schedule alone (fixed, or the funnel)
    size_law: SizeLaw | None = None

    @property
    def adaptive(self) -> bool:
        """Whether the tube's size is a state of the controller (:mod:`.adaptive`)."""
        return self.size_law is not None

    @property
    def n_states(self) -> int:
        """The controller's state: the angles, and the tube's log size if adaptive."""
        return self.n_angles + (1 if self.adaptive else 0)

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
    def on_tube(self, alpha, size, guess=None, strict: bool = True) -> np.ndarray:
        """The configuration relative to the reference (..., dim) at which z = 0 for the
        angles alpha (..., n_angles) and a fixed tube of dilations ``size[:2]`` (``guess``:
        a nearby one, for a solver that needs a start); with ``strict=False``, NaN where
        no configuration of the tracker's domain has it, rather than DomainError."""

    def sizing(self, radius: float) -> tuple[float, float]:
        """The dilations (a, b) of this tracker's tube of position radius ``radius``."""
        A, B = self.tube.sizing(radius)
        return math.exp(A), math.exp(B)

    def evaluate(self, t, q, alpha, pose, twist):
        """The law within the vehicle's limits (:meth:`bounded`): controls and angle rates.

        Within a sampled loop's step the accelerations' limits join the rows, measured from
        the command being held, and the bounded angles' rows are those of the sample's
        measured state (a midpoint's predicted one would let an angle pass its limit over
        the period actually held): :func:`~.bounded.sample_controls`. One robot runs on
        Python floats (:func:`~.bounded.sample_controls_floats`).
        """
        if self.adaptive:
            return self._evaluate_adaptive(t, q, alpha, pose, twist)
        previous = self._previous
        q_now = q if previous is None else previous[2]
        m = self.vehicle.n_controls
        if q.ndim == 1 and alpha.ndim == 1 and pose.ndim == 1 and q_now.ndim == 1:
            parts = self.split_one(self.tube.size(t), q, alpha, pose, twist)
            if parts is not None:
                k = len(parts) // 2
                rows, accel, start = self._rows_floats(q_now, previous)
                u, _ = sample_controls_floats(parts[:k], parts[k:], rows, accel, start)
                u = np.array(u)
                return u[:m], u[m:]
        ff, fb = self.split(t, q, alpha, pose, twist)
        accel, start = self._accel_rows(previous)
        u, _ = sample_controls(ff, fb, self.limit_rows(q_now), accel, start)
        return u[..., :m], u[..., m:]

    def _evaluate_adaptive(self, t, q, state, pose, twist):
        """:meth:`evaluate` with the tube's log size rho as the state's last entry.

        The law is affine in rho' (the tube's motion enters u_ff only, through df/dt):
        u = u_ff(0) + rho' g + s u_fb. It is evaluated for a still tube and for a unit
        rate. The tube keeps moving as it did (rho' held from the last sample) while the
        feedback's scale s is chosen within every limit, as :meth:`evaluate` does; rho' then
        moves towards :func:`~.adaptive.size_rate`'s (from the reference's admissibility,
        the room the limits leave that s, and how near the tube the vehicle is) as far as
        the limits allow, so that the tube's motion never makes a command jump past an
        acceleration limit. z' = s K z holds exactly wherever s >= 0.
        """
        k = self.n_angles
        alpha, rho = state[..., :k], state[..., k]
        still, unit = self.adaptive_sizes(rho)
        if np.ndim(rho) == 0:  # one robot: floats take the compiled law
            still, unit = (tuple(map(float, still)), tuple(map(float, unit)))
        ff0, fb = self.split_sized(still, q, alpha, pose, twist)
        ff1, _ = self.split_sized(unit, q, alpha, pose, twist)
        g = ff1 - ff0
        previous = self._previous
        rows = self.limit_rows(q if previous is None else previous[2])
        accel, start = self._accel_rows(previous)
        both = rows if accel is None else rows + accel
        held = np.zeros(np.shape(rho))
        if previous is not None and self._alpha_dot is not None:
            held = held + self._alpha_dot[..., k]
        ff = ff0 + held[..., None] * g
        lo, hi = scale_interval(ff, fb, both)
        room = np.where((lo <= hi) & (hi >= 0.0), np.minimum(hi, 1.0), -1.0)
        law = self.size_law
        share = (admissibility(twist, law.lateral_tolerance) * authority(room, law)
                 * on_tube_share(self.position_error_of_z(t, q, state, pose),
                           self.tube.radius * np.exp(rho)))
        cap, cap_rate = self.size_cap(t)
        wanted = size_rate(rho, size_floor(twist, self.tube.radius, self.rate, law), cap,
                           cap_rate, share, law, self.tube.funnel_rate or law.shrink_rate)
        u, _ = sample_controls(ff, fb, rows, accel, start)
        t_lo, t_hi = scale_interval(u, g, both)
        change = np.clip(wanted - held, np.minimum(t_lo, 0.0), np.maximum(t_hi, 0.0))
        u = u + change[..., None] * g
        m = self.vehicle.n_controls
        return u[..., :m], np.concatenate([u[..., m:], (held + change)[..., None]], axis=-1)

    def adaptive_sizes(self, rho) -> tuple[tuple, tuple]:
        """The law's size tuples for the tube whose position radius is e^rho times the
        target's: still, and moving with rho' = 1 (the law is affine in rho')."""
        raise ParameterError(f"the {self.name} tracker has no adaptive tube")

    def position_error_of_z(self, t, q, state, pose) -> np.ndarray:
        """|z_p|, the position part of the error z the law drives to zero (m)."""
        raise ParameterError(f"the {self.name} tracker has no adaptive tube")

    def size_cap(self, t) -> tuple:
        """The largest log size rho allowed at time t and its rate: the funnel's envelope
        (0 once it has closed, or without a funnel)."""
        raise ParameterError(f"the {self.name} tracker has no adaptive tube")

    def tube_radius(self, state) -> np.ndarray:
        """The tube's position radius (m) of controller states (..., n_states): the target's
        times e^rho if adaptive, else the target's."""
        state = np.asarray(state, dtype=float)
        target = self.tube.radius
        if not self.adaptive:
            return np.full(state.shape[:-1], target)
        return target * np.exp(state[..., self.n_angles])

    def deliverable(self, w, period):
        """``w`` itself: :meth:`evaluate` designed it within every limit (the controls',
        the accelerations' against the held command, the bounded angles')."""
        return w

    def split_one(self, size, q, alpha, pose, twist) -> list | None:
        """[*u_ff, *u_fb] for one robot on Python floats (a compiled law), or None where
        there is no such path or it fails (the array path then gives inf / nan)."""
        return None

    def _accel_rows(self, previous) -> tuple[Rows | None, np.ndarray | None]:
        """The accelerations' rows against the held command, and the start of the fallback
        (the held command and angle rate, slowed as much as the accelerations allow; a
        control with no rate limit and the angle rates may stop at once)."""
        data = self._limit_data
        if previous is None or not previous[1] or data["ba"] is None:
            return None, None
        prev, period, _ = previous
        return acceleration_rows(data["Ca"], data["ba"], prev, period, self.n_angles)

    def _rows_floats(self, q, previous):
        """:meth:`limit_rows` and :meth:`_accel_rows` for one robot, as lists of
        (coefficients, lo, hi) triples."""
        data = self._limit_data
        rows = list(data["fixed"])
        if data["H"] is not None:
            veh = self.vehicle
            qs = q.tolist()
            # q' at each unit control (q' = B(q) w is linear in w), on floats
            columns = [veh._rhs(qs, unit, comp.FLOAT) for unit in data["units"]]
            for (H, bound), h in zip(data["H"], self._angle_horizons.tolist(), strict=True):
                beta = comp.wrap_angle(sparse_dot(H, qs))
                rows.append((tuple((j, h * sparse_dot(H, col)) for j, col in enumerate(columns)
                                   if sparse_dot(H, col) != 0),
                             min(-bound - beta, 0.0), max(bound - beta, 0.0), True))
        if previous is None or not previous[1] or data["ba"] is None:
            return rows, None, None
        prev, period, _ = previous
        prev = prev.tolist()
        accel, slow = [], 1.0
        for terms, b in data["accel"]:
            change = sparse_dot(terms, prev)
            accel.append((terms, change - b * period, change + b * period, False))
            if change:
                slow = min(slow, b * period / abs(change))
        start = [(1.0 - slow) * w if lim else 0.0
                 for w, lim in zip(prev, data["limited_list"], strict=True)]
        return rows, accel, start + [0.0] * self.n_angles

    @cached_property
    def _limit_data(self) -> dict:
        """The limits' rows that do not depend on the state, as arrays and float triples."""
        veh = self.vehicle
        m = veh.n_controls
        fixed = self._fixed_rows
        Ca, ba = veh.limits.rate_rows(veh.control_names)
        H, bound, _ = veh.angle_limits()
        return {"fixed": [(sparse(c), lo, hi, False) for c, lo, hi in zip(
                    fixed.C.tolist(), fixed.lo.tolist(), fixed.hi.tolist(), strict=True)],
                "Ca": Ca, "ba": ba if len(ba) else None,
                # the accelerations' rows on u as sparse terms (a row's terms on w are its
                # terms on u: the angle rates' columns are zero)
                "accel": [(sparse(c), b) for c, b in zip(Ca.tolist(), ba.tolist(),
                                                         strict=True)],
                "limited_list": (np.any(Ca != 0, axis=0) if len(ba)
                                 else np.zeros(m, dtype=bool)).tolist(),
                "H": [(sparse(row), b) for row, b in zip(H.tolist(), bound.tolist(),
                                                         strict=True)] if len(bound) else None,
                "units": [tuple(row) for row in np.eye(m).tolist()]}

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
    def _angle_horizons(self) -> np.ndarray:
        """T per bounded angle (:meth:`limit_rows`): 1 / rate plus the longest stopping time
        of the controls that move it (those with a nonzero rate at some configuration)."""
        veh = self.vehicle
        stop = veh.limits.stopping_times(veh.control_names)
        probes = np.random.default_rng(0).uniform(-0.5, 0.5, (8, veh.dim))
        moves = np.any(np.abs(veh.angle_rates(probes)) > 1e-12, axis=0)  # (r, m)
        return 1.0 / self.rate + np.max(np.where(moves, stop, 0.0), axis=-1,
                                        initial=0.0)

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
        (steering, hitches): |beta + T beta'| <= max with beta' = H B(q) w, a barrier
        (an angle nears its bound at most geometrically). T is one control period 1 / rate
        plus the time the controls that move the angle need to stop within their
        accelerations' limits (:attr:`_angle_horizons`): a steering angle, moved by a rate
        that can stop at once, has T = 1 / rate; a hitch, moved by a tractor that brakes,
        looks as far ahead as the braking takes. Rows hold at u = 0 wherever the angles are
        within their bounds.
        """
        H, bound, names = self.vehicle.angle_limits()
        fixed = self._fixed_rows
        if not len(bound):
            return fixed
        q = np.asarray(q, dtype=float)
        rates = self.vehicle.angle_rates(q)  # (..., r, m)
        k = self.n_angles
        C = np.concatenate([self._angle_horizons[:, None] * rates,
                            np.zeros((*rates.shape[:-1], k))], axis=-1)
        beta = comp.wrap_angle(q @ H.T)
        lo = np.minimum(-bound - beta, 0.0)
        hi = np.maximum(bound - beta, 0.0)
        return fixed + Rows(C, lo, hi, tuple(ANGLE_ROW + name for name in names))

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
        return self.with_start_size(best.reshape(*batch, k))

    def with_start_size(self, alpha) -> np.ndarray:
        """The controller's initial state for angles ``alpha`` (..., n_angles): adaptive, the
        angles and the run's first log size (the funnel's first tube, :meth:`start`)."""
        alpha = np.asarray(alpha, dtype=float)
        if not self.adaptive:
            return alpha
        t0 = 0.0 if self.tube.schedule is None else self.tube.schedule[0]
        rho0 = np.broadcast_to(np.asarray(self.size_cap(t0)[0], dtype=float),
                               alpha.shape[:-1])
        return np.concatenate([alpha, rho0[..., None]], axis=-1)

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
