"""What every vehicle shares: world-frame kinematics q' = B(q) w, written symbolically once.

A vehicle's configuration is (x, y, theta, ...) with (x, y, theta) the pose of its reference
body (the tractor's rear-axle midpoint); headings are absolute angles in the world frame,
shape variables (a steering angle) are not. The kinematics are invariant under planar
motions, which is what lets a chart work in the reference's frame.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence

import numpy as np
import sympy as sp

from .. import _components as comp
from .._symbolic import lambdify_matrix
from .._validate import as_batch
from ..errors import DomainError, ParameterError
from .limits import Limits

__all__ = ["Vehicle"]


class Vehicle(ABC):
    """The interface of the world-frame vehicle models.

    Subclasses set the class attributes and implement :meth:`_rhs` (component form, the
    kinematics), :meth:`constraint_residual`, :meth:`outlines` and :meth:`chart`.

    Attributes
    ----------
    kind : str
        The vehicle's type name as used by the command line ("unicycle", "car", ...).
    config_names, control_names : tuple of str
        Names of the configuration coordinates and of the controls, in order; they are the
        column names of ``trajectory.csv``.
    heading_indices : tuple of int
        Configuration components that are absolute headings (rotate with a change of frame).
    limits : Limits
        The vehicle's physical limits (speeds, accelerations, steering and hitch angles).
        Trackers keep their commands within them; the plant saturates a command beyond
        them (:meth:`saturate`), as a real actuator would.
    limit_names : tuple of str
        The :class:`Limits` fields that apply to this kind of vehicle.
    hitches : tuple of float
        The trailers' hitch lengths, tractor first (none for a single body).
    """

    kind: str
    config_names: tuple[str, ...]
    control_names: tuple[str, ...]
    heading_indices: tuple[int, ...]
    hitches: tuple[float, ...] = ()
    limit_names: tuple[str, ...]

    def __init__(self, limits: Limits | None = None, **given: float | None) -> None:
        """``limits`` (default :meth:`default_limits`) with the ``given`` ones replaced
        (None keeps the default)."""
        if limits is None:
            limits = self.default_limits()
        elif not isinstance(limits, Limits):
            raise ParameterError(f"limits must be a Limits object, got {limits!r}")
        limits = limits.replace(**{k: v for k, v in given.items() if v is not None})
        extra = sorted(set(limits.as_dict()) - set(self.limit_names))
        if extra:
            raise ParameterError(f"limit {extra[0]} does not apply to a {self.kind}; its "
                                 f"limits are {', '.join(self.limit_names)}")
        self.limits = limits
        self._control_rows = limits.control_rows(self.control_names)
        self._B_fn = None

    @classmethod
    def default_limits(cls) -> Limits:
        """The limits of the real vehicle this model stands for (see each subclass)."""
        return Limits()

    @property
    def dim(self) -> int:
        """Dimension of the configuration."""
        return len(self.config_names)

    @property
    def n_controls(self) -> int:
        return len(self.control_names)

    # --- kinematics ------------------------------------------------------------------------
    def symbols(self) -> tuple[sp.Symbol, ...]:
        """Sympy symbols of the configuration, named as ``config_names``."""
        return sp.symbols(self.config_names, real=True)

    def symbolic_B(self) -> sp.Matrix:
        """B(q) of q' = B(q) w as a (dim x n_controls) sympy matrix in :meth:`symbols`:
        the Jacobian in w of :meth:`_rhs` traced on symbols (one formula for both)."""
        w = sp.symbols(f"w_0:{self.n_controls}", real=True)
        return sp.Matrix(self._rhs(self.symbols(), w, comp.SYMBOLIC)).jacobian(w)

    def B(self, q) -> np.ndarray:
        """B(q), shape (..., dim, n_controls)."""
        if self._B_fn is None:
            self._B_fn = lambdify_matrix(self.symbolic_B(), self.symbols())
        q = as_batch(q, self.dim, "configuration q")
        return self._B_fn(*np.moveaxis(q, -1, 0))

    def rhs(self, q: np.ndarray, w: np.ndarray) -> np.ndarray:
        """q' = B(q) w, shape (..., dim); q (..., dim), w (..., n_controls), not checked."""
        if q.ndim == 1 and w.ndim == 1:  # one robot: on plain floats
            return np.array(self._rhs(q.tolist(), w.tolist(), comp.FLOAT))
        return comp.join(self._rhs(comp.split(q), comp.split(w)))

    @abstractmethod
    def _rhs(self, q: Sequence, w: Sequence, xp: comp.Backend = comp.ARRAY) -> tuple:
        """q' = B(q) w on components: arrays, floats (``xp=FLOAT``) or sympy symbols
        (``xp=SYMBOLIC``, from which :meth:`symbolic_B` is derived). Linear in w."""

    def advance(self, q: np.ndarray, w: np.ndarray, h: float, substeps: int = 1) -> np.ndarray:
        """q after ``substeps`` RK4 steps of length h with the controls w held, (..., dim).

        On components, so one robot runs on plain floats. Not checked; w is used as
        given (saturate it first for the plant's view).
        """
        if q.ndim == 1 and w.ndim == 1:
            qc, wc, xp = tuple(q.tolist()), tuple(w.tolist()), comp.FLOAT
        else:
            qc, wc, xp = comp.split(q), comp.split(w), comp.ARRAY
        f = self._rhs
        for _ in range(substeps):
            k1 = f(qc, wc, xp)
            k2 = f(tuple(a + h / 2 * b for a, b in zip(qc, k1, strict=True)), wc, xp)
            k3 = f(tuple(a + h / 2 * b for a, b in zip(qc, k2, strict=True)), wc, xp)
            k4 = f(tuple(a + h * b for a, b in zip(qc, k3, strict=True)), wc, xp)
            qc = tuple(a + h / 6 * (b1 + 2 * b2 + 2 * b3 + b4)
                       for a, b1, b2, b3, b4 in zip(qc, k1, k2, k3, k4, strict=True))
        return comp.join(qc)

    def saturate(self, w: np.ndarray) -> np.ndarray:
        """The controls the actuators deliver: ``w`` shrunk along itself into the limits'
        polytope |C w| <= b (a box, or a drive's wheel-speed diamond) where it is outside.

        The plant's model of a saturating actuator, for laws that do not respect the limits
        (the classical baselines); this library's trackers never command beyond them.
        """
        C, b = self._control_rows
        if not len(b):
            return w
        load = np.abs(w @ C.T) / b
        peak = np.max(load, axis=-1, keepdims=True)
        return np.where(peak > 1, w / np.maximum(peak, 1), w)

    def angle_limits(self) -> tuple[np.ndarray, np.ndarray, tuple[str, ...]]:
        """The configuration's bounded angles (a steering angle, hitch angles) as
        (H, bound, names): |H q| <= bound, H of shape (r, dim). None by default."""
        return np.zeros((0, self.dim)), np.zeros(0), ()

    def angle_rates(self, q: np.ndarray) -> np.ndarray:
        """H B(q), shape (..., r, m): the bounded angles' rates per unit of each control
        (q' = B(q) w is linear in w, so column j is H q' at w = e_j)."""
        H, _, _ = self.angle_limits()
        q = np.asarray(q, dtype=float)
        cols = [self.rhs(q, np.eye(self.n_controls)[j]) @ H.T for j in range(self.n_controls)]
        return np.stack(cols, axis=-1)

    def relative(self, q: np.ndarray, ref_pose: np.ndarray) -> np.ndarray:
        """q_rel: the configuration seen from the reference frame, shape (..., dim).

        Position R(-theta_r) (p - p_r); every heading minus theta_r, wrapped to [-pi, pi);
        shape variables unchanged. The kinematics are the same in this frame.
        """
        return comp.join(self.relative_components(comp.split(q), comp.split(ref_pose)))

    def relative_components(self, q: Sequence, ref_pose: Sequence,
                            xp: comp.Backend = comp.ARRAY) -> list:
        """:meth:`relative` on components (arrays, or floats with ``xp=FLOAT``)."""
        parts = list(q)
        xr, yr, thr = ref_pose
        c, s = xp.cos(thr), xp.sin(thr)
        dx, dy = parts[0] - xr, parts[1] - yr
        parts[0], parts[1] = c * dx + s * dy, c * dy - s * dx
        for i in self.heading_indices:
            parts[i] = xp.wrap(parts[i] - thr)
        return parts

    # --- geometry --------------------------------------------------------------------------
    def tracked_pose(self, q: np.ndarray) -> np.ndarray:
        """Pose (x, y, theta) of the body that tracks the reference, shape (..., 3)."""
        return q[..., :3]

    def axles(self, q: np.ndarray) -> list[np.ndarray]:
        """Midpoints (..., 2) of every body's axle, tractor first (one body: its own)."""
        return [q[..., :2]]

    @abstractmethod
    def constraint_residual(self, t: np.ndarray, q: np.ndarray) -> np.ndarray:
        """The no-slip constraints recomputed from a recorded motion q(t), by differences.

        Each interval [t_k, t_k+1] gives a chord; the constraints are evaluated on it at the
        interval's midpoint. Returns (T-1, ..., k) residuals in m/s (or rad/s): zero for an
        admissible motion up to a differencing error of second order in the spacing (and
        exactly zero for a unicycle arc with held controls), O(speed) for a skid.
        """

    @staticmethod
    def _chords(t, q):
        """Per interval: chord velocity (vx, vy) and the midpoint configuration."""
        dt = np.diff(t).reshape(-1, *[1] * (q.ndim - 1))
        dq = np.diff(q, axis=0) / dt
        mid = (q[1:] + q[:-1]) / 2
        return dq, mid

    def check_domain(self, q: np.ndarray,  # noqa: B027 (a hook: most models have no limit)
                     name: str = "initial configuration") -> None:
        """Raise :class:`DomainError` if ``q`` is outside the model's domain."""

    def domain_violation(self, q: np.ndarray) -> np.ndarray:
        """Boolean (...): where ``q`` is outside the model's domain (nowhere by default)."""
        return np.zeros(q.shape[:-1], dtype=bool)

    @abstractmethod
    def outlines(self, q: np.ndarray) -> list[np.ndarray]:
        """Polygons to draw (bodies and wheels), each (..., k, 2) in world coordinates."""

    @abstractmethod
    def chart(self, name: str):
        """The :class:`~transverse.vehicles.chart.Chart` ``name`` from the configuration
        relative to the reference to a (2, n) chain (each vehicle has a default name);
        ParameterError for an unknown name. (Not annotated: the chart module builds on
        this one.)"""

    def describe(self) -> dict:
        """The vehicle as recorded in ``metrics.json``."""
        return {"type": self.kind, "limits": self.limits.as_dict()}

    def __repr__(self) -> str:
        params = ", ".join(f"{k}={v!r}" for k, v in self.describe().items() if k != "type")
        return f"{type(self).__name__}({params})"


def rectangle(centre_x, centre_y, heading, length: float, width: float) -> np.ndarray:
    """Corners of a rectangle centred at (x, y) with the given heading, shape (..., 4, 2)."""
    c, s = np.cos(heading)[..., None], np.sin(heading)[..., None]
    lx = np.array([1, 1, -1, -1]) * length / 2
    ly = np.array([1, -1, -1, 1]) * width / 2
    px = np.asarray(centre_x)[..., None] + c * lx - s * ly
    py = np.asarray(centre_y)[..., None] + s * lx + c * ly
    return np.stack([px, py], axis=-1)


def check_angles_below(q: np.ndarray, indices: Sequence[int], names: Sequence[str],
                       what: str, limit: float | None = None) -> None:
    """Raise DomainError naming the first |q_i| >= pi/2 among ``indices``, or above the
    vehicle's ``limit`` on those angles."""
    for i, name in zip(indices, names, strict=True):
        bad = np.abs(q[..., i]) >= np.pi / 2
        if np.any(bad):
            value = q[..., i][bad].flat[0]
            raise DomainError(f"{what}: |{name}| = {abs(value):.4g} rad is not below pi/2")
        if limit is not None and np.any(np.abs(q[..., i]) > limit):
            value = q[..., i][np.abs(q[..., i]) > limit].flat[0]
            raise DomainError(f"{what}: |{name}| = {abs(value):.4g} rad is beyond the "
                              f"vehicle's limit {limit:g} rad")
