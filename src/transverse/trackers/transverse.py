"""What the transverse trackers share: a transverse function with two dilations whose tube
lives in time (:class:`~transverse.functions.tube.Tube`), a gain, and initial angles of least
initial error.
"""

from __future__ import annotations

from abc import abstractmethod

import numpy as np

from .._validate import positive
from ..errors import ParameterError
from ..functions.base import TransverseFunction
from ..functions.torus import batched_argmin
from ..functions.tube import Tube
from . import lookahead
from .base import Tracker

__all__ = ["TransverseTracker", "angle_bound", "check_fraction"]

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

    def start(self, t, q, ref_pose) -> None:
        """Begin a run: the tube's first size fits the initial position error (its funnel,
        see :meth:`Tube.start`)."""
        e0, _ = self.errors(np.asarray(q, dtype=float), np.asarray(ref_pose, dtype=float))
        self.tube.start(float(t), e0)

    def reset(self, alpha=None) -> None:
        super().reset(alpha)
        self.tube.reset()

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
