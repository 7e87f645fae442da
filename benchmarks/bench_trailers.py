"""Train benchmarks (issue 4, partial): prints a table; not a test.

* time to derive the flat-output chart symbolically and lambdify it, per train;
* us per ``tracker.step`` for one train, and its ratio to the plain unicycle's local chart
  (N = 0);
* wall time of 20 s of tracking (circle, 1 kHz) where the sampled loop holds;
* with ``--effort``: control effort against precision for a unicycle with N = 1, 2 trailers
  on ``still`` and ``sideways``, in the fastest loop that holds (sampled at 1 kHz, else
  5 kHz, else continuous), 10 s runs, effort after t = 5 s.

Usage: python benchmarks/bench_trailers.py [--max-trailers N] [--effort]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import transverse as tv
from transverse.report import default_initial


def step_us(tracker, repeats: int = 5000) -> float:
    ref = tv.Reference.builtin("circle")
    arrays = ref.at(np.arange(repeats) * 1e-3).as_array()
    q = default_initial(tracker.vehicle, arrays[0, :3], offset=(0.0, 0.0, 0.0))
    tracker.step(0.0, q, arrays[0])
    tic = time.perf_counter()
    for i in range(1, repeats):
        tracker.step(i * 1e-3, q, arrays[i])
    return (time.perf_counter() - tic) / (repeats - 1) * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--max-trailers", type=int, default=2,
                        help="largest N (N = 3 takes minutes to derive; default 2)")
    parser.add_argument("--effort", action="store_true",
                        help="also the effort-against-precision table (several minutes)")
    args = parser.parse_args()
    base = step_us(tv.Tracker.for_vehicle("unicycle", 0.3, chart="local"))
    print(f"{'vehicle':<22} {'n':>2} {'derive s':>9} {'us/step':>8} {'ratio':>6} "
          f"{'20 s at 1 kHz':>14}")
    print(f"{'unicycle (local chart)':<22} {3:>2} {'-':>9} {base:8.1f} {1.0:6.2f}")
    for kind in ("unicycle-trailers", "car-trailers"):
        for n_trailers in range(1, args.max_trailers + 1):
            params = {"hitches": [0.6] * n_trailers}
            if kind == "car-trailers":
                params["wheelbase"] = 0.5
            veh = tv.make_vehicle(kind, **params)
            tic = time.perf_counter()
            tracker = tv.Tracker.for_vehicle(veh, 0.3)
            derive = time.perf_counter() - tic
            us = step_us(tracker)
            q0 = default_initial(veh, np.zeros(3), offset=(0.1, -0.1, 0.1))
            try:
                res = tv.simulate(tracker, "circle", q0, 20.0, rate=1000.0)
                run = f"{res.wall_time:.2f} s holds={res.metrics(transient=10.0)['holds']}"
            except tv.TransverseError as err:
                run = f"fails: {str(err)[:40]}"
            print(f"{kind + f' N={n_trailers}':<22} {tracker.chart.n:>2} {derive:9.2f} "
                  f"{us:8.1f} {us / base:6.2f}  {run}")
    if args.effort:
        effort_table()


def effort_table() -> None:
    print()
    print(f"{'train':<12} {'reference':<9} {'precision':>9} {'loop':>10} {'max err':>8} "
          f"{'max|v|':>9} {'max|omega|':>11} {'int u^2':>10} {'wall s':>7}")
    for n_trailers in (1, 2):
        veh = tv.make_vehicle("unicycle-trailers", hitches=[0.6] * n_trailers)
        for name in ("still", "sideways"):
            for precision in (1.0, 0.5, 0.3):
                tracker = tv.Tracker.for_vehicle(veh, precision)
                ref = tv.Reference.builtin(name)
                p0 = ref.at(0.0).pose
                # the last axle starts 0.1 m off the reference point
                q0 = np.array([p0[0] + 0.6 * n_trailers + 0.1, p0[1], *[p0[2]] * (1 + n_trailers)])
                # the fastest loop that holds: sampled at 1 kHz, 5 kHz, else continuous
                for rate in (1000.0, 5000.0, None):
                    loop = f"{rate / 1000:g} kHz" if rate else "continuous"
                    try:
                        res = tv.simulate(tracker, ref, q0, 10.0, rate=rate)
                        break
                    except tv.TransverseError as err:
                        failure = err
                else:
                    print(f"N={n_trailers:<10} {name:<9} {precision:9.2f} {loop:>10} "
                          f"fails: {str(failure)[:50]}")
                    continue
                after = res.t >= 5.0
                u = res.controls[after]
                energy = float(np.sum(u**2, axis=1).mean() * (res.t[after][-1] - 5.0))
                print(f"N={n_trailers:<10} {name:<9} {precision:9.2f} {loop:>10} "
                      f"{res.errors.position[after].max():8.3f} {np.abs(u[:, 0]).max():9.2f} "
                      f"{np.abs(u[:, 1]).max():11.1f} {energy:10.3g} {res.wall_time:7.1f}",
                      flush=True)


if __name__ == "__main__":
    main()
