"""The ``transverse`` command line."""

from __future__ import annotations

import argparse
import sys

from . import __version__
from .errors import TransverseError


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="transverse",
        description="Transverse-function feedback control of nonholonomic systems "
                    "(Morin & Samson).")
    parser.add_argument("--version", action="version", version=f"transverse {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    demo = sub.add_parser("demo", help="stabilise a perturbed (2,5) chain with Prop. 3",
                          description="Prop. 3 keeps a (2,5) chain system, pushed by an "
                                      "unbounded time-varying perturbation, in the tube around "
                                      "the origin; prints |x| and |x - f(alpha)| over time.")
    demo.add_argument("--duration", type=float, default=8.0, help="seconds (default 8)")
    demo.add_argument("--eps", type=float, default=1.0, help="tube size eps (default 1)")
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status (2 for bad input, with one line on stderr)."""
    parser = _parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 0
    try:
        if args.command == "demo":
            return _demo(args)
    except TransverseError as err:
        print(f"transverse {args.command}: error: {err}", file=sys.stderr)
        return 2
    return 0


def _demo(args) -> int:
    from ._validate import positive
    from .demo import chain_demo

    duration = positive(args.duration, "--duration")
    eps = positive(args.eps, "--eps")
    print(chain_demo(duration, eps).table())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
