"""Prop. 3's law (17) in a vehicle's chart: the controller of the seed's sections 5.1-5.2.

A chart puts the tracking error in (2, n) chain form; g0 is the chart's image of the
reference's motion, and u = N w maps the vehicle's controls to the chain's
(docs/mathematics.md sections 4, 5 and 7). The law is :func:`chart_controls`, on components: it
runs a batch on arrays, and, traced once on sympy symbols, gives the compiled one-robot
path (:mod:`.kernels`).
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cached_property

import numpy as np
import sympy as sp

from .. import _components as comp
from .._validate import check_precision, positive
from ..errors import ParameterError
from ..feedback.chain import ChainLaw, apply_exp_shift
from ..functions.chain import ChainTransverseFunction, chain_transverse_function
from ..functions.tube import (
    Tube,
    chain_log_dilations,
    chain_tube_bounds,
    dilation_exponents,
    dilation_scale,
    is_fixed,
)
from ..vehicles import Vehicle
from ..vehicles.chart import Chart
from .kernels import compile_floats
from .transverse import TransverseTracker, angle_bound, check_fraction

__all__ = ["ChartTracker", "chart_controls"]


def chart_controls(law: ChainLaw, x, N, g0, value, jac, size, exponents) -> tuple[list, list]:
    """Law (17) in a chart, on components, split into feedforward and feedback.

    Parameters
    ----------
    law : ChainLaw
        Its gain K (its own function is not used: the tube's size is ``size``).
    x, N, g0
        The chart's terms (:meth:`Chart.terms`): the chain state, the input map u = N w as
        (N11, N12, N21, N22), and the perturbation.
    value, jac
        The unit transverse function's n components and n x (n - 2) Jacobian at alpha.
    size : (a, b, a'/a, b'/b)
        The tube's dilations at t and their logarithmic rates (:meth:`Tube.size`).
    exponents : (p, q)
        Integer exponents of the dilations per component (:func:`dilation_exponents`).

    Returns
    -------
    (ff, fb) : two lists [w_1, w_2, alpha_dot_3, ..., alpha_dot_n]
        The vehicle's controls and the angle rates: ff carries the reference's motion and
        the tube's, fb = the feedback; ff + s fb gives z' = s K z (``ChainLaw.components_for``
        with ``split``). f_t = D(a, b) f and its known df/dt = f (p a'/a + q b'/b) enter
        (17) there, so that this holds exactly while the tube moves.
    """
    a, b, rate_a, rate_b = size
    p, q = exponents
    scale = dilation_scale(a, b, exponents)
    f = [v * s for v, s in zip(value, scale, strict=True)]
    df = [[d * s for d in row] for row, s in zip(jac, scale, strict=True)]
    f_dot = None  # a fixed tube: no df/dt term
    if not is_fixed(rate_a, rate_b):
        f_dot = [v * (pk * rate_a + qk * rate_b) for v, pk, qk in zip(f, p, q, strict=True)]
    n11, n12, n21, n22 = N
    det = n11 * n22 - n12 * n21

    def controls(u1, u2, *alpha_dot):
        return [(n22 * u1 - n12 * u2) / det, (n11 * u2 - n21 * u1) / det, *alpha_dot]

    ff, fb = law.components_for(f, df, x, g0, f_dot, split=True)
    return controls(*ff), controls(*fb)


_KERNELS: dict[tuple, Callable | None] = {}


def chart_kernel(chart: Chart, unit: ChainTransverseFunction, law: ChainLaw
                 ) -> Callable | None:
    """:func:`chart_controls` compiled for one robot on Python floats, or None.

    ``fn(q_rel, (a_r, b_r, omega_r), alpha, (a, b, a'/a, b'/b)) -> [*ff, *fb]``, each
    [w_1, w_2, *alpha_dot],
    traced from :func:`chart_controls` with the chart's and the unit function's exact
    expressions. None for more than two angles, where law (17) solves its angle rates
    numerically (``solve_chain_components``). Cached per chart, function and gain.
    """
    k = unit.n_angles
    if k > 2:
        return None
    key = (chart.fingerprint, unit, law.K.tobytes())
    if key not in _KERNELS:
        twist = sp.symbols("xi_a xi_b xi_omega", real=True)
        size = sp.symbols("tube_a tube_b tube_rate_a tube_rate_b", real=True)
        x, N, g0 = chart.symbolic_terms(twist)
        f, angles = unit.symbolic()
        jac = f.jacobian(sp.Matrix(angles))
        ff, fb = chart_controls(law, x, N, g0, list(f),
                                [[jac[i, j] for j in range(k)] for i in range(chart.n)],
                                size, dilation_exponents(chart.n))
        outputs = [*ff, *fb]
        _KERNELS[key] = compile_floats([chart.symbols, twist, angles, size], outputs,
                                       chart.program)
    return _KERNELS[key]


#: share of a vehicle's steering or hitch limit the tube may use by default
TUBE_SHARE_OF_ANGLE_LIMIT = 0.8


class ChartTracker(TransverseTracker):
    """Prop. 3's law (17) in a vehicle's chart: the controller of sections 5.1-5.2.

    Parameters
    ----------
    vehicle : Vehicle
    chart : Chart
        From the vehicle's configuration relative to the reference to a (2, n) chain.
    precision, gain, tube_fraction, heading_bound, steer_bound, funnel_rate, first_tube,
    rate, max_angle_step
        See :func:`~transverse.trackers.factory.tracker_for_vehicle`. The function is
        Prop. 2's with both chain dilations (eps, eta) chosen so that the tube's position
        radius is ``tube_fraction * precision`` and it is as wide as the angle bounds allow
        (docs/mathematics.md section 13).
    """

    def __init__(self, vehicle: Vehicle, chart: Chart, precision: float, *, gain: float = 1.0,
                 tube_fraction: float = 0.9, heading_bound: float = np.pi / 4,
                 steer_bound: float | None = None, funnel_rate: float | None = 0.5,
                 first_tube: float | None = None, rate: float | None = None,
                 max_angle_step: float | None = None) -> None:
        self.vehicle = vehicle
        self._design(rate, max_angle_step)
        self.chart = chart
        self.name = f"{vehicle.kind}-{chart.name}"
        self.precision = check_precision(precision)
        self.gain = positive(gain, "gain")
        self.tube_fraction = check_fraction(tube_fraction)
        self.bounds = {"heading": angle_bound(heading_bound, "heading_bound")}
        if steer_bound is not None and "steer" not in chart.limits:
            raise ParameterError(f"steer_bound applies to a car, not a {vehicle.kind}")
        for name in chart.limits:  # the steering of a car, the last hitch of a train
            given = steer_bound if name == "steer" else None
            limit = vehicle.limits.max_steer if name == "steer" else vehicle.limits.max_hitch
            if given is None and limit is not None:
                # the tube keeps clear of the vehicle's own limit: the feedback needs room
                given = min(np.pi / 4, TUBE_SHARE_OF_ANGLE_LIMIT * limit)
            self.bounds[name] = angle_bound(given, f"{name}_bound")
            if limit is not None and self.bounds[name] > limit:
                raise ParameterError(f"{name}_bound {self.bounds[name]:g} rad is beyond the "
                                     f"vehicle's limit {limit:g} rad")
        unit = chain_transverse_function(chart.n, 1.0)
        limits = tuple(chart.limit_component(name, b) for name, b in self.bounds.items())

        def sizing(radius: float) -> tuple[float, float]:
            return chain_log_dilations(unit, chart.position, limits, radius)

        radius = self.tube_fraction * self.precision
        A, B = sizing(radius)
        self.eps, self.eta = float(np.exp(A)), float(np.exp(B - A))
        self.f = unit.with_eps(self.eps, self.eta)
        self.law = ChainLaw(self.f, K=-self.gain)
        self.n_angles = self.f.n_angles
        funnel_rate = None if funnel_rate is None else positive(funnel_rate, "funnel_rate")
        if first_tube is not None and funnel_rate is None:
            raise ParameterError("first_tube sizes the funnel's first tube; it needs a "
                                 "funnel_rate")
        bounds = chain_tube_bounds(self.f, chart.position, chart.heading_error,
                                   chart.limits.get("steer"))
        self.tube = Tube(sizing, radius, bounds, funnel_rate=funnel_rate,
                         first_tube=(1.0 if chart.n <= 4 else 3.0) if first_tube is None
                         else first_tube)
        self._unit = unit
        self._exponents = dilation_exponents(chart.n)
        super().__init__()

    @cached_property
    def _kernel(self) -> Callable | None:
        """The compiled one-robot law (:func:`chart_kernel`), built on first use."""
        return chart_kernel(self.chart, self._unit, self.law)

    @property
    def funnel_rate(self) -> float | None:
        """The tube's funnel rate (1/s), None for a fixed tube."""
        return self.tube.funnel_rate

    @property
    def first_tube(self) -> float:
        """The first tube's radius is at least this many times the target's."""
        return self.tube.first_tube

    # --- the law -------------------------------------------------------------------------
    def split_sized(self, size, q, alpha, pose, twist):
        if q.ndim == 1 and alpha.ndim == 1 and pose.ndim == 1:
            out = self.split_one(size, q, alpha, pose, twist)
            if out is not None:
                half = len(out) // 2
                return np.array(out[:half]), np.array(out[half:])
        q_rel = self.vehicle.relative_components(comp.split(q), comp.split(pose))
        x, N, g0 = self.chart.terms(q_rel, comp.split(twist))
        value, jac = self._unit.components(comp.split(alpha))
        ff, fb = chart_controls(self.law, x, N, g0, value, jac, size, self._exponents)
        return comp.join(ff), comp.join(fb)

    def on_tube(self, alpha, size, guess=None, strict: bool = True) -> np.ndarray:
        """The configuration relative to the reference where z = 0: Phi(q_rel) = f(alpha)
        (:meth:`Chart.inverse`, from ``guess`` if given)."""
        a, b = size[0], size[1]
        x = self._unit.value(np.asarray(alpha, dtype=float)) * comp.join(
            dilation_scale(a, b, self._exponents))
        return self.chart.inverse(x, guess, strict=strict)

    def split_one(self, size, q, alpha, pose, twist):
        """The compiled law for one robot on Python floats ([*ff, *fb]), or None where
        there is none (three or more angles) or it raises (a float overflow or a division
        by zero, which the array path turns into inf/nan)."""
        if type(size[0]) is not float or self._kernel is None:
            return None
        q_rel = self.vehicle.relative_components(q.tolist(), pose.tolist(), comp.FLOAT)
        try:
            return self._kernel(q_rel, twist.tolist(), alpha.tolist(), size)
        except (ArithmeticError, ValueError):
            return None

    # --- the initial angles --------------------------------------------------------------
    def _cost_data(self, q, ref_pose):
        x = self.chart.phi(self.vehicle.relative(q, ref_pose))
        a, b, _, _ = self.tube.start_size()
        return x, np.broadcast_to(comp.join(dilation_scale(a, b, self._exponents)), x.shape)

    def _alpha_cost(self, data, index, alpha):
        # |x - s u(alpha)|^2 expanded: on a grid shared by the robots, two matrix products
        x, scale = data[0][index], data[1][index]
        u = self._unit.value(alpha)
        path = "rn,gn->rg" if u.shape[0] == 1 and len(index) > 1 else "rn,rgn->rg"
        u = u[0] if path == "rn,gn->rg" else np.broadcast_to(u, (len(index), *u.shape[1:]))
        return (np.sum(x * x, axis=-1)[:, None] - 2 * np.einsum(path, x * scale, u)
                + np.einsum(path, scale * scale, u * u))

    # --- the theory's coordinates --------------------------------------------------------
    def transverse_value(self, t, alpha) -> np.ndarray:
        """f_t(alpha) of the tube in force at time t, (..., n)."""
        a, b, _, _ = self.tube.size(t)
        return self._unit.value(alpha) * comp.join(dilation_scale(a, b, self._exponents))

    def z(self, t, q, alpha, ref_pose) -> np.ndarray:
        """z = e^{-A x1} (Phi(q_rel) - f_t(alpha)), in which Prop. 3 gives z' = K z."""
        x = self.chart.phi(self.vehicle.relative(np.asarray(q, dtype=float),
                                                 np.asarray(ref_pose, dtype=float)))
        t = np.asarray(t, dtype=float).reshape(-1, *[1] * (x.ndim - 2)) if x.ndim > 1 else t
        return apply_exp_shift(-x[..., 0], x - self.transverse_value(t, alpha))

    # --- domain --------------------------------------------------------------------------
    def in_domain(self, q, ref_pose):
        return self.chart.in_domain(self.vehicle.relative(np.asarray(q, dtype=float),
                                                          np.asarray(ref_pose, dtype=float)))

    def check_initial(self, q, ref_pose):
        super().check_initial(q, ref_pose)
        self.chart.check_domain(self.vehicle.relative(np.asarray(q, dtype=float),
                                                      np.asarray(ref_pose, dtype=float)),
                                "the initial configuration relative to the reference")

    def describe(self):
        tube = self.tube
        return {"controller": "transverse", "law": "Prop. 3 (17)", "chart": self.chart.name,
                "n": self.chart.n, "eps": self.eps, "eta": self.eta,
                "construction": self.f.construction, "mu": list(self.f.mu),
                **({"nu": list(self.f.nu)} if self.f.nu else {}),
                "K": -self.gain, "funnel_rate": self.funnel_rate,
                "first_tube": self.first_tube,
                "tube_radius": tube.position_radius,
                "tube_heading_bound": tube.heading_bound,
                **({"tube_steer_bound": tube.steer_bound} if tube.steer_bound else {}),
                "tube_fraction": self.tube_fraction}

