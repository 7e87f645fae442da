"""``transverse sweep``: its arguments (:func:`add_parser`) and its run (:func:`main`).

Every factor of :data:`~transverse.sweep.design.FACTORS` is a flag taking a
comma-separated list of levels (``--precision 0.2,0.5``); ``--seeds N`` gives the seeds
0..N-1. With ``--samples N`` the design is Monte-Carlo: a list is a choice, ``LO:HI`` a
uniform number and ``log:LO:HI`` a log-uniform one.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..errors import ParameterError, SchedulerError
from .design import FACTORS, DesignError

__all__ = ["add_parser", "main"]

#: factors set by flags of another form than ``--name LIST``
_SPECIAL = {"seed": "--seeds", "physics": "--physics"}


def _flag(factor: str) -> str:
    return _SPECIAL.get(factor, "--" + factor.replace("_", "-"))


def add_parser(sub) -> argparse.ArgumentParser:
    """Add the ``sweep`` subcommand to the ``transverse`` parser's subparsers."""
    p = sub.add_parser(
        "sweep", help="run a grid or a Monte-Carlo design of cases on Dask, into one table",
        description="Run every case of a design (the cartesian product of the factors' "
                    "levels, or --samples N random cases) on a local Dask cluster, an "
                    "existing one (--scheduler tcp://host:port) or in-process (--scheduler "
                    "serial); kinematic cases that differ only in their seed run as one "
                    "vectorised batch, MuJoCo cases (--physics) one task each. Writes "
                    "sweep.parquet, sweep.csv (one row per case, docs/formats.md) and "
                    "sweep.png; a rerun into the same --out skips the cases it has.")
    p.add_argument("--design", metavar="FILE.yaml", default=None,
                   help="the design as YAML (factors:, samples:, seed:), instead of the "
                        "factor flags")
    factors = p.add_argument_group("factors", "each a comma-separated list of levels "
                                              "(default: one level, the default shown)")
    for name, f in FACTORS.items():
        if name in _SPECIAL:
            continue
        default = "the vehicle's" if f.default is None else f.default
        factors.add_argument(_flag(name), dest=name, default=None, metavar="LIST",
                             help=f"{f.help} (default {default})")
    factors.add_argument("--seeds", type=int, default=None, metavar="N",
                         help="seeds 0..N-1 of each case (its start, its noise; default 1 "
                              "seed; with --samples drawn unless given)")
    factors.add_argument("--physics", action="store_true",
                         help="drive the MuJoCo robots (unicycle, car) instead of the "
                              "kinematic models")
    p.add_argument("--samples", type=int, default=None, metavar="N",
                   help="a Monte-Carlo design of N cases: a list is a uniform choice, LO:HI "
                        "a uniform number, log:LO:HI a log-uniform one")
    p.add_argument("--sample-seed", type=int, default=0, metavar="S",
                   help="seed of the Monte-Carlo draws (default 0)")
    p.add_argument("--scheduler", default="local", metavar="ADDR",
                   help="local (default: a LocalCluster of --workers processes), serial "
                        "(in this process), or a scheduler's address tcp://host:port")
    p.add_argument("--workers", type=int, default=2, metavar="N",
                   help="processes of the local cluster (default 2)")
    p.add_argument("--no-batch", action="store_true",
                   help="run every kinematic case as a task of its own")
    p.add_argument("--retry-errors", action="store_true",
                   help="on resume, run again the cases whose row is an error")
    p.add_argument("--out", default="transverse-sweep", metavar="DIR",
                   help="output folder (default ./transverse-sweep)")
    return p


def _number(flag: str, text: str) -> float:
    from .._validate import parse_number

    return parse_number(text, flag)


def _levels(name: str, text: str, monte_carlo: bool):
    """A flag's text as the factor's levels, or (Monte-Carlo) a distribution."""
    from .design import LogUniform, Uniform

    flag = _flag(name)
    if FACTORS[name].kind is str:
        levels = [v.strip() for v in text.split(",")]
        if not all(levels):
            raise ParameterError(f"{flag}: empty name in {text!r}")
        return levels
    if monte_carlo and ":" in text:
        parts = text.split(":")
        law = Uniform
        if parts[0] == "log":
            law, parts = LogUniform, parts[1:]
        if len(parts) != 2:
            raise ParameterError(f"{flag}: a range is LO:HI or log:LO:HI, got {text!r}")
        return law(*(_number(flag, v) for v in parts))
    return [_number(flag, v) for v in text.split(",")]


def _design(args):
    from .design import Grid, MonteCarlo, load_design

    given = {name: getattr(args, name) for name in FACTORS
             if name not in _SPECIAL and getattr(args, name) is not None}
    if args.design is not None:
        if given or args.seeds is not None or args.physics or args.samples is not None:
            raise ParameterError("--design takes the whole design: give the factors in the "
                                 "file or as flags, not both")
        return load_design(args.design)
    monte_carlo = args.samples is not None
    factors = {name: _levels(name, text, monte_carlo) for name, text in given.items()}
    if args.seeds is not None:
        if args.seeds < 1:
            raise ParameterError(f"--seeds must be at least 1, got {args.seeds}")
        factors["seed"] = range(args.seeds)
    if args.physics:
        factors["physics"] = True
    if monte_carlo:
        return MonteCarlo(args.samples, args.sample_seed, **factors)
    return Grid(**factors)


def main(args) -> int:
    """Run ``transverse sweep``; bad input raises a TransverseError naming the flag."""
    from .run import sweep
    from .table import FIGURE

    try:
        design = _design(args)
        if args.workers < 1:
            raise ParameterError(f"--workers must be at least 1, got {args.workers}")
        result = sweep(design, out=args.out, scheduler=args.scheduler, workers=args.workers,
                       batch=not args.no_batch, retry_errors=args.retry_errors)
    except DesignError as err:
        if args.design is not None:
            raise ParameterError(f"design file {args.design}: {err}") from None
        name = _flag(err.factor) if err.factor in FACTORS else f"--{err.factor}"
        raise ParameterError(f"{name}: {err.detail}") from None
    except SchedulerError as err:  # its message starts with "scheduler"
        raise SchedulerError(f"--{err}") from None
    figure = Path(args.out) / FIGURE
    result.plot(figure)
    summary = result.summary()
    print(summary.to_string(float_format=lambda v: f"{v:.3g}"))
    print(f"{len(result.table)} cases: ran {result.ran} in {result.tasks} tasks on "
          f"{result.scheduler}, {result.skipped} from the folder's table; "
          f"{result.wall_time:.1f} s")
    failed = len(result.errors)
    if failed:
        print(f"transverse sweep: {failed} case(s) failed: see the error column",
              file=sys.stderr)
    print(f"wrote {result.out / 'sweep.parquet'}, {result.out / 'sweep.csv'}, {figure}")
    return 0
