"""Charts: from a vehicle's configuration relative to the reference frame to a (2, n) chain.

One generic mechanism serves every vehicle (docs/architecture.md). A chart is written once as sympy
expressions Phi(q_rel) of the relative configuration

    q_rel = (R(-theta_r) (p - p_r), theta_i - theta_r (each heading), shape variables),

and everything a chain law needs is derived from Phi and the vehicle's kinematics B(q):

* q_rel' = B(q_rel) w + E(q_rel) xi_r, where xi_r = (a_r, b_r, omega_r) is the reference's
  velocity in its own frame (equation (19)) and E is the motion of the frame,
  E xi_r = (omega_r y - a_r, -omega_r x - b_r, -omega_r, ..., 0);
* x' = DPhi B w + DPhi E xi_r. For a chain chart DPhi B w = g1(x) u1 + g2 u2, so
  u = N w with N the first two rows of DPhi B (g1 starts (1, 0), g2 = e2), and the
  perturbation is g0 = DPhi E xi_r.

A new vehicle (more trailers) needs only new expressions Phi.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import cached_property

import numpy as np
import sympy as sp

from .._program import Program
from .._symbolic import as_matrix_function, broadcast_components
from .._validate import as_batch
from ..errors import DomainError
from .base import Vehicle

__all__ = ["Chart", "frame_motion"]


def frame_motion(vehicle: Vehicle, q: Sequence[sp.Symbol]) -> sp.Matrix:
    """E(q_rel): q_rel' gains E xi_r when the reference frame moves with body twist xi_r."""
    E = sp.zeros(vehicle.dim, 3)
    E[0, :] = sp.Matrix([[-1, 0, q[1]]])
    E[1, :] = sp.Matrix([[0, -1, -q[0]]])
    for i in vehicle.heading_indices:
        E[i, 2] = -1
    return E


class Chart:
    """A chart Phi: q_rel -> x in R^n putting the tracking error dynamics in chain form.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle whose relative configuration Phi is written in (``vehicle.symbols()``).
    exprs : sequence of n sympy expressions
        Phi(q_rel), components in chain order: x1' = u1, x2' = u2, x_k' = x_{k-1} u1 (+ g0).
    name : str
        Chart name ("local", "global", ...).
    position : (int, int)
        Chain components whose Euclidean norm is the distance between the tracked point and
        the reference point (0-based).
    heading : (int, str)
        Which chain component carries the tracked body's heading error e, and how:
        ``"tan"`` for x_i = tan(e), ``"minus"`` for x_i = -e.
    domain : sequence of (sympy expression, str)
        Conditions |expr(q_rel)| < pi/2 defining the chart's domain, with their names.
    limits : dict, optional
        Angles the tube must keep small, by name, as ``name: (i, scale)``: an angle bound b
        holds in the tube if |x_i| <= scale * tan(b) there. The heading error is always
        one (from ``heading``); a car adds its steering angle.
    program : Program, optional
        The assignments ``exprs`` are written with, if any (a train's chart: see
        :mod:`transverse._program`); derivatives are taken through them.

    Notes
    -----
    :meth:`terms` evaluates Phi, N and DPhi E in a single lambdified function with common
    subexpressions shared, on components, so that one robot costs numpy scalars.
    """

    def __init__(self, vehicle: Vehicle, exprs: Sequence, name: str,
                 position: tuple[int, int], heading: tuple[int, str],
                 domain: Sequence[tuple[sp.Expr, str]] = (),
                 limits: dict[str, tuple[int, float]] | None = None,
                 program: Program | None = None) -> None:
        self.vehicle = vehicle
        self.name = name
        self.symbols = vehicle.symbols()
        self.position = position
        self.heading_index, self.heading_kind = heading
        if self.heading_kind not in ("tan", "minus"):
            raise ValueError(f"heading kind must be 'tan' or 'minus', got {self.heading_kind!r}")
        self.limits = dict(limits or {})
        self.program = Program(self.symbols) if program is None else program
        self.phi_expr = [sp.sympify(e) for e in exprs]
        self.n = len(self.phi_expr)
        self.jacobian_expr = sp.Matrix([self.program.gradient(e) for e in self.phi_expr])
        DB = self.jacobian_expr * vehicle.symbolic_B()
        self.input_expr = DB[:2, :]
        self.drift_expr = self.jacobian_expr * frame_motion(vehicle, self.symbols)
        self._flat = [*self.phi_expr, *self.input_expr, *self.drift_expr]
        self._terms = self.program.lambdify(self.symbols, self._flat)
        self.domain_exprs = tuple(domain)
        self._domain = [(sp.lambdify(self.symbols, e, modules="numpy"), label)
                        for e, label in self.domain_exprs]

    # Lambdified on first use: a train's chart is large and a tracker needs only _terms.
    @cached_property
    def _phi(self):
        return broadcast_components(self.program.lambdify(self.symbols, self.phi_expr))

    @cached_property
    def _jac(self):
        flat = self.program.lambdify(self.symbols, list(self.jacobian_expr))
        return as_matrix_function(broadcast_components(flat), self.jacobian_expr.shape)

    @cached_property
    def _terms_math(self):
        """:meth:`terms`' expressions on Python floats (``math``), or None if they need
        functions ``math`` lacks."""
        try:
            return self.program.lambdify(self.symbols, self._flat, modules="math")
        except Exception:  # any printing failure means: no float path
            return None

    def terms_floats(self, q_rel, xi_r):
        """:meth:`terms` for one robot on Python floats: lists of floats.

        Several times cheaper than numpy scalars for a single state. May raise
        ValueError, ZeroDivisionError or OverflowError where the numpy version would give
        nan or inf; None if there is no float form (see :attr:`_terms_math`).
        """
        fn = self._terms_math
        if fn is None:
            return None
        out = fn(*q_rel)
        n = self.n
        return out[:n], out[n:n + 4], _drift(out[n + 4:], xi_r)

    def phi(self, q_rel) -> np.ndarray:
        """x = Phi(q_rel), shape (..., n)."""
        q_rel = as_batch(q_rel, self.vehicle.dim, "relative configuration")
        return self._phi(*np.moveaxis(q_rel, -1, 0))

    def jacobian(self, q_rel) -> np.ndarray:
        """DPhi(q_rel), shape (..., n, dim)."""
        q_rel = as_batch(q_rel, self.vehicle.dim, "relative configuration")
        return self._jac(*np.moveaxis(q_rel, -1, 0))

    def inverse(self, x, guess=None, iterations: int = 40, strict: bool = True
                ) -> np.ndarray:
        """q_rel with Phi(q_rel) = x, shape (..., dim): Newton's method from ``guess``
        (default q_rel = 0, the reference's own configuration), for chain states near the
        origin such as a tube's.

        Where it does not converge to 1e-10 (x outside the chart's image, or too far from
        the origin for Newton's method) it raises DomainError, or with ``strict=False``
        gives NaN there (a batch of tubes of which some leave the chart).
        """
        x = np.asarray(x, dtype=float)
        q = (np.zeros((*x.shape[:-1], self.vehicle.dim)) if guess is None
             else np.array(np.broadcast_to(guess, (*x.shape[:-1], self.vehicle.dim))))
        for _ in range(iterations):
            r = self._phi(*np.moveaxis(q, -1, 0)) - x
            # entries already lost (NaN) do not hold the others' iterations up
            if np.max(np.abs(np.nan_to_num(r, nan=0.0)), initial=0.0) < 1e-12:
                break
            J = self._jac(*np.moveaxis(q, -1, 0))
            q = q - np.linalg.solve(J, r[..., None])[..., 0]
        r = self._phi(*np.moveaxis(q, -1, 0)) - x
        if not strict:
            return np.where(np.all(np.abs(r) < 1e-10, axis=-1)[..., None], q, np.nan)
        if not np.max(np.abs(r), initial=0.0) < 1e-10:
            raise DomainError(f"no configuration of the {self.name} chart found for chain "
                              f"states up to |x| = {np.max(np.abs(x)):.3g} (residual "
                              f"{np.nanmax(np.abs(r)):.3g})")
        return q

    def terms(self, q_rel, xi_r):
        """Chain state x, input map N (u = N w) and perturbation g0 = DPhi E xi_r.

        On components, the hot path of a tracker.

        Parameters
        ----------
        q_rel : sequence of dim components
            The relative configuration.
        xi_r : sequence of 3 components
            The reference's body twist (a_r, b_r, omega_r).

        Returns
        -------
        x : list of n components
        N : tuple of 4 components (N11, N12, N21, N22)
        g0 : list of n components
        """
        n = self.n
        out = self._terms(*q_rel)
        return out[:n], tuple(out[n:n + 4]), _drift(out[n + 4:], xi_r)

    def symbolic_terms(self, xi_r) -> tuple[list, tuple, list]:
        """:meth:`terms` as sympy expressions in :attr:`symbols` (and the program's names),
        for a body twist ``xi_r`` of three sympy symbols: what a generated fast path of a
        chart tracker is traced from."""
        return (list(self.phi_expr), tuple(self.input_expr),
                _drift(list(self.drift_expr), xi_r))

    @property
    def fingerprint(self) -> tuple:
        """The chart's expressions and the assignments they use: equal for equal charts."""
        return (self.name, tuple(self._flat), tuple(self.program.needed(self._flat)))

    def limit_component(self, name: str, bound: float) -> tuple[int, float]:
        """(i, c): the angle ``name`` stays within ``bound`` in the tube if |x_i| <= c."""
        if name == "heading":
            i = self.heading_index
            return i, float(np.tan(bound) if self.heading_kind == "tan" else bound)
        i, scale = self.limits[name]
        return i, float(scale * np.tan(bound))

    def heading_error(self, x: np.ndarray) -> np.ndarray:
        """The tracked body's heading error from chain coordinates x (..., n)."""
        xh = x[..., self.heading_index]
        return np.arctan(xh) if self.heading_kind == "tan" else -xh

    def in_domain(self, q_rel: np.ndarray) -> np.ndarray:
        """Boolean (...): whether q_rel is inside the chart's domain."""
        ok = np.ones(q_rel.shape[:-1], dtype=bool)
        cols = np.moveaxis(q_rel, -1, 0)
        for fn, _ in self._domain:
            ok &= np.abs(fn(*cols)) < np.pi / 2
        return ok

    def check_domain(self, q_rel: np.ndarray, what: str) -> None:
        """Raise :class:`DomainError` naming the first condition ``q_rel`` violates."""
        cols = np.moveaxis(np.asarray(q_rel, dtype=float), -1, 0)
        for fn, label in self._domain:
            value = np.broadcast_to(np.abs(fn(*cols)), q_rel.shape[:-1])
            if np.any(value >= np.pi / 2):
                worst = float(value[value >= np.pi / 2].flat[0])
                raise DomainError(f"{what} is outside the {self.name} chart's domain: "
                                  f"|{label}| = {worst:.4g} rad is not below pi/2")

    def __repr__(self) -> str:
        return f"Chart({self.name!r}, vehicle={self.vehicle.kind}, n={self.n})"


def _drift(D, xi_r) -> list:
    """g0 = DPhi E xi_r from DPhi E flattened row-major (n x 3) and xi_r = (a_r, b_r,
    omega_r)."""
    a, b, om = xi_r
    return [D[3 * i] * a + D[3 * i + 1] * b + D[3 * i + 2] * om for i in range(len(D) // 3)]
