"""Vehicles tracking references, simulated in the world frame.

What is checked is the theory: the charts put the error dynamics in chain form with
g0 = DPhi E xi_r (against finite differences of the world-frame motion), the laws give
z' = K z (Prop. 3) and z' = -k z (SE(2)) along world-frame simulations, the tube has the
radius the precision asks for, and every vehicle on every built-in reference stays within
the precision after the transient while its recorded motion satisfies its no-slip
constraints.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.linalg import expm

import transverse as tv
from transverse.systems import ChainSystem

CHARTS = [("unicycle", "local"), ("unicycle", "global"), ("car", "local")]
TRACKERS = [("unicycle", "se2"), *CHARTS]

#: the theory's kinematic model: controls unbounded and instantaneous (every vehicle has its
#: real limits by default; the limited case is tested in tests/test_bounded.py)
KINEMATIC = {"limits": tv.Limits.unlimited()}
#: and the angles' rate unbounded too (its default bound, 0.4 rad per sample at 100 Hz,
#: holds even without vehicle limits): the law is then exactly the unbounded one, z' = K z
UNBOUNDED = {**KINEMATIC, "max_angle_step": 1e9}


def start_near(ref: tv.Reference, vehicle: tv.Vehicle, offset: float) -> np.ndarray:
    """A start ``offset`` off the reference's initial pose in x, y and heading."""
    p0 = ref.at(ref.t0).pose
    q0 = np.zeros(vehicle.dim)
    q0[:3] = p0 + np.array([offset, -offset, offset])
    return q0


# --- charts -----------------------------------------------------------------------------


@pytest.mark.parametrize(("kind", "chart"), CHARTS)
def test_chart_puts_the_world_frame_error_in_chain_form(kind, chart):
    """d/dt Phi(q_rel(t)) = G(x) N w + g0 with g0 = DPhi E xi_r, for any reference motion.

    The left side is a central difference of the chart along a world-frame motion of the
    vehicle (its own kinematics, random held controls) and an arbitrary, non-admissible
    reference motion; nothing of the chart's derivation is used on that side.
    """
    rng = np.random.default_rng(1)
    veh = tv.make_vehicle(kind)
    ch = veh.chart(chart)
    G = ChainSystem(ch.n).G
    for _ in range(20):
        q = np.r_[rng.uniform(-1, 1, 2), rng.uniform(-1.0, 1.0),
                  rng.uniform(-0.8, 0.8, veh.dim - 3)]
        w = rng.uniform(-1, 1, 2)
        ref_pose = rng.uniform(-1, 1, 3)
        ref_pose[2] = q[2] - rng.uniform(-1.0, 1.0)  # inside the local charts' domain
        ref_vel = rng.uniform(-1, 1, 3)  # world-frame (vx, vy, omega): any, even sideways

        def x_at(h, q=q, w=w, ref_pose=ref_pose, ref_vel=ref_vel):
            qh = q + h * veh.rhs(q, w) + h**2 / 2 * _second(veh, q, w)
            return ch.phi(veh.relative(qh, ref_pose + h * ref_vel))

        h = 1e-5
        lhs = (x_at(h) - x_at(-h)) / (2 * h)
        q_rel = veh.relative(q, ref_pose)
        c, s = np.cos(ref_pose[2]), np.sin(ref_pose[2])
        xi_r = np.array([c * ref_vel[0] + s * ref_vel[1], c * ref_vel[1] - s * ref_vel[0],
                         ref_vel[2]])
        x, N, g0 = ch.terms(list(q_rel), list(xi_r))
        x = np.array(x, dtype=float)
        Nm = np.array(N, dtype=float).reshape(2, 2)
        rhs = G(x) @ (Nm @ w) + np.array(g0, dtype=float)
        # central difference: truncation h^2 |x'''| / 6 and rounding 1e-16 |x| / h,
        # relative to the size of the (steeply growing, for the car) chart components
        np.testing.assert_allclose(lhs, rhs, rtol=1e-6, atol=1e-8 * (1 + np.abs(rhs).max()))
        assert abs(np.linalg.det(Nm)) > 1e-6, "the chart must make both inputs assignable"


def _second(veh, q, w):
    """q'' for held controls, by a difference of the vector field along itself."""
    e = 1e-6
    return (veh.rhs(q + e * veh.rhs(q, w), w) - veh.rhs(q - e * veh.rhs(q, w), w)) / (2 * e)


def test_chart_domains_and_relative_configuration():
    car = tv.Car(wheelbase=0.4)
    ch = car.chart()
    assert ch.in_domain(np.array([0.0, 0.0, 1.0, 1.0]))
    assert not ch.in_domain(np.array([0.0, 0.0, 1.6, 0.0]))
    assert not ch.in_domain(np.array([0.0, 0.0, 0.0, -1.6]))
    # Relative configuration: the vehicle seen from a reference at (1, 1) heading pi/2.
    q_rel = car.relative(np.array([1.0, 2.0, np.pi / 2 + 0.1, 0.3]), np.array([1, 1, np.pi / 2]))
    np.testing.assert_allclose(q_rel, [1.0, 0.0, 0.1, 0.3], atol=1e-15)


# --- the laws along world-frame simulations --------------------------------------------


@pytest.mark.parametrize(("kind", "chart"), CHARTS)
@pytest.mark.parametrize("ref_name", ["sideways", "spin", "circle"])
def test_chart_law_gives_z_equals_expm_Kt_in_the_world_frame(kind, chart, ref_name):
    """Prop. 3 through a chart: z = e^{-A x1}(Phi(q_rel) - f(alpha)) obeys z(t) = e^{Kt} z(0)."""
    # z' = K z is the unbounded law's: no limits, no angle-rate bound (the theory's model)
    tracker = tv.Tracker.for_vehicle(kind, 0.5, chart=chart, **UNBOUNDED)
    ref = tv.Reference.builtin(ref_name)
    res = tv.simulate(tracker, ref, start_near(ref, tracker.vehicle, 0.2), 3.0,
                      rtol=1e-11, atol=1e-12)
    z = tracker.z(res.t, res.q, res.alpha, res.reference.pose)
    predicted = np.stack([expm(tracker.law.K * (t - res.t[0])) @ z[0] for t in res.t])
    assert np.abs(z[-1]).max() < 0.1 * np.abs(z[0]).max()  # it did decay
    np.testing.assert_allclose(z, predicted, atol=1e-6 * np.abs(z[0]).max())


@pytest.mark.parametrize("kind", ["unicycle", "car"])
def test_the_funnel_keeps_z_equals_expm_Kt_while_the_tube_shrinks(kind):
    """A start far outside the tube: the first tube fits the error and shrinks; the law
    compensates df/dt, so z' = K z still holds exactly and the precision is met after it."""
    # z' = K z is the unbounded law's: no limits, no angle-rate bound (the theory's model)
    tracker = tv.Tracker.for_vehicle(kind, 0.1, chart="local", **UNBOUNDED)
    ref = tv.Reference.builtin("sideways")
    res = tv.simulate(tracker, ref, start_near(ref, tracker.vehicle, 0.4), 3.0,
                      rtol=1e-11, atol=1e-12)
    assert tracker.tube.schedule is not None
    a0, _, rate_a, _ = tracker.tube.size(0.0)
    assert a0 > 2 * tracker.eps and rate_a < 0  # the first tube is wider, and shrinks
    z = tracker.z(res.t, res.q, res.alpha, res.reference.pose)
    predicted = np.stack([expm(tracker.law.K * (t - res.t[0])) @ z[0] for t in res.t])
    np.testing.assert_allclose(z, predicted, atol=1e-6 * np.abs(z[0]).max())
    # the funnel closes on the target tube: f is then the tracker's own function
    alpha = np.random.default_rng(0).uniform(0, 2 * np.pi, (50, tracker.n_angles))
    np.testing.assert_allclose(tracker.transverse_value(1e3, alpha), tracker.f.value(alpha),
                               rtol=1e-12)
    assert tracker.tube.size(1e3)[2:] == (0.0, 0.0)


@pytest.mark.parametrize("ref_name", ["sideways", "spin", "figure8", "still"])
def test_se2_law_gives_exponential_z_in_the_world_frame(ref_name):
    """SE(2): z = g~ f(alpha)^-1 has z_p(t) = e^{-k1 t} z_p(0), z_th(t) = e^{-k2 t} z_th(0)."""
    # exact exponential decay is the unbounded law's: no limits, no angle-rate bound
    tracker = tv.Tracker.for_vehicle("unicycle", 0.3, gain=1.5, **UNBOUNDED)
    ref = tv.Reference.builtin(ref_name)
    q0 = start_near(ref, tracker.vehicle, 0.0) + np.array([0.4, -0.3, 2.5])  # heading off 2.5
    res = tv.simulate(tracker, ref, q0, 3.0, rtol=1e-11, atol=1e-12)
    zx, zy, zth = np.moveaxis(tracker.z(res.t, res.q, res.alpha, res.reference.pose), -1, 0)
    decay = np.exp(-1.5 * (res.t - res.t[0]))
    np.testing.assert_allclose(zx, zx[0] * decay, atol=1e-7)
    np.testing.assert_allclose(zy, zy[0] * decay, atol=1e-7)
    np.testing.assert_allclose(zth, zth[0] * decay, atol=1e-7)
    assert abs(zth[0]) > 1.0, "the start must test the global (no pi/2 limit) property"


def test_se2_function_is_transverse_with_the_analytic_determinant():
    import sympy as sp

    x, y, th = sp.symbols("x y theta")
    unicycle = tv.ControlAffineSystem([[sp.cos(th), sp.sin(th), 0], [0, 0, 1]], state=[x, y, th])
    f = tv.SE2TransverseFunction(0.2, 3.0)
    alpha = np.linspace(0, 2 * np.pi, 50)[:, None]
    H = tv.transversality_matrix(unicycle, f, alpha)
    c = 0.2 * 3.0
    expected = -(0.2**2) * 3.0 / (2 * np.sqrt(1 + c**2 * np.cos(alpha[:, 0]) ** 2))
    np.testing.assert_allclose(np.linalg.det(H), expected, rtol=1e-12)
    assert tv.certify(unicycle, f).holds


# --- precision -> tube -------------------------------------------------------------------


@pytest.mark.parametrize(("kind", "chart"), TRACKERS)
@pytest.mark.parametrize("precision", [0.05, 0.3])
def test_tube_radius_is_the_fraction_of_precision_asked(kind, chart, precision):
    """The tube's position radius, measured on a fine torus grid, is 0.9 * precision."""
    tracker = tv.Tracker.for_vehicle(kind, precision, chart=chart)
    k = tracker.n_angles
    grid = np.stack(np.meshgrid(*[np.linspace(0, 2 * np.pi, 721 if k == 1 else 181)] * k),
                    -1).reshape(-1, k)
    values = tracker.f.value(grid)
    if chart == "se2":
        radius = np.hypot(values[:, 0], values[:, 1])
    else:
        i, j = tracker.chart.position
        radius = np.hypot(values[:, i], values[:, j])
    assert radius.max() <= 0.9 * precision * (1 + 1e-9)
    assert radius.max() >= 0.9 * precision * (1 - 2e-3)  # grid resolution


# --- every vehicle on every reference ---------------------------------------------------

def loop_for(kind: str, precision: float) -> tuple[float, bool]:
    """Control rates (Hz, and whether the midpoint hold is used) that keep the bound: the
    unicycle is content with 100 Hz; the car's steering moves at tens to hundreds of rad/s
    in a tight tube, so it needs 1 kHz at precision 0.3, and at 0.1 either 5 kHz with the
    plain hold or 2 kHz with the midpoint hold (second order in the period), which is
    used here (measured: plain 1 kHz leaves the tube on ``sideways`` and blows up on
    ``line``, ``zigzag``, ``tour``; plain 2 kHz leaves the model on ``tour``; midpoint 1 kHz
    exceeds 0.1 by 0.3 % on one reference)."""
    if kind == "unicycle":
        return 100.0, False
    return (1000.0, False) if precision >= 0.2 else (2000.0, True)


@pytest.mark.parametrize("precision", [0.1, 0.3])
@pytest.mark.parametrize("ref_name", tv.BUILTIN_REFERENCES)
@pytest.mark.parametrize("kind", ["unicycle", "car"])
def test_every_vehicle_tracks_every_reference_within_precision(kind, ref_name, precision):
    rate, midpoint = loop_for(kind, precision)
    # the kinematic tracking bound is the theory's model's; the tracker is designed for the
    # loop's rate (angle steps up to 0.4 rad per sample: at 2 kHz it binds on sideways and
    # tour, and the bound still holds)
    tracker = tv.Tracker.for_vehicle(kind, precision, rate=rate, **KINEMATIC)
    ref = tv.Reference.builtin(ref_name)
    duration = 25.0 if ref.duration is None else ref.duration
    res = tv.simulate(tracker, ref, start_near(ref, tracker.vehicle, 0.1), duration,
                      rate=rate, midpoint=midpoint)
    # K = -I: after 10 s the decaying error is e^-10 ~ 5e-5 of its start.
    after = res.t >= res.t[0] + 10.0
    assert res.errors.position[after].max() <= precision
    # The recorded world-frame motion satisfies the vehicle's own constraints, recomputed
    # from chords of the trajectory. With held controls a unicycle moves on exact arcs, so
    # its residual is RK4 and rounding error. The car's steering changes within a period,
    # so its chords deviate at second order in the spacing h: about h^2 |steer_rate|^2 v
    # / L, bounded here by 1e-2 of the speeds; a skid would leave O(speed).
    residual = np.abs(tracker.vehicle.constraint_residual(res.t, res.q)).max()
    speed = max(1.0, np.abs(res.controls[..., 0]).max())
    assert residual <= (1e-9 if kind == "unicycle" else 1e-2) * speed
    if kind == "car":
        assert np.abs(res.q[:, 3]).max() < np.pi / 2
        assert np.abs(res.errors.heading).max() < np.pi / 2


# --- charts against each other, rates, batches ------------------------------------------


@pytest.mark.parametrize("chart", ["se2", "local", "global"])
@pytest.mark.parametrize("ref_name", ["still", "line", "sideways", "spin", "figure8"])
def test_unicycle_charts_all_hold_the_bound(chart, ref_name):
    tracker = tv.Tracker.for_vehicle("unicycle", 0.2, chart=chart)
    ref = tv.Reference.builtin(ref_name)
    res = tv.simulate(tracker, ref, start_near(ref, tracker.vehicle, 0.2), 20.0)
    assert res.errors.position[res.t >= 10.0].max() <= 0.2


@pytest.mark.parametrize(("kind", "rate"), [
    ("unicycle", 100.0), ("unicycle", 1000.0), ("car", 1000.0),
])
def test_sampled_data_rates_that_hold_the_bound(kind, rate):
    """Rates enough for precision 0.2 on sideways and circle, for the theory's kinematic
    model (the small car with its real limits cannot carry sideways at all: see the next
    test)."""
    for ref_name in ("sideways", "circle"):
        # the theory's kinematic model, the tracker designed for the loop's rate
        tracker = tv.Tracker.for_vehicle(kind, 0.2, rate=rate, **KINEMATIC)
        ref = tv.Reference.builtin(ref_name)
        res = tv.simulate(tracker, ref, start_near(ref, tracker.vehicle, 0.1), 20.0, rate=rate)
        assert res.errors.position[res.t >= 10.0].max() <= 0.2


def test_car_at_100_hz_is_refused_with_a_clear_error_when_it_cannot_keep_up():
    """The small car (its default limits) designed for 100 Hz cannot carry ``sideways`` in
    any tube (docs/mathematics.md section 19): feasibility says so before running, with the
    limit that binds. Run anyway, the loop keeps every limit, falls behind and reports that
    the bound was not held; it does not raise."""
    tracker = tv.Tracker.for_vehicle("car", 0.1)
    assert tracker.rate == 100.0
    ref = tv.Reference.builtin("sideways")
    # sideways slides at a constant body twist: its first 5 s say what the rest would
    feasible = tracker.feasibility(ref, duration=5.0)
    assert np.isinf(feasible.required)
    with pytest.raises(tv.ParameterError, match="cannot carry this reference within its "
                                                 "limits at any precision"):
        feasible.check(0.1, "this car")
    res = tv.simulate(tracker, ref, start_near(ref, tracker.vehicle, 0.4), 20.0, rate=100.0)
    metrics = res.metrics(transient=10.0)
    lim = tracker.vehicle.limits
    assert not any(metrics["limit_violations"].values())
    assert np.abs(res.commanded[:, 0]).max() <= lim.max_speed * (1 + 1e-9)
    assert np.abs(res.commanded[:, 1]).max() <= lim.max_steer_rate * (1 + 1e-9)
    # the speed's changes, from rest before the first sample
    assert (np.abs(np.diff(res.commanded[:, 0], prepend=0.0)).max() * 100.0
            <= lim.max_accel * (1 + 1e-9))
    assert np.abs(res.q[:, 3]).max() <= lim.max_steer * (1 + 1e-9)
    assert metrics["status"] == "not held" and "above the bound" in metrics["status_reason"]
    assert res.errors.position[-1] > 1.0


def test_a_batch_runs_as_arrays_and_equals_single_runs():
    # the theory's kinematic model: with acceleration limits a robot's command depends on
    # the batch it runs in (reported; the limited case is tested in tests/test_bounded.py)
    tracker = tv.Tracker.for_vehicle("unicycle", 0.2, **KINEMATIC)
    rng = np.random.default_rng(3)
    q0 = np.column_stack([rng.uniform(-1, 1, (5, 2)), rng.uniform(-3, 3, 5)])
    batch = tv.simulate(tracker, "figure8", q0, 5.0, rate=200.0)
    assert batch.q.shape == (1001, 5, 3) and batch.alpha.shape == (1001, 5, 1)
    for i in (0, 4):
        single = tv.simulate(tracker, "figure8", q0[i], 5.0, rate=200.0)
        np.testing.assert_allclose(batch.q[:, i], single.q, rtol=0, atol=1e-12)


def test_step_advances_alpha_with_the_held_rate_over_irregular_periods():
    # the stepping rule of the unbounded law: no acceleration limit ties a step's command to
    # the previous one (the limited case is tested in tests/test_bounded.py)
    tracker = tv.Tracker.for_vehicle("car", 0.3, **KINEMATIC)
    ref = tv.Reference.builtin("circle")
    q = np.array([0.1, -0.1, 0.1, 0.0])
    times = [0.0, 0.013, 0.02, 0.05]
    tracker.step(times[0], q, ref.at(times[0]))
    for t_prev, t in itertools.pairwise(times):
        alpha_prev = tracker.alpha.copy()
        _, alpha_dot = tracker.controls(t_prev, q, alpha_prev, ref.at(t_prev))
        w = tracker.step(t, q, ref.at(t))
        np.testing.assert_allclose(tracker.alpha, alpha_prev + alpha_dot * (t - t_prev))
        np.testing.assert_allclose(w, tracker.controls(t, q, tracker.alpha, ref.at(t))[0])
    with pytest.raises(tv.ParameterError, match="before"):
        tracker.step(0.01, q, ref.at(0.01))


def test_step_with_a_hold_gives_the_controls_of_the_hold_midpoint():
    # the stepping rule of the unbounded law: no acceleration limit ties a step's command to
    # the previous one (the limited case is tested in tests/test_bounded.py)
    tracker = tv.Tracker.for_vehicle("car", 0.3, **KINEMATIC)
    ref = tv.Reference.builtin("circle")
    q = np.array([0.1, -0.1, 0.1, 0.05])
    hold = 0.01
    w = tracker.step(0.0, q, ref.at(0.0), hold=hold)
    alpha = tracker.alpha.copy()
    # by hand: the controls of t predict the car, the angles and the reference h/2 ahead
    w0, rate0 = tracker.controls(0.0, q, alpha, ref.at(0.0))
    q_mid = q + hold / 2 * tracker.vehicle.rhs(q, w0)
    ref_mid = ref.at(hold / 2)  # the circle's body twist is constant: exact
    w_mid, rate_mid = tracker.controls(hold / 2, q_mid, alpha + rate0 * hold / 2, ref_mid)
    np.testing.assert_allclose(w, w_mid, rtol=1e-12)
    tracker.step(hold, q, ref.at(hold), hold=hold)
    np.testing.assert_allclose(tracker.alpha, alpha + rate_mid * hold, rtol=1e-12)


def test_predict_pose_follows_a_constant_body_twist_exactly():
    for name in ("circle", "line", "still"):
        ref = tv.Reference.builtin(name)
        state = ref.at(np.array([1.0, 3.0]))
        pose, twist = tv.trackers.reference_arrays(state)
        np.testing.assert_allclose(tv.trackers.predict_pose(pose, twist, 0.37),
                                   ref.at(np.array([1.37, 3.37])).pose, atol=1e-12)
        np.testing.assert_allclose(tv.trackers.predict_pose(pose[0], twist[0], 0.37),
                                   ref.at(1.37).pose, atol=1e-12)


def test_the_midpoint_loop_is_tracker_step_with_a_hold_and_second_order():
    # the orders of the unbounded law's sampled loops against its continuous one: the
    # theory's model, no angle-rate bound
    tracker = tv.Tracker.for_vehicle("car", 0.3, **UNBOUNDED)
    ref = tv.Reference.builtin("circle")
    q0 = np.array([0.05, -0.05, 0.05, 0.0])
    alpha0 = tracker.initial_alpha_for(ref, q0)
    res = tv.simulate(tracker, ref, q0, 0.5, rate=100.0, midpoint=True, alpha0=alpha0)
    tracker.reset(alpha0)
    states = ref.at(res.t)
    for i in range(len(res.t)):
        w = tracker.step(res.t[i], res.q[i], states.as_array()[i], hold=0.01)
        np.testing.assert_allclose(w, res.commanded[i], rtol=1e-9, atol=1e-12)
    # against the continuous loop: halving the period quarters the midpoint loop's error
    # and only halves the plain one's
    exact = tv.simulate(tracker, ref, q0, 1.0, alpha0=alpha0).q[-1]
    err = {(rate, mid): np.abs(tv.simulate(tracker, ref, q0, 1.0, rate=rate, midpoint=mid,
                                           alpha0=alpha0).q[-1] - exact).max()
           for rate in (100.0, 200.0) for mid in (False, True)}
    assert err[100.0, True] / err[200.0, True] > 3.0
    assert err[100.0, False] / err[200.0, False] < 2.5
    assert err[200.0, True] < 0.2 * err[200.0, False]


def test_result_csv_round_trip(tmp_path):
    tracker = tv.Tracker.for_vehicle("car", 0.3)
    res = tv.simulate(tracker, "line", [0.1, -0.1, 0.1, 0.0], 2.0, rate=1000.0)
    path = tmp_path / "trajectory.csv"
    res.to_csv(path)
    table = np.genfromtxt(path, delimiter=",", names=True)
    assert table.dtype.names[:7] == ("t", "x", "y", "theta", "steer", "v", "steer_rate")
    np.testing.assert_array_equal(table["t"], res.t)
    np.testing.assert_array_equal(table["steer_rate"], res.controls[:, 1])
    np.testing.assert_array_equal(table["ref_theta"], res.reference.pose[:, 2])
    np.testing.assert_array_equal(table["alpha_2"], res.alpha[:, 1])


def test_actuator_limits_saturate_and_are_reported():
    """A transverse tracker commands nothing beyond its vehicle's limits (by design, not by
    clipping): the plant's saturation never acts, in a sampled loop and in the continuous
    one (where the command is the law's own output), though the unbounded law would break
    the limits on this run."""
    veh = tv.Unicycle(max_speed=0.5, max_turn_rate=2.0)
    tracker = tv.Tracker.for_vehicle(veh, 0.2)
    for rate in (200.0, None):
        res = tv.simulate(tracker, "sideways", [0.3, -0.3, 0.5], 5.0, rate=rate)
        np.testing.assert_array_equal(res.commanded, res.controls)
        metrics = res.metrics()
        assert metrics["saturated_fraction"] == 0
        # the controls' limits; the sampled loop keeps the accelerations' (here the wheels')
        # too, which the continuous loop cannot see
        checked = ("max_speed", "max_turn_rate", "max_wheel_speed",
                   *(("max_wheel_accel",) if rate else ()))
        assert {name: metrics["limit_violations"][name] for name in checked} == dict.fromkeys(
            checked, 0)
        assert np.abs(res.controls[:, 0]).max() <= 0.5 * (1 + 1e-9)
        assert np.abs(res.controls[:, 1]).max() <= 2.0 * (1 + 1e-9)
        # not vacuous: the unbounded law, on the same states, asks for more than both limits
        ff, fb = tracker.split(res.t, res.q, res.alpha, *tv.trackers.reference_arrays(
            res.reference))
        unbounded = ff + fb
        assert np.abs(unbounded[:, 0]).max() > 0.5 and np.abs(unbounded[:, 1]).max() > 2.0


@pytest.mark.parametrize(("make", "match"), [
    (lambda: tv.Tracker.for_vehicle("car", 0.0), "precision"),
    (lambda: tv.Tracker.for_vehicle("car", -1.0), "precision"),
    (lambda: tv.Tracker.for_vehicle("boat", 0.2), "unknown vehicle 'boat'"),
    (lambda: tv.Tracker.for_vehicle("car", 0.2, chart="se2"), "unicycle"),
    (lambda: tv.Tracker.for_vehicle("unicycle", 0.2, chart="polar"), "polar"),
    (lambda: tv.Tracker.for_vehicle("unicycle", 0.2, steer_bound=0.3), "steer_bound"),
    (lambda: tv.Tracker.for_vehicle("car", 0.2, heading_bound=2.0), "heading_bound"),
    (lambda: tv.Tracker.for_vehicle("car", 0.2, wheelbase=0.0), "wheelbase"),
    (lambda: tv.Unicycle(max_speed=-1.0), "max_speed|v"),
    (lambda: tv.Reference.builtin("hover"), "hover"),
    (lambda: tv.simulate(tv.Tracker.for_vehicle("car", 0.2), "line", [0, 0, 0, 1.6], 1.0),
     "steer"),
    (lambda: tv.simulate(tv.Tracker.for_vehicle("car", 0.2), "line", [0, 0, 2.0, 0.0], 1.0),
     "theta - theta_r"),
    (lambda: tv.simulate(tv.Tracker.for_vehicle("car", 0.2), "line", [0, 0, 0], 1.0),
     "trailing dimension 4"),
    (lambda: tv.simulate(tv.Tracker.for_vehicle("unicycle", 0.2), "line", [0, np.nan, 0], 1.0),
     "nan"),
    (lambda: tv.simulate(tv.Tracker.for_vehicle("unicycle", 0.2), "tour", [0, 0, 0], 100.0),
     "past the reference's end"),
    (lambda: tv.simulate(tv.Tracker.for_vehicle("unicycle", 0.2), "line", [0, 0, 0], 1.0,
                         rate=0.0), "rate"),
])
def test_bad_input_raises_one_transverse_error_naming_the_value(make, match):
    with pytest.raises(tv.TransverseError, match=match):
        make()


def test_the_global_unicycle_trackers_accept_any_heading_but_the_local_chart_does_not():
    ref = tv.Reference.builtin("line")
    q0 = [0.0, 0.0, 3.0]  # facing backwards
    for chart in ("se2", "global"):
        res = tv.simulate(tv.Tracker.for_vehicle("unicycle", 0.2, chart=chart), ref, q0, 15.0)
        assert res.errors.position[res.t >= 10].max() <= 0.2
    with pytest.raises(tv.DomainError, match="local chart"):
        tv.simulate(tv.Tracker.for_vehicle("unicycle", 0.2, chart="local"), ref, q0, 15.0)


def test_leaving_the_chart_domain_mid_run_is_an_error_not_a_result():
    # At 5 Hz the local chart's heading error passes pi/2, where tan stays finite and the
    # law silently runs with the wrong sign; the run must say so. The theory's kinematic
    # model, the tracker designed for 100 Hz (measured: one designed for 5 Hz, whose angles
    # move at most 0.4 rad per sample, holds the bound here, and so does the default robot)
    tracker = tv.Tracker.for_vehicle("unicycle", 0.2, chart="local", funnel_rate=None,
                                     **KINEMATIC)
    with pytest.raises(tv.DomainError, match="local chart's domain"):
        tv.simulate(tracker, "circle", [-1.0, 1.0, 1.3], 20.0, rate=5.0)


def test_durations_respect_the_start_time_and_whole_periods():
    tracker = tv.Tracker.for_vehicle("unicycle", 0.2)
    ref = tv.Reference.builtin("tour")
    res = tv.simulate(tracker, ref, [0.0, 0.0, 0.0], t0=30.0, rate=10.0)
    assert res.t[0] == 30.0 and res.t[-1] == pytest.approx(ref.t0 + ref.duration)
    res = tv.simulate(tracker, ref, [0.0, 0.0, 0.0], 10.06, rate=10.0)
    assert res.t[-1] == pytest.approx(10.0)  # never past the duration asked


def test_each_robot_of_a_batch_has_its_own_funnel():
    """Robots with different initial errors, run together, move as if run alone (to the
    interpolation of their first tube) and each meets the precision."""
    # batch equals single runs for the theory's kinematic model (see the batch test above),
    # the tracker designed for the loop's rate
    tracker = tv.Tracker.for_vehicle("car", 0.3, rate=1000.0, **KINEMATIC)
    q0 = np.array([[0.1, -0.1, 0.1, 0.0], [1.2, 0.8, 0.3, 0.0], [-0.6, 0.2, -0.2, 0.0]])
    batch = tv.simulate(tracker, "circle", q0, 15.0, rate=1000.0)
    assert np.ndim(tracker.tube.schedule[1]) == 1  # one schedule per robot
    assert batch.errors.position[batch.t >= 10.0].max() <= 0.3
    alone = tv.simulate(tracker, "circle", q0[0], 15.0, rate=1000.0)
    assert tracker.tube.schedule is None  # robot 0 starts inside the tube: no funnel alone
    # In the batch robot 0's first tube is interpolated at a radius below the table's
    # first point, i.e. the target tube itself: it runs exactly as alone.
    np.testing.assert_allclose(batch.q[:, 0], alone.q, atol=1e-9)
