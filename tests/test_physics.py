"""Trackers on MuJoCo robots (issue 7): tracking with real physics, the loop's mechanics
(noise, delays, determinism), clear failures, and the Result's tools on a physics run."""

from __future__ import annotations

import json

import matplotlib
import numpy as np
import pytest

import transverse as tv
from transverse import physics
from transverse.vehicles import Limits

matplotlib.use("Agg")

# Runs start on the reference's initial pose; 20 s with the error judged after 10 s (the
# funnel has closed by then: the kinematic loops settle in under 5 s).
DURATION, TRANSIENT = 20.0, 10.0

# Nominal physics (friction 0.9, motors within their torque, 1 kHz physics, 100 Hz control)
# keeps the diff drive within 1.25 x precision. Measured (mujoco 4.0.1): 0.91 x on circle,
# as kinematically (the tube radius is 0.9 x); 1.03 x on sideways, where the continual
# heading reversals meet the wheel-torque limit and the tyres creep (slip up to ~0.2 m/s),
# leaving the robot a few cm behind the kinematic one. 1.25 x leaves room for that and no
# more: a broken conversion or delay handling costs several precisions.
UNICYCLE_MULTIPLE = 1.25
# The car at 100 Hz control too (the tracker's controls are those of each period's midpoint,
# and its angles start at the stable state of the reference's motion): measured 0.50 x on
# still (the start's own error), 0.90 x on circle, 0.95 x on stop-and-go, as kinematically
# (0.50 / 0.88 / 0.91). Before, at 100 Hz it left its chart on the circle; a circle with
# 1 cm of noise or 50 ms of control delay failed even at 1 kHz. Sideways is refused: no
# tube carries it within the model's limits (1.98 m/s, 8 rad/s, 0.75 rad); the kinematic
# loop, kept within them, is 2.8 m off after its transient (before the limits it asked for
# ~5 m/s and ~70 rad/s of steering rate).
CAR_MULTIPLE, CAR_RATE = 1.1, 100.0


def unicycle(precision: float = 0.2) -> tv.Tracker:
    return tv.Tracker.for_vehicle("unicycle", precision)


def car(precision: float = 0.3) -> tv.Tracker:
    """The car's tracker on the MuJoCo car's kinematic vehicle: its limits from car.xml
    (the default small car's 2 m/s is above the model's 1.98 m/s, and refused)."""
    return tv.Tracker.for_vehicle(physics.vehicle_for("car"), precision)


@pytest.mark.parametrize("reference", ["circle", "sideways"])
def test_diff_drive_tracks_within_a_multiple_of_precision(reference):
    res = physics.run(unicycle(), reference, duration=DURATION, rate=100.0)
    m = res.metrics(transient=TRANSIENT)
    assert m["max_position_error"] <= UNICYCLE_MULTIPLE * 0.2
    assert m["max_abs_lateral_slip"] < 0.1  # the wheels grip sideways


@pytest.mark.parametrize("reference", ["still", "circle", "stop-and-go"])
def test_car_tracks_within_a_multiple_of_precision_at_100_hz(reference):
    tracker = car()
    res = physics.run(tracker, reference, duration=DURATION, rate=CAR_RATE)
    m = res.metrics(transient=TRANSIENT)
    assert m["max_position_error"] <= CAR_MULTIPLE * 0.3
    assert res.q.shape == (len(res.t), 4)
    if reference == "circle":
        # q[:, 3] is the steering joint: on the circle of radius 2 it settles near
        # atan(L / R) = 0.245 rad, give or take the tube's own steering.
        after = res.t >= TRANSIENT
        assert abs(np.median(res.q[after, 3]) - np.arctan(0.5 / 2.0)) < 0.1


@pytest.mark.parametrize("settings", [{"noise": 0.01}, {"control_delay": 0.05}])
def test_car_holds_the_circle_with_noise_or_a_long_control_delay(settings):
    tracker = car()
    res = physics.run(tracker, "circle", duration=DURATION, rate=CAR_RATE, **settings)
    assert res.metrics(transient=TRANSIENT)["max_position_error"] <= CAR_MULTIPLE * 0.3


def test_car_starts_from_the_angles_whose_transient_fits_its_servo():
    """On the reference, two angle pairs tie for the least initial error; from one the
    kinematic loop asked ~10x the steering rate it needs from the other (> 30 rad/s before
    the limits). Kept within the 8 rad/s servo by design, from that one it now runs at the
    servo's limit and loses the reference (measured: 1.48 m off within 4 s); from the chosen
    one it asks about half the servo's rate (4.1 rad/s) and stays within the precision."""
    tracker = car()
    ref = tv.Reference.builtin("circle")
    q0 = np.zeros(4)
    chosen = tracker.initial_alpha_for(ref, q0)
    servo = tracker.vehicle.limits.max_steer_rate  # 8 rad/s, from car.xml

    def run(alpha0):
        res = tv.simulate(tracker, ref, q0, 4.0, rate=100.0, midpoint=True, alpha0=alpha0)
        return np.abs(res.commanded[:, 1]).max(), res.errors.position.max()

    rate, error = run(chosen)
    assert rate < 0.6 * servo and error <= tracker.precision
    rate, error = run([3 * np.pi / 2, np.pi / 2])
    assert servo * (1 - 1e-9) <= rate <= servo * (1 + 1e-12)  # at the limit, never beyond
    assert error > 3 * tracker.precision


def test_car_sideways_is_refused_with_what_it_would_need():
    tracker = car()
    with pytest.raises(tv.ParameterError,
                       match=r"'sideways' is beyond what car\.xml can do .* m/s, .* rad/s of "
                             r"steering rate .*model gives 1\.98 m/s, 8 rad/s"):
        physics.run(tracker, "sideways", duration=10.0, rate=CAR_RATE)


def test_same_seed_same_run_other_seed_other_run():
    kwargs = {"duration": 3.0, "noise": 0.01, "measurement_delay": 0.02}
    a = physics.run(unicycle(), "circle", seed=3, **kwargs)
    b = physics.run(unicycle(), "circle", seed=3, **kwargs)
    c = physics.run(unicycle(), "circle", seed=4, **kwargs)
    for name in ("q", "measured", "commanded", "controls", "alpha", "slip", "lateral_slip"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert not np.array_equal(a.measured, c.measured)
    assert not np.array_equal(a.q, c.q)


def test_noise_is_what_the_tracker_sees_and_changes_the_run():
    clean = physics.run(unicycle(), "circle", duration=3.0)
    noisy = physics.run(unicycle(), "circle", duration=3.0, noise=0.05, seed=1)
    np.testing.assert_allclose(clean.measured, clean.q, atol=1e-12)
    residual = noisy.measured - noisy.q
    assert 0.03 < np.std(residual[:, :2]) < 0.07  # sigma = 5 cm on x and y
    assert 0.06 < np.std(residual[:, 2]) < 0.14  # heading: sigma / 0.5 m = 0.1 rad
    assert not np.allclose(clean.q, noisy.q)


def test_delays_shift_what_the_tracker_sees_and_what_the_motors_get():
    # 50 ms at 100 Hz: five control periods.
    res = physics.run(unicycle(), "circle", duration=3.0, measurement_delay=0.05,
                      control_delay=0.05)
    np.testing.assert_allclose(res.measured[5:], res.q[:-5], atol=1e-12)
    np.testing.assert_allclose(res.measured[:5], np.broadcast_to(res.q[0], (5, 3)),
                               atol=1e-6)  # before the start the robot stood still
    np.testing.assert_allclose(res.controls[5:], res.commanded[:-5], atol=1e-12)
    assert np.all(res.controls[:5] == 0.0)
    plain = physics.run(unicycle(), "circle", duration=3.0)
    assert not np.allclose(plain.q, res.q)


def test_a_delay_between_control_samples_arrives_on_its_physics_step():
    res = physics.run(unicycle(), "circle", duration=1.0, control_delay=0.015)
    # the command of t_k arrives at t_k + 15 ms: row k holds row k - 2's
    np.testing.assert_allclose(res.controls[2:], res.commanded[:-2], atol=1e-12)


def test_motor_limits_saturate_in_the_simulator():
    # A line at 97 % of top speed from a standing start: the tracker built on the model's
    # limits commands up to the top speed and never beyond it (by design) ...
    ref = tv.Reference.builtin("line", speed=1.9)
    res = physics.run(unicycle(), ref, duration=3.0)
    top = res.physics["model"]["top_speed"]
    assert top * (1 - 1e-9) <= np.max(res.commanded[:, 0]) <= top * (1 + 1e-12)
    assert all(count == 0 for count in res.metrics()["limit_violations"].values())
    # ... while one built for an unlimited unicycle asks more, and the simulator's actuators
    # clamp it to their range
    free = tv.Tracker.for_vehicle(tv.Unicycle(limits=Limits.unlimited()), 0.2)
    res = physics.run(free, ref, duration=3.0, check_limits=False, check_demand=False)
    assert np.max(res.commanded[:, 0]) > top
    assert np.max(res.controls[:, 0]) <= top + 1e-12
    assert res.metrics()["saturated_fraction"] > 0.5


def test_slip_is_small_on_a_good_floor_and_large_on_a_slippery_one():
    grip = physics.run(unicycle(), "circle", duration=2.0)
    ice = physics.run(unicycle(), "circle", duration=2.0, friction=0.25)
    assert np.abs(grip.slip).max() < 0.02 and np.abs(grip.lateral_slip).max() < 0.01
    # At the start the tracker ramps the rims up at its wheel-acceleration limit, 4 m/s^2,
    # of which the icy floor passes at most mu g = 0.225 x 9.81 = 2.2 m/s^2: the rims
    # outrun the body by ~1.8 m/s^2 over the ~0.1 s ramp, ~0.16 m/s (measured 0.14; before
    # the limits the first command was a step and the rims spun up past 0.2 m/s).
    assert np.abs(ice.slip).max() > 0.1
    assert ice.metrics()["max_abs_slip"] > 10 * grip.metrics()["max_abs_slip"]


def test_a_reference_beyond_the_motors_is_refused():
    with pytest.raises(tv.ParameterError, match=r"too fast.*motors top out at 1\.95 m/s"):
        physics.run(unicycle(), tv.Reference.builtin("line", speed=2.5), duration=2.0)
    with pytest.raises(tv.ParameterError, match="wheel rim speed"):
        physics.run(unicycle(), tv.Reference.builtin("spin", omega=12.0), duration=2.0)
    with pytest.raises(tv.ParameterError, match=r"too fast.*drive tops out"):
        physics.run(car(), tv.Reference.builtin("circle", speed=2.5), duration=2.0)


def test_a_bad_model_file_is_reported_with_its_name(tmp_path):
    broken = tmp_path / "broken.xml"
    broken.write_text("<mujoco><worldbody><body><geom type='sphere'/></body></worldbody>")
    with pytest.raises(tv.InputFileError, match=r"broken\.xml: MuJoCo cannot load"):
        physics.run(unicycle(), "circle", model=broken, duration=1.0)
    with pytest.raises(tv.InputFileError, match=r"missing\.xml: model file not found"):
        physics.run(unicycle(), "circle", model=tmp_path / "missing.xml", duration=1.0)
    bare = tmp_path / "bare.xml"
    bare.write_text("<mujoco><worldbody><body name='chassis'><freejoint/>"
                    "<geom type='sphere' size='0.1'/></body></worldbody></mujoco>")
    with pytest.raises(tv.InputFileError, match="no joint named 'left_wheel'"):
        physics.run(unicycle(), "circle", model=bare, duration=1.0)


def test_a_tracker_whose_vehicle_allows_more_than_the_model_is_refused():
    # the default small car: 2 m/s against car.xml's 1.98 m/s
    small_car = tv.Tracker.for_vehicle("car", 0.3)
    with pytest.raises(tv.ParameterError,
                       match=r"car has max_speed 2 but car\.xml gives 1\.98.*vehicle_for"):
        physics.run(small_car, "circle", duration=1.0)
    unlimited = tv.Tracker.for_vehicle(tv.Unicycle(limits=tv.Limits.unlimited()), 0.2)
    with pytest.raises(tv.ParameterError, match=r"has max_speed none but diffdrive\.xml"):
        physics.run(unlimited, "circle", duration=1.0)
    # tighter than the model is the user's choice, and runs; so does an opt-out
    slow = tv.Tracker.for_vehicle(physics.vehicle_for("unicycle", max_speed=1.0), 0.2)
    assert physics.run(slow, "circle", duration=0.5).vehicle.limits.max_speed == 1.0
    res = physics.run(unlimited, "circle", duration=0.5, check_limits=False)
    assert res.vehicle.limits.max_speed is None


def test_the_physics_vehicle_carries_the_models_limits_into_the_run():
    res = physics.run(car(), "circle", duration=1.0)
    assert res.vehicle.limits == physics.model_limits("car")
    m = res.metrics()
    assert m["limits"] == physics.model_limits("car").as_dict()
    assert m["limits"]["max_steer"] == res.physics["model"]["max_steer"] == 0.75
    assert set(m["limit_violations"]) == {"max_speed", "max_accel", "max_steer",
                                          "max_steer_rate"}


def test_a_model_of_other_dimensions_is_refused():
    narrow = tv.Tracker.for_vehicle(tv.Unicycle(width=0.3), 0.2)
    with pytest.raises(tv.ParameterError, match=r"track 0\.4 m differs"):
        physics.run(narrow, "circle", duration=1.0)
    long = tv.Tracker.for_vehicle(tv.Car(wheelbase=0.6), 0.3)
    with pytest.raises(tv.ParameterError, match=r"wheelbase 0\.5 m differs"):
        physics.run(long, "circle", duration=1.0)


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"rate": 300.0}, "whole number of physics steps per control step"),
    ({"control_delay": 0.0005}, "not a whole number of physics steps"),
    ({"noise": -0.1}, "non-negative standard deviation"),
    ({"friction": 0.0}, "friction"),
])
def test_bad_settings_are_refused(kwargs, match):
    with pytest.raises(tv.ParameterError, match=match):
        physics.run(unicycle(), "circle", duration=1.0, **kwargs)


def test_the_result_works_like_a_kinematic_one(tmp_path):
    tracker = car()
    res = physics.run(tracker, "circle", duration=1.0, rate=100.0, noise=0.01)
    assert isinstance(res, tv.Result)
    T = len(res.t)
    assert res.slip.shape == (T, 2) and res.lateral_slip.shape == (T, 2)
    assert res.alpha.shape == (T, tracker.n_angles)
    np.testing.assert_allclose(res.tracked, res.q[:, :3])
    np.testing.assert_allclose(res.reference.pose, tv.Reference.builtin("circle").at(res.t).pose)
    m = res.metrics()
    json.dumps(m)
    assert m["physics"]["model"]["wheelbase"] == 0.5 and m["real_time_factor"] > 0
    path = tmp_path / "trajectory.csv"
    res.to_csv(path)
    lines = path.read_text().splitlines()
    header = lines[0].split(",")
    assert header[:5] == ["t", "x", "y", "theta", "steer"]
    assert {"meas_x", "slip_rear_left", "lateral_slip_front_axle", "alpha_1"} <= set(header)
    assert len(lines) == T + 1
    fig = res.plot(tmp_path / "run.png")
    assert (tmp_path / "run.png").stat().st_size > 0
    assert fig is not None
