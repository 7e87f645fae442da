"""Soak: long runs in bounded memory (issue 18). Each run keeps one sample a second
(``simulate(..., record=k)``), is judged online over every sample after the transient
predicted before it, and is measured in a process of its own (peak resident memory by
``resource.getrusage``, wall time).

Cases: the unicycle on the circle for 24 h at 100 Hz and for 1 h at 1 kHz, the car on
stop-and-go for 1 h at 100 Hz (a reference it holds from the command line's default
start). Prints per case: simulated hours, samples, wall seconds (and per simulated hour),
peak memory, and whether the error stayed within the bound throughout the judged window.

Usage: python benchmarks/bench_soak.py [--scale S] [CASE ...]
    --scale S   run every case S times its length (0.05: a 1.2 h and two 3-minute runs,
                for the per-hour cost and the memory's slope)
    CASE        unicycle-24h, unicycle-1khz, car-1h (default: all, one process each)
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time

#: name -> (vehicle, reference, hours, rate Hz)
CASES = {
    "unicycle-24h": ("unicycle", "circle", 24.0, 100.0),
    "unicycle-1khz": ("unicycle", "circle", 1.0, 1000.0),
    "car-1h": ("car", "stop-and-go", 1.0, 100.0),
}
#: samples kept per simulated second
RECORD_RATE = 1.0


def run_case(name: str, scale: float) -> dict:
    """One case in this process: its figures, JSON-ready."""
    from transverse import Reference, simulate
    from transverse.report import default_initial
    from transverse.trackers import tracker_for_reference

    vehicle, ref_name, hours, rate = CASES[name]
    duration = hours * 3600.0 * scale
    reference = Reference.builtin(ref_name)
    tracker, _ = tracker_for_reference(vehicle, reference, "auto", duration=60.0, rate=rate)
    q0 = default_initial(tracker.vehicle, reference.at(reference.t0).pose)
    base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    tic = time.perf_counter()
    result = simulate(tracker, reference, q0, duration, rate=rate, midpoint=True,
                      record=round(rate / RECORD_RATE))
    wall = time.perf_counter() - tic
    m = result.metrics()
    return {"case": name, "hours": duration / 3600, "rate": rate,
            "samples": round(duration * rate) + 1, "kept": len(result.t), "wall_s": wall,
            "wall_s_per_hour": wall / (duration / 3600),
            "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
            "mb_before_run": base, "status": m["status"], "holds": m["holds"],
            "transient_s": m["transient_time"],
            "max_error_after": m["max_position_error"],
            "bound": m["max_bound_after_transient"], "precision": m["precision"]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("cases", nargs="*", metavar="CASE", help=", ".join(CASES))
    parser.add_argument("--scale", type=float, default=1.0)
    parser.add_argument("--inline", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    unknown = sorted(set(args.cases) - set(CASES))
    if unknown:
        parser.error(f"unknown case(s) {', '.join(unknown)}; choose from {', '.join(CASES)}")
    args.cases = args.cases or list(CASES)
    if args.inline:
        print(json.dumps(run_case(args.cases[0], args.scale)))
        return
    print(f"{'case':<15} {'hours':>6} {'rate':>6} {'samples':>10} {'wall s':>8} "
          f"{'s/hour':>7} {'peak MB':>8} {'transient':>9} {'max err':>8} {'bound':>6} "
          f"{'held':>5}")
    for name in args.cases:
        # a process per case: ru_maxrss is the process's peak
        done = subprocess.run([sys.executable, __file__, "--inline", "--scale",
                               str(args.scale), name], capture_output=True, text=True,
                              check=True)
        r = json.loads(done.stdout.strip().splitlines()[-1])
        print(f"{r['case']:<15} {r['hours']:6.2f} {r['rate']:6.0f} {r['samples']:10d} "
              f"{r['wall_s']:8.1f} {r['wall_s_per_hour']:7.1f} {r['peak_mb']:8.0f} "
              f"{r['transient_s']:9.2f} {r['max_error_after']:8.4f} {r['bound']:6.3f} "
              f"{'yes' if r['holds'] else 'NO':>5}", flush=True)


if __name__ == "__main__":
    main()
