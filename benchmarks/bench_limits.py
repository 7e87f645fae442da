"""Limits by design (issue 15): what each vehicle can hold within its default limits,
stated before running, beside the physical estimates; then runs of the shipped MuJoCo
differential drive and of the kinematic car within their limits.

Prints three tables:
1. per built-in reference: the feasibility (the smallest precision held after 3 s) of the
   unicycle and the car at 50 and 100 Hz, beside the four-arc wiggle's estimate for the car
   and the shift-and-turn estimate for the differential drive (docs/mathematics.md 10, 19);
2. the MuJoCo robot from 1.5 m away, 120 and 180 degrees off: held after 15 s of 30, the
   largest error after it, reversals of v per second, and the peak wheel speed and wheel
   acceleration commanded as fractions of the limits;
3. the kinematic car from the command line's default start, every built-in reference.

Usage: python benchmarks/bench_limits.py
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from transverse import Reference, physics, simulate
from transverse.errors import TransverseError
from transverse.references import BUILTIN_REFERENCES
from transverse.report import default_initial
from transverse.trackers import reference_arrays, tracker_for_reference

#: a person walking, stopping, sidestepping, turning on the spot and backing up: segments of
#: (duration s, forward m/s, sideways m/s, turn rate rad/s)
WALKER = [(4.0, 1.0, 0.0, 0.0), (2.0, 0.0, 0.0, 0.0), (3.0, 0.0, 0.3, 0.0),
          (2.0, 0.0, 0.0, math.pi / 4), (3.0, -0.4, 0.0, 0.0), (4.0, 0.8, 0.0, 0.2),
          (12.0, 0.0, 0.0, 0.0)]


def walker_csv(path) -> Reference:
    """The walker (accelerations up to about 1.5 m/s^2) recorded at 30 Hz with 5 mm of
    position noise, read back from CSV: the path a user's recorded walk takes."""
    walk = Reference.from_body_twist(WALKER, blend=1.5, name="walker")
    t = np.linspace(0.0, walk.duration, round(walk.duration * 30) + 1)
    noise = np.random.default_rng(7).normal(0, 0.005, (len(t), 3)) * np.array([1, 1, 0])
    np.savetxt(path, np.column_stack([t, walk.at(t).pose + noise]), delimiter=",",
               header="t,x,y,theta", comments="")
    return Reference.from_csv(path)


def car_anchor(s: float, lim, wheelbase: float) -> float:
    """The four-arc wiggle's precision for a sideways speed s."""
    if s <= 0:
        return 0.0
    R = wheelbase / math.tan(lim.max_steer)
    return max(4 * R * s / lim.max_speed,
               math.sqrt(16 * R * lim.max_steer * s / lim.max_steer_rate))


def drive_anchor(s: float, lim) -> float:
    """A differential drive's: each shift of 2p sideways costs a turn on the spot and back
    (pi track / 2 of wheel travel) and 2p of driving at the wheel speed, so
    2p / ((pi b / 2 + 2p) / v_w) >= s, i.e. p >= pi b s / (4 (v_w - s))."""
    if s <= 0:
        return 0.0
    return math.pi * lim.wheel_track * s / (4 * (lim.max_wheel_speed - s))


def required(kind, ref, rate, duration):
    try:
        _, feas = tracker_for_reference(kind, ref, "auto", rate=rate, duration=duration)
        return feas.required
    except TransverseError:
        return math.nan


def main() -> None:
    print("1. feasibility, m (inf: no tube carries it within the limits)")
    print(f"{'reference':<12} {'uni 50':>7} {'uni 100':>8} {'estimate':>9} {'car 50':>7} "
          f"{'car 100':>8} {'estimate':>9} {'s':>5}")
    robot = physics.vehicle_for("unicycle").limits
    for name in BUILTIN_REFERENCES:
        ref = Reference.builtin(name)
        duration = None if ref.duration else 20.0
        tic = time.perf_counter()
        figures = [required(k, ref, r, duration) for k in ("unicycle", "car")
                   for r in (50.0, 100.0)]
        times = np.linspace(ref.t0, ref.t0 + (duration or ref.duration), 400)
        _, twist = reference_arrays(ref.at(times))
        s = float(np.max(np.abs(twist[:, 1])))  # the body frame's sideways speed
        car = tracker_for_reference("car", Reference.builtin("still"), 1.0)[0].vehicle
        print(f"{name:<12} {figures[0]:>7.3g} {figures[1]:>8.3g} "
              f"{drive_anchor(s, robot):>9.3g} {figures[2]:>7.3g} {figures[3]:>8.3g} "
              f"{car_anchor(s, car.limits, car.wheelbase):>9.3g} "
              f"{time.perf_counter() - tic:>5.1f}")
    print()
    print("2. MuJoCo differential drive, 1.5 m behind, judged after 15 s of 30")
    print(f"{'reference':<12} {'rate':>5} {'off':>4} {'prec':>5} {'held':>5} {'max err':>8} "
          f"{'rev/s':>6} {'wheel':>6} {'accel':>6} {'wall':>5}")
    here = Path(".bench_limits_walker.csv")
    try:
        for name in ("still", "sideways", "spin", "stop-and-go", "tour", "walker"):
            ref = walker_csv(here) if name == "walker" else Reference.builtin(name)
            duration = min(30.0, ref.duration) if ref.duration else 30.0
            for rate in (50.0, 100.0):
                for off in (120, 180):
                    veh = physics.vehicle_for("unicycle")
                    tr, _ = tracker_for_reference(veh, ref, "auto", rate=rate,
                                                  duration=duration)
                    p = ref.at(ref.t0).pose
                    q0 = [p[0] - 1.5 * math.cos(p[2]), p[1] - 1.5 * math.sin(p[2]),
                          p[2] + math.radians(off)]
                    tic = time.perf_counter()
                    res = physics.run(tr, ref, duration=duration, rate=rate, q0=q0)
                    m = res.metrics(transient=15.0)
                    w, lim = res.commanded, veh.limits
                    v = w[res.t > res.t[0] + 15, 0]
                    sign = np.sign(v[np.abs(v) > 0.02 * lim.max_speed])
                    rev = np.count_nonzero(np.diff(sign) != 0) / (duration - 15)
                    wheel = np.abs(w[:, 0]) + np.abs(w[:, 1]) * lim.wheel_track / 2
                    dw = np.diff(np.vstack([np.zeros(2), w]), axis=0) * rate
                    accel = np.abs(dw[:, 0]) + np.abs(dw[:, 1]) * lim.wheel_track / 2
                    print(f"{name:<12} {rate:>5.0f} {off:>4d} {tr.precision:>5.2f} "
                          f"{m['holds']!s:>5} {m['max_position_error']:>8.3f} "
                          f"{rev:>6.2f} {wheel.max() / lim.max_wheel_speed:>6.2f} "
                          f"{accel.max() / lim.max_wheel_accel:>6.2f} "
                          f"{time.perf_counter() - tic:>5.1f}")
    finally:
        here.unlink(missing_ok=True)
    print()
    print("3. kinematic car (small car's limits), default start, precision auto")
    print(f"{'reference':<12} {'rate':>5} {'prec':>6} {'outcome':<44}")
    for name in BUILTIN_REFERENCES:
        ref = Reference.builtin(name)
        duration = None if ref.duration else 20.0
        for rate in (50.0, 100.0):
            tr, feas = tracker_for_reference("car", ref, "auto", rate=rate, duration=duration)
            q0 = default_initial(tr.vehicle, ref.at(ref.t0).pose)
            try:
                res = simulate(tr, ref, q0, duration, rate=rate, midpoint=True)
                m = res.metrics()
                outcome = (f"held, settled {m['settling_time']:.1f} s" if m["holds"] else
                           f"not held, max error {m['max_position_error']:.2f} m")
            except TransverseError as err:
                outcome = str(err)[:44]
            stated = "inf" if not math.isfinite(feas.required) else f"{tr.precision:.2f}"
            print(f"{name:<12} {rate:>5.0f} {stated:>6} {outcome:<44}")


if __name__ == "__main__":
    main()
