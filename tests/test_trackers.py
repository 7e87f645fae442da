"""The trackers' house: one interface, the tube in time, the compiled one-robot paths.

What is checked: every tracker, classical ones included, implements the whole interface; the
compiled one-robot path of each transverse tracker is its law (against the array path, and
against law (17) and the SE(2) law written as matrices, at random states, tube sizes and
tube rates); a moving tube keeps the SE(2) error exactly exponential; the tube's rates are
the derivatives of its sizes; the initial angles are no worse than a fine grid's best.
"""

from __future__ import annotations

import inspect

import numpy as np
import pytest
from scipy.linalg import expm

import transverse as tv
from transverse import baselines
from transverse.feedback.chain import chain_shift
from transverse.functions.torus import torus_grid
from transverse.functions.tube import dilation_exponents
from transverse.systems import ChainSystem
from transverse.trackers import ChartTracker, SE2Tracker, Tracker, TransverseTracker

RNG_SEED = 7
#: the theory's unbounded law: the kinematic model (no vehicle limits) and no bound on the
#: angles' rate, so that the tracker's output is u_ff + u_fb (the limited case is tested in
#: tests/test_bounded.py)
UNBOUNDED = {"limits": tv.Limits.unlimited(), "max_angle_step": 1e9}
CHARTS = [("unicycle", "local", {}), ("unicycle", "global", {}), ("car", "local", {}),
          ("car", "local", {"wheelbase": 0.3}), ("unicycle-trailers", None, {})]


# --- the interface ----------------------------------------------------------------------

def test_every_tracker_implements_the_whole_interface():
    classes = [ChartTracker, SE2Tracker, *(getattr(baselines, name) for name in
                                           baselines.__all__
                                           if name.endswith("Tracker")
                                           and name not in ("BaselineTracker",
                                                            "RobotFrameTracker"))]
    assert len(classes) == 7
    for cls in classes:
        assert issubclass(cls, Tracker), cls
        assert not inspect.isabstract(cls), (cls, cls.__abstractmethods__)
    for cls in classes[2:]:  # classical trackers have no tube and no transverse function
        assert not issubclass(cls, TransverseTracker)
        assert not hasattr(cls, "tube") and not hasattr(cls, "eps")


def test_a_step_at_a_non_finite_time_is_refused():
    tracker = tv.Tracker.for_vehicle("unicycle", 0.2)
    ref = tv.Reference.builtin("circle").at(0.0)
    for t in (np.nan, np.inf):
        with pytest.raises(tv.NonFiniteError, match="step time"):
            tracker.step(t, [0.0, 0.0, 0.0], ref)
    with pytest.raises(tv.NonFiniteError, match="configuration q"):
        tracker.step(0.0, [0.0, np.nan, 0.0], ref)
    assert tracker.alpha is None  # nothing was started by the refused calls


# --- the compiled one-robot paths -------------------------------------------------------

def random_states(tracker, rng, count):
    """Configurations inside the chart's domain, reference samples, angles, tube sizes."""
    veh = tracker.vehicle
    for _ in range(count):
        pose = np.r_[rng.uniform(-2, 2, 2), rng.uniform(-4, 4)]
        q = np.zeros(veh.dim)
        q[:2] = pose[:2] + rng.uniform(-0.5, 0.5, 2)
        q[2:] = pose[2] + rng.uniform(-0.6, 0.6, veh.dim - 2)  # headings near the ref's
        if veh.kind == "car":
            q[3] = rng.uniform(-0.6, 0.6)  # steering is relative already
        twist = rng.uniform(-1, 1, 3)
        alpha = rng.uniform(0, 2 * np.pi, tracker.n_angles)
        scale = np.exp(rng.uniform(-0.7, 0.7, 2))
        size = (tracker.eps * scale[0], tracker.eps * tracker.eta * scale[1],
                *rng.uniform(-1, 1, 2))
        yield q, pose, twist, alpha, size


def with_size(tracker, size):
    """The tracker's tube forced to ``size`` (as a funnel would set it), for one call."""
    tracker.tube.size = lambda t, size=size: tuple(float(v) for v in size)


@pytest.mark.parametrize(("kind", "chart", "params"), CHARTS)
def test_the_compiled_chart_path_is_law_17(kind, chart, params):
    """The one-robot path (compiled from chart_controls), both of its parts, against (a) the
    array path and (b) law (17) as matrices, split as in docs/mathematics.md section 19:
    H U_fb = e^{A x1} K e^{-A x1} x~ and H U_ff = g0_1 A x~ - g0 + df/dt, so that
    H (U_ff + U_fb) = e^{A x1} (K + g0_1 A) e^{-A x1} x~ - g0 + df/dt, with
    H = [g1(f) | g2 | -df/dalpha] and u = N w, f = D(a, b) f_unit and df/dt =
    f (p a'/a + q b'/b), all built here from the chart and the function's own values; and
    (c) the tracker's output is u_ff + u_fb where nothing bounds it."""
    # the unbounded law of the theory (the kinematic model, no angle-rate bound)
    tracker = tv.Tracker.for_vehicle(kind, 0.3, chart=chart, gain=0.7, **UNBOUNDED, **params)
    assert tracker._kernel is not None
    ch, n = tracker.chart, tracker.chart.n
    A = chain_shift(n)
    K = -0.7 * np.eye(n)
    p, qe = (np.array(e, dtype=float) for e in dilation_exponents(n))
    rng = np.random.default_rng(RNG_SEED)
    m = tracker.vehicle.n_controls
    for q, pose, twist, alpha, size in random_states(tracker, rng, 25):
        with_size(tracker, size)
        out = tracker.split_one(tuple(map(float, size)), q, alpha, pose, twist)  # the kernel
        assert out is not None
        half = len(out) // 2
        compiled = np.array(out[:half]), np.array(out[half:])
        arrays = tracker.split(np.zeros(1), q[None], alpha[None], pose[None],
                               twist[None])  # the array path (a batch of one)
        for part, part_arr in zip(compiled, arrays, strict=True):  # ff, then fb
            for sl in (slice(None, m), slice(m, None)):  # controls, angle rates
                np.testing.assert_allclose(part[sl], part_arr[0, sl], rtol=1e-12,
                                           atol=1e-12 * np.abs(part[sl]).max())
        ff, fb = compiled
        w, alpha_dot = tracker.evaluate(0.0, q, alpha, pose, twist)
        np.testing.assert_array_equal(np.r_[w, alpha_dot], ff + fb)  # s = 1: nothing binds
        x, N, g0 = (np.array(v, dtype=float) for v in ch.terms(
            list(tracker.vehicle.relative(q, pose)), list(twist)))
        a, b, ra, rb = size
        scale = a**p * b**qe
        f = tracker._unit.value(alpha) * scale
        df = tracker._unit.jacobian(alpha) * scale[:, None]
        H = np.column_stack([ChainSystem(n).G(f), -df])

        def U(u, N=N):  # (u1, u2) = N w, then the angle rates
            return np.r_[N.reshape(2, 2) @ u[:m], u[m:]]

        e = expm(A * x[0])
        rhs_fb = e @ K @ np.linalg.inv(e) @ (x - f)
        rhs_ff = g0[0] * A @ (x - f) - g0 + f * (p * ra + qe * rb)
        for u, rhs in ((ff, rhs_ff), (fb, rhs_fb), (ff + fb, rhs_ff + rhs_fb)):
            np.testing.assert_allclose(H @ U(u), rhs, rtol=1e-9,
                                       atol=1e-9 * np.abs(rhs).max())


def se2_matrix(x, y, th):
    c, s = np.cos(th), np.sin(th)
    return np.array([[c, -s, x], [s, c, y], [0.0, 0.0, 1.0]])


def test_the_compiled_se2_path_is_the_se2_law():
    """The one-robot path, both of its parts, against (a) the array path and (b) the law
    with group matrices, split as in docs/mathematics.md section 19: A(alpha) u_ff =
    Ad_{g~^-1} xi_r + f^-1 df/dt and A(alpha) u_fb = Ad_{g~^-1} lambda(z), so that
    A(alpha)(v, omega, alpha_dot) = Ad_{g~^-1}(xi_r + lambda(z)) + f^-1 df/dt, z = g~ f^-1,
    f^-1 df/dalpha and f^-1 df/dt by central differences of the homogeneous matrix of f;
    and (c) the tracker's output is u_ff + u_fb where nothing bounds it."""
    # the unbounded law of the theory (the kinematic model, no angle-rate bound)
    tracker = tv.Tracker.for_vehicle("unicycle", 0.3, gain=1.3, **UNBOUNDED)
    k = 1.3
    rng = np.random.default_rng(RNG_SEED)
    for q, pose, twist, alpha, size in random_states(tracker, rng, 25):
        with_size(tracker, size)
        # the kernel: [*ff, *fb]; its size is (a, b, a'/a, b'/b, centre, centre')
        out = np.array(tracker._kernel(q.tolist(), pose.tolist(), twist.tolist(),
                                       alpha.tolist(), (*size, 0.0, 0.0)))
        ff, fb = out[:3], out[3:]
        ff_arr, fb_arr = tracker.split(np.zeros(1), q[None], alpha[None], pose[None],
                                       twist[None])  # the array path (a batch of one)
        np.testing.assert_allclose(ff, ff_arr[0], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(fb, fb_arr[0], rtol=1e-12, atol=1e-12)
        w, alpha_dot = tracker.evaluate(0.0, q, alpha, pose, twist)
        np.testing.assert_array_equal(np.r_[w, alpha_dot], ff + fb)  # s = 1: nothing binds
        a, b, ra, rb = size

        def F(al, a=a, b=b):
            fx, fy, fth, *_ = tv.functions.se2.se2_components(al, a, b)
            return se2_matrix(fx, fy, fth)

        def twist_of(M):  # (M[0, 2], M[1, 2], M[1, 0]) of a Lie algebra element
            return np.array([M[0, 2], M[1, 2], M[1, 0]])

        h = 1e-6
        Fa = F(alpha[0])
        w_alpha = twist_of(np.linalg.solve(Fa, (F(alpha[0] + h) - F(alpha[0] - h)) / (2 * h)))
        Ft = [F(alpha[0], a * np.exp(s * ra * h), b * np.exp(s * rb * h)) for s in (1, -1)]
        w_t = twist_of(np.linalg.solve(Fa, (Ft[0] - Ft[1]) / (2 * h)))
        g_err = np.linalg.solve(se2_matrix(*pose), se2_matrix(*q))
        Z = g_err @ np.linalg.inv(Fa)
        zp, zth = Z[:2, 2], np.arctan2(Z[1, 0], Z[0, 0])
        lam = np.r_[-k * zp + k * zth * np.array([-zp[1], zp[0]]), -k * zth]
        R, p = g_err[:2, :2], g_err[:2, 2]

        def ad_inv(u, R=R, p=p):  # Ad_{g~^-1} of a body twist (a, b, omega)
            return np.r_[R.T @ (u[:2] + u[2] * np.array([-p[1], p[0]])), u[2]]

        A_mat = np.array([[1, 0, -w_alpha[0]], [0, 0, -w_alpha[1]], [0, 1, -w_alpha[2]]])
        # xi_r + lambda(z): the whole law, with the tolerance relative to Ad_{g~^-1} of it
        whole = ad_inv(twist + lam)
        np.testing.assert_allclose(A_mat @ (ff + fb), whole + w_t, rtol=1e-6,
                                   atol=1e-6 * np.abs(whole).max())
        for u, rhs in ((ff, ad_inv(twist) + w_t), (fb, ad_inv(lam))):
            np.testing.assert_allclose(A_mat @ u, rhs, rtol=1e-6, atol=1e-6 * np.abs(rhs).max())


# --- the tube in time -------------------------------------------------------------------

@pytest.mark.parametrize("ref_name", ["sideways", "spin", "still"])
def test_a_shrinking_se2_tube_keeps_z_exactly_exponential(ref_name):
    """SE(2) with a funnel: the first tube fits the initial error and shrinks; with f^-1
    df/dt compensated, z_p(t) = e^{-k t} z_p(0) and z_theta(t) = e^{-k t} z_theta(0) still
    hold, and the precision is met once the tube has closed."""
    # exact exponential decay is the unbounded law's: no limits, no angle-rate bound
    veh = tv.Unicycle(limits=tv.Limits.unlimited())
    tracker = SE2Tracker(veh, 0.2, gain=1.0, funnel_rate=1.0, max_angle_step=1e9)
    ref = tv.Reference.builtin(ref_name)
    q0 = ref.at(ref.t0).pose + np.array([1.2, -0.9, 2.0])
    res = tv.simulate(tracker, ref, q0, 12.0, rtol=1e-11, atol=1e-12)
    a0, _, rate_a, _ = tracker.tube.size(res.t[0])
    assert a0 > 4 * tracker.eps and rate_a < 0  # a wide first tube, shrinking
    zx, zy, zth = np.moveaxis(tracker.z(res.t, res.q, res.alpha, res.reference.pose), -1, 0)
    decay = np.exp(-(res.t - res.t[0]))
    np.testing.assert_allclose(zx, zx[0] * decay, atol=1e-7)
    np.testing.assert_allclose(zy, zy[0] * decay, atol=1e-7)
    np.testing.assert_allclose(zth, zth[0] * decay, atol=1e-7)
    assert res.errors.position[res.t >= 10.0].max() <= 0.2


@pytest.mark.parametrize(("kind", "chart"), [("unicycle", "se2"), ("car", "local")])
def test_the_tube_rates_are_the_derivatives_of_its_sizes(kind, chart):
    tracker = (SE2Tracker(tv.Unicycle(), 0.2, funnel_rate=0.5) if chart == "se2"
               else tv.Tracker.for_vehicle(kind, 0.2, chart=chart))
    q0 = np.zeros(tracker.vehicle.dim)
    q0[:2] = (1.0, -0.5)
    tracker.start(0.0, q0, np.zeros(3))
    assert tracker.tube.schedule is not None
    h = 1e-5
    for t in (0.01, 0.3, 2.0, 7.0):
        _, _, ra, rb = tracker.tube.size(t)
        up, down = tracker.tube.size(t + h), tracker.tube.size(t - h)
        np.testing.assert_allclose((np.log(up[0]) - np.log(down[0])) / (2 * h), ra,
                                   rtol=1e-6, atol=1e-9)
        np.testing.assert_allclose((np.log(up[1]) - np.log(down[1])) / (2 * h), rb,
                                   rtol=1e-6, atol=1e-9)
    # closed: the target tube exactly, not moving
    a, b, ra, rb = tracker.tube.size(1e4)
    assert (ra, rb) == (0.0, 0.0)
    np.testing.assert_allclose((a, b), (tracker.eps, tracker.eps * tracker.eta), rtol=1e-15)


# --- initial angles ---------------------------------------------------------------------

@pytest.mark.parametrize(("kind", "chart"), [("unicycle", "se2"), ("unicycle", "local"),
                                             ("car", "local")])
def test_the_initial_angles_are_as_good_as_a_fine_grids_best(kind, chart):
    """The coarse grid and its Newton polish, for every robot of a batch (a funnel gives
    each its own first tube): the initial error |z| found is never above the minimum over
    the grid the search used to take (720 points for one angle, 32 x 32 for two), and within
    0.1 % of the minimum over a grid 8 times finer per axis than its own coarse one (a flat
    valley of the car's cost is polished to ~0.05 % in |z|, not to rounding)."""
    tracker = tv.Tracker.for_vehicle(kind, 0.2, chart=chart)
    rng = np.random.default_rng(RNG_SEED)
    n = 200
    q0 = np.zeros((n, tracker.vehicle.dim))
    q0[:, :2] = rng.uniform(-1.5, 1.5, (n, 2))
    q0[:, 2] = rng.uniform(-1.2, 1.2, n)
    pose = np.array([0.2, -0.1, 0.1])
    tracker.start(0.0, q0, pose)
    alpha = tracker.initial_alpha(q0, pose)
    data = tracker._cost_data(q0, np.broadcast_to(pose, (n, 3)))
    index = np.arange(n)

    def least(points_per_axis):
        grid = torus_grid(tracker.n_angles, points_per_axis)
        return np.sqrt(tracker._alpha_cost(data, index, grid[None]).min(axis=1))

    found = np.sqrt(tracker._alpha_cost(data, index, alpha[:, None, :])[:, 0])
    k = tracker.n_angles
    assert np.all(found <= least({1: 720, 2: 32}[k]) * (1 + 1e-12))
    assert np.all(found <= least({1: 512, 2: 128}[k]) * (1 + 1e-3))


def test_a_start_just_past_the_target_tube_needs_no_funnel():
    # the first tube is sized at the error rounded to 3 digits: 0.18004 m is the target's
    # 0.18 m, a funnel of zero spread (it raised a math domain error on log(0))
    from transverse.functions.tube import Tube, TubeBounds

    tube = Tube(lambda r: (np.log(r), 0.0), 0.18, TubeBounds(0.18, 0.5), funnel_rate=0.5)
    tube.start(0.0, 0.18004)
    assert tube.schedule is None and tube.size(1.0) == tube.size(0.0)
