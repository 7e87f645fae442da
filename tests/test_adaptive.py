"""The adaptive tube (docs/mathematics.md section 21): the centred SE(2) function, its rest
states, the exactness of z' = s K z while the size and the centre move, and what a run
with the default size law achieves."""

import math

import numpy as np
import pytest

import transverse as tv
from transverse.errors import ParameterError
from transverse.functions.se2 import SE2Shape, SE2TransverseFunction, se2_components
from transverse.functions.tube import se2_radius
from transverse.report import default_initial
from transverse.trackers.adaptive import SizeLaw
from transverse.trackers.sampling import reference_arrays

ALPHA = np.linspace(-np.pi, np.pi, 721)


@pytest.mark.parametrize("centre", [0.0, 0.4, 1.0])
def test_the_centred_function_is_transverse_with_the_derived_determinant(centre):
    # det H = w2 = -(a b / 2) cos f_theta for every centre (section 21), never zero
    eps, eta = 0.3, 1.7
    f = SE2TransverseFunction(eps, eta, centre)
    _, w2, _ = f.twist(ALPHA)
    fth = se2_components(ALPHA, eps, eps * eta, centre=centre)[2]
    np.testing.assert_allclose(w2, -(eps * eps * eta / 2) * np.cos(fth), rtol=1e-12)
    assert np.max(w2) < 0


def test_the_centred_function_passes_through_the_identity():
    fx, fy, fth, *_ = se2_components(0.0, 0.3, 0.5, centre=1.0)
    assert (fx, fy, fth) == (0.0, 0.0, 0.0)
    # and its heading amplitude is arctan(b (1 + c)), at alpha = pi
    fth = se2_components(ALPHA, 0.3, 0.5, centre=1.0)[2]
    assert np.max(np.abs(fth)) == pytest.approx(math.atan(0.5 * 2.0), rel=1e-9)


def _on_tube_rate(tracker, size, alpha, pose, twist):
    """alpha' of the law's feedforward with the robot exactly on the tube (z = 0)."""
    a, b, *_, c, _ = size
    fx, fy, fth, *_ = se2_components(alpha, a, b, centre=c)
    th = pose[2]
    q = np.stack([pose[0] + np.cos(th) * fx - np.sin(th) * fy,
                  pose[1] + np.sin(th) * fx + np.cos(th) * fy, th + fth], axis=-1)
    full = tuple(np.full(alpha.shape, float(v)) for v in size)
    ff, fb = tracker.split_sized(full, q, alpha[:, None], np.broadcast_to(pose, q.shape),
                                 np.broadcast_to(twist, q.shape))
    np.testing.assert_allclose(fb, 0.0, atol=1e-9)  # on the tube the feedback vanishes
    return ff[:, 2]


@pytest.mark.parametrize("centre", [0.0, 1.0])
def test_on_a_straight_reference_the_angle_obeys_the_derived_rest_dynamics(centre):
    # alpha' = (2 v / a)(c - cos alpha) on the tube (sections 20 and 21): rests where
    # cos alpha = c, the one with sin alpha < 0 stable for v > 0
    tracker = tv.SE2Tracker(tv.Unicycle(limits=tv.Limits.unlimited()), 0.2)
    a, b, v = 0.05, 0.5, 0.4
    alpha = np.linspace(-3.0, 3.0, 61)
    rate = _on_tube_rate(tracker, (a, b, 0.0, 0.0, centre, 0.0), alpha,
                         np.array([1.0, -2.0, 0.7]), np.array([v, 0.0, 0.0]))
    np.testing.assert_allclose(rate, 2 * v / a * (centre - np.cos(alpha)), rtol=1e-9,
                               atol=1e-9)


def _unlimited_adaptive(**law):
    return tv.Tracker.for_vehicle(tv.Unicycle(limits=tv.Limits.unlimited()), 0.2,
                                  adaptive=SizeLaw(**law), max_angle_step=1e9)


@pytest.mark.parametrize("reference", ["circle", "sideways", "figure8"])
def test_z_obeys_k_z_exactly_while_the_size_and_the_centre_move(reference):
    # the law compensates df/dt of the moving size and centre: dz/dt = -k z to the finite
    # difference's accuracy, at states where the tube shrinks or grows (rho' != 0)
    tracker = _unlimited_adaptive()
    ref = tv.Reference.builtin(reference)
    rng = np.random.default_rng(4)
    t, h = 2.0, 1e-5
    pose, twist = reference_arrays(ref.at(t))
    after, _ = reference_arrays(ref.at(t + h))
    before, _ = reference_arrays(ref.at(t - h))
    moved = 0
    for _ in range(12):
        q = pose + rng.normal(0.0, 0.05, 3)
        state = np.array([rng.uniform(-np.pi, np.pi), rng.uniform(-3.0, 0.0)])
        w, rate = tracker.evaluate(t, q, state, pose, twist)
        moved += abs(rate[1]) > 1e-3
        q_dot = tracker.vehicle.rhs(q, w)
        # central differences along the closed loop's velocity: second order in h, so the
        # fast angles of a small tube (hundreds of rad/s, unlimited) do not blur the check
        dz = (tracker.z(t + h, q + h * q_dot, state + h * rate, after)
              - tracker.z(t - h, q - h * q_dot, state - h * rate, before)) / (2 * h)
        # tolerance: the central difference's error is ~ (h alpha')^2 / 6 relative, about
        # 1e-5 at the small tubes' 1e2 rad/s; a missing df/dt term would be ~ rho' = O(1)
        np.testing.assert_allclose(dz, -tracker.gain * tracker.z(t, q, state, pose),
                                   rtol=1e-4, atol=1e-7)
    assert moved >= 6  # the claim was checked with the tube in motion


@pytest.mark.parametrize("rho", [0.0, -0.5, -2.0, -5.0])
def test_the_shape_keeps_the_radius_and_the_heading_bound_it_is_given(rho):
    shape = SE2Shape(math.pi / 4, 0.18)
    (a, b, _, _, c, _), _ = shape.sizes(np.array(rho))
    a, b, c = float(a), float(b), float(c)
    assert a * se2_radius(b, c) == pytest.approx(0.18 * math.exp(rho), rel=1e-6)
    fth = se2_components(ALPHA, a, b, centre=c)[2]
    assert np.max(np.abs(fth)) == pytest.approx(math.pi / 4, rel=1e-6)


def test_the_shape_is_the_original_function_from_the_target_up_and_c1_there():
    shape = SE2Shape(math.pi / 4, 0.18)
    c, dc = shape.centre(np.array([0.0, 0.3, -1e-7]))
    np.testing.assert_allclose(c, 0.0, atol=1e-12)
    np.testing.assert_allclose(dc, 0.0, atol=1e-6)
    # and the unit rate's size tuple is the derivative of the still one's in rho
    (a0, b0, *_, c0, _), (_, _, ra, rb, _, rc) = shape.sizes(np.array(-1.2))
    (a1, b1, *_, c1, _), _ = shape.sizes(np.array(-1.2 + 1e-6))
    assert float(ra) == pytest.approx(math.log(a1 / a0) / 1e-6, rel=1e-4)
    assert float(rb) == pytest.approx(math.log(b1 / b0) / 1e-6, rel=1e-4)
    assert float(rc) == pytest.approx((c1 - c0) / 1e-6, rel=1e-4)


def _run(reference, rate=100.0, duration=25.0):
    ref = tv.Reference.builtin(reference)
    tracker = tv.Tracker.for_vehicle("unicycle", 0.2, rate=rate, adaptive=True)
    q0 = default_initial(tracker.vehicle, ref.at(0.0).pose)
    return tracker, tv.simulate(tracker, ref, q0, duration, rate=rate, midpoint=True)


@pytest.mark.parametrize("reference", ["line", "circle"])
def test_an_admissible_reference_is_tracked_at_the_floors_offset_without_wiggle(reference):
    tracker, res = _run(reference)
    after = res.t >= 15.0  # the window is fixed before the run: 15 s of 25
    # the floor: 2 periods at 0.5 m/s = 1 cm; at rest on a line the robot is 2 r^2 / r_T
    # from the reference (section 21): 1.1 mm, and a circle's curvature adds a little
    floor = 2 * 0.5 / 100.0
    assert np.max(res.errors.position[after]) <= 1.2 * 2 * floor**2 / tracker.tube.radius
    assert np.max(np.abs(res.errors.heading[after])) <= 1e-2
    omega = np.abs(res.commanded[after, 1])
    assert np.max(omega) <= 1.2 * np.max(np.abs(res.reference.omega[after])) + 0.05
    # within the robot's limits at every sample, recomputed from the commands
    lim = tracker.vehicle.limits
    wheels = np.abs(res.commanded[:, 0, None] + np.array([1, -1]) * res.commanded[:, 1, None]
                    * lim.wheel_track / 2)
    assert np.max(wheels) <= lim.max_wheel_speed * (1 + 1e-9)


def test_a_sideways_reference_keeps_the_full_tube_and_the_precision():
    tracker, res = _run("sideways", duration=20.0)
    after = res.t >= 10.0
    assert np.max(res.errors.position[after]) <= 0.2
    # the tube stays at its full size: the target's, or the funnel's envelope above it
    # (1.02 e^-(0.5 t) in log size: 0.7 % at t = 10 s)
    radius = tracker.tube_radius(res.alpha[after])
    assert np.min(radius) >= tracker.tube.radius * (1 - 1e-6)
    assert np.max(radius) <= tracker.tube.radius * 1.01


def test_bad_size_laws_and_combinations_are_refused():
    with pytest.raises(ParameterError, match="floor"):
        SizeLaw(floor=1.5)
    with pytest.raises(ParameterError, match="authority"):
        SizeLaw(authority=(0.9, 0.5))
    with pytest.raises(ParameterError, match="centre"):
        tv.Tracker.for_vehicle("unicycle", 0.2, adaptive=True, centre=1.0)
    with pytest.raises(ParameterError, match="adaptive"):
        tv.Tracker.for_vehicle("car", 0.2, adaptive=True)
    with pytest.raises(ParameterError, match="centre"):
        SE2TransverseFunction(0.2, 1.0, centre=1.5)


def test_the_continuous_loop_integrates_the_size_as_a_state():
    tracker = tv.Tracker.for_vehicle("unicycle", 0.2, adaptive=True)
    ref = tv.Reference.builtin("line")
    res = tv.simulate(tracker, ref, default_initial(tracker.vehicle, ref.at(0.0).pose), 20.0)
    assert res.alpha.shape[-1] == tracker.n_states == 2
    after = res.t >= 15.0
    floor = 2 * 0.5 / tracker.rate  # the design rate's floor holds in the continuous loop too
    assert np.max(res.errors.position[after]) <= 1.2 * 2 * floor**2 / tracker.tube.radius


def test_the_command_line_writes_the_tube_in_force_and_refuses_a_car(tmp_path):
    from test_cli import read_trajectory, run

    out = run("track", "--vehicle", "unicycle", "--reference", "line", "--adaptive",
              "--duration", "20", "--out", tmp_path / "run")
    assert out.returncode == 0, out.stderr
    rows = read_trajectory(tmp_path / "run" / "trajectory.csv")
    # the tube column is the radius in force: the funnel's first tube, then shrunk to the
    # floor (1 cm), never above the precision's share after the funnel
    assert rows["tube"][0] == pytest.approx(0.5)
    assert rows["tube"][-1] == pytest.approx(0.01, rel=1e-3)
    assert np.all(rows["tube"][rows["t"] > 10.0] <= 0.18 * (1 + 1e-9))
    refused = run("track", "--vehicle", "car", "--reference", "line", "--adaptive",
                  "--out", tmp_path / "car")
    assert refused.returncode == 2 and refused.stderr.count("\n") == 1
    assert "adaptive" in refused.stderr and not (tmp_path / "car").exists()
