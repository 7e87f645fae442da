"""The command line's values: numbers parsed strictly, range-checked against what the code
can do (docs/formats.md, "Input ranges"), and turned into vehicle parameters and limits,
before any work (:mod:`transverse.cli`)."""

from __future__ import annotations

import argparse
import re

import numpy as np

from ._validate import (
    MAX_ANGLE,
    MAX_COORDINATE,
    MAX_RATE,
    check_at_most,
    check_precision,
    check_steps,
    parse_number,
    parse_numbers,
    positive,
)
from .errors import ParameterError

#: the vehicle limits the commands take, as (flag, metavar, what it bounds), by the field of
#: :class:`~transverse.vehicles.Limits` they set
LIMIT_FLAGS = {
    "max_speed": ("--max-speed", "M/S", "|v|, forward speed"),
    "max_accel": ("--max-accel", "M/S2", "|v'|, acceleration"),
    "max_turn_rate": ("--max-turn-rate", "RAD/S", "|omega|, a unicycle's turn rate"),
    "max_turn_accel": ("--max-turn-accel", "RAD/S2", "|omega'|, a unicycle's turn "
                                                     "acceleration"),
    "max_steer": ("--max-steer", "RAD", "|steer|, a car's steering angle (below pi/2)"),
    "max_steer_rate": ("--max-steer-rate", "RAD/S", "|steer'|, a car's steering rate"),
    "max_hitch": ("--max-hitch", "RAD", "|beta_i|, every hitch angle of a train (below "
                                        "pi/2)"),
}


def _limit_values(args, kinds, what: str) -> dict[str, float]:
    """The --max-* flags given, by Limits field, each checked: a valid limit (positive,
    finite, an angle below pi/2) and a limit of at least one of the vehicle ``kinds``.

    Refused with the flag and its value named, before anything runs.
    """
    from .vehicles import VEHICLES, Limits
    from .vehicles.limits import LIMIT_UNITS

    given = {}
    for field, (flag, _, _) in LIMIT_FLAGS.items():
        value = getattr(args, field, None)
        if value is None:
            continue
        if not any(field in VEHICLES[k].limit_names for k in kinds):
            flags = [f for name, (f, _, _) in LIMIT_FLAGS.items()
                     if any(name in VEHICLES[k].limit_names for k in kinds)]
            raise ParameterError(f"{flag} {value:g} does not apply to {what}; its limits are "
                                 f"{', '.join(flags)}")
        try:
            Limits(**{field: value})
        except ParameterError as err:
            text = str(err)  # Limits names the field: say the flag the user typed
            raise ParameterError(flag + text[len(field):] if text.startswith(field)
                                 else f"{flag} {value:g}: {text}") from None
        if field in LIMIT_CEILINGS:
            check_at_most(value, LIMIT_CEILINGS[field], flag, LIMIT_UNITS[field], "")
        given[field] = value
    return given


def _physics_limits(kind: str, given: dict[str, float]):
    """--physics: the MuJoCo model's limits (read from its MJCF), tightened by the flags
    given; a flag beyond the model's is refused (the motors cannot give it)."""
    from .vehicles.limits import LIMIT_UNITS

    if kind not in ("unicycle", "car"):
        raise ParameterError(f"--physics has models of the unicycle and the car, not of "
                             f"a {kind}")
    from . import physics

    model = physics.model_limits(kind)
    for field, value in given.items():
        ceiling = getattr(model, field)
        if ceiling is not None and value > ceiling * (1 + 1e-9):
            raise ParameterError(
                f"{LIMIT_FLAGS[field][0]} {value:g} is beyond the MuJoCo model's "
                f"{ceiling:.4g} {LIMIT_UNITS[field]}: --physics takes its limits from the "
                f"model, which a flag may only tighten")
    return model.replace(**given)


def _precision(text: str):
    """``--precision``: a length in metres, or ``auto``."""
    if text == "auto":
        return text
    try:
        return parse_number(text, "--precision")
    except ParameterError:
        raise argparse.ArgumentTypeError(f"must be a length in metres or auto, got {text!r}"
                                         ) from None


def _vehicle_params(args) -> dict:
    """--wheelbase, --trailers and --hitches as keyword arguments of the vehicle."""
    params = {}
    if args.wheelbase is not None:
        if not args.vehicle.startswith("car"):
            raise ParameterError("--wheelbase applies to --vehicle car or car-trailers")
        params["wheelbase"] = _length(args.wheelbase, "--wheelbase")
    params.update(_train(args))
    return params


def _train(args) -> dict:
    """--trailers and --hitches for the trains, checked against each other."""
    is_train = args.vehicle.endswith("-trailers")
    if not is_train:
        if args.trailers is not None or args.hitches is not None:
            raise ParameterError(f"--trailers and --hitches apply to trains, not to "
                                 f"--vehicle {args.vehicle}")
        return {}
    hitches = None
    most = MAX_TRAILERS[args.vehicle]
    if args.hitches is not None:
        hitches = parse_numbers(args.hitches, "--hitches", "lengths d1,...,dN in metres")
        for i, d in enumerate(hitches, start=1):
            if not d > 0:
                raise ParameterError(f"--hitches: d{i} = {d:g} must be a positive length")
            _length(d, f"--hitches: d{i} =")
        if len(hitches) > most:
            raise ParameterError(f"--hitches gives {len(hitches)} trailers; a {args.vehicle} "
                                 f"has at most {most}: {_TRAILERS_WHY}")
    if args.trailers is not None:
        if args.trailers < 1:
            raise ParameterError(f"--trailers must be at least 1, got {args.trailers}")
        if args.trailers > most:
            raise ParameterError(f"--trailers {args.trailers}: a {args.vehicle} has at most "
                                 f"{most} trailers: {_TRAILERS_WHY}")
        if hitches is not None and len(hitches) != args.trailers:
            raise ParameterError(f"--trailers {args.trailers} but --hitches gives "
                                 f"{len(hitches)} lengths")
        hitches = hitches or [0.6] * args.trailers
    return {"hitches": hitches or [0.6]}


def _initial(text: str, vehicle) -> list[float]:
    """--initial: the vehicle's configuration, its positions and angles within the
    ceilings."""
    names = ",".join(vehicle.config_names)
    values = parse_numbers(text, "--initial", f"numbers {names}")
    if len(values) != vehicle.dim:
        raise ParameterError(f"--initial needs {vehicle.dim} values {names} for a "
                             f"{vehicle.kind}, got {len(values)}")
    _check_coordinates(values, vehicle.config_names, "--initial")
    vehicle.check_domain(np.asarray(values), "--initial")  # a jack-knife, a steer at pi/2
    return values


# --- the ranges each flag is checked against, before any work (docs/formats.md) ----------

#: the shortest and longest wheelbase or hitch, m: a toy's centimetre to a road train's
#: 100 m; outside, the chart's 1/L terms leave the range the tube's sizing is tuned for
VEHICLE_LENGTHS = (1e-2, 1e2)
#: the largest error decay rate, funnel rate and first-tube factor: beyond 1e3 (1/s, or
#: times the precision) the sampled loop at any rate the tool runs cannot follow
MAX_GAIN = 1e3
#: the longest planning budget, s
MAX_TIME_LIMIT = 3600.0
#: ceilings of the --max-* limits: three times the speed of sound, 1000 g, and turn rates
#: of 1000 rad/s (what the reference files may hold, transverse.references.files)
LIMIT_CEILINGS = {"max_speed": 1e3, "max_accel": 1e4, "max_turn_rate": 1e3,
                  "max_turn_accel": 1e5, "max_steer_rate": 1e3}


def _stored_chain_dimension() -> int:
    from .functions.chain import stored_coefficients

    return max(stored_coefficients())


#: the longest chain the command line builds a tracker for: n = 6 builds in ~9 s on a
#: 2-core machine, n = 7 in 160-290 s (measured: 3 car trailers, 4 unicycle trailers), which
#: a user cannot tell from a hang; the library takes up to the stored n = 8
CLI_CHAIN_DIMENSION = 6

#: the most trailers per train: its chain has n = N + 3 (unicycle) or N + 4 (car)
#: dimensions
MAX_TRAILERS = {"unicycle-trailers": min(_stored_chain_dimension(), CLI_CHAIN_DIMENSION) - 3,
                "car-trailers": min(_stored_chain_dimension(), CLI_CHAIN_DIMENSION) - 4,
                "unicycle": 0, "car": 0}
_TRAILERS_WHY = (f"the command line builds trackers for chains up to n = "
                 f"{CLI_CHAIN_DIMENSION} (N + 3 for a unicycle, N + 4 for a car); longer "
                 f"ones take minutes to build (the library takes up to n = "
                 f"{_stored_chain_dimension()})")


def _number(text: str) -> float:
    """argparse type: a finite decimal number (strict: not 1_0, nan or inf)."""
    try:
        return parse_number(text, "value")
    except ParameterError:
        raise argparse.ArgumentTypeError(f"must be a finite decimal number, got {text!r}"
                                         ) from None


def _limit_number(text: str) -> float:
    """argparse type of the --max-* flags: a decimal number, or nan or inf, which
    :class:`~transverse.vehicles.Limits` then refuses with the limit's unit."""
    if text.strip().lower().lstrip("+-") in ("nan", "inf", "infinity"):
        return float(text)
    try:
        return parse_number(text, "value")
    except ParameterError:
        raise argparse.ArgumentTypeError(f"invalid float value: {text!r}") from None


# A whole number as typed, short enough for int() (Python refuses 4300 digits and more).
_INTEGER = re.compile(r"[+-]?\d{1,18}")


def _integer(text: str) -> int:
    """argparse type: a whole number (strict: not 1_0 or 1.5)."""
    if not _INTEGER.fullmatch(text.strip()):
        raise argparse.ArgumentTypeError(f"must be a whole number, got {text!r}")
    return int(text)


def _precision_value(value):
    """--precision: ``auto`` or a length in the range of check_precision."""
    return value if value == "auto" else check_precision(value, "--precision")


def _rate(value: float) -> float:
    """--rate in (0, MAX_RATE] Hz."""
    rate = positive(value, "--rate")
    return check_at_most(rate, MAX_RATE, "--rate", "Hz", "a control period of 10 us")


def _length(value: float, flag: str) -> float:
    """A wheelbase or hitch length within VEHICLE_LENGTHS."""
    low, high = VEHICLE_LENGTHS
    value = positive(value, flag)
    if not low <= value <= high:
        raise ParameterError(f"{flag} {value:g} m is outside [{low:g}, {high:g}] m, the "
                             f"lengths of the vehicles this tool models")
    return value


def _in_range(value: float | None, flag: str, low: float, high: float, unit: str) -> None:
    """Refuse ``value`` (if given) outside [low, high], naming the flag and the range."""
    def shown(v):
        return str(v) if isinstance(v, int) else f"{v:g}"

    if value is not None and not low <= value <= high:
        raise ParameterError(f"{flag} {shown(value)} is outside [{shown(low)}, {shown(high)}] "
                             f"{unit}".strip())


def _check_coordinates(values, names, flag: str) -> None:
    """Positions within MAX_COORDINATE, angles (every other name) within MAX_ANGLE."""
    for name, value in zip(names, values, strict=True):
        if name in ("x", "y"):
            check_at_most(value, MAX_COORDINATE, f"{flag}: {name} =", "m",
                          "double precision keeps 1e-10 m there")
        else:
            check_at_most(value, MAX_ANGLE, f"{flag}: {name} =", "rad", "")


def _pose(text: str, flag: str) -> list[float]:
    """--start or --goal: x,y,theta within the ceilings."""
    values = parse_numbers(text, flag, "three numbers x,y,theta")
    if len(values) != 3:
        raise ParameterError(f"{flag} must be three numbers x,y,theta, got {len(values)} in "
                             f"{text!r}")
    _check_coordinates(values, ("x", "y", "theta"), flag)
    return values


def _check_track_options(args) -> None:
    """track's gain, tube and --physics flags, each in its range, and the loop's flags
    against each other."""
    if args.continuous and (args.midpoint or args.no_midpoint):
        raise ParameterError("--midpoint and --no-midpoint apply to the sampled loop, "
                             "not --continuous")
    if args.midpoint and args.no_midpoint:
        raise ParameterError("--midpoint and --no-midpoint contradict each other")
    if args.physics and args.continuous:
        raise ParameterError("--physics runs a sampled loop: --continuous does not apply")
    physical = {"noise": args.noise, "delay": args.delay, "friction": args.friction}
    changed = [f"--{k}" for k, v in physical.items() if v != (1.0 if k == "friction" else 0.0)]
    if changed and not args.physics:
        raise ParameterError(f"{', '.join(changed)} apply only with --physics")
    positive(args.gain, "--gain")
    _in_range(args.gain, "--gain", 0, MAX_GAIN, "1/s")
    _in_range(args.funnel_rate, "--funnel-rate", 0, MAX_GAIN, "1/s (>= 0)")
    if args.first_tube is not None:  # its floor, 1, is the tracker's to state
        check_at_most(args.first_tube, MAX_GAIN, "--first-tube", "times the target tube", "")
    _in_range(args.noise, "--noise", 0, MAX_COORDINATE, "m")
    _in_range(args.delay, "--delay", 0, MAX_TIME_LIMIT, "s")
    _in_range(args.friction, "--friction", 1e-3, MAX_GAIN, "times the nominal friction")


def _check_run_length(args, reference, duration: float | None, rate: float,
                      transient: float | None) -> None:
    """A run within the reference, of at least one control step and at most
    MAX_CONTROL_STEPS (output rows of the continuous loop), and a --transient within it."""
    from .simulate import OUTPUT_RATE

    if duration is None:
        duration = reference.duration
    elif reference.duration is not None and duration > reference.duration * (1 + 1e-12):
        raise ParameterError(f"--duration {duration:g} s runs past the end of reference "
                             f"{reference.name!r}, {reference.duration:g} s long")
    if args.continuous:
        check_steps(duration, OUTPUT_RATE, f"--continuous over {duration:g} s (rows at "
                                           f"{OUTPUT_RATE:g} Hz)")
    else:
        check_steps(duration, rate, f"{duration:g} s at --rate {rate:g} Hz")
    if transient is not None and transient > duration:
        raise ParameterError(f"--transient {transient:g} s is longer than the run "
                             f"({duration:g} s)")
    if args.delay and args.delay >= duration:
        raise ParameterError(f"--delay {args.delay:g} s is not shorter than the run "
                             f"({duration:g} s)")


def _check_plan_options(args, world):
    """plan's numbers, the precision and margin within the map's size; returns the
    heading ('tangent' or radians)."""
    xmin, ymin, xmax, ymax = world.bounds
    side = min(xmax - xmin, ymax - ymin)
    check_precision(args.precision, "--precision", min(side / 2, 1e3),
                    f"at most half the map's smaller side, {side:g} m")
    _in_range(args.margin, "--margin", 0, side / 2, "m (at most half the map's smaller side)")
    positive(args.speed, "--speed")
    _in_range(args.speed, "--speed", 0, LIMIT_CEILINGS["max_speed"], "m/s")
    positive(args.time_limit, "--time-limit")
    _in_range(args.time_limit, "--time-limit", 0, MAX_TIME_LIMIT, "s")
    _rate(args.rate)
    _in_range(args.seed, "--seed", 0, 2**31 - 1, "")
    if args.heading == "tangent":
        return "tangent"
    try:
        heading = parse_number(args.heading, "--heading")
    except ParameterError:
        raise ParameterError(f"--heading must be 'tangent' or an angle in radians, got "
                             f"{args.heading!r}") from None
    return check_at_most(heading, MAX_ANGLE, "--heading", "rad", "")
