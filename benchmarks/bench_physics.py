"""Physics benchmark (issue 7): prints tables; not a test.

1. Real-time factor of :func:`transverse.physics.run`'s loop (simulated seconds per wall
   second, one core) at 1 kHz physics, for both vehicles at 100 Hz and 1 kHz control (the
   midpoint rule, and at 1 kHz also the plain step), where the time goes (tracker, MuJoCo
   alone), and the one-off setup (the kinematic demand check and the choice of the initial
   angles); MuJoCo's cost per step for each integrator on the shipped models.
2. The robustness table: for each vehicle and for still, circle, sideways, stop-and-go,
   the steady error (largest position error after a 15 s transient of a 30 s run) at
   nominal settings and with one factor changed at a time (noise sigma 1 / 5 cm, a
   measurement or control delay of 10 / 50 ms, friction x0.5 / x0.25), as a multiple of
   the precision (the kinematic guarantee), next to the kinematic simulation's own figure.
   Both vehicles are controlled at 100 Hz, precision 0.2 m and 0.3 m. The car at 1 kHz
   control, nominal physics, closes the output.

Usage: python benchmarks/bench_physics.py [--quick]
"""

from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np

import transverse as tv
from transverse import physics
from transverse.physics.robustness import CONDITIONS, format_table, robustness_table

PRECISION = {"unicycle": 0.2, "car": 0.3}


def real_time_factor(kind: str, rate: float, reference: str, duration: float,
                     midpoint: bool = True) -> dict:
    tracker = tv.Tracker.for_vehicle(physics.vehicle_for(kind), PRECISION[kind])  # its limits
    tic = time.perf_counter()
    res = physics.run(tracker, reference, duration=duration, rate=rate, midpoint=midpoint)
    total = time.perf_counter() - tic
    steps = len(res.t)
    m = res.metrics(transient=duration / 2)
    return {"rtf": res.real_time_factor, "tracker_share": res.control_time * steps /
            res.wall_time, "step_us": res.control_time * 1e6, "setup": total - res.wall_time,
            "holds": m["holds"], "ratio": m["max_position_error"] / PRECISION[kind]}


def mujoco_us_per_step(name: str, integrator: str, steps: int = 20_000) -> float:
    """mj_step alone, robot driving a gentle arc (contacts active)."""
    path = physics.model_path(name, "unicycle")
    xml = path.read_text().replace('integrator="implicitfast"', f'integrator="{integrator}"')
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data, nstep=200)
    data.ctrl[:] = [10.0, 12.0] if name == "diffdrive" else [10.0, 0.5]
    mujoco.mj_step(model, data, nstep=500)
    tic = time.perf_counter()
    mujoco.mj_step(model, data, nstep=steps)
    return (time.perf_counter() - tic) / steps * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true",
                        help="shorter runs, fewer conditions")
    args = parser.parse_args()
    duration = 10.0 if args.quick else 30.0

    print("MuJoCo alone: us per mj_step (1 ms), by integrator")
    for name in ("diffdrive", "car"):
        cells = [f"{i} {mujoco_us_per_step(name, i):5.1f}"
                 for i in ("implicitfast", "Euler", "RK4")]
        print(f"  {name:9s} " + "   ".join(cells))

    print(f"\nreal-time factor of physics.run's loop, 1 kHz physics, {duration:g} s runs "
          f"(one core); 'step' = the tracker's step, 'setup' = the demand check and the "
          f"initial angles, before the loop; 'x prec' = steady error / precision")
    print("  vehicle   control Hz  step rule  reference      RTF  tracker  step us  "
          "setup s  x prec  holds")
    for kind, rate, midpoint in (("unicycle", 100.0, True), ("car", 100.0, True),
                                 ("unicycle", 1000.0, True), ("car", 1000.0, True),
                                 ("unicycle", 1000.0, False), ("car", 1000.0, False)):
        rule = "midpoint" if midpoint else "plain"
        for ref in ("circle", "stop-and-go", "sideways"):
            try:
                r = real_time_factor(kind, rate, ref, duration, midpoint)
            except tv.TransverseError as exc:
                print(f"  {kind:9s} {rate:10.0f}  {rule:9s}  {ref:12s} fails: "
                      f"{str(exc)[:70]}")
                continue
            print(f"  {kind:9s} {rate:10.0f}  {rule:9s}  {ref:12s} {r['rtf']:5.1f}x "
                  f"{r['tracker_share']:7.0%} {r['step_us']:8.0f} {r['setup']:8.2f} "
                  f"{r['ratio']:7.2f}  {r['holds']}")

    conditions = CONDITIONS if not args.quick else CONDITIONS[::3]
    print(f"\nrobustness: steady error = max position error after {duration / 2:g} s of a "
          f"{duration:g} s run; 'x prec' = that / precision, 'kin x' = the kinematic loop's, "
          f"'sat' = fraction of control samples with an actuator at its limit, 'slip' = "
          f"largest wheel or axle slip speed (m/s), both after the transient")
    tic = time.perf_counter()
    rows = robustness_table(vehicles=[("unicycle", 0.2, 100.0), ("car", 0.3, 100.0)],
                            conditions=conditions, duration=duration,
                            transient=duration / 2)
    print(format_table(rows))
    print(f"({time.perf_counter() - tic:.0f} s)")

    print("\nthe car at 1 kHz control, nominal physics")
    rows = robustness_table(vehicles=[("car", 0.3, 1000.0)], conditions=CONDITIONS[:1],
                            duration=duration, transient=duration / 2)
    print(format_table(rows))
    ok = [r for r in rows if not r["failure"]]
    print(f"  {len(ok)} of {len(rows)} references run; "
          f"worst steady error {np.nanmax([r['ratio'] for r in ok]):.2f} x precision")


if __name__ == "__main__":
    main()
