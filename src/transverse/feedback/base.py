"""What every feedback law shares: input checks, the transversality precondition, and the
closed-loop vector field of the state x together with the torus angles alpha.
"""

from __future__ import annotations

import numpy as np

from .._validate import as_batch, check_finite
from ..errors import NotTransverseError, ShapeError
from ..functions.base import TransverseFunction
from ..functions.certify import Certificate, certify
from ..functions.chain import ChainTransverseFunction
from ..systems import ChainSystem, ControlAffineSystem

__all__ = ["FeedbackLaw", "require_transverse"]

_CERTIFICATES: dict[tuple, Certificate] = {}


def require_transverse(system: ControlAffineSystem, f: TransverseFunction) -> Certificate:
    """Certify f for ``system`` once (cached) and raise :class:`NotTransverseError` if it fails.

    For a Prop. 2 function on a chain system the certificate of the undilated function is
    used: Proposition 2 says every dilation f_eps of a transverse f is transverse, and the
    undilated one is far better conditioned numerically.
    """
    if f.n != system.n:
        raise ShapeError(f"f has values in R^{f.n} but the system's state is in R^{system.n}")
    if isinstance(f, ChainTransverseFunction) and isinstance(system, ChainSystem):
        key = ("chain", f.construction, f.coefficients)
        cert = _CERTIFICATES.get(key)
        if cert is None:
            cert = _CERTIFICATES[key] = certify(system, f.with_eps(1.0), grid_budget=20_000)
    else:
        # Cached on f, holding the system too so that its id cannot be reused.
        cache = f.__dict__.setdefault("_certificates", {})
        if id(system) not in cache:
            cache[id(system)] = (system, certify(system, f, grid_budget=20_000))
        cert = cache[id(system)][1]
    if not cert.holds:
        raise NotTransverseError(f"{f!r} is not transverse to the system's fields: {cert.message}")
    return cert


class FeedbackLaw:
    """Base of the laws: a pure function (t, x, alpha) -> (u, alpha_dot).

    Attributes
    ----------
    system : ControlAffineSystem
        The plant model, including the known perturbation g0 the law compensates.
    f : TransverseFunction
        The transverse function.
    certificate : Certificate
        Its transversality certificate for ``system``.
    """

    system: ControlAffineSystem
    f: TransverseFunction
    certificate: Certificate

    def _inputs(self, t, x, alpha) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        x = as_batch(x, self.system.n, "state x")
        alpha = as_batch(alpha, self.f.n_angles, "alpha")
        t = np.asarray(t, dtype=float)
        check_finite(t, "time t")
        return t, x, alpha

    def extended_control(self, t, x, alpha) -> np.ndarray:
        """U_bar = (u_1..u_m, alpha_dot), shape (..., m + n_angles)."""
        raise NotImplementedError

    def __call__(self, t, x, alpha) -> tuple[np.ndarray, np.ndarray]:
        """The controls u, shape (..., m), and the angle rates alpha_dot, (..., n_angles)."""
        U = self.extended_control(t, x, alpha)
        m = self.system.m
        return U[..., :m], U[..., m:]

    def closed_loop(self, t: float, y: np.ndarray) -> np.ndarray:
        """Right-hand side of the closed loop for ``scipy.integrate.solve_ivp``.

        ``y`` stacks x and alpha, shape (n + n_angles,) or (n + n_angles, N) for N
        trajectories at once (solve_ivp's vectorized layout).
        """
        n = self.system.n
        yt = np.moveaxis(np.asarray(y, dtype=float), 0, -1)
        x, alpha = yt[..., :n], yt[..., n:]
        u, alpha_dot = self(t, x, alpha)
        xdot = self.system.rhs(t, x, u)
        return np.moveaxis(np.concatenate([xdot, alpha_dot], axis=-1), -1, 0)
