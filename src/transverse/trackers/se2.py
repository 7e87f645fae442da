"""The unicycle tracker on the group SE(2) (docs/mathematics.md section 6): global, no pi/2 limit.

With g~ = g_r^-1 g the pose of the robot in the reference frame and z = g~ f(alpha)^-1,

    A(alpha) (v, omega, alpha_dot) = Ad_{g~^-1}(xi_r + lambda(z)) + f^-1 df/dt

gives z_p' = -k1 z_p and z_theta' = -k2 z_theta exactly, for any reference twist xi_r and
any motion of the tube (df/dt at fixed alpha, docs/mathematics.md section 14). The law is
:func:`se2_controls`, on components: arrays for a batch, and, traced once on sympy symbols,
the compiled one-robot path.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import cached_property

import numpy as np
import sympy as sp

from .. import _components as comp
from .._validate import check_precision, positive
from ..functions.se2 import (
    SE2Shape,
    SE2TransverseFunction,
    check_centre,
    se2_components,
    se2_heading_amplitude,
    se2_time_derivative,
)
from ..functions.tube import Tube, TubeBounds, is_fixed, se2_radius
from ..vehicles import Vehicle
from .adaptive import SizeLaw
from .kernels import compile_floats
from .transverse import TransverseTracker, angle_bound, check_fraction

__all__ = ["SE2Tracker", "se2_controls", "se2_error"]


def se2_error(rel, alpha, a, b, xp: comp.Backend = comp.ARRAY, centre: float = 0.0):
    """z = g~ f(alpha)^-1 on components, and the parts of f the law reuses.

    ``rel`` = (p_x, p_y, p_theta), the robot's pose in the reference frame; (a, b) the
    function's dilations. Returns ((z_x, z_y, z_theta), (f_x', f_y', f_theta'),
    (cos, sin) of p_theta and of f_theta), z_theta wrapped to [-pi, pi). The rotation by
    p_theta - f_theta is composed from the two (a grid of angles against a batch of robots
    then costs no trigonometry per pair), and f_theta = arctan(b (cos alpha - c)) gives
    its cos and sin without any (c the function's centre).
    """
    px, py, pth = rel
    fx, fy, fth, dfx, dfy, dfth = se2_components(alpha, a, b, xp, centre)
    cp, sp_ = xp.cos(pth), xp.sin(pth)
    bc = b * (xp.cos(alpha) - centre)
    cf = 1 / xp.sqrt(1 + bc * bc)
    sf = bc * cf
    cr, sr = cp * cf + sp_ * sf, sp_ * cf - cp * sf
    z = (px - (cr * fx - sr * fy), py - (sr * fx + cr * fy), xp.wrap(pth - fth))
    return z, (dfx, dfy, dfth), (cp, sp_, cf, sf)


def se2_controls(rel, alpha, twist, size, gain, xp: comp.Backend = comp.ARRAY,
                 centre: float = 0.0) -> tuple[list, list]:
    """The SE(2) law on components, split: (ff, fb), each [v, omega, alpha_dot].

    Parameters
    ----------
    rel : (p_x, p_y, p_theta)
        The robot's pose in the reference frame.
    alpha : angle
    twist : (a_r, b_r, omega_r)
        The reference's body twist.
    size : (a, b, a'/a, b'/b) or (a, b, a'/a, b'/b, c, c')
        The tube's dilations at t and their logarithmic rates (:meth:`Tube.size`), and, for
        an adaptive tube, the function's centre and its rate.
    gain : float
        k1 = k2.
    centre : float
        The function's centre c (:class:`~transverse.functions.se2.SE2TransverseFunction`)
        where ``size`` has none.

    Returns
    -------
    (ff, fb)
        ff = A^-1 (Ad_{g~^-1} xi_r + f^-1 df/dt) carries the reference's and the tube's
        motion, fb = A^-1 Ad_{g~^-1} lambda(z) the feedback; ff + s fb gives
        z_p' = -s k1 z_p and z_theta' = -s k2 z_theta (docs/mathematics.md section 19).
    """
    a, b, rate_a, rate_b, *moving = size
    centre, rate_c = moving if moving else (centre, 0.0)
    (zx, zy, zth), (dfx, dfy, dfth), (cp, sp_, cf, sf) = se2_error(rel, alpha, a, b, xp,
                                                                    centre)
    px, py, _ = rel
    a_r, b_r, om_r = twist
    k = gain
    # A(alpha) = [[1, 0, -w1], [0, 0, -w2], [0, 1, -w3]], w = f^-1 df/dalpha
    w1, w2 = cf * dfx + sf * dfy, cf * dfy - sf * dfx

    def solve(ux, uy, om, tube):
        # Ad_{g~^-1}(u, om) = (R(p_theta)^T (u + om J p), om)
        ux, uy = ux - om * py, uy + om * px
        r1, r2 = cp * ux + sp_ * uy, cp * uy - sp_ * ux
        if tube:
            # + f^-1 df/dt = (R(-f_theta) (f_x, f_y)_t, f_theta_t): the tube's own motion
            tx, ty, tth = se2_time_derivative(alpha, a, b, rate_a, rate_b, xp, centre,
                                              rate_c)
            r1, r2, om = r1 + cf * tx + sf * ty, r2 + cf * ty - sf * tx, om + tth
        alpha_dot = -r2 / w2
        return [r1 + w1 * alpha_dot, om + dfth * alpha_dot, alpha_dot]

    # xi_r, and lambda(z) = (-k1 z_p + k2 z_theta J z_p, -k2 z_theta)
    ff = solve(a_r, b_r, om_r, not (is_fixed(rate_a, rate_b) and is_fixed(rate_c, 0.0)))
    fb = solve(-k * zx - k * zth * zy, -k * zy + k * zth * zx, -k * zth, False)
    return ff, fb


_KERNELS: dict[tuple, Callable] = {}


def se2_kernel(vehicle: Vehicle, gain: float) -> Callable:
    """:func:`se2_controls` compiled for one robot on Python floats, cached per gain:
    ``fn((x, y, theta), (x_r, y_r, theta_r), (a_r, b_r, omega_r), (alpha,),
    (a, b, a'/a, b'/b, c, c')) -> [*ff, *fb]``, each [v, omega, alpha_dot]."""
    key = (vehicle.kind, gain)
    if key not in _KERNELS:
        q = sp.symbols("x y theta", real=True)
        pose = sp.symbols("x_r y_r theta_r", real=True)
        twist = sp.symbols("xi_a xi_b xi_omega", real=True)
        alpha = sp.Symbol("alpha", real=True)
        size = sp.symbols("tube_a tube_b tube_rate_a tube_rate_b tube_c tube_rate_c",
                          real=True)
        rel = vehicle.relative_components(q, pose, comp.SYMBOLIC)
        ff, fb = se2_controls(rel, alpha, twist, size, gain, comp.SYMBOLIC)
        _KERNELS[key] = compile_floats([q, pose, twist, [alpha], size], [*ff, *fb])
    return _KERNELS[key]


class SE2Tracker(TransverseTracker):
    """The unicycle tracker on SE(2) (docs/mathematics.md section 6): global, no pi/2 limit.

    Parameters
    ----------
    vehicle : Unicycle
    precision, gain, tube_fraction, heading_bound : float
        See :func:`~transverse.trackers.factory.tracker_for_vehicle`; b = eps eta =
        tan(heading_bound) / (1 + centre) (the heading part of f is
        arctan(b (cos alpha - centre))), and eps is set from the position radius of f.
    funnel_rate : float, optional
        A first tube fitted to the initial error shrinks to the target at this rate (1/s),
        as the chart trackers' does (:meth:`Tube.start`); default None, a fixed tube.
    first_tube : float
        With a funnel: the first tube is at least this many times the target.
    rate, max_angle_step : float, optional
        See :func:`~transverse.trackers.factory.tracker_for_vehicle`.
    centre : float
        The function's centre c in [0, 1] (:class:`SE2TransverseFunction`); 1 puts f(0)
        at the identity, where the angle rests on an admissible reference.
    size_law : SizeLaw, optional
        An adaptive tube (:mod:`.adaptive`): its size is a state of the controller, capped by
        the funnel (``funnel_rate``) and the target.
    """

    def __init__(self, vehicle: Vehicle, precision: float, *, gain: float = 1.0,
                 tube_fraction: float = 0.9, heading_bound: float = np.pi / 4,
                 funnel_rate: float | None = None, first_tube: float = 1.0,
                 rate: float | None = None, max_angle_step: float | None = None,
                 centre: float = 0.0, size_law: SizeLaw | None = None) -> None:
        self.vehicle = vehicle
        self._design(rate, max_angle_step)
        self.name = "unicycle-se2"
        self.precision = check_precision(precision)
        self.gain = positive(gain, "gain")
        self.tube_fraction = check_fraction(tube_fraction)
        self.heading_bound = angle_bound(heading_bound, "heading_bound")
        self.centre = check_centre(centre)
        self.size_law = size_law
        b = float(np.tan(self.heading_bound)) / se2_heading_amplitude(self.centre)

        def sizing(radius: float) -> tuple[float, float]:
            return math.log(radius / se2_radius(b, self.centre)), math.log(b)

        radius = self.tube_fraction * self.precision
        self.tube = Tube(sizing, radius, TubeBounds(radius, self.heading_bound),
                         funnel_rate=funnel_rate, first_tube=first_tube)
        A, B = self.tube.log_target
        self.eps = math.exp(A)
        self.eta = math.exp(B) / self.eps
        self.f = SE2TransverseFunction(self.eps, self.eta, self.centre)
        self.n_angles = 1
        super().__init__()

    @cached_property
    def _kernel(self) -> Callable:
        """The compiled one-robot law (:func:`se2_kernel`), built on first use."""
        return se2_kernel(self.vehicle, self.gain)

    @cached_property
    def shape(self) -> SE2Shape:
        """The function's shape along the adaptive tube's sizes."""
        return SE2Shape(self.heading_bound, self.tube.radius)

    def adaptive_sizes(self, rho):
        return self.shape.sizes(rho)

    def position_error_of_z(self, t, q, state, pose):
        z = self.z(t, q, state, pose)
        return np.hypot(z[..., 0], z[..., 1])

    def size_cap(self, t):
        if self.tube.schedule is None:
            return 0.0, 0.0
        a, _, rate_a, _ = self.tube.size(t)
        return np.log(a) - self.tube.log_target[0], rate_a

    def _size_at(self, t, state):
        """(a, b, c) of the tube in force: the state's size if adaptive, else the
        schedule's dilations and the fixed centre."""
        if self.adaptive:
            (a, b, _, _, c, _), _ = self.adaptive_sizes(np.asarray(state, dtype=float)[..., 1])
            return a, b, c
        a, b, _, _ = self.tube.size(t)
        return a, b, self.centre

    def split_sized(self, size, q, alpha, pose, twist):
        if q.ndim == 1 and alpha.ndim == 1 and pose.ndim == 1:
            out = self.split_one(size, q, alpha, pose, twist)
            if out is not None:
                return np.array(out[:3]), np.array(out[3:])
        rel = self.vehicle.relative_components(comp.split(q), comp.split(pose))
        ff, fb = se2_controls(rel, comp.split(alpha)[0], comp.split(twist), size, self.gain,
                              centre=self.centre)
        return comp.join(ff), comp.join(fb)

    def split_one(self, size, q, alpha, pose, twist):
        """The compiled law for one robot on Python floats ([*ff, *fb]), or None where it
        raises (an overflow or a division by zero: the array path gives inf / nan)."""
        if type(size[0]) is not float:
            return None
        try:
            return self._kernel(q.tolist(), pose.tolist(), twist.tolist(), alpha.tolist(),
                                size if len(size) == 6 else (*size, self.centre, 0.0))
        except (ArithmeticError, ValueError):
            return None

    def on_tube(self, alpha, size, guess=None, strict: bool = True) -> np.ndarray:
        """The configuration relative to the reference where z = 0: g~ = f(alpha) (on the
        group: every tube has one)."""
        a, b = size[0], size[1]
        fx, fy, fth, _, _, _ = se2_components(np.asarray(alpha, dtype=float)[..., 0], a, b,
                                              centre=self.centre)
        return np.stack(np.broadcast_arrays(fx, fy, fth), axis=-1)

    def z(self, t, q, alpha, ref_pose) -> np.ndarray:
        """z = g~ f(alpha)^-1 as (..., 3): (z_x, z_y, z_theta), z_theta wrapped.

        The law gives z_p' = -k1 z_p and z_theta' = -k2 z_theta.
        """
        q = np.asarray(q, dtype=float)
        t = np.asarray(t, dtype=float).reshape(-1, *[1] * (q.ndim - 2)) if q.ndim > 1 else t
        a, b, c = self._size_at(t, alpha)
        rel = comp.split(self.vehicle.relative(q, np.asarray(ref_pose, dtype=float)))
        z, _, _ = se2_error(rel, np.asarray(alpha, dtype=float)[..., 0], a, b, centre=c)
        return comp.join(z)

    def _cost_data(self, q, ref_pose):
        a, b, _, _ = self.tube.start_size()
        return (*comp.split(self.vehicle.relative(q, ref_pose)), a, b)

    def _alpha_cost(self, data, index, alpha):
        *rel, a, b = data
        rows = [part[index, None] for part in rel]
        if np.ndim(a):  # one first tube per robot
            a, b = a[index, None], b[index, None]
        (zx, zy, zth), _, _ = se2_error(rows, alpha[..., 0], a, b, centre=self.centre)
        return zx**2 + zy**2 + zth**2

    def describe(self):
        return {"controller": "transverse", "law": "SE(2) (docs/mathematics.md section 6)",
                "chart": "se2", "eps": self.eps, "eta": self.eta, "k1": self.gain,
                "k2": self.gain, "tube_radius": self.tube.position_radius,
                "tube_heading_bound": self.tube.heading_bound,
                "tube_fraction": self.tube_fraction,
                **({"centre": self.centre} if self.centre else {}),
                **({"adaptive": {"floor": self.size_law.floor,
                                 "shrink_rate": self.size_law.shrink_rate,
                                 "growth_rate": self.size_law.growth_rate}}
                   if self.size_law else {}),
                **({"funnel_rate": self.tube.funnel_rate} if self.tube.funnel_rate else {})}
