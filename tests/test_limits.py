"""Vehicle limits (issue 15): the Limits object, the vehicles that carry them, the plant's
saturation onto them, the MuJoCo models that give theirs, the checks of a run's metrics,
and the command line's limit flags and their refusals."""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from test_cli import run as run_cli

import transverse as tv
from transverse import physics
from transverse.baselines import KanayamaTracker
from transverse.report import write_run
from transverse.simulate import limit_checks
from transverse.vehicles import CarTrailers, Limits, UnicycleTrailers
from transverse.vehicles.car import SMALL_CAR
from transverse.vehicles.unicycle import ROBOT_LIMITS

MAPS = Path(__file__).resolve().parents[1] / "examples" / "maps"

# --- the Limits object ------------------------------------------------------------------


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"max_speed": 0.0}, r"max_speed must be a positive finite number \(m/s\), got 0"),
    ({"max_speed": -1.0}, r"max_speed must be a positive finite number \(m/s\), got -1"),
    ({"max_accel": math.nan}, r"max_accel must be a positive finite number .*got nan"),
    ({"max_turn_rate": math.inf}, r"max_turn_rate must be .*\(rad/s\), got inf"),
    ({"max_steer_rate": "fast"}, r"max_steer_rate must be a positive number, got 'fast'"),
    ({"max_steer": 1.6}, r"max_steer must be below pi/2 rad .*got 1\.6"),
    ({"max_steer": math.pi / 2}, r"max_steer must be below pi/2"),
    ({"max_hitch": 2.0}, r"max_hitch must be below pi/2"),
    ({"max_wheel_speed": 1.0}, r"need wheel_track"),
])
def test_a_bad_limit_is_refused_naming_it(kwargs, message):
    with pytest.raises(tv.ParameterError, match=message):
        Limits(**kwargs)


def test_limits_are_frozen_floats_and_replace_makes_a_new_object():
    lim = Limits(max_speed=2, max_steer=0.5)
    assert isinstance(lim.max_speed, float) and lim.max_speed == 2.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        lim.max_speed = 3.0
    faster = lim.replace(max_speed=3.0, max_steer=None)
    assert faster.max_speed == 3.0 and faster.max_steer is None
    assert lim.max_speed == 2.0 and lim.max_steer == 0.5  # the original is unchanged
    with pytest.raises(tv.ParameterError, match="unknown limit 'max_sped'"):
        lim.replace(max_sped=1.0)
    with pytest.raises(tv.ParameterError, match="max_speed must be a positive"):
        lim.replace(max_speed=0.0)  # replace validates too


def test_as_dict_and_describe_list_only_the_limits_set():
    lim = Limits(max_speed=2.0, max_steer=0.6)
    assert lim.as_dict() == {"max_speed": 2.0, "max_steer": 0.6}
    assert lim.describe() == "max_speed 2 m/s, max_steer 0.6 rad"
    assert Limits.unlimited().as_dict() == {} and Limits.unlimited().describe() == "no limits"


controls = arrays(np.float64, (64, 2), elements=st.floats(-20, 20))


@settings(max_examples=50, deadline=None)
@given(controls)
def test_control_rows_are_the_box_and_the_wheel_diamond(w):
    C, b = ROBOT_LIMITS.control_rows(("v", "omega"))
    inside = np.all(np.abs(w @ C.T) <= b, axis=-1)
    v, om = w[:, 0], w[:, 1]
    expected = ((np.abs(v) <= 1.95) & (np.abs(om) <= 9.75)
                & (np.abs(v) + np.abs(om) * 0.2 <= 1.95))
    assert np.array_equal(inside, expected)


def test_rate_rows_bound_the_accelerations_and_ignore_what_has_none():
    lim = Limits(max_accel=2.0, max_turn_accel=5.0, max_steer_rate=4.0)
    C, b = lim.rate_rows(("v", "omega"))
    np.testing.assert_array_equal(C, np.eye(2))
    np.testing.assert_array_equal(b, [2.0, 5.0])
    C, b = lim.rate_rows(("v", "steer_rate"))  # no limit on the steering's acceleration
    np.testing.assert_array_equal(C, [[1.0, 0.0]])
    C, b = ROBOT_LIMITS.rate_rows(("v", "omega"))  # the wheels' acceleration diamond
    np.testing.assert_array_equal(C, [[1.0, 0.2], [1.0, -0.2]])
    np.testing.assert_array_equal(b, [4.0, 4.0])
    assert Limits().control_rows(("v", "omega"))[0].shape == (0, 2)


# --- vehicles carry them ------------------------------------------------------------------


def test_every_vehicle_has_its_real_limits_by_default():
    assert tv.Unicycle().limits == ROBOT_LIMITS == tv.Unicycle.default_limits()
    car = tv.Car().limits
    assert car == SMALL_CAR
    assert (car.max_speed, car.max_accel, car.max_steer, car.max_steer_rate) == (
        2.0, 2.0, 0.6, 4.0)
    assert UnicycleTrailers().limits == ROBOT_LIMITS.replace(max_hitch=1.0)
    assert CarTrailers().limits == SMALL_CAR.replace(max_hitch=1.0)
    assert tv.make_vehicle("car").describe()["limits"] == SMALL_CAR.as_dict()


def test_constructor_limits_replace_the_defaults_one_by_one():
    car = tv.Car(max_steer=0.4, max_speed=1.0)
    assert car.limits == SMALL_CAR.replace(max_steer=0.4, max_speed=1.0)
    robot = tv.Unicycle(max_turn_rate=2.0, max_accel=1.5)
    assert robot.limits == ROBOT_LIMITS.replace(max_turn_rate=2.0, max_accel=1.5)
    train = tv.CarTrailers(hitches=[0.5], max_hitch=0.7)
    assert train.limits.max_hitch == 0.7 and train.limits.max_steer == 0.6
    only = tv.Unicycle(limits=Limits(max_speed=1.0))
    assert only.limits.as_dict() == {"max_speed": 1.0}
    free = tv.Car(limits=Limits.unlimited())
    assert free.limits.as_dict() == {}
    np.testing.assert_array_equal(free.saturate(np.array([50.0, -80.0])), [50.0, -80.0])


@pytest.mark.parametrize(("make", "name"), [
    (lambda: tv.Unicycle(limits=Limits(max_steer=0.5)), "max_steer"),
    (lambda: tv.Car(limits=ROBOT_LIMITS), "max_turn_rate"),
    (lambda: tv.Car(limits=Limits(max_hitch=0.5)), "max_hitch"),
    (lambda: tv.Unicycle(limits=Limits(max_steer_rate=1.0)), "max_steer_rate"),
])
def test_a_limit_that_does_not_apply_is_refused_naming_it(make, name):
    with pytest.raises(tv.ParameterError, match=rf"limit {name} does not apply to a"):
        make()


def test_limits_must_be_a_limits_object():
    with pytest.raises(tv.ParameterError, match="limits must be a Limits object"):
        tv.Unicycle(limits={"max_speed": 1.0})


@pytest.mark.parametrize("vehicle", [tv.Car(), tv.CarTrailers(hitches=[0.6])])
def test_a_start_steered_beyond_max_steer_is_outside_the_domain(vehicle):
    q = np.zeros(vehicle.dim)
    q[3] = 0.55
    vehicle.check_domain(q)  # within 0.6
    q[3] = -0.7
    with pytest.raises(tv.DomainError, match=r"\|steer\| = 0\.7 rad is beyond the vehicle's "
                                              r"limit 0\.6 rad"):
        vehicle.check_domain(q)
    lax = type(vehicle)(max_steer=0.8, **({"hitches": [0.6]} if vehicle.hitches else {}))
    lax.check_domain(q)  # the same start, a car that steers further


def test_a_start_beyond_the_hitch_limit_is_outside_the_domain():
    train = tv.UnicycleTrailers(hitches=[0.6], max_hitch=0.5)
    with pytest.raises(tv.DomainError, match=r"\|beta_1\| = 0\.6 rad is beyond the hitch "
                                              r"limit 0\.5"):
        train.check_domain([0.0, 0.0, 0.6, 0.0])


# --- the plant's saturation ---------------------------------------------------------------


@pytest.mark.parametrize("vehicle", [tv.Unicycle(), tv.Car(), tv.Unicycle(max_turn_rate=2.0)])
@settings(max_examples=40, deadline=None)
@given(w=controls)
def test_saturate_keeps_the_direction_and_lands_on_the_polytope(vehicle, w):
    C, b = vehicle.limits.control_rows(vehicle.control_names)
    s = vehicle.saturate(w)  # all 64 commands at once, as arrays
    load = np.max(np.abs(w @ C.T) / b, axis=-1)
    new = np.max(np.abs(s @ C.T) / b, axis=-1)
    # the same direction: s = lambda w with 0 < lambda <= 1
    cross = w[:, 0] * s[:, 1] - w[:, 1] * s[:, 0]
    np.testing.assert_allclose(cross, 0.0, atol=1e-9 * (1 + np.abs(w).max() ** 2))
    assert np.all(np.sum(w * s, axis=-1) >= 0)
    # inside the polytope; on its boundary where the command was outside, unchanged inside
    assert np.all(new <= 1 + 1e-12)
    np.testing.assert_allclose(new[load > 1], 1.0, rtol=1e-12)
    np.testing.assert_array_equal(s[load <= 1], w[load <= 1])


def test_saturate_on_the_wheel_diamond():
    robot = tv.Unicycle()  # |v| + 0.2 |omega| <= 1.95 binds before either box
    s = robot.saturate(np.array([1.5, 5.0]))
    assert abs(s[0]) + 0.2 * abs(s[1]) == pytest.approx(1.95)
    np.testing.assert_allclose(s / np.linalg.norm(s), np.array([1.5, 5.0]) / np.hypot(1.5, 5))


# --- the MuJoCo models give theirs ----------------------------------------------------------


def test_the_robots_default_limits_are_the_shipped_diff_drive_models():
    model = physics.model_limits("unicycle")
    assert set(model.as_dict()) == set(ROBOT_LIMITS.as_dict())
    for name in ("max_speed", "max_turn_rate", "max_wheel_speed", "wheel_track"):
        assert getattr(model, name) == pytest.approx(getattr(ROBOT_LIMITS, name), rel=1e-12)
    # 0.9 x 2 x 1 N m / (0.065 m x 6.9 kg) = 4.01 m/s^2; the default rounds it down
    assert model.max_wheel_accel == pytest.approx(0.9 * 2 * 1.0 / (0.065 * 6.9))
    assert 0 <= model.max_wheel_accel - ROBOT_LIMITS.max_wheel_accel < 0.05


def test_the_car_models_limits_are_read_from_its_actuators():
    lim = physics.model_limits("car")
    assert lim.max_speed == pytest.approx(33 * 0.06)
    assert lim.max_accel == pytest.approx(0.9 * 3.0 / (0.06 * 14.1))
    assert (lim.max_steer, lim.max_steer_rate) == (0.75, 8.0)
    vehicle = physics.vehicle_for("car")
    assert vehicle.limits == lim and vehicle.wheelbase == 0.5


def test_the_limits_follow_the_mjcf_not_a_copy_of_it(tmp_path):
    # Slower motors and a heavier battery in a copy of the shipped model: the limits move.
    text = (physics.MODEL_DIR / "diffdrive.xml").read_text()
    text = text.replace('ctrlrange="-30 30"', 'ctrlrange="-20 20"')
    text = text.replace('name="battery" type="box" pos="-0.02 0 0.09" size="0.08 0.1 0.04" '
                        'mass="2"', 'name="battery" type="box" pos="-0.02 0 0.09" '
                        'size="0.08 0.1 0.04" mass="4.1"')
    path = tmp_path / "slow.xml"
    path.write_text(text)
    lim = physics.model_limits("unicycle", path)
    assert lim.max_speed == pytest.approx(20 * 0.065)
    assert lim.max_turn_rate == pytest.approx(20 * 0.065 / 0.2)
    assert lim.max_wheel_accel == pytest.approx(0.9 * 2.0 / (0.065 * 9.0))
    assert physics.vehicle_for("unicycle", path).limits == lim


# --- what a run's metrics check ---------------------------------------------------------------


class UnlimitedKanayama(KanayamaTracker):
    """Kanayama's law sending its commands as they are: a user's own law that knows no
    limits (every tracker of this library sends only commands within them: a transverse one
    by design, a classical one clipped by :meth:`Tracker.deliverable`)."""

    def deliverable(self, w, period):
        return w


def test_limit_violations_count_the_commands_beyond_the_limits_and_fail_the_run():
    # On a 0.5 m/s line with a 0.3 m/s robot the law commands beyond the limits, and the
    # plant clips.
    vehicle = tv.Unicycle(limits=Limits(max_speed=0.3, max_accel=0.5))
    res = tv.simulate(UnlimitedKanayama(vehicle), "line", [-0.4, 0.3, 0.4], 4.0, rate=50.0)
    m = res.metrics()
    v = res.commanded[:, 0]
    assert m["limit_violations"]["max_speed"] == np.count_nonzero(np.abs(v) > 0.3 * (1 + 1e-9))
    accel = np.abs(np.diff(v)) * 50.0
    assert m["limit_violations"]["max_accel"] == np.count_nonzero(accel > 0.5 * (1 + 1e-9))
    assert m["limit_violations"]["max_speed"] > 0
    assert m["max_abs_v_rate"] == pytest.approx(accel.max())
    assert m["max_abs_omega_rate"] == pytest.approx(
        np.abs(np.diff(res.commanded[:, 1])).max() * 50.0)
    assert m["max_abs_v"] <= 0.3 + 1e-12  # what the plant delivered
    assert m["status"] == "failed" and m["status_reason"].startswith("max_speed 0.3 m/s")
    assert m["limits"] == {"max_speed": 0.3, "max_accel": 0.5}
    # the library's own classical tracker sends only what the limits allow: nothing to count
    kept = tv.simulate(KanayamaTracker(vehicle), "line", [-0.4, 0.3, 0.4], 4.0, rate=50.0)
    assert all(count == 0 for count in kept.metrics()["limit_violations"].values())
    assert np.abs(kept.commanded[:, 0]).max() <= 0.3 * (1 + 1e-9)


def test_status_is_held_or_not_held_by_the_bound():
    free = tv.Unicycle(limits=Limits.unlimited())
    held = tv.simulate(KanayamaTracker(free), "circle", [0.0, -0.1, 0.0], 6.0, rate=100.0)
    m = held.metrics(transient=3.0)
    assert m["status"] == "held" and m["status_reason"] is None
    assert m["limit_violations"] == {} and m["limits"] == {}
    # beside a still reference Kanayama's law has no feedback: 0.5 m off for ever
    parked = tv.simulate(KanayamaTracker(free), "still", [0.0, 0.5, 0.0], 3.0, rate=100.0)
    m = parked.metrics(transient=1.0)
    assert m["status"] == "not held" and not m["holds"]
    assert re.search(r"position error 0\.5 m above the bound 0\.2 m at t = 1 s",
                     m["status_reason"])


def test_the_car_records_its_steering_angle_and_it_is_checked_against_max_steer():
    tracker = tv.Tracker.for_vehicle(tv.Car(limits=Limits.unlimited()), 0.2)
    res = tv.simulate(tracker, "circle", [0.0, 0.0, 0.0, 0.0], 3.0, rate=200.0)
    m = res.metrics()
    steer = np.abs(res.q[:, 3])
    assert m["max_abs_steer"] == pytest.approx(steer.max()) and steer.max() > 0.2
    assert m["limit_violations"] == {}  # an unlimited car has nothing to violate
    # the same motion judged against a car that steers up to 0.2 rad at 1 rad/s
    checks = limit_checks(tv.Car(limits=Limits(max_steer=0.2, max_steer_rate=1.0)), res.t,
                          res.commanded, res.q)
    value, limit = checks["max_steer"]
    np.testing.assert_array_equal(value, steer)
    assert limit == 0.2
    np.testing.assert_array_equal(checks["max_steer_rate"][0], np.abs(res.commanded[:, 1]))
    train = tv.CarTrailers(hitches=[0.6], max_hitch=0.3)
    q = np.zeros((4, train.dim))
    q[:, 2] = [0.0, 0.1, 0.4, 0.2]  # tractor heading; the trailer stays at 0
    value, limit = limit_checks(train, np.arange(4.0), np.zeros((4, 2)), q)["max_hitch"]
    np.testing.assert_allclose(value, [0.0, 0.1, 0.4, 0.2])
    assert limit == 0.3


def test_metrics_json_is_strict_json(tmp_path):
    free = tv.Unicycle(limits=Limits.unlimited())
    res = tv.simulate(KanayamaTracker(free), "circle", [0.0, -0.1, 0.0], 1.0, rate=50.0)
    metrics = {**res.metrics(), "odd": [math.nan, math.inf, np.float64(-math.inf), 1.5]}
    write_run(res, tmp_path, metrics=metrics)
    text = (tmp_path / "metrics.json").read_text()

    def refuse(name):
        raise AssertionError(f"non-standard JSON constant {name}")

    loaded = json.loads(text, parse_constant=refuse)
    assert loaded["odd"] == [None, None, None, 1.5]
    assert loaded["eps"] is None  # a classical law has no eps
    header = (tmp_path / "trajectory.csv").read_text().splitlines()[0].split(",")
    assert header[-1] == "bound"


# --- the command line -------------------------------------------------------------------------


def run(*args) -> tuple[int, str, str, list[str]]:
    """``transverse ARGS`` in this process (``test_cli.run``): (status, stdout, stderr,
    warnings)."""
    out = run_cli(*args)
    return out.returncode, out.stdout, out.stderr, out.warnings


UNI = ["track", "--vehicle", "unicycle", "--reference", "circle", "--duration", 1,
       "--rate", 100]
CAR = ["track", "--vehicle", "car", "--reference", "circle", "--duration", 1, "--rate", 100]
TRAIN = ["track", "--vehicle", "car-trailers", "--reference", "line", "--duration", 1,
         "--rate", 100]
PLAN = ["plan", "--map", MAPS / "corridor.json"]
COMPARE = ["compare", "--scenarios", "circle", "--duration", 2, "--transient", 1]
BAD_LIMITS = {
    "zero speed": ([*UNI, "--max-speed", 0], "--max-speed must be a positive finite number"
                   " (m/s), got 0"),
    "negative accel": ([*CAR, "--max-accel", -2], "--max-accel must be a positive finite "
                       "number (m/s^2), got -2"),
    "nan turn rate": ([*UNI, "--max-turn-rate", "nan"], "--max-turn-rate must be a positive "
                      "finite number (rad/s), got nan"),
    "infinite steer rate": ([*CAR, "--max-steer-rate", "inf"], "--max-steer-rate must be a "
                            "positive finite number (rad/s), got inf"),
    "steer at pi/2": ([*CAR, "--max-steer", 1.5708], "--max-steer must be below pi/2 rad"),
    "hitch beyond pi/2": ([*TRAIN, "--max-hitch", 2], "--max-hitch must be below pi/2 rad"),
    "not a number": ([*UNI, "--max-speed", "fast"], "--max-speed: invalid float value: "
                     "'fast'"),
    "steer for a unicycle": ([*UNI, "--max-steer", 0.5], "--max-steer 0.5 does not apply to "
                             "--vehicle unicycle"),
    "turn rate for a car": ([*CAR, "--max-turn-rate", 2], "--max-turn-rate 2 does not apply "
                            "to --vehicle car"),
    "hitch for a car": ([*CAR, "--max-hitch", 0.5], "--max-hitch 0.5 does not apply to "
                        "--vehicle car"),
    "turn accel for a car train": ([*TRAIN, "--max-turn-accel", 3], "--max-turn-accel 3 does "
                                   "not apply to --vehicle car-trailers"),
    "physics beyond the model": ([*UNI, "--physics", "--max-speed", 3], "--max-speed 3 is "
                                 "beyond the MuJoCo model's 1.95 m/s"),
    "physics car beyond its servo": ([*CAR, "--physics", "--max-steer", 1.0], "--max-steer 1 "
                                     "is beyond the MuJoCo model's 0.75 rad"),
    "plan: steer for a unicycle": ([*PLAN, "--max-steer", 0.5], "--max-steer 0.5 does not "
                                   "apply to --vehicle unicycle"),
    "plan: zero speed": ([*PLAN, "--vehicle", "car", "--max-speed", 0], "--max-speed must be"),
    "compare: steer": ([*COMPARE, "--max-steer", 0.5], "--max-steer 0.5 does not apply to "
                       "compare"),
    "compare: nan": ([*COMPARE, "--max-turn-accel", "nan"], "--max-turn-accel must be a "
                     "positive finite number"),
    "demo: hitch": (["demo", "--no-animation", "--max-hitch", 0.5], "--max-hitch 0.5 does not "
                    "apply to the demo's unicycle and car"),
    "demo: inf": (["demo", "--no-animation", "--max-steer", "inf"], "--max-steer must be"),
}


@pytest.mark.parametrize("case", BAD_LIMITS)
def test_a_bad_limit_flag_exits_2_with_one_line_and_no_files(tmp_path, case):
    args, message = BAD_LIMITS[case]
    out = tmp_path / "out"
    status, stdout, stderr, caught = run(*args, "--out", out)
    assert status == 2, (stdout, stderr)
    lines = stderr.splitlines()
    assert len(lines) == 1, stderr
    assert lines[0].startswith("transverse") and ": error: " in lines[0]
    assert message in lines[0]
    assert "Traceback" not in stderr and caught == []
    assert not out.exists()


def test_every_driving_command_takes_every_limit_flag():
    flags = ["--max-speed", "--max-accel", "--max-turn-rate", "--max-turn-accel",
             "--max-steer", "--max-steer-rate", "--max-hitch"]
    for command in ("track", "plan", "compare", "demo"):
        status, stdout, _, _ = run(command, "--help")
        assert status == 0
        for flag in flags:
            assert flag in stdout, (command, flag)
    _, stdout, _, _ = run("track", "--help")
    # the tube's design parameter is not a vehicle limit, and says so
    assert "not a vehicle limit" in " ".join(stdout.split())


def test_track_limit_flags_replace_the_vehicles_defaults(tmp_path):
    status, stdout, stderr, _ = run(*CAR, "--max-speed", 1.2, "--max-steer", 0.5,
                                    "--out", tmp_path)
    # a 1 s run ends before its predicted transient: nothing judged, exit 1, files written
    assert status == 1 and "nothing to judge" in stderr, stderr
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["limits"] == SMALL_CAR.replace(max_speed=1.2, max_steer=0.5).as_dict()
    assert m["vehicle"]["limits"] == m["limits"]
    assert m["max_abs_v"] <= 1.2 + 1e-12  # what the car received
    assert "max_speed 1.2 m/s" in stdout  # the summary says what the limits were
    assert "max_abs_steer" in m and "max_abs_steer_rate_rate" in m


def test_track_physics_takes_the_models_limits_and_the_flags_tighten_them(tmp_path):
    status, _, stderr, _ = run(*UNI, "--physics", "--max-speed", 1.0, "--out", tmp_path)
    # a 1 s run ends before its predicted transient: nothing judged, exit 1, files written
    assert status == 1 and "nothing to judge" in stderr, stderr
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["limits"] == physics.model_limits("unicycle").replace(max_speed=1.0).as_dict()


def test_compare_gives_every_controller_the_same_limits(tmp_path):
    status, _, stderr, _ = run(*COMPARE, "--controllers", "kanayama,mpc,transverse-se2",
                               "--max-speed", 0.4, "--max-turn-rate", 1.5,
                               "--out", tmp_path)
    assert status == 0, stderr
    md = (tmp_path / "comparison.md").read_text()
    assert "limits: max_speed 0.4 m/s, max_turn_rate 1.5 rad/s" in md
    with open(tmp_path / "comparison.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert {r["controller"] for r in rows} == {"kanayama", "mpc", "transverse-se2"}
    for r in rows:  # what each vehicle received: within the limits, whoever commanded it
        assert float(r["max_abs_v"]) <= 0.4 + 1e-9
        assert float(r["max_abs_omega"]) <= 1.5 + 1e-9
