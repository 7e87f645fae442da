"""Adaptive size (issue 16): the SE(2) tracker with a fixed tube against the adaptive one
(docs/mathematics.md section 21), on the robot's default limits, 100 Hz, midpoint hold, from
the command line's default start, precision 0.2 m.

Prints per built-in reference (and the walker of ``bench_limits``): the largest position and
heading errors after 15 s of 25 (the window fixed before the runs), the largest |omega|
commanded there against the reference's own, the tube's smallest radius, and the mean cost
of a control step.

Usage: python benchmarks/bench_adaptive.py
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from transverse import Reference, Tracker, simulate
from transverse.errors import TransverseError
from transverse.report import default_initial

REFERENCES = ("line", "circle", "figure8", "reverse", "stop-and-go", "still", "sideways",
              "spin", "zigzag")
RATE, DURATION, JUDGED_AFTER, PRECISION = 100.0, 25.0, 15.0, 0.2


def run(reference: Reference, adaptive: bool) -> str:
    tracker = Tracker.for_vehicle("unicycle", PRECISION, rate=RATE, adaptive=adaptive)
    q0 = default_initial(tracker.vehicle, reference.at(reference.t0).pose)
    duration = min(DURATION, reference.duration or DURATION)
    try:
        res = simulate(tracker, reference, q0, duration, rate=RATE, midpoint=True)
    except TransverseError as exc:
        return f"failed: {exc}"[:60]
    after = res.t >= res.t[0] + JUDGED_AFTER
    pos = np.max(res.errors.position[after])
    head = np.max(np.abs(res.errors.heading[after]))
    omega = np.max(np.abs(res.commanded[after, 1]))
    omega_r = np.max(np.abs(res.reference.omega[after]))
    tube = np.min(tracker.tube_radius(res.alpha[after]))
    return (f"{pos:10.2e} {head:9.1e} {omega:7.3f} {omega_r:7.3f} {tube:9.1e} "
            f"{res.control_time * 1e6:7.0f}")


def main() -> None:
    from bench_limits import walker_csv  # the benchmarks' walker, recorded to CSV

    print(f"SE(2) tracker, precision {PRECISION} m, {RATE:g} Hz, judged after "
          f"{JUDGED_AFTER:g} s of {DURATION:g}")
    print(f"{'reference':12s} {'tube':8s} {'max pos':>10s} {'max head':>9s} {'|omega|':>7s} "
          f"{'ref':>7s} {'min tube':>9s} {'us/step':>7s}")
    with tempfile.TemporaryDirectory() as tmp:
        refs = [(name, Reference.builtin(name)) for name in REFERENCES]
        refs.append(("walker csv", walker_csv(Path(tmp) / "walker.csv")))
        for name, ref in refs:
            for adaptive in (False, True):
                print(f"{name:12s} {'adaptive' if adaptive else 'fixed':8s} "
                      f"{run(ref, adaptive)}")


if __name__ == "__main__":
    main()
