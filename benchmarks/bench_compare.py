"""Comparison benchmark (issue 5): the full grid of `transverse compare`; not a test.

Prints the two markdown tables (error after the transient per scenario; per controller:
scenarios held, worst controls, microseconds per control step measured inside the
sampled-data loop), then the wall time of each controller over the grid and the ratio of its
time per step to the SE(2) transverse tracker's.

Usage: python benchmarks/bench_compare.py [--quick] [--out DIR]
"""

from __future__ import annotations

import argparse
import subprocess
import time
from pathlib import Path

from transverse.compare import QUICK_SCENARIOS, compare


def git_commit() -> str | None:
    """This checkout's commit (with "+changes" if the tree is dirty), or None outside one."""
    here = Path(__file__).resolve().parent
    try:
        sha = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=here,
                             capture_output=True, text=True, timeout=5, check=True)
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                               cwd=here, capture_output=True, text=True, timeout=5)
    except (OSError, subprocess.SubprocessError):
        return None
    return sha.stdout.strip() + ("+changes" if dirty.stdout.strip() else "")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="3 scenarios, 8 s runs")
    parser.add_argument("--out", default=None, help="also write the comparison's files here")
    args = parser.parse_args()
    options = ({"scenarios": list(QUICK_SCENARIOS), "duration": 8.0,
                "transient": 5.0} if args.quick else {})
    commit = git_commit()
    tic = time.perf_counter()
    cmp = compare(**options, commit=commit)
    total = time.perf_counter() - tic
    print(cmp.to_markdown())
    print()
    ref = next(s for s in cmp.summary() if s["controller"] == "transverse-se2")
    print(f"{'controller':<18} {'grid wall s':>11} {'us/step':>9} {'x se2':>7}")
    for s in cmp.summary():
        wall = sum(r.wall_time for (c, _), r in cmp.results.items() if c == s["controller"])
        us = 1e6 * s["control_time_per_step"]
        print(f"{s['controller']:<18} {wall:11.2f} {us:9.1f} "
              f"{s['control_time_per_step'] / ref['control_time_per_step']:7.2f}")
    print(f"grid of {len(cmp.rows)} runs in {total:.1f} s")
    if args.out:
        print("wrote " + ", ".join(str(p) for p in cmp.write(args.out)))


if __name__ == "__main__":
    main()
