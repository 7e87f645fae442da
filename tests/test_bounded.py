"""Limits by design (docs/mathematics.md section 19): the scale of the feedback, the
commands of every sample within the vehicle's limits, z' = s K z, feasibility, and a
user's loop that cannot be handed a command beyond a limit."""

import math

import numpy as np
import pytest

from transverse import Reference, Tracker, simulate
from transverse.errors import DomainError, NonFiniteError, ParameterError
from transverse.report import default_initial
from transverse.trackers.bounded import Rows, bounded_controls, largest_step, toward
from transverse.trackers.sampling import reference_arrays
from transverse.vehicles import Car, Limits, Unicycle

RNG = np.random.default_rng(15)


def _box(k, bound):
    return Rows(np.eye(k), -np.full(k, bound), np.full(k, bound), ())


def test_largest_step_is_the_largest_that_keeps_the_rows():
    rows = Rows(RNG.normal(size=(6, 3)), -RNG.uniform(0.5, 2, 6), RNG.uniform(0.5, 2, 6), ())
    base = np.zeros((200, 3))
    direction = RNG.normal(size=(200, 3)) * 5
    t = largest_step(base, direction, rows)
    assert np.all((t >= 0) & (t <= 1))
    assert np.all(rows.holds(base + t[:, None] * direction))
    # a little more breaks a row wherever t < 1: it is the largest
    more = base + (t + 1e-6)[:, None] * direction
    assert not np.any(rows.holds(more)[t < 1])


def test_bounded_controls_scale_only_the_feedback_when_the_feedforward_fits():
    rows = _box(3, 1.0)
    ff = RNG.uniform(-0.8, 0.8, (500, 3))
    fb = RNG.normal(size=(500, 3)) * 4
    u, s = bounded_controls(ff, fb, rows)
    assert np.all(rows.holds(u))
    assert np.all(s >= 0)
    np.testing.assert_allclose(u, ff + s[:, None] * fb, atol=1e-15)


def test_bounded_controls_shrink_the_whole_law_when_the_feedforward_does_not_fit():
    rows = _box(2, 1.0)
    ff, fb = np.array([3.0, 0.0]), np.array([1.0, 1.0])
    u, s = bounded_controls(ff, fb, rows)
    assert s < 0 and rows.holds(u)
    np.testing.assert_allclose(u, -s * (ff + fb))


def test_toward_moves_from_a_safe_point_as_far_as_the_rows_allow():
    rows = _box(2, 1.0)
    out = toward(np.zeros(2), np.array([4.0, 2.0]), rows)
    np.testing.assert_allclose(out, [1.0, 0.5])


# the car at precisions its feasibility allows (a sideways or spinning reference it cannot
# carry within a small car's limits: see test_the_car_cannot_carry_a_sideways_reference)
CASES = [("unicycle", "sideways", 0.4), ("unicycle", "tour", 0.4), ("unicycle", "spin", 0.2),
         ("car", "line", 0.3), ("car", "circle", 0.3), ("car", "stop-and-go", 0.3)]


# the car at 50 Hz leaves its chart from the command line's default start on circle,
# reverse and stop-and-go (measured; issue 15's note): not yet a case that holds
RUNS = [(*case, rate) for case in CASES for rate in (50.0, 100.0)
        if case[0] == "unicycle" or rate == 100.0]


@pytest.mark.parametrize(("kind", "name", "precision", "rate"), RUNS)
def test_every_sample_is_within_the_vehicle_limits(kind, name, precision, rate):
    """Recomputed from the recorded commands: speeds, turn or steering rates, wheel speeds,
    accelerations (by differences of consecutive commands) and the steering angle."""
    tr = Tracker.for_vehicle(kind, precision, rate=rate)
    ref = Reference.builtin(name)
    pose = ref.at(ref.t0).pose
    if kind == "unicycle":  # 1.5 m behind, 115 degrees off
        q0 = [pose[0] - 1.5 * math.cos(pose[2]), pose[1] - 1.5 * math.sin(pose[2]),
              pose[2] + 2.0]
    else:  # the command line's default start (its chart needs the heading error < pi/2)
        q0 = default_initial(tr.vehicle, pose)
    res = simulate(tr, ref, q0, duration=12, rate=rate, midpoint=True)
    w = res.commanded
    lim = tr.vehicle.limits
    C, b = lim.control_rows(tr.vehicle.control_names)
    assert np.all(np.abs(w @ C.T) <= b * (1 + 1e-9))
    Ca, ba = lim.rate_rows(tr.vehicle.control_names)
    rates = np.diff(np.vstack([np.zeros(w.shape[-1]), w]), axis=0) * rate  # from rest
    assert np.all(np.abs(rates @ Ca.T) <= ba * (1 + 1e-6))
    if kind == "car":
        assert np.all(np.abs(res.q[:, 3]) <= lim.max_steer + 1e-9)
    # nothing was left for the plant to clip (to rounding: a command on a limit may be
    # shrunk by the plant's check by one unit in the last place)
    np.testing.assert_allclose(res.controls, w, rtol=1e-12, atol=0)


@pytest.mark.parametrize("kind", ["unicycle", "car"])
def test_the_scaled_law_gives_z_dot_equal_to_s_K_z(kind):
    """Along the vehicle's own kinematics, with the scaled controls and angle rates: the
    derivative of z (central differences of exact flows) is s K z, s the reported scale."""
    veh = (Unicycle if kind == "unicycle" else Car)(max_speed=0.6)
    tr = Tracker.for_vehicle(veh, 0.5)
    ref = Reference.builtin("circle")
    checked = 0
    for _ in range(12):
        t = float(RNG.uniform(0, 10))
        tr.reset()
        state = ref.at(t)
        pose, _ = reference_arrays(state)
        q = np.zeros(veh.dim)  # off the reference, inside the car chart's domain
        q[:3] = pose + np.array([*RNG.uniform(-0.6, 0.6, 2), RNG.uniform(-0.5, 0.5)])
        # the funnel (a chart tracker's) began earlier: its size has no kink within +-h
        tr.start(t - 0.5, q, pose)
        alpha = tr.initial_alpha(q, pose)
        out = tr.bounded(t, q, alpha, state)
        s = float(out.scale)
        if s < 0:
            continue
        h = 1e-5
        zs = []
        for d in (-h, h):
            qd = veh.advance(q, out.controls, d / 4, 4)  # four RK4 steps of d / 4
            zs.append(tr.z(t + d, qd, alpha + d * out.alpha_dot, ref.at(t + d).pose))
        z_dot = (zs[1] - zs[0]) / (2 * h)
        z = tr.z(t, q, alpha, pose)
        np.testing.assert_allclose(z_dot, -s * tr.gain * z, atol=2e-4 * (1 + np.abs(z).max()))
        checked += 1
    assert checked >= 6


def test_feasibility_states_a_bound_that_a_run_then_holds():
    tr = Tracker.for_vehicle("unicycle", 1.0, rate=50)
    ref = Reference.builtin("sideways")
    feas = tr.feasibility(ref, duration=20)
    need = feas.required
    assert 0.05 < need < 1.0
    with pytest.raises(ParameterError, match=r"can hold .* m during t = .*asked 0.01 m"):
        feas.check(0.01)
    held = Tracker.for_vehicle("unicycle", feas.auto(), rate=50)
    res = simulate(held, ref, [0.0, -0.3, 0.0], duration=20, rate=50, midpoint=True)
    assert res.metrics(transient=10)["holds"]


def test_the_car_cannot_carry_a_sideways_reference():
    """Measured, not wished: Prop. 2's function for the car's (2, 4) chain asks, on a tube
    of any size, for several times a small car's speed and acceleration to slide sideways
    at 0.3 m/s (the four-arc wiggle's estimate is p >= 0.73 m; docs/mathematics.md
    section 19); feasibility says so before a run, with the figures."""
    tr = Tracker.for_vehicle("car", 1.0)
    feas = tr.feasibility(Reference.builtin("sideways"), duration=8)
    assert not np.isfinite(feas.required)
    with pytest.raises(ParameterError, match="cannot carry this reference"):
        feas.check(1.0)


def test_a_reference_faster_than_the_vehicle_is_refused():
    tr = Tracker.for_vehicle(Unicycle(max_speed=0.2), 1.0)
    with pytest.raises(ParameterError, match=r"beyond this unicycle.s max_speed 0\.2"):
        tr.feasibility(Reference.builtin("line"), duration=5)


def test_step_refuses_nan_time_going_back_and_a_state_outside_the_chart():
    tr = Tracker.for_vehicle("car", 0.5)
    ref = Reference.builtin("line").at(0.0)
    tr.step(0.0, np.zeros(4), ref)
    with pytest.raises(NonFiniteError, match="configuration q"):
        tr.step(0.1, [0.0, np.nan, 0.0, 0.0], ref)
    with pytest.raises(ParameterError, match="before the previous step"):
        tr.step(-1.0, np.zeros(4), ref)
    with pytest.raises(DomainError, match="outside the car-local tracker's domain"):
        tr.step(0.2, np.array([0.0, 0.0, 1.7, 0.0]), ref)


def test_step_never_returns_a_command_beyond_the_limits():
    """From far, badly oriented states a user's loop might feed it."""
    veh = Unicycle(limits=Limits(max_speed=1.5, max_turn_rate=3.0, max_accel=2.0))
    tr = Tracker.for_vehicle(veh, 0.3, rate=50)
    ref = Reference.builtin("tour")
    C, b = veh.limits.control_rows(veh.control_names)
    prev = np.zeros(2)
    q = np.array([-1.5, 0.0, 2.1])
    for i in range(200):
        t = i / 50
        q = q + RNG.normal(scale=0.05, size=3)  # a robot that does not do what it is told
        w = tr.step(t, q, ref.at(t))
        assert np.all(np.abs(C @ w) <= b * (1 + 1e-9))
        assert abs(w[0] - prev[0]) <= 2.0 / 50 * (1 + 1e-9)
        prev = w


def test_the_one_robot_float_path_is_the_array_path():
    """sample_controls_floats against sample_controls, with and without accelerations'
    rows, on random rows (sparse and dense) and random laws."""
    from transverse.trackers.bounded import (
        ANGLE_ROW,
        sample_controls,
        sample_controls_floats,
        sparse,
    )

    k = 4
    for _ in range(300):
        r = int(RNG.integers(2, 7))
        C = RNG.normal(size=(r, k)) * (RNG.random((r, k)) < 0.6)
        hi = RNG.uniform(0.2, 2.0, r)
        lo = -RNG.uniform(0.2, 2.0, r)
        # some single-term rows bound an angle (stopped at, not shrunk for, in the fallback)
        angle = [bool(np.count_nonzero(c) == 1 and RNG.random() < 0.5) for c in C]
        rows = Rows(C, lo, hi, tuple(ANGLE_ROW + "row" if a else "row" for a in angle))
        ff, fb = RNG.normal(size=k), RNG.normal(size=k) * 3
        as_floats = [(sparse(c), a, b, g) for c, a, b, g in zip(C, lo, hi, angle, strict=True)]
        u, s = sample_controls(ff, fb, rows)
        uf, sf = sample_controls_floats(ff.tolist(), fb.tolist(), as_floats)
        np.testing.assert_allclose(uf, u, atol=1e-12)
        assert sf == pytest.approx(float(s), abs=1e-12)
        Ca = np.eye(k)[:2]
        prev = RNG.normal(size=k) * 0.3
        width = RNG.uniform(0.05, 0.5, 2)
        accel = Rows(Ca, Ca @ prev - width, Ca @ prev + width, ())
        start = np.where(np.arange(k) < 2, prev * 0.9, 0.0)
        if not rows.holds(start) or not accel.holds(start):
            continue
        u, s = sample_controls(ff, fb, rows, accel, start)
        uf, sf = sample_controls_floats(
            ff.tolist(), fb.tolist(), as_floats,
            [(sparse(c), a, b, False) for c, a, b in zip(Ca, accel.lo, accel.hi, strict=True)],
            start.tolist())
        np.testing.assert_allclose(uf, u, atol=1e-12)
        assert (math.isnan(sf) and math.isnan(float(s))) or sf == pytest.approx(float(s))
        assert (rows + accel).holds(np.asarray(uf), rtol=1e-9)


def _cli(*args) -> tuple[int, str]:
    from test_cli import run

    out = run(*args)
    return out.returncode, out.stderr


@pytest.mark.parametrize(("args", "message"), [
    (["--reference", "line", "--max-speed", "0.2"],
     r"the reference moves at 0\.5 m/s at t = 0 s, beyond this unicycle's max_speed 0\.2"),
    (["--reference", "sideways", "--precision", "0.05"],
     r"this unicycle can hold 0\.2\d+ m during t = .* s of this reference within its "
     r"limits \(max_wheel_accel 4 binds\); asked 0\.05 m"),
])
def test_the_command_line_refuses_what_the_limits_cannot_do(tmp_path, args, message):
    import re

    out = tmp_path / "run"
    status, err = _cli("track", "--vehicle", "unicycle", *args, "--out", out)
    assert status == 2
    assert len(err.strip().splitlines()) == 1 and re.search(message, err)
    assert not out.exists() or not any(out.iterdir())


def test_precision_auto_runs_what_the_vehicle_can_hold_and_writes_it(tmp_path):
    import json

    status, _ = _cli("track", "--vehicle", "unicycle", "--reference", "sideways",
                     "--rate", "50", "--duration", "20", "--transient", "10",
                     "--out", tmp_path)
    assert status == 0
    m = json.loads((tmp_path / "metrics.json").read_text())
    need = m["feasibility"]["required_precision"]
    assert m["precision"] >= need and m["precision"] == pytest.approx(need, rel=0.1)
    assert m["status"] == "held"
    assert m["max_abs_v"] <= m["limits"]["max_speed"]


@pytest.mark.parametrize("kind", ["unicycle", "car"])
def test_one_robot_on_floats_moves_as_a_batch_on_arrays(kind):
    """The whole bounded step (rows at the measured state, the accelerations against the
    held command, the fallbacks) on Python floats for one robot and on arrays for a batch:
    the same motion, with the real limits binding (the run starts from rest, off the
    reference)."""
    tr = Tracker.for_vehicle(kind, 0.3, rate=50)
    ref = Reference.builtin("line")
    q0 = default_initial(tr.vehicle, ref.at(ref.t0).pose)
    one = simulate(tr, ref, q0, duration=6, rate=50, midpoint=True)
    batch = simulate(tr, ref, np.stack([q0, q0]), duration=6, rate=50, midpoint=True)
    C, b = tr.vehicle.limits.rate_rows(tr.vehicle.control_names)
    rates = np.diff(one.commanded, axis=0) * 50
    assert np.max(np.abs(rates @ C.T) / b) > 0.99  # an acceleration limit binds
    for robot in range(2):
        np.testing.assert_allclose(batch.q[:, robot], one.q, rtol=0, atol=1e-9)
        np.testing.assert_allclose(batch.commanded[:, robot], one.commanded, rtol=0,
                                   atol=1e-9)


def test_feasibility_counts_a_tube_that_leaves_the_chart_as_carrying_nothing():
    # a heading bound of 1.2 rad makes the car's large tubes reach chain states no
    # configuration of its chart has: those tubes carry nothing, and the statement is
    # still made (it raised a DomainError from the chart's inverse)
    tracker = Tracker.for_vehicle("car", 1.0, rate=50, heading_bound=1.2)
    grid = np.stack(np.meshgrid(*[np.linspace(0, 2 * np.pi, 9)] * 2), -1).reshape(-1, 2)
    with pytest.raises(DomainError):
        tracker.on_tube(grid, tracker.sizing(20.0))  # such a tube exists
    assert np.isnan(tracker.on_tube(grid, tracker.sizing(20.0), strict=False)).any()
    feas = tracker.feasibility(Reference.builtin("sideways"), duration=4.0)
    assert feas.precision.shape == feas.t.shape
    assert not np.isfinite(feas.required)  # a car cannot slide sideways: no tube carries it
