"""Train benchmarks (issue 4): prints tables; not a test.

* time to derive the flat-output chart symbolically and lambdify it, per train;
* us per ``tracker.step`` for one train, and its ratio to the plain unicycle's local chart
  (N = 0);
* wall time of 20 s of tracking ``circle`` at precision 0.3, from the last axle 0.14 m off
  the reference, in the fastest loop that holds (see ``LOOPS``), with the peak controls;
* with ``--effort``: control effort against precision for a unicycle with N = 1, 2 trailers
  on ``still`` and ``sideways``, in the fastest loop that holds, 10 s runs: the peak over
  the whole run (the transient) and the effort after t = 5 s; and the same at gain 0.2.

Usage: python benchmarks/bench_trailers.py [--max-trailers N] [--car-trailers-3] [--effort]
(--car-trailers-3 derives the car with 3 trailers too, which takes several minutes.)
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import transverse as tv
from transverse.report import default_initial

# Sampled at 1 kHz (zero-order hold, then midpoint hold), at 5 kHz, else continuous.
LOOPS = (("1 kHz", {"rate": 1000.0}), ("1 kHz mid", {"rate": 1000.0, "midpoint": True}),
         ("5 kHz", {"rate": 5000.0}), ("continuous", {}))


def step_us(tracker, repeats: int = 5000) -> float:
    ref = tv.Reference.builtin("circle")
    arrays = ref.at(np.arange(repeats) * 1e-3).as_array()
    q = default_initial(tracker.vehicle, arrays[0, :3], offset=(0.0, 0.0, 0.0))
    tracker.step(0.0, q, arrays[0])
    tic = time.perf_counter()
    for i in range(1, repeats):
        tracker.step(i * 1e-3, q, arrays[i])
    return (time.perf_counter() - tic) / (repeats - 1) * 1e6


def fastest_holding_loop(tracker, ref, q0, duration):
    """(loop name, result) of the first loop of ``LOOPS`` that holds, or (None, error)."""
    failure = None
    for name, options in LOOPS:
        try:
            return name, tv.simulate(tracker, ref, q0, duration, **options)
        except tv.TransverseError as err:
            failure = err
    return None, failure


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--max-trailers", type=int, default=3,
                        help="largest N (default 3); the car stops at 2 unless "
                             "--car-trailers-3")
    parser.add_argument("--car-trailers-3", action="store_true",
                        help="also derive and run the car with 3 trailers")
    parser.add_argument("--effort", action="store_true",
                        help="also the effort-against-precision table (several minutes)")
    args = parser.parse_args()
    base = step_us(tv.Tracker.for_vehicle("unicycle", 0.3, chart="local"))
    print(f"{'vehicle':<22} {'n':>2} {'derive s':>9} {'us/step':>8} {'ratio':>6} "
          f"{'loop':>10} {'20 s wall':>9} {'holds':>5} {'max|u1|':>8} {'max|u2|':>8}")
    print(f"{'unicycle (local chart)':<22} {3:>2} {'-':>9} {base:8.1f} {1.0:6.2f}")
    for kind in ("unicycle-trailers", "car-trailers"):
        largest = args.max_trailers
        if kind == "car-trailers" and not args.car_trailers_3:
            largest = min(largest, 2)
        for n_trailers in range(1, largest + 1):
            params = {"hitches": [0.6] * n_trailers}
            if kind == "car-trailers":
                params["wheelbase"] = 0.5
            veh = tv.make_vehicle(kind, **params)
            tic = time.perf_counter()
            tracker = tv.Tracker.for_vehicle(veh, 0.3)
            derive = time.perf_counter() - tic
            us = step_us(tracker)
            q0 = default_initial(veh, np.zeros(3), offset=(0.1, -0.1, 0.1))
            loop, res = fastest_holding_loop(tracker, tv.Reference.builtin("circle"), q0, 20.0)
            if loop is None:
                run = f"{'-':>10} fails: {str(res)[:40]}"
            else:
                u = np.abs(res.controls).max(axis=0)
                run = (f"{loop:>10} {res.wall_time:9.2f} "
                       f"{'yes' if res.metrics(transient=10.0)['holds'] else 'no':>5} "
                       f"{u[0]:8.1f} {u[1]:8.1f}")
            print(f"{kind + f' N={n_trailers}':<22} {tracker.chart.n:>2} {derive:9.2f} "
                  f"{us:8.1f} {us / base:6.2f} {run}", flush=True)
    if args.effort:
        effort_table()


def effort_table() -> None:
    print()
    print(f"{'train':<6} {'reference':<9} {'prec':>5} {'gain':>5} {'loop':>10} {'max err':>8} "
          f"{'peak|v|':>8} {'peak|w|':>8} {'late|v|':>8} {'late|w|':>8} {'int u^2':>9} "
          f"{'wall s':>7}", flush=True)
    for n_trailers in (1, 2):
        veh = tv.make_vehicle("unicycle-trailers", hitches=[0.6] * n_trailers)
        for name in ("still", "sideways"):
            for gain in (1.0, 0.2):
                for precision in (1.0, 0.5, 0.3):
                    tracker = tv.Tracker.for_vehicle(veh, precision, gain=gain)
                    ref = tv.Reference.builtin(name)
                    p0 = ref.at(0.0).pose
                    # the last axle starts 0.1 m off the reference point
                    q0 = np.array([p0[0] + 0.6 * n_trailers + 0.1, p0[1],
                                   *[p0[2]] * (1 + n_trailers)])
                    loop, res = fastest_holding_loop(tracker, ref, q0, 10.0)
                    head = f"N={n_trailers:<4} {name:<9} {precision:5.2f} {gain:5.2f}"
                    if loop is None:
                        print(f"{head} {'-':>10} fails: {str(res)[:50]}", flush=True)
                        continue
                    after = res.t >= 5.0
                    u = res.controls[after]
                    peak = np.abs(res.controls).max(axis=0)
                    energy = float(np.sum(u**2, axis=1).mean() * (res.t[after][-1] - 5.0))
                    print(f"{head} {loop:>10} {res.errors.position[after].max():8.3f} "
                          f"{peak[0]:8.2f} {peak[1]:8.1f} {np.abs(u[:, 0]).max():8.2f} "
                          f"{np.abs(u[:, 1]).max():8.1f} {energy:9.3g} {res.wall_time:7.1f}",
                          flush=True)


if __name__ == "__main__":
    main()
