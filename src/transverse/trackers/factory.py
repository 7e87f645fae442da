"""Which tracker for which vehicle: the factory behind :meth:`Tracker.for_vehicle`."""

from __future__ import annotations

import inspect

import numpy as np

from ..errors import ParameterError
from ..vehicles import CHARTS, Vehicle, make_vehicle, vehicle_parameters
from .adaptive import SizeLaw
from .base import Tracker
from .chart import ChartTracker
from .feasibility import Feasibility
from .se2 import SE2Tracker
from .transverse import TransverseTracker

__all__ = ["FALLBACK_PRECISION", "tracker_for_reference", "tracker_for_vehicle"]


def tracker_for_vehicle(vehicle: str | Vehicle = "unicycle", precision: float = 0.2, *,
                        chart: str | None = None, gain: float = 1.0,
                        tube_fraction: float = 0.9, heading_bound: float = np.pi / 4,
                        steer_bound: float | None = None, funnel_rate: float | None = 0.5,
                        first_tube: float | None = None, rate: float | None = None,
                        max_angle_step: float | None = None,
                        adaptive: bool | SizeLaw = False, centre: float | None = None,
                        **vehicle_params) -> TransverseTracker:
    """The transverse tracker for a vehicle, given the precision wanted.

    Parameters
    ----------
    vehicle : str or Vehicle
        "unicycle", "car", "unicycle-trailers", "car-trailers", or a vehicle object. Extra
        keyword arguments are passed to the vehicle's constructor when a name is given
        (``wheelbase=0.4``).
    precision : float
        Bound on the tracked point's position error after the transient, metres.
    chart : str, optional
        Unicycle: "se2" (default, global), "local", "global". Car: "local". Trains: "flat".
    gain : float
        Convergence rate of the error (K = -gain I, or k1 = k2 = gain on SE(2)).
    tube_fraction : float
        Fraction of ``precision`` given to the tube's radius, in (0, 1).
    heading_bound : float
        The largest heading error in the tube, radians in (0, pi/2) (default pi/4).
        Smaller means less heading oscillation and more speed; it sets the second
        dilation eta of the transverse function.
    steer_bound : float, optional
        Car only: the largest steering angle in the tube (default pi/4, or 0.8 of the
        car's max_steer if smaller); a bound on the tube, not a vehicle limit.
    funnel_rate : float or None
        Chart trackers: the first tube is sized to the initial error and shrinks to
        the precision at this rate (1/s), which keeps the transient's controls near
        those of the steady state; None for a fixed tube (see :meth:`Tube.start`). The
        SE(2) tracker's tube is fixed (its constructor takes a funnel too).
    first_tube : float, optional
        Chart trackers: the first tube's radius is at least this many times the target
        one, even from a start inside it. Default 1 for n <= 4 and 3 for n >= 5, where
        the transverse function's control gain is ~30x larger: the angles then find
        their steady state in a wide tube, where the reference's motion costs less
        (measured on a unicycle with 2 trailers: the 1 kHz loop holds from 12 of 12
        starts, against 5 with 1).
    rate : float, optional
        The control rate the tracker is designed for, Hz (default 100): the angles move
        at most ``max_angle_step`` per sample, and a bounded angle (steering, hitch) nears
        its limit at most geometrically over one period (docs/mathematics.md section 19).
    max_angle_step : float, optional
        Largest change of the torus angles per control sample, rad (default 0.4).
    adaptive : bool or SizeLaw
        The SE(2) tracker: the tube's size becomes a state of the controller that shrinks
        where the reference can be followed exactly and grows back, up to the precision,
        where it cannot or the limits bind (:mod:`~transverse.trackers.adaptive`; True
        for the default :class:`SizeLaw`). Its tube starts as the funnel's (``funnel_rate``).
    centre : float, optional
        The SE(2) function's centre in [0, 1] (default 0, Prop. 2's image): with 1 the
        tube's point at rest on an admissible reference is the reference's. An adaptive
        tube moves it with its size (:class:`~transverse.functions.se2.SE2Shape`).

    The tracker's commands stay within the vehicle's limits (``vehicle.limits``) by
    design: the feedback's share is scaled down where a limit would be broken, which
    keeps z' = s K z with s in (0, 1] (:meth:`TransverseTracker.bounded`).
    """
    vehicle = _vehicle(vehicle, vehicle_params)
    charts = CHARTS.get(vehicle.kind)
    # (se2 for another vehicle has its own message below)
    if chart not in (None, "se2") and charts is not None and chart not in charts:
        raise ParameterError(f"unknown chart {chart!r} for a {vehicle.kind}; its charts are "
                             f"{', '.join(charts)}")
    if chart is None and vehicle.kind == "unicycle":
        chart = "se2"
    if chart == "se2":
        if vehicle.kind != "unicycle":
            raise ParameterError(f"the se2 tracker is for the unicycle, not a {vehicle.kind}")
        if first_tube is not None:
            raise ParameterError("first_tube applies to chart trackers (the se2 one has "
                                 "no funnel)")
        if steer_bound is not None:
            raise ParameterError("steer_bound applies to a car")
        law = (SizeLaw() if adaptive is True else adaptive) or None
        if law is not None and not isinstance(law, SizeLaw):
            raise ParameterError(f"adaptive must be True, False or a SizeLaw, got "
                                 f"{adaptive!r}")
        if law is not None and centre is not None:
            raise ParameterError("centre is the adaptive tube's to move with its size; "
                                 "give one or the other")
        return SE2Tracker(vehicle, precision, gain=gain, tube_fraction=tube_fraction,
                          heading_bound=heading_bound, rate=rate,
                          max_angle_step=max_angle_step,
                          centre=0.0 if centre is None else centre,
                          size_law=law, funnel_rate=funnel_rate if law else None)
    if adaptive:
        raise ParameterError(f"an adaptive tube is, so far, the se2 tracker's only (a "
                             f"unicycle's default chart), not the {vehicle.kind}'s")
    if centre is not None:
        raise ParameterError("centre applies to the se2 tracker")
    return ChartTracker(vehicle, vehicle.chart() if chart is None else vehicle.chart(chart),
                        precision, gain=gain,
                        tube_fraction=tube_fraction, heading_bound=heading_bound,
                        steer_bound=steer_bound, funnel_rate=funnel_rate,
                        first_tube=first_tube, rate=rate, max_angle_step=max_angle_step)


Tracker._factory = tracker_for_vehicle


def _vehicle(vehicle, params: dict) -> Vehicle:
    """The vehicle named (built with ``params``) or given; an option that is neither the
    tracker's nor the vehicle's is refused by name, with both lists."""
    if isinstance(vehicle, str):
        from ..vehicles import VEHICLES

        if vehicle in VEHICLES:
            accepted = vehicle_parameters(vehicle)
            unknown = sorted(set(params) - set(accepted))
            if unknown:
                raise ParameterError(
                    f"unknown option {', '.join(unknown)}: the tracker's options are "
                    f"{', '.join(_TRACKER_OPTIONS)}, a {vehicle}'s parameters "
                    f"{', '.join(accepted)}")
        return make_vehicle(vehicle, **params)
    if params:
        raise ParameterError(f"vehicle parameters {sorted(params)} given with a vehicle "
                             f"object; set them on the object")
    if not isinstance(vehicle, Vehicle):
        raise ParameterError(f"vehicle must be a name or a Vehicle, got {vehicle!r}")
    return vehicle


#: the tracker's own options (tracker_for_vehicle's keyword-only ones; the rest of the
#: keywords are the vehicle's)
_TRACKER_OPTIONS = tuple(name for name, p in inspect.signature(tracker_for_vehicle)
                         .parameters.items() if p.kind is inspect.Parameter.KEYWORD_ONLY)

#: the precision ``"auto"`` falls back to where no tube can carry the reference within the
#: vehicle's limits (the run then goes ahead, within the limits, and is judged against it)
FALLBACK_PRECISION = 1.0


def tracker_for_reference(vehicle: str | Vehicle, reference, precision: float | str = "auto",
                          *, duration: float | None = None, t0: float | None = None,
                          **options) -> tuple[TransverseTracker, Feasibility]:
    """The transverse tracker for a vehicle on a given reference, with the precision
    checked against what the vehicle can hold within its limits, before running.

    Parameters
    ----------
    vehicle, options
        As :func:`tracker_for_vehicle` (``rate`` is the control rate the feasibility is
        judged at).
    reference : Reference
    precision : float or "auto"
        A bound below what the vehicle can hold (:meth:`TransverseTracker.feasibility`) is
        refused with the figures (ParameterError). ``"auto"``: the smallest that can be held,
        or FALLBACK_PRECISION where none can (the feasibility says so).
    duration, t0 : float, optional
        The part of the reference the run covers.

    Returns
    -------
    (tracker, feasibility)
    """
    from .._validate import check_precision

    if isinstance(precision, str):
        if precision != "auto":
            raise ParameterError(f"precision must be a length in metres or 'auto', got "
                                 f"{precision!r}")
    else:
        precision = check_precision(precision)
    tracker_options = {k: options.pop(k) for k in list(options) if k in _TRACKER_OPTIONS}
    vehicle = _vehicle(vehicle, options)
    probe = tracker_for_vehicle(vehicle, FALLBACK_PRECISION, **tracker_options)
    feas = probe.feasibility(reference, duration=duration, t0=t0)
    what = f"this {probe.vehicle.kind}"
    if precision == "auto":
        chosen = feas.auto() if np.isfinite(feas.required) else FALLBACK_PRECISION
    else:
        chosen = precision
        feas.check(chosen, what)
    tracker = tracker_for_vehicle(vehicle, chosen, **tracker_options)
    tracker.feasibility_result = feas
    return tracker, feas
