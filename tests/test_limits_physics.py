"""Issue 15's acceptance on the shipped MuJoCo differential-drive robot (its limits read
from its MJCF): from 1.5 m away with the heading 120 or 180 degrees off, at 50 and 100 Hz,
it converges and holds the bound that feasibility states, without chattering."""

import math

import numpy as np
import pytest

from transverse import Reference, physics
from transverse.trackers import tracker_for_reference

#: the run and the part of it that is judged: fixed in advance, not read off the result
DURATION, TRANSIENT = 30.0, 15.0

#: reversals of the commanded v per second after the transient (sign changes between
#: commands above 2 % of the top speed, so that a command resting at 0 while the reference
#: stands still does not count): the tube's oscillation reverses v about twice per period
#: of its angle, at most about 1 /s on these references; a chattering law reverses every
#: few samples (the issue's report: 25-50 /s)
MAX_FLIPS = 2.0


# a walker CSV (benchmarks/bench_limits.py) is not among them yet: the robot settles
# within 0.11 m by t = 10 s, then loses it where the walker goes from backing up to
# walking on (t = 14 s: 1.38 m at 50 Hz against the stated 0.26 m); see issue 15's note
@pytest.mark.parametrize("rate", [50.0, 100.0])
@pytest.mark.parametrize("off", [120, 180])
@pytest.mark.parametrize("name", ["still", "sideways", "spin", "stop-and-go", "tour"])
def test_the_mujoco_robot_converges_and_holds_the_stated_bound(name, off, rate):
    ref = Reference.builtin(name)
    duration = min(DURATION, ref.duration) if ref.duration else DURATION
    vehicle = physics.vehicle_for("unicycle")
    tracker, feasibility = tracker_for_reference(vehicle, ref, "auto", rate=rate,
                                                 duration=duration)
    assert math.isfinite(feasibility.required)
    p = ref.at(ref.t0).pose
    q0 = [p[0] - 1.5 * math.cos(p[2]), p[1] - 1.5 * math.sin(p[2]), p[2] + math.radians(off)]
    res = physics.run(tracker, ref, duration=duration, rate=rate, q0=q0)
    m = res.metrics(transient=TRANSIENT)
    assert m["holds"], m["max_position_error"]
    after = res.t > res.t[0] + TRANSIENT
    v = res.commanded[after, 0]
    lim = vehicle.limits
    sign = np.sign(v[np.abs(v) > 0.02 * lim.max_speed])
    flips = np.count_nonzero(np.diff(sign) != 0) / (res.t[-1] - res.t[0] - TRANSIENT)
    assert flips <= MAX_FLIPS
    wheel = np.abs(res.commanded[:, 0]) + np.abs(res.commanded[:, 1]) * lim.wheel_track / 2
    assert np.all(wheel <= lim.max_wheel_speed * (1 + 1e-9))
