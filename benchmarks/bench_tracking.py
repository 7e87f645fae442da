"""Tracking benchmarks: prints tables; not a test.

* us per ``tracker.step`` for one robot, per tracker, plain and with the midpoint hold (the
  best of several rounds: the machine's noise only ever adds);
* us per robot for the initial angles of a batch of 10^4 robots, and their share of a
  0.5 s batched run at 1 kHz;
* ns per robot-step for 10^4 unicycles run together (1 kHz sampled-data, RK4 in between);
* wall time of 20 s of one-robot tracking at 1 kHz;
* the price of precision: max |v|, |omega| (or steer rate) after the transient on
  ``sideways`` against the precision asked.

Usage: python benchmarks/bench_tracking.py [--quick]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import transverse as tv

TRACKERS = [("unicycle", "se2"), ("unicycle", "local"), ("unicycle", "global"), ("car", "local")]


def start(vehicle: str) -> list[float]:
    return [0.5, -0.5, 0.3] + ([0.1] if vehicle == "car" else [])


def per_step_us(vehicle: str, chart: str, repeats: int, hold: float | None = None,
                rounds: int = 7) -> float:
    tracker = tv.Tracker.for_vehicle(vehicle, 0.2, chart=chart)
    ref = tv.Reference.builtin("sideways")
    arrays = ref.at(np.arange(repeats) * 1e-3).as_array()
    q = np.array(start(vehicle))
    best = np.inf
    for r in range(rounds):
        tracker.reset()
        tracker.step(100.0 * r, q, arrays[0], hold=hold)
        tic = time.perf_counter()
        for i in range(1, repeats):
            tracker.step(100.0 * r + i * 1e-3, q, arrays[i], hold=hold)
        best = min(best, (time.perf_counter() - tic) / (repeats - 1) * 1e6)
    return best


def initial_angles(vehicle: str, n_robots: int) -> tuple[float, float]:
    """us per robot for the initial angles of a batch, and their share of its 0.5 s run."""
    tracker = tv.Tracker.for_vehicle(vehicle, 0.2)
    rng = np.random.default_rng(0)
    q0 = np.zeros((n_robots, tracker.vehicle.dim))
    q0[:, :2] = rng.uniform(-1, 1, (n_robots, 2))
    q0[:, 2] = rng.uniform(-3, 3, n_robots) if vehicle == "unicycle" else rng.uniform(
        -1.2, 1.2, n_robots)
    ref = tv.Reference.builtin("circle")
    pose = ref.at(0.0).pose
    tracker.start(0.0, q0, pose)
    tic = time.perf_counter()
    tracker.initial_alpha(q0, pose)
    angles = time.perf_counter() - tic
    tic = time.perf_counter()
    tv.simulate(tracker, ref, q0, 0.5, rate=1000.0)
    return angles / n_robots * 1e6, angles / (time.perf_counter() - tic)


def batch_ns(n_robots: int, seconds: float) -> float:
    tracker = tv.Tracker.for_vehicle("unicycle", 0.2)
    rng = np.random.default_rng(0)
    q0 = np.column_stack([rng.uniform(-1, 1, (n_robots, 2)), rng.uniform(-3, 3, n_robots)])
    res = tv.simulate(tracker, "circle", q0, seconds, rate=1000.0)
    return res.wall_time / (len(res.t) - 1) / n_robots * 1e9


def one_robot_wall(vehicle: str, chart: str) -> tuple[float, bool]:
    tracker = tv.Tracker.for_vehicle(vehicle, 0.2, chart=chart)
    res = tv.simulate(tracker, "circle", start(vehicle), 20.0, rate=1000.0)
    return res.wall_time, res.metrics()["holds"]


def effort(vehicle: str, chart: str, precisions) -> list[tuple]:
    """Sideways at 0.3 m/s; the car's loop runs at 5 kHz below precision 0.2 (1 kHz is not
    enough there, see the tests)."""
    rows = []
    for p in precisions:
        rate = 5000.0 if vehicle == "car" and p < 0.2 else 1000.0
        tracker = tv.Tracker.for_vehicle(vehicle, p, chart=chart)
        try:
            res = tv.simulate(tracker, "sideways", start(vehicle), 30.0, rate=rate)
        except tv.TransverseError as err:
            rows.append((p, rate, float("nan"), float("nan"), float("nan"), str(err)[:40]))
            continue
        m = res.metrics(transient=15.0)
        c1, c2 = res.vehicle.control_names
        rows.append((p, rate, m["max_position_error"], m[f"max_abs_{c1}_after_transient"],
                     m[f"max_abs_{c2}_after_transient"], m["holds"]))
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats and robots")
    args = parser.parse_args()
    repeats = 2_000 if args.quick else 5_000
    print("us per tracker.step, one robot (best of 7 rounds)")
    print("  tracker            plain   hold 10 ms")
    for vehicle, chart in TRACKERS:
        print(f"  {vehicle:9s} {chart:7s} {per_step_us(vehicle, chart, repeats):6.2f} "
              f"{per_step_us(vehicle, chart, repeats, hold=0.01):9.2f}")
    robots = 1_000 if args.quick else 10_000
    print(f"initial angles of {robots} robots (us per robot; share of a 0.5 s run at 1 kHz)")
    for vehicle in ("unicycle", "car"):
        us, share = initial_angles(vehicle, robots)
        print(f"  {vehicle:9s} {us:8.2f} us  {share:6.1%}")
    n = 1_000 if args.quick else 10_000
    print(f"ns per robot-step, {n} unicycles (se2), 1 kHz sampled, RK4: "
          f"{batch_ns(n, 0.2 if args.quick else 1.0):.1f}")
    print("wall time of 20 s of one-robot tracking at 1 kHz (circle)")
    for vehicle, chart in TRACKERS:
        wall, holds = one_robot_wall(vehicle, chart)
        print(f"  {vehicle:9s} {chart:7s} {wall:6.3f} s  holds={holds}")
    precisions = (0.1, 0.3) if args.quick else (0.05, 0.1, 0.2, 0.3, 0.5)
    print("price of precision on sideways (0.3 m/s), after a 15 s transient")
    print("  tracker           precision  rate Hz  max err  max|u1|  max|u2|  holds")
    for vehicle, chart in TRACKERS:
        for p, rate, err, u1, u2, holds in effort(vehicle, chart, precisions):
            print(f"  {vehicle:9s} {chart:7s} {p:9.2f} {rate:8.0f} {err:8.3f} {u1:8.2f} "
                  f"{u2:8.2f}  {holds}")


if __name__ == "__main__":
    main()
