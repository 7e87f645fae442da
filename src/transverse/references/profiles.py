"""Body-twist profiles: a piecewise-constant body twist blended by smoothsteps, and the motion
it drives (:meth:`~transverse.references.Reference.from_body_twist`)."""

from __future__ import annotations

import numpy as np

from .._validate import as_floats, check_finite, positive
from ..errors import ParameterError, ShapeError

__all__ = ["TwistProfile", "smoothstep", "smoothstep_integral", "smoothstep_rate"]

# Enough Gauss-Legendre nodes that quadrature over a smooth piece of at most
# _MAX_QUADRATURE_STEP seconds is exact to rounding for the gentle twists references use.
_GAUSS_NODES, _GAUSS_WEIGHTS = np.polynomial.legendre.leggauss(8)
_MAX_QUADRATURE_STEP = 0.5


# --- smoothstep -----------------------------------------------------------------------------


def smoothstep(s: np.ndarray) -> np.ndarray:
    """Quintic 10 s^3 - 15 s^4 + 6 s^5, 0 before s = 0 and 1 after s = 1; C^2."""
    c = np.clip(s, 0.0, 1.0)
    return c**3 * (10.0 - 15.0 * c + 6.0 * c**2)


def smoothstep_rate(s: np.ndarray) -> np.ndarray:
    """Derivative of :func:`smoothstep` with respect to s."""
    c = np.clip(s, 0.0, 1.0)
    return 30.0 * c**2 * (1.0 - c) ** 2


def smoothstep_integral(s: np.ndarray) -> np.ndarray:
    """Integral of :func:`smoothstep` from -inf to s."""
    c = np.clip(s, 0.0, 1.0)
    return c**4 * (2.5 - 3.0 * c + c**2) + np.maximum(s - 1.0, 0.0)


# --- body-twist profile ---------------------------------------------------------------------


class TwistProfile:
    """Blended piecewise-constant body twist and the motion it drives (from_body_twist).

    Parameters
    ----------
    segments, blend, start
        As in :meth:`~transverse.references.Reference.from_body_twist`, which describes the
        motion and how it is integrated.
    """

    def __init__(self, segments, blend, start) -> None:
        table = as_floats(segments, "segments")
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
        return self.first + smoothstep(self._phase(t)) @ self.jumps

    def heading(self, t: np.ndarray) -> np.ndarray:
        """theta(t) in closed form: the integral of omega."""
        turned = self.blend * smoothstep_integral(self._phase(t)) @ self.jumps[:, 2]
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
