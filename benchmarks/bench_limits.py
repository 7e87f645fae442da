"""Limits by design: for each built-in reference, the precision each vehicle can hold within
its default limits (feasibility, stated before running) beside the four-arc wiggle's
estimate, and runs of the kinematic unicycle from 1.5 m away, 120 and 180 degrees off, at
50 and 100 Hz: whether the stated bound held after 15 s, the sign flips of v per second
and the peak demand against the limits.

Usage: python benchmarks/bench_limits.py
"""

from __future__ import annotations

import math
import time

import numpy as np

from transverse import Reference, Tracker, simulate
from transverse.errors import TransverseError
from transverse.references import BUILTIN_REFERENCES
from transverse.trackers import reference_arrays


def anchor_car(speed_sideways: float, lim, wheelbase: float) -> float:
    """The four-arc wiggle's precision for a sideways speed s (docs/mathematics.md 10)."""
    if speed_sideways <= 0:
        return 0.0
    R = wheelbase / math.tan(lim.max_steer)
    return max(4 * R * speed_sideways / lim.max_speed,
               math.sqrt(16 * R * lim.max_steer * speed_sideways / lim.max_steer_rate))


def main() -> None:
    print("feasibility (m): the smallest precision held within the default limits, after 3 s")
    print(f"{'reference':<12} {'unicycle 50':>12} {'unicycle 100':>13} {'car 50':>8} "
          f"{'car 100':>8} {'car anchor':>10} {'time/s':>7}")
    for name in BUILTIN_REFERENCES:
        ref = Reference.builtin(name)
        duration = None if ref.duration else 20.0
        row, tic = [], time.perf_counter()
        for kind in ("unicycle", "car"):
            for rate in (50.0, 100.0):
                tr = Tracker.for_vehicle(kind, 1.0, rate=rate)
                try:
                    row.append(tr.feasibility(ref, duration=duration).required)
                except TransverseError:
                    row.append(math.nan)
        car = Tracker.for_vehicle("car", 1.0).vehicle
        times = np.linspace(ref.t0, ref.t0 + (duration or ref.duration), 400)
        _, twist = reference_arrays(ref.at(times))
        lateral = np.max(np.abs(twist[:, 1]))  # the body frame's sideways speed
        print(f"{name:<12} {row[0]:>12.3g} {row[1]:>13.3g} {row[2]:>8.3g} {row[3]:>8.3g} "
              f"{anchor_car(float(lateral), car.limits, car.wheelbase):>10.3g} "
              f"{time.perf_counter() - tic:>7.1f}")
    print()
    print("unicycle (default limits) from 1.5 m behind, heading off; judged after 15 s of 30")
    print(f"{'reference':<12} {'rate':>5} {'off':>5} {'precision':>9} {'holds':>6} "
          f"{'max err':>8} {'flips/s':>8} {'|v|/lim':>8} {'accel/lim':>9}")
    for name, precision in (("still", 0.1), ("sideways", 0.3), ("spin", 0.1),
                            ("stop-and-go", 0.1), ("tour", 0.3), ("line", 0.1)):
        ref = Reference.builtin(name)
        for rate in (50.0, 100.0):
            for off in (120, 180):
                tr = Tracker.for_vehicle("unicycle", precision, rate=rate)
                p = ref.at(ref.t0).pose
                q0 = [p[0] - 1.5 * math.cos(p[2]), p[1] - 1.5 * math.sin(p[2]),
                      p[2] + math.radians(off)]
                res = simulate(tr, ref, q0, duration=30, rate=rate, midpoint=True)
                m = res.metrics(transient=15)
                w = res.commanded
                lim = tr.vehicle.limits
                v = w[res.t > 15, 0]
                flips = np.count_nonzero(np.diff(np.sign(v)) != 0) / 15
                wheel = np.abs(w[:, 0]) + np.abs(w[:, 1]) * lim.wheel_track / 2
                accel = np.diff(np.vstack([np.zeros(2), w]), axis=0) * rate
                wheel_accel = np.abs(accel[:, 0]) + np.abs(accel[:, 1]) * lim.wheel_track / 2
                print(f"{name:<12} {rate:>5.0f} {off:>5d} {precision:>9.2f} "
                      f"{m['holds']!s:>6} {m['max_position_error']:>8.3f} {flips:>8.2f} "
                      f"{wheel.max() / lim.max_wheel_speed:>8.2f} "
                      f"{wheel_accel.max() / lim.max_wheel_accel:>9.2f}")


if __name__ == "__main__":
    main()
