"""The ``transverse`` command line (README; files in docs/formats.md). Bad input: one line on
stderr, exit 2."""

from __future__ import annotations

import argparse
import math
import os
import re
import sys
from pathlib import Path

from . import __version__
from ._validate import (
    check_precision,
    check_steps,
    positive,
)
from .cli_inputs import (
    LIMIT_FLAGS,
    _check_plan_options,
    _check_run_length,
    _check_track_options,
    _initial,
    _integer,
    _limit_number,
    _limit_values,
    _number,
    _physics_limits,
    _pose,
    _precision,
    _precision_value,
    _rate,
    _vehicle_params,
)
from .errors import DomainError, NonFiniteError, ParameterError, TransverseError
from .report import prepare_output_folder, remove_empty
from .sweep import cli as sweep_cli


def _add_limits(parser: argparse.ArgumentParser, defaults: str) -> None:
    """The --max-* flags of LIMIT_FLAGS, in a group of their own."""
    group = parser.add_argument_group(
        "vehicle limits", f"replace the vehicle's default limits ({defaults}); the tracker "
                          f"keeps its commands within them")
    for field, (flag, metavar, what) in LIMIT_FLAGS.items():
        group.add_argument(flag, dest=field, type=_limit_number, default=None,
                           metavar=metavar, help=what)


_DEFAULT_LIMITS = ("unicycle: the shipped MuJoCo robot's, 1.95 m/s, 9.75 rad/s, wheels "
                   "4 m/s^2; car: 2 m/s, 2 m/s^2, steer 0.6 rad at 4 rad/s; trains add "
                   "hitch angles up to 1 rad")


class _Parser(argparse.ArgumentParser):
    """argparse that reports a usage error as one line (no usage dump) and exits 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def _parser() -> argparse.ArgumentParser:
    from .compare import CONTROLLERS, SCENARIOS
    from .references import BUILTIN_REFERENCES

    parser = _Parser(
        prog="transverse",
        description="Transverse-function feedback control of nonholonomic vehicles "
                    "(Morin & Samson): track any reference with a chosen precision.")
    parser.add_argument("--version", action="version", version=f"transverse {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    demo = sub.add_parser(
        "demo", help="a unicycle and a car follow a reference that stops, slides sideways, "
                     "spins and loops",
        description="A unicycle and a car each track the built-in 'tour' reference (still, "
                    "line, stop, sideways, spin on the spot, loop) with one smooth feedback "
                    "law; writes trajectory.csv, metrics.json, a PNG and a GIF per vehicle "
                    "and prints a summary table.")
    demo.add_argument("--out", default="transverse-demo", metavar="DIR",
                      help="output folder (default ./transverse-demo)")
    demo.add_argument("--precision", type=_precision, default="auto", metavar="METRES|auto",
                      help="position error bound after the transient (default auto: the "
                           "smallest each vehicle can hold within its limits)")
    demo.add_argument("--rate", type=_number, default=100.0, metavar="HZ",
                      help="control rate of the sampled-data loop (default 100)")
    demo.add_argument("--no-animation", action="store_true", help="skip the GIFs")
    _add_limits(demo, "each applies to the demo's vehicles it is a limit of; "
                + _DEFAULT_LIMITS)

    track = sub.add_parser(
        "track", help="simulate a vehicle tracking a reference",
        description="Simulate a vehicle in the world frame tracking a reference with a "
                    "guaranteed position error after the transient; writes trajectory.csv, "
                    "metrics.json and tracking.png (and tracking.gif with --animate, run.mcap "
                    "with --format mcap).")
    track.add_argument("--vehicle", required=True,
                       choices=["unicycle", "car", "unicycle-trailers", "car-trailers"])
    track.add_argument("--trailers", type=_integer, default=None, metavar="N",
                       help="number of trailers (trains; default: as many as --hitches)")
    track.add_argument("--hitches", default=None, metavar="d1,...,dN",
                       help="hitch lengths in metres (trains; default 0.6 each)")
    track.add_argument("--chart", default=None,
                       help="unicycle: se2 (default), local, global; car: local")
    track.add_argument("--wheelbase", type=_number, default=None, metavar="L",
                       help="car wheelbase in metres (default 0.5)")
    ref = track.add_mutually_exclusive_group(required=True)
    ref.add_argument("--reference", choices=BUILTIN_REFERENCES, metavar="NAME",
                     help=f"built-in reference: {', '.join(BUILTIN_REFERENCES)}")
    ref.add_argument("--reference-file", metavar="REF.csv",
                     help="reference CSV: t,x,y,theta[,vx,vy,omega]")
    ref.add_argument("--reference-bag", metavar="BAG",
                     help="ROS 2 bag (rosbag2 folder, .db3 or .mcap) with --topic: a Path, "
                          "Odometry, PoseStamped or TF (with --frame) topic")
    track.add_argument("--topic", default=None, help="--reference-bag: the topic")
    track.add_argument("--frame", default=None, metavar="CHILD",
                       help="--reference-bag on a TF topic: the child frame")
    track.add_argument("--precision", type=_precision, default="auto", metavar="METRES|auto",
                       help="position error bound after the transient; auto (default): the "
                            "smallest this vehicle can hold within its limits on this "
                            "reference; a smaller one is refused with the figures")
    track.add_argument("--duration", type=_number, default=None, metavar="S",
                       help="seconds (default: the reference's length, or 30)")
    track.add_argument("--rate", type=_number, default=100.0, metavar="HZ",
                       help="control rate of the sampled-data loop, which the tracker is "
                            "designed for (default 100)")
    track.add_argument("--continuous", action="store_true",
                       help="the continuous closed loop instead (the theory's check; the "
                            "tracker is still designed for --rate)")
    track.add_argument("--no-midpoint", action="store_true",
                       help="hold each sample's controls of its own time, not of the middle "
                            "of its period (the midpoint hold is the default)")
    track.add_argument("--midpoint", action="store_true",
                       help="with --rate: hold the controls of the middle of each period "
                            "(explicit midpoint rule, second order; --physics always does)")
    track.add_argument("--initial", default=None, metavar="CONFIG",
                       help="initial configuration x,y,theta[,steer] (default: off the "
                            "reference by (-0.4, 0.3) m and 0.4 rad)")
    track.add_argument("--gain", type=_number, default=1.0, help="error decay rate (default 1)")
    track.add_argument("--heading-bound", type=_number, default=None, metavar="RAD",
                       help="largest heading error in the tube (default pi/4)")
    track.add_argument("--steer-bound", type=_number, default=None, metavar="RAD",
                       help="car: the tube's steering-angle bound, a design parameter of "
                            "the tracker, not a vehicle limit (that is --max-steer); by "
                            "default the tracker chooses it, never beyond the vehicle's "
                            "max steer")
    track.add_argument("--funnel-rate", type=_number, default=0.5, metavar="PER_S",
                       help="chart trackers: the first tube fits the initial error and "
                            "shrinks to the precision at this rate; 0 for a fixed tube "
                            "(default 0.5)")
    track.add_argument("--first-tube", type=_number, default=None, metavar="FACTOR",
                       help="chart trackers: the first tube is at least FACTOR times the "
                            "target one (default 1, or 3 for chains of n >= 5: trains)")
    track.add_argument("--adaptive", action=argparse.BooleanOptionalAction, default=False,
                       help="the unicycle's se2 tracker: a tube whose size is a state of the "
                            "controller, shrinking to millimetres where the reference can be "
                            "followed exactly and growing back up to the precision where it "
                            "cannot (docs/mathematics.md section 21; default off)")
    track.add_argument("--physics", action="store_true",
                       help="drive a MuJoCo robot (motors of finite torque, tyre friction) "
                            "instead of the kinematic model; sampled-data at --rate "
                            "(--rate, default 100 Hz) over 1 kHz physics")
    track.add_argument("--noise", type=_number, default=0.0, metavar="METRES",
                       help="--physics: position noise of the measured pose (default 0)")
    track.add_argument("--delay", type=_number, default=0.0, metavar="S",
                       help="--physics: measurement delay, seconds (default 0)")
    track.add_argument("--friction", type=_number, default=1.0, metavar="SCALE",
                       help="--physics: scale of the nominal friction (default 1)")
    track.add_argument("--transient", type=_number, default=None, metavar="S",
                       help="judge the error against the bound from this time on (default: "
                            "the transient predicted before the run from the gain, the "
                            "tube's schedule and the initial error); exit 1 if not held")
    track.add_argument("--record-rate", type=_number, default=None, metavar="HZ",
                       help="keep every k-th sample of the --rate loop in trajectory.csv "
                            "(HZ = rate / k), the metrics still judged over every sample: "
                            "long runs in bounded memory")
    track.add_argument("--follow-distance", type=_number, default=None, metavar="D",
                       help="track the point D metres behind the reference's own frame "
                            "(following a person) rather than the reference itself")
    track.add_argument("--out", default=".", metavar="DIR", help="output folder (default .)")
    track.add_argument("--animate", action="store_true", help="also write tracking.gif")
    track.add_argument("--format", action="append", choices=["mcap"], default=[],
                       help="mcap: also write run.mcap, a recording Foxglove opens")
    _add_limits(track, _DEFAULT_LIMITS + "; with --physics the MuJoCo model's, which the "
                       "flags may only tighten")

    plan = sub.add_parser(
        "plan", help="a feasible motion among obstacles: plan for a point, then track it",
        description="Section 6 of Morin & Samson: plan a path for a point among the map's "
                    "obstacles inflated by the vehicle's footprint radius + precision + "
                    "margin (OMPL), time it, and integrate the vehicle tracking it with the "
                    "transverse tracker; the vehicle's own motion is the output, checked "
                    "against the raw obstacles. Writes trajectory.csv, metrics.json and "
                    "plan.png.")
    plan.add_argument("--map", required=True, metavar="MAP",
                      help="map file: JSON (docs/formats.md) or ROS map_server YAML")
    plan.add_argument("--start", default=None, metavar="x,y,theta",
                      help="start pose (default: the map's suggested start)")
    plan.add_argument("--goal", default=None, metavar="x,y,theta",
                      help="goal pose (default: the map's suggested goal)")
    plan.add_argument("--vehicle", default="unicycle",
                      choices=["unicycle", "car", "unicycle-trailers", "car-trailers"])
    plan.add_argument("--trailers", type=_integer, default=None, metavar="N",
                      help="number of trailers (trains)")
    plan.add_argument("--hitches", default=None, metavar="d1,...,dN",
                      help="hitch lengths in metres (trains; default 0.6 each)")
    plan.add_argument("--wheelbase", type=_number, default=None, metavar="L",
                      help="car wheelbase in metres (default 0.5)")
    plan.add_argument("--precision", type=_number, default=0.2, metavar="METRES",
                      help="tracking precision, also kept from the obstacles (default 0.2)")
    plan.add_argument("--margin", type=_number, default=0.1, metavar="METRES",
                      help="extra clearance from the obstacles (default 0.1)")
    plan.add_argument("--planner", default="rrtstar",
                      help="OMPL planner: rrtstar (default), bitstar, prmstar, rrtconnect")
    plan.add_argument("--time-limit", type=_number, default=0.3, metavar="S",
                      help="planning time budget in seconds (default 0.3)")
    plan.add_argument("--seed", type=_integer, default=0, help="planner seed (default 0)")
    plan.add_argument("--speed", type=_number, default=1.0, metavar="M_PER_S",
                      help="top speed of the timed plan (default 1)")
    plan.add_argument("--heading", default="tangent", metavar="tangent|RAD",
                      help="heading of the plan while travelling: its tangent (default) or "
                           "a fixed angle in radians (the plan need not be admissible)")
    plan.add_argument("--rate", type=_number, default=100.0, metavar="HZ",
                      help="control rate of the sampled-data loop (default 100)")
    plan.add_argument("--out", default=".", metavar="DIR", help="output folder (default .)")
    plan.add_argument("--format", action="append", choices=["mcap"], default=[],
                      help="mcap: also write run.mcap, a recording Foxglove opens (with the "
                           "map)")
    _add_limits(plan, _DEFAULT_LIMITS)

    comp = sub.add_parser(
        "compare", help="transverse trackers against classical trackers and MPC",
        description="Run every controller (transverse trackers on SE(2) and in two charts; "
                    "Kanayama, Samson, Morin-Samson, Dixon; a CasADi MPC) on every scenario "
                    "from the same start in one sampled-data loop; writes comparison.csv, "
                    "comparison.md and comparison.png and prints the tables.")
    comp.add_argument("--out", default=".", metavar="DIR", help="output folder (default .)")
    comp.add_argument("--quick", action="store_true",
                      help="3 scenarios (still-lateral, circle, sideways), 8 s runs: for CI")
    comp.add_argument("--controllers", default=None, metavar="A,B,...",
                      help=f"subset of: {', '.join(CONTROLLERS)}")
    comp.add_argument("--scenarios", default=None, metavar="A,B,...",
                      help=f"subset of: {', '.join(s.name for s in SCENARIOS)}")
    comp.add_argument("--precision", type=_number, default=0.2, metavar="METRES",
                      help="the transverse trackers' precision and the bound every "
                           "controller is judged by (default 0.2)")
    comp.add_argument("--rate", type=_number, default=100.0, metavar="HZ",
                      help="control rate of the common sampled-data loop (default 100)")
    comp.add_argument("--duration", type=_number, default=None, metavar="S",
                      help="seconds per run (default 20; 8 with --quick)")
    comp.add_argument("--transient", type=_number, default=None, metavar="S",
                      help="errors are measured after this time (default half the "
                           "duration; 5 with --quick)")
    _add_limits(comp, "every controller drives the same unicycle: the shipped MuJoCo "
                      "robot's, 1.95 m/s, 9.75 rad/s, wheels 4 m/s^2; the MPC takes them "
                      "as constraints, the classical laws are clipped to them")
    sweep_cli.add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status (2 for bad input, with one line on stderr)."""
    parser = _parser()
    args = parser.parse_args(_attach_negative_lists(sys.argv[1:] if argv is None else argv))
    if args.command is None:
        parser.print_help()
        return 0
    try:
        if args.command == "demo":
            return _demo(args)
        if args.command == "track":
            return _track(args)
        if args.command == "compare":
            return _compare(args)
        if args.command == "plan":
            return _plan(args)
        if args.command == "sweep":
            return sweep_cli.main(args)
    except TransverseError as err:
        # the --out folders this command made, proved writable, hold nothing: take them back
        remove_empty(getattr(args, "created_folders", []))
        print(f"transverse {args.command}: error: {err}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        # the reader (head, less) went away: stop quietly, as a Unix tool does
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    return 0


# Options whose value is a comma-separated list of numbers, which may start with a minus.
_NUMBER_LIST_OPTIONS = ("--initial", "--start", "--goal")
_NEGATIVE_LIST = re.compile(r"-\.?\d")


def _attach_negative_lists(argv: list[str]) -> list[str]:
    """Rewrite ``--initial -1,0,0`` as ``--initial=-1,0,0``.

    argparse takes a value starting with '-' for an option unless it is a single number, so
    without this a configuration starting with a negative x would be refused.
    """
    out = []
    i = 0
    while i < len(argv):
        arg = argv[i]
        if (arg in _NUMBER_LIST_OPTIONS and i + 1 < len(argv)
                and _NEGATIVE_LIST.match(argv[i + 1])):
            out.append(f"{arg}={argv[i + 1]}")
            i += 2
        else:
            out.append(arg)
            i += 1
    return out


def _demo(args) -> int:
    from .demo import DEMO_REFERENCES, DEMO_VEHICLES, run_demo
    from .references import Reference

    precision = _precision_value(args.precision)
    rate = _rate(args.rate)
    for kind in DEMO_VEHICLES:
        duration = Reference.builtin(DEMO_REFERENCES[kind]).duration or 20.0
        check_steps(duration, rate, f"--rate {rate:g} Hz over the {kind}'s {duration:g} s")
    limits = _limit_values(args, DEMO_VEHICLES, "the demo's unicycle and car")
    args.created_folders = []
    for kind in DEMO_VEHICLES:  # before the runs, so a bad --out fails at once
        args.created_folders[:0] = prepare_output_folder(Path(args.out) / kind)
    runs, table = run_demo(args.out, precision=precision, rate=rate,
                           animate=not args.no_animation, progress=True, limits=limits)
    print(table)
    print(f"files in {Path(args.out).resolve()}/{{unicycle,car}}/")
    status = 0
    for label, result in runs:
        if result.failure is not None:
            print(f"transverse demo: error: {label}: {result.failure}; try a "
                  f"higher --rate or a larger --precision (files written for inspection)",
                  file=sys.stderr)
            status = 1
        elif _judged(f"demo: {label}", result.metrics()):
            status = 1
    return status


def _track(args) -> int:
    from .references import Reference
    from .report import default_initial, summary_table, write_run
    from .simulate import simulate
    from .trackers import tracker_for_reference
    from .vehicles import make_vehicle

    params = _vehicle_params(args)
    limits = _limit_values(args, [args.vehicle], f"--vehicle {args.vehicle}")
    if args.physics:
        params["limits"] = _physics_limits(args.vehicle, limits)
    else:
        params.update(limits)
    transient = None if args.transient is None else positive(args.transient, "--transient")
    options = {}
    if args.heading_bound is not None:
        options["heading_bound"] = args.heading_bound
    if args.steer_bound is not None:
        options["steer_bound"] = args.steer_bound
    _check_track_options(args)
    options["funnel_rate"] = args.funnel_rate or None
    if args.adaptive:
        options["adaptive"] = True
    if args.first_tube is not None:
        options["first_tube"] = args.first_tube
    if args.reference_bag is None and (args.topic, args.frame) != (None, None):
        raise ParameterError("--topic and --frame apply to --reference-bag")
    reference = (Reference.builtin(args.reference) if args.reference
                 else Reference.from_csv(args.reference_file) if args.reference_file
                 else Reference.from_bag(args.reference_bag, args.topic, frame=args.frame))
    if args.follow_distance is not None:
        distance = args.follow_distance
        if not (math.isfinite(distance) and distance >= 0):
            raise ParameterError(f"--follow-distance must be a distance >= 0 in metres, got "
                                 f"{distance}")
        reference = reference.offset(-distance, 0.0)
    duration = None if args.duration is None else positive(args.duration, "--duration")
    if duration is None and reference.duration is None:
        duration = 30.0
    rate = _rate(args.rate)
    precision = _precision_value(args.precision)
    _check_run_length(args, reference, duration, rate, transient)
    initial = (None if args.initial is None
               else _initial(args.initial, make_vehicle(args.vehicle, **params)))
    args.created_folders = prepare_output_folder(args.out)  # before the run: fail at once
    try:
        tracker, _ = tracker_for_reference(
            args.vehicle, reference, precision, duration=duration, chart=args.chart,
            gain=positive(args.gain, "--gain"), rate=rate, **options, **params)
    except ParameterError as err:
        raise ParameterError(str(err).replace("precision must", "--precision must")) from None
    length = duration if duration is not None else reference.duration
    if transient is not None and transient >= length:
        raise ParameterError(f"--transient {transient:g} s leaves nothing to judge: it is "
                             f"no shorter than the run ({length:g} s)")
    if args.continuous:
        rate = None
    veh = tracker.vehicle
    q0 = default_initial(veh, reference.at(reference.t0).pose) if initial is None else initial
    every = _record_every(args.record_rate, rate, args.physics)
    failure = None
    if args.physics:
        from . import physics

        result = physics.run(tracker, reference, duration=duration, rate=rate,
                             noise=args.noise,
                             measurement_delay=args.delay, friction=args.friction, q0=q0)
        result.transient = transient
    else:
        try:
            result = simulate(tracker, reference, q0, duration, rate=rate, progress=True,
                              midpoint=rate is not None and not args.no_midpoint,
                              transient=transient, record=every)
        except (DomainError, NonFiniteError) as err:
            if getattr(err, "result", None) is None:
                raise
            result, failure = err.result, err
    metrics = result.metrics()
    written = write_run(result, args.out, animate=args.animate, metrics=metrics,
                        mcap="mcap" in args.format)
    print(summary_table([(f"{veh.kind} ({tracker.name})", result)]))
    print("wrote " + ", ".join(str(p) for p in written))
    if failure is not None:
        hint = _track_hint(args, tracker)
        print(f"transverse track: error: {failure.fact}; {hint} (files written for "
              f"inspection)", file=sys.stderr)
        return 1
    return _judged("track", metrics)


def _judged(command: str, metrics: dict) -> int:
    """Exit status of a run that went to its end: 0 if its guarantee was met, else 1 with
    the reason on stderr (its files are written)."""
    if metrics["status"] == "held":
        return 0
    print(f"transverse {command}: the guarantee was not met ({metrics['status']}): "
          f"{metrics['status_reason']} (files written for inspection)", file=sys.stderr)
    return 1


def _track_hint(args, tracker) -> str:
    """What to try after a run left its domain, in flags ``track`` has."""
    if args.continuous:
        return "try a larger --precision, a smaller initial error (--initial) or a lower --gain"
    tries = ["a higher --rate"]
    if args.no_midpoint:
        tries.append("the midpoint hold (without --no-midpoint)")
    tries += ["a lower --gain", "a larger --precision", "a smaller initial error (--initial)"]
    hint = "try " + ", ".join(tries[:-1]) + " or " + tries[-1]
    if tracker.name.endswith("-local") and args.vehicle == "unicycle":
        hint += ", or --chart se2 (global)"
    return hint


def _record_every(record_rate, rate, physics: bool) -> int | None:
    """--record-rate HZ as every k-th sample of the --rate loop (None: every sample)."""
    from ._validate import positive

    if record_rate is None:
        return None
    record_rate = positive(record_rate, "--record-rate")
    if physics or rate is None:
        raise ParameterError("--record-rate applies to the kinematic sampled loop, not "
                             + ("--physics" if physics else "--continuous"))
    k = round(rate / record_rate)
    if k < 1 or not math.isclose(k * record_rate, rate, rel_tol=1e-9):
        raise ParameterError(f"--record-rate {record_rate:g} Hz must divide --rate "
                             f"{rate:g} Hz a whole number of times")
    return k


def _plan(args) -> int:
    from .planning import Map, plan

    params = _vehicle_params(args)  # the flags first, the map's file after
    params.update(_limit_values(args, [args.vehicle], f"--vehicle {args.vehicle}"))
    world = Map.load(args.map)
    poses = {}
    for name in ("start", "goal"):
        text = getattr(args, name)
        if text is None:
            if name not in world.suggested:
                raise ParameterError(f"--{name} is needed: the map {args.map} suggests none")
            poses[name] = world.suggested[name]
            continue
        poses[name] = _pose(text, f"--{name}")
    heading = _check_plan_options(args, world)
    args.created_folders = prepare_output_folder(args.out)  # before planning: fail at once
    try:
        result = plan(world, poses["start"], poses["goal"], args.vehicle, heading=heading,
                      precision=args.precision, margin=args.margin,
                      planner=args.planner, time_limit=args.time_limit,
                      seed=args.seed, speed=args.speed, rate=args.rate, **params)
    except (DomainError, NonFiniteError) as err:
        if getattr(err, "result", None) is None:
            raise
        from .report import write_run

        written = write_run(err.result, args.out, name="plan")
        print("wrote " + ", ".join(str(p) for p in written))
        print(f"transverse plan: error: {err.fact}; try a higher --rate, a lower --speed or "
              f"a larger --precision (files written for inspection)", file=sys.stderr)
        return 1
    written = result.write(args.out, mcap="mcap" in args.format)
    m = result.metrics()
    print(f"{args.vehicle} on {world.name}: {m['time']:.1f} s, {m['length']:.2f} m driven "
          f"({m['plan_length']:.2f} m planned), {m['reversals']} reversals")
    print(f"  min clearance {m['min_clearance']:.3f} m "
          f"({'collision-free' if m['collision_free'] else 'NOT collision-free'}), max "
          f"deviation from the plan {m['max_deviation_from_plan']:.3f} m, max tracking "
          f"error {m['max_tracking_error']:.3f} m (precision {m['precision']:g}), goal error "
          f"{m['goal_position_error']:.3f} m / {m['goal_heading_error']:.3f} rad")
    t = m["timings"]
    print(f"  plan {t['plan']:.2f} s + integration {t['integrate']:.2f} s + check "
          f"{t['verify']:.2f} s = {t['total']:.2f} s")
    print("wrote " + ", ".join(str(p) for p in written))
    if m["status"] != "held":
        print(f"transverse plan: the guarantee was not met: {m['status_reason']} (files "
              f"written for inspection); try a higher --rate, a lower --speed or a larger "
              f"--margin", file=sys.stderr)
        return 1
    return 0


def _compare(args) -> int:
    from .compare import QUICK_SCENARIOS, compare
    from .vehicles import Unicycle

    given = _limit_values(args, ["unicycle"], "compare (every controller drives a unicycle)")
    limits = Unicycle.default_limits().replace(**given) if given else None
    names = {}
    for option in ("controllers", "scenarios"):
        text = getattr(args, option)
        if text is not None:
            names[option] = [v.strip() for v in text.split(",")]
            if not all(names[option]):
                raise ParameterError(f"--{option}: empty name in {text!r}")
    if args.quick and "scenarios" not in names:
        names["scenarios"] = list(QUICK_SCENARIOS)
    duration = args.duration if args.duration is not None else (8.0 if args.quick else 20.0)
    transient = (args.transient if args.transient is not None
                 else (5.0 if args.quick else duration / 2))
    precision = check_precision(args.precision, "--precision")
    rate = _rate(args.rate)
    check_steps(positive(duration, "--duration"), rate,
                f"--duration {duration:g} s at --rate {rate:g} Hz")
    transient = positive(transient, "--transient")
    args.created_folders = prepare_output_folder(args.out)  # before the 24 runs
    result = compare(**names, precision=precision, rate=rate, duration=duration,
                     transient=transient, limits=limits,
                     progress=lambda msg: print(f"  {msg}", file=sys.stderr, flush=True))
    written = result.write(args.out)
    print(result.to_markdown())
    print("wrote " + ", ".join(str(p) for p in written))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
