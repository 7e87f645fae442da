"""Dixon, Dawson, Zergeroglu and Zhang's unified tracking and regulation law (2000)."""

from __future__ import annotations

import numpy as np

from .. import _components as comp
from .._validate import positive
from .base import RobotFrameTracker, robot_frame_errors

__all__ = ["DixonTracker"]


class DixonTracker(RobotFrameTracker):
    """A kinematic law that both tracks and regulates, driven by a decaying oscillator.

    W. E. Dixon, D. M. Dawson, E. Zergeroglu, F. Zhang, "Robust tracking and regulation
    control for mobile robots", Int. J. Robust Nonlinear Control 10(4):199-216, 2000 (the
    seed paper's reference [1]); the same design is chapter 2 of Dixon, Dawson,
    Zergeroglu, Behal, *Nonlinear Control of Wheeled Mobile Robots*, Springer, 2001. Neither
    text was at hand: the structure below is the paper's (transformed error (w, z),
    oscillator z_d of norm delta_d), the equations are derived and checked here (Notes), and
    the equation numbers of the paper are not cited for that reason.

    With the robot-frame errors (e_x, e_y, e_theta) of :mod:`~transverse.baselines.base`,

        z = (z1, z2) = (e_theta, e_x),    w = 2 e_y - z1 z2,
        u = (u1, u2) = (omega_r - omega, e_x') = z',

    the error obeys w' = u^T J^T z + f, J = [[0, -1], [1, 0]], with the known drift
    f = 2 (v_r sin z1 - omega_r z2). The law is, with z~ = z - z_d,

        u = u_a - k2 z,    u_a = ((k1 w + f) / delta_d^2) J z_d + Omega1 z_d,
        Omega1 = k2 + delta_d' / delta_d + w (k1 w + f) / delta_d^2,
        z_d' = (delta_d' / delta_d) z_d + ((k1 w + f) / delta_d^2 + w Omega1) J z_d,
        delta_d(t) = alpha0 exp(-alpha1 (t - t0)) + eps1,    |z_d(t0)| = delta_d(t0),

    and the vehicle's controls are omega = omega_r - u1, v = omega e_y + v_r cos e_theta - u2.

    Parameters
    ----------
    vehicle, precision
        See :class:`~transverse.baselines.base.BaselineTracker`.
    k1 : float
        Convergence rate of w, 1/s; default 2.
    k2 : float
        Convergence rate of z~, 1/s; default 2.
    alpha0 : float
        Initial excess of the oscillator's radius over eps1 (rad and m, as z mixes
        them); default 1.
    alpha1 : float
        Decay rate of that excess, 1/s; default 1.
    eps1 : float, optional
        Final radius of the oscillator, and so the bound of the steady error (Notes);
        default ``0.9 * precision``, the share of the precision a transverse tracker
        gives its tube.

    Attributes
    ----------
    n_angles : int
        2: the controller's state ``alpha`` is the oscillator z_d, integrated by
        :func:`~transverse.simulate` like a transverse tracker's angles.

    Notes
    -----
    *Error dynamics.* From e_x' = omega e_y - v + v_r cos e_theta, e_y' = -omega e_x +
    v_r sin e_theta and e_theta' = omega_r - omega, w' = 2 e_y' - z1' z2 - z1 z2' =
    u1 z2 - u2 z1 + 2 (v_r sin z1 - omega_r z2) = u^T J^T z + f: the coefficients 2 and -1
    of w are the only ones that make the control enter w' through J alone.

    *Lyapunov function.* Write z = z~ + z_d, use z^T J z = 0 and |z_d| = delta_d. Then
    w' = -k1 w + z~^T (Omega1 J z_d - ((k1 w + f) / delta_d^2) z_d) and
    z~' = -k2 z~ - w (Omega1 J z_d - ((k1 w + f) / delta_d^2) z_d), so that
    V = (w^2 + |z~|^2) / 2 has V' = -k1 w^2 - k2 |z~|^2 exactly, and z_d^T z_d' =
    delta_d' delta_d keeps |z_d| = delta_d. (Written with u = u_a - k2 z~ the same law
    has Omega1 without its k2; ``tests/test_baselines.py`` checks V' on a recorded run.)

    *Steady error.* w and z~ tend to zero at least at the rate min(k1, k2), so z tends
    to the circle |z| = delta_d -> eps1: e_x = z2 and e_y = (w + z1 z2) / 2 -> z1 z2 / 2.
    The position error tends to |z2| sqrt(1 + z1^2 / 4), at most eps1 (for eps1 < 2), and
    the heading error |z1| to at most eps1 rad. The error does not vanish: on a moving
    reference the oscillator turns at (k1 w + f) / delta_d^2 + w Omega1 -> f / eps1^2 and
    the robot keeps weaving inside the ball; a smaller eps1 weaves faster, with larger
    turn rates. The reference's sideways speed b_r is not seen (base.py), so on a
    non-admissible reference f is wrong and the bound is lost. z1 is the heading error
    wrapped to [-pi, pi) (base.py), where the paper's is unwrapped: the argument holds
    while |z1| < pi, which |z1| <= sqrt(2 V(t0)) + delta_d(t0) guarantees for moderate
    initial errors.

    *Sampled loop.* The formulas use the oscillator's actual norm |z_d| where the paper
    writes delta_d (equal in the continuous loop): with that, the cancellation above holds
    whatever the norm, and the explicit update of a sampled-data loop, which lets the
    norm drift, costs no stability. The drift itself is pulled back to delta_d at the
    rate ``norm_rate`` (1/s), a term that vanishes when |z_d| = delta_d.
    """

    name = "dixon"
    citation = "Dixon, Dawson, Zergeroglu and Zhang, IJRNC 10(4) 2000"
    n_angles = 2
    #: rate (1/s) at which a drifted oscillator norm returns to delta_d; slow against a
    #: 100 Hz loop, fast against the run
    norm_rate = 10.0

    def __init__(self, vehicle=None, precision: float = 0.2, *, k1: float = 2.0,
                 k2: float = 2.0, alpha0: float = 1.0, alpha1: float = 1.0,
                 eps1: float | None = None) -> None:
        precision = positive(precision, "precision")
        self.gains = {"k1": positive(k1, "k1"), "k2": positive(k2, "k2"),
                      "alpha0": positive(alpha0, "alpha0"), "alpha1": positive(alpha1, "alpha1"),
                      "eps1": 0.9 * precision if eps1 is None else positive(eps1, "eps1")}
        super().__init__(vehicle, precision)

    # --- the run's clock ------------------------------------------------------------------
    def start(self, t, q, ref_pose) -> None:
        """Start delta_d's clock: delta_d decays from the run's start time ``t``."""
        self._t0 = float(t)

    def reset(self, alpha=None) -> None:
        """Forget the oscillator and the run's start (until then, time counts from 0)."""
        super().reset(alpha)
        self._t0 = 0.0

    def delta(self, t):
        """(delta_d, delta_d') at time(s) t: the oscillator's radius and its rate."""
        g = self.gains
        decay = g["alpha0"] * np.exp(-g["alpha1"] * (np.asarray(t, dtype=float) - self._t0))
        return decay + g["eps1"], -g["alpha1"] * decay

    def initial_alpha(self, q, ref_pose) -> np.ndarray:
        """z_d(t0) of norm delta_d(t0), along z(t0) so that z~(t0) is as small as can be.

        With z(t0) = 0 (a pure lateral offset) any direction is as good; it is the heading
        error's, z_d = (delta_d, 0).
        """
        ex, _ey, eth = robot_frame_errors(comp.split(np.asarray(q, dtype=float)),
                                          comp.split(np.asarray(ref_pose, dtype=float)))
        norm = np.hypot(eth, ex)
        radius = self.gains["alpha0"] + self.gains["eps1"]
        tiny = norm < 1e-12
        scale = radius / np.where(tiny, 1.0, norm)
        zd = comp.join((np.where(tiny, radius, scale * eth), np.where(tiny, 0.0, scale * ex)))
        return np.broadcast_to(zd, (*np.shape(q)[:-1], 2)).copy()

    # --- the law --------------------------------------------------------------------------
    def _law(self, t, e, v_r, om_r, state):
        ex, ey, eth = e
        zd1, zd2 = state
        k1, k2 = self.gains["k1"], self.gains["k2"]
        delta, delta_dot = self.delta(t)
        z1, z2 = eth, ex
        w = 2 * ey - z1 * z2
        f = 2 * (v_r * np.sin(z1) - om_r * z2)
        rho2 = zd1**2 + zd2**2
        rate = delta_dot / delta + self.norm_rate * (delta / np.sqrt(rho2) - 1)
        a = (k1 * w + f) / rho2
        omega1 = k2 + rate + w * a
        # J z_d = (-zd2, zd1)
        u1 = -a * zd2 + omega1 * zd1 - k2 * z1
        u2 = a * zd1 + omega1 * zd2 - k2 * z2
        spin = a + w * omega1
        om = om_r - u1
        v = om * ey + v_r * np.cos(eth) - u2
        return v, om, rate * zd1 - spin * zd2, rate * zd2 + spin * zd1
