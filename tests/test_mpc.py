"""The CasADi MPC baseline: convergence, hard input bounds, its local minima, its refusals.

Short sampled-data runs at 20 Hz (the MPC's dt is 0.05 s, one control period); the whole
file takes a few seconds.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

import transverse as tv
from transverse.baselines.mpc import MPCSolverError, MPCTracker

RATE = 20.0


def run(tracker, reference, q0, duration, rate=RATE, **kwargs):
    return tv.simulate(tracker, reference, np.asarray(q0, dtype=float), duration, rate,
                       **kwargs)


def smallest_curvature_at_rest(tracker: MPCTracker, lateral: float) -> float:
    """Smallest eigenvalue of the Hessian, in the controls, of the MPC's horizon cost at the
    plan u = 0, for a robot parked ``lateral`` metres beside a ``still`` reference.

    The cost rebuilt independently (single shooting, same RK4, same weights): positive means
    u = 0 is a strict local minimum of the horizon problem, which a local solver warm-started
    there keeps forever.
    """
    N, h = tracker.horizon, tracker.dt
    w_p, w_th, w_u, w_du = tracker.weights
    U = ca.SX.sym("U", 2, N)
    x = ca.vertcat(0.0, lateral, 0.0)
    cost, last = 0, ca.DM.zeros(2)

    def f(s, c):
        return ca.vertcat(c[0] * ca.cos(s[2]), c[0] * ca.sin(s[2]), c[1])

    for k in range(N):
        u = U[:, k]
        k1 = f(x, u)
        k2 = f(x + h / 2 * k1, u)
        k3 = f(x + h / 2 * k2, u)
        k4 = f(x + h * k3, u)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        c = tracker.terminal if k == N - 1 else 1.0
        cost += (c * (w_p * ca.sumsqr(x[:2]) + w_th * (1 - ca.cos(x[2])))
                 + w_u * ca.sumsqr(u) + w_du * ca.sumsqr(u - last))
        last = u
    hess = ca.Function("curvature", [U], [ca.hessian(cost, ca.vec(U))[0]])(np.zeros((2, N)))
    return float(np.linalg.eigvalsh(np.array(hess)).min())


# --- tracking -------------------------------------------------------------------------------


@pytest.mark.parametrize("rate", [RATE, 10.0])
def test_converges_on_a_circle_from_an_offset_start(rate):
    """0.3 m outside the circle and 0.3 rad off: after 5 s the error is below 1e-3 m.

    Why so small a bound: the circle is a unicycle motion and the MPC's feedforward u_r is
    its exact (v_r, omega_r), so zero error is the global minimum (zero) of every horizon's
    cost and an equilibrium of the closed loop; the MPC's model is the plant's, up to RK4 at
    0.05 s against RK4 at 1 ms with the same held controls (omega dt = 0.0125 rad, an error
    of order v dt (omega dt)^4 ~ 1e-9 m a step). What remains after the transient is its
    exponential tail and the solver's tolerance: measured 1e-5 m at 5 s and 1e-9 m at
    10 s, so 1e-3 m leaves a hundredfold margin. At 10 Hz the warm start shifts by two of
    the MPC's intervals and the same holds.
    """
    ref = tv.Reference.builtin("circle")
    tracker = MPCTracker(ref)
    result = run(tracker, ref, [0.0, -0.3, 0.3], 10.0, rate)
    after = result.t >= 5.0
    assert result.errors.position[0] == pytest.approx(0.3)
    assert result.errors.position[after].max() < 1e-3
    assert np.abs(result.errors.heading[after]).max() < 1e-3
    assert tracker.failures == 0
    # The warm start at work: after the transient a step takes a few Newton iterations.
    assert np.mean(np.array(tracker.iterations)[after]) <= 4
    assert result.alpha.shape == (len(result.t), 0)


class _Spy:
    """The tracker's NLP solver, recording the raw solutions (before the final clip)."""

    def __init__(self, nlp):
        self.nlp, self.raw = nlp, []

    def __call__(self, **kwargs):
        sol = self.nlp(**kwargs)
        self.raw.append(np.asarray(sol["x"]).ravel().copy())
        return sol

    def stats(self):
        return self.nlp.stats()


@pytest.mark.parametrize(("name", "params", "q0"), [
    # 1.4 m off and facing away: the transient asks for full speed and full turn
    ("circle", {}, [-1.0, -1.0, np.pi]),
    # 1 m/s along x against a speed bound of 0.8: the reference asks for more for ever
    ("line", {"speed": 1.0}, [0.0, 0.3, 0.3]),
])
def test_the_input_bounds_hold_on_a_reference_that_asks_for_more(name, params, q0):
    ref = tv.Reference.builtin(name, **params)
    tracker = MPCTracker(ref, max_speed=0.8, max_turn_rate=0.6)
    spy = _Spy(tracker._nlp)
    tracker._nlp = spy
    result = run(tracker, ref, q0, 8.0)
    bound = np.array([0.8, 0.6])
    for controls in (result.controls, result.commanded):
        assert np.all(np.abs(controls) <= bound + 1e-12)
    # the solver itself meets them (the final clip is for its tolerance only), ...
    raw = np.array(spy.raw).reshape(len(spy.raw), -1, 5)[..., :2]
    assert np.all(np.abs(raw) <= bound + 1e-7)
    # ... and they are active, or the test would show nothing
    assert np.all(np.abs(result.controls).max(axis=0) >= bound - 1e-6)
    assert np.mean(np.abs(result.controls[:, 0]) >= 0.8 - 1e-6) > 0.5
    assert tracker.failures == 0


def test_the_vehicles_wheel_speeds_and_accelerations_are_constraints_of_the_horizon():
    """A drive whose wheels top out at 0.6 m/s and 0.25 m/s^2, on a track of 0.4 m: the box
    alone (0.8 m/s, 0.6 rad/s, the MPC's own bounds) would allow |v| + 0.2 |omega| = 0.92."""
    robot = tv.Unicycle(limits=tv.Limits(max_wheel_speed=0.6, max_wheel_accel=0.25,
                                         wheel_track=0.4))
    ref = tv.Reference.builtin("circle")
    tracker = MPCTracker(ref, robot, max_speed=0.8, max_turn_rate=0.6)
    spy = _Spy(tracker._nlp)
    tracker._nlp = spy
    result = run(tracker, ref, [-1.0, -1.0, np.pi], 6.0)
    w = result.commanded
    rim = np.abs(w[:, 0]) + 0.2 * np.abs(w[:, 1])
    assert np.all(rim <= 0.6 * (1 + 1e-12))
    rim_rate = (np.abs(np.diff(w[:, 0])) + 0.2 * np.abs(np.diff(w[:, 1]))) * RATE
    assert np.all(rim_rate <= 0.25 * (1 + 1e-9))
    # active, or the test would show nothing
    assert rim.max() >= 0.6 - 1e-6 and rim_rate.max() >= 0.25 - 1e-6
    # the solver's own plans meet them over the whole horizon: constraints, not a clip
    raw = np.array(spy.raw).reshape(len(spy.raw), -1, 5)[..., :2]
    assert np.all(np.abs(raw[..., 0]) + 0.2 * np.abs(raw[..., 1]) <= 0.6 + 1e-6)
    steps = np.abs(np.diff(raw, axis=1))
    assert np.all(steps[..., 0] + 0.2 * steps[..., 1] <= 0.25 * tracker.dt + 1e-6)
    assert result.metrics()["limit_violations"] == {"max_wheel_speed": 0, "max_wheel_accel": 0}
    assert tracker.describe()["constraints"] == ["|v +- omega 0.2| <= 0.6 m/s",
                                                 "|v' +- omega' 0.2| <= 0.25 m/s^2"]
    assert tracker.failures == 0


def test_the_first_step_of_a_run_is_not_rate_limited_and_the_next_are():
    # The first command may be anything within the box (the plant's previous command is
    # unknown: it starts at the feedforward); after it each step changes v by at most
    # max_accel / rate. 1 m behind a 1 m/s line, the MPC wants to catch up.
    robot = tv.Unicycle(limits=tv.Limits(max_accel=0.5))
    ref = tv.Reference.builtin("line", speed=1.0)
    tracker = MPCTracker(ref, robot)
    result = run(tracker, ref, [-1.0, 0.0, 0.0], 4.0)
    v = result.commanded[:, 0]
    assert v[0] > 1.0  # more than the feedforward, at once
    dv = np.abs(np.diff(v))
    assert np.all(dv <= 0.5 / RATE * (1 + 1e-9))
    assert dv.max() >= 0.5 / RATE * (1 - 1e-6)


@pytest.mark.parametrize("heading", [0.0, 1e-3])
def test_still_from_a_lateral_offset_measured_behaviour(heading):
    """Parked 0.3 m beside a still reference: the MPC never reaches it.

    What happens, measured. The horizon cost's Hessian in the controls at the plan u = 0 is
    positive for lateral offsets below e* ~ 0.14 m (horizon 1 s, default weights) and
    indefinite above: a parallel-parking manoeuvre pays off in one horizon only from far
    enough. Below e*, u = 0 is a strict local minimum: Brockett's obstruction shows up in
    an MPC as a dead zone of stationary plans, not as a theorem it escapes.

    * Exactly beside it, heading 0: the problem is symmetric, the gradient at u = 0 is
      exactly zero, and Ipopt's iterates keep the symmetry: the robot never moves, error
      0.3 m for ever, although u = 0 is a saddle there.
    * With the symmetry broken (heading 1e-3 rad) the MPC manoeuvres (up to |v| ~ 1.7 m/s,
      |omega| ~ 2.9 rad/s), reduces the error by a factor of four, and parks for good at
      0.074 m, inside the dead zone, heading aligned.
    """
    ref = tv.Reference.builtin("still")
    tracker = MPCTracker(ref)
    result = run(tracker, ref, [0.0, 0.3, heading], 10.0)
    # e* lies between 0.14 m and 0.15 m
    assert smallest_curvature_at_rest(tracker, 0.14) > 0 > smallest_curvature_at_rest(
        tracker, 0.15)
    final = result.errors.position[-1]
    tail = result.t >= 8.0
    assert tracker.failures == 0
    if heading == 0.0:
        assert np.all(result.controls == 0.0)
        assert np.all(result.errors.position == pytest.approx(0.3, abs=1e-12))
        assert smallest_curvature_at_rest(tracker, 0.3) < 0  # a saddle it does not leave
    else:
        assert np.abs(result.controls).max() > 1.0  # it did manoeuvre
        assert 0.05 < final < 0.14
        assert smallest_curvature_at_rest(tracker, final) > 0  # parked at a local minimum
        assert np.ptp(result.errors.position[tail]) < 1e-6
        assert np.abs(result.controls[tail]).max() < 1e-3
        assert abs(result.errors.heading[-1]) < 1e-3


def test_the_preview_stops_at_a_finite_references_end():
    ref = tv.Reference.builtin("tour")  # 40 s long: a loop, then 3 s stopped
    tracker = MPCTracker(ref)
    times = tracker._preview_times(39.9, tracker.horizon)
    assert times.max() == 40.0 and times[0] == 39.9
    x, y, th = ref.at(35.0).pose
    behind = [x - 0.1 * np.cos(th), y - 0.1 * np.sin(th), th]  # along the heading: reachable
    result = run(tracker, ref, behind, 5.0, t0=35.0)
    assert result.t[-1] == pytest.approx(40.0)
    assert tracker.failures == 0
    assert result.errors.position[-1] < 1e-3


def test_a_run_is_reproducible_and_reset_forgets_the_warm_start():
    ref = tv.Reference.builtin("figure8")
    tracker = MPCTracker(ref)
    first = run(tracker, ref, [0.1, -0.2, 0.5], 2.0)
    assert tracker._plan is not None and len(tracker.solve_times) == len(first.t)
    second = run(tracker, ref, [0.1, -0.2, 0.5], 2.0)  # start() clears the previous plan
    np.testing.assert_array_equal(first.q, second.q)
    tracker.reset()
    assert tracker._plan is None and tracker.failures == 0 and tracker.solve_times == []
    # Tracker.step: the interface a real control loop calls
    w = tracker.step(0.0, [0.1, -0.2, 0.5], ref.at(0.0))
    np.testing.assert_allclose(w, first.controls[0], rtol=1e-9, atol=1e-12)


def test_describe():
    tracker = MPCTracker("circle", horizon=10, dt=0.1, max_speed=1.5, max_turn_rate=2.0,
                         weights=(5.0, 2.0, 0.5, 0.2))
    d = tracker.describe()
    assert d["controller"] == "mpc"
    assert d["horizon"] == 10 and d["dt"] == 0.1
    assert d["weights"] == {"position": 5.0, "heading": 2.0, "controls": 0.5,
                            "control_rate": 0.2}
    assert d["bounds"] == {"v": 1.5, "omega": 2.0}
    assert d["solver"].startswith("ipopt")
    # a vehicle with tighter actuators bounds the MPC further
    slow = MPCTracker("circle", tv.Unicycle(max_speed=0.5), max_speed=1.5)
    assert slow.describe()["bounds"] == {"v": 0.5, "omega": 4.0}


# --- solver failures ------------------------------------------------------------------------


def test_a_failed_step_applies_the_previous_plan_shifted_and_is_counted(monkeypatch):
    ref = tv.Reference.builtin("circle")
    tracker = MPCTracker(ref)
    converged = tracker._converged
    calls = []

    def fails_after_five(stats, sol, w):
        calls.append(None)
        return len(calls) <= 5 and converged(stats, sol, w)

    monkeypatch.setattr(tracker, "_converged", fails_after_five)
    q = np.array([0.0, -0.3, 0.3])
    for k in range(5):
        tracker.step(k / RATE, q, ref.at(k / RATE))
    plan = tracker._plan[1].reshape(-1, 5)
    # the next two steps fall back on that plan, shifted by one and by two intervals
    for k, expected in ((5, plan[1, :2]), (6, plan[2, :2])):
        w = tracker.step(k / RATE, q, ref.at(k / RATE))
        np.testing.assert_allclose(w, expected, rtol=1e-12)
    assert tracker.failures == 2


def test_a_failure_on_the_first_step_raises(monkeypatch):
    tracker = MPCTracker("circle")
    monkeypatch.setattr(tracker, "_converged", lambda stats, sol, w: False)
    with pytest.raises(MPCSolverError, match="first step") as info:
        run(tracker, "circle", [0.0, -0.3, 0.3], 1.0)
    assert isinstance(info.value, tv.TransverseError)


def test_the_sqp_solver_option_tracks_a_reachable_reference():
    tracker = MPCTracker("circle", solver="sqpmethod")
    result = run(tracker, "circle", [0.0, -0.3, 0.3], 8.0)
    assert result.errors.position[result.t >= 5.0].max() < 1e-3
    assert tracker.describe()["solver"] == "sqpmethod/qrqp, gauss-newton Hessian"


# --- refusals -------------------------------------------------------------------------------


def test_a_continuous_run_is_refused():
    with pytest.raises(tv.ParameterError, match="sampled-data"):
        tv.simulate(MPCTracker("circle"), "circle", [0.0, 0.0, 0.0], 1.0, rate=None)


def test_a_batch_is_refused():
    tracker = MPCTracker("circle")
    with pytest.raises(tv.ParameterError, match=r"one robot.*batch of 2"):
        run(tracker, "circle", np.zeros((2, 3)), 1.0)
    with pytest.raises(tv.ParameterError, match="one optimisation problem per robot"):
        tracker.step(0.0, np.zeros((3, 3)), tv.Reference.builtin("circle").at(0.0))


def test_another_reference_than_the_previewed_one_is_refused():
    tracker = MPCTracker("circle")
    with pytest.raises(tv.ParameterError, match="build the MPC with the run's reference"):
        run(tracker, tv.Reference.builtin("still", x=1.0), [0.0, 0.0, 0.0], 1.0)


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"horizon": 0}, "horizon"),
    ({"horizon": -3}, "horizon"),
    ({"horizon": 2.5}, "horizon"),
    ({"horizon": True}, "horizon"),
    ({"dt": 0.0}, "dt"),
    ({"dt": -0.05}, "dt"),
    ({"dt": float("nan")}, "dt"),
    ({"max_speed": 0.0}, "max_speed"),
    ({"max_turn_rate": -1.0}, "max_turn_rate"),
    ({"weights": (1.0, 1.0, 1.0)}, "weights"),
    ({"weights": (0.0, 1.0, 1.0, 1.0)}, "weights"),
    ({"weights": (1.0, -1.0, 1.0, 1.0)}, "weights"),
    ({"weights": "heavy"}, "weights"),
    ({"terminal": 0.5}, "terminal"),
    ({"solver": "snopt"}, "solver"),
    ({"hessian": "bfgs"}, "hessian"),
    ({"precision": 0.0}, "precision"),
])
def test_bad_parameters(kwargs, match):
    with pytest.raises(tv.ParameterError, match=match):
        MPCTracker("circle", **kwargs)


def test_bad_reference_or_vehicle():
    with pytest.raises(tv.ParameterError, match="unknown reference"):
        MPCTracker("nowhere")
    with pytest.raises(tv.ParameterError, match="reference must be"):
        MPCTracker(42)
    with pytest.raises(tv.ParameterError, match="unicycle"):
        MPCTracker("circle", tv.make_vehicle("car"))
