"""The classical unicycle trackers, measured against what their sources claim.

Kanayama, Samson and Morin-Samson track a moving reference to zero error but lose all
feedback when the reference stands still; Dixon's oscillator tracks and regulates, to a
ball whose radius is its eps1. The errors are recomputed here from the recorded world-frame
motion (nothing of the laws is reused), and the Lyapunov functions of Morin-Samson and
Dixon are checked along recorded runs by finite differences.
"""

from __future__ import annotations

import numpy as np
import pytest

from transverse.baselines import (
    DixonTracker,
    KanayamaTracker,
    MorinSamsonTracker,
    SamsonTracker,
)
from transverse.errors import DomainError, ParameterError
from transverse.simulate import simulate
from transverse.vehicles import Car, Limits, Unicycle

CLASSICAL = [KanayamaTracker, SamsonTracker, MorinSamsonTracker]
ALL = [*CLASSICAL, DixonTracker]
#: circle starts at the origin heading along +x: 0.3 m outside it, 0.3 rad off
CIRCLE_START = np.array([0.0, -0.3, 0.3])
#: still stands at the origin: a pure lateral offset, no heading or along-track error
STILL_START = np.array([0.0, 0.3, 0.0])
#: circle's radius 2 m at 0.5 m/s
V_R, OMEGA_R = 0.5, 0.25


def kinematic() -> Unicycle:
    """The kinematic unicycle of the sources' theorems: controls unbounded and instantaneous
    (a classical law's commands are clipped into a real vehicle's limits, which the theorems
    do not cover; the limited case is tested in tests/test_bounded.py)."""
    return Unicycle(limits=Limits.unlimited())


def robot_errors(result):
    """(e_x, e_y, e_theta): the reference seen from the robot, from the recorded motion."""
    pose = result.reference.pose
    if result.batch:
        pose = pose[:, None, :]
    x, y, th = np.moveaxis(result.q, -1, 0)
    xr, yr, thr = np.moveaxis(pose, -1, 0)
    dx, dy = xr - x, yr - y
    e_th = np.angle(np.exp(1j * (thr - th)))
    return np.cos(th) * dx + np.sin(th) * dy, np.cos(th) * dy - np.sin(th) * dx, e_th


# --- tracking a moving reference ---------------------------------------------------------


@pytest.mark.parametrize("cls", CLASSICAL)
def test_classical_trackers_converge_on_a_circle(cls):
    r = simulate(cls(), "circle", CIRCLE_START, 20.0, rate=100)
    assert r.errors.position[0] == pytest.approx(0.3)
    late = r.t >= 15
    assert r.errors.position[late].max() < 1e-3
    assert np.abs(r.errors.heading[late]).max() < 1e-3


def test_samson_decays_at_the_rate_its_gains_place():
    """Linearised on the circle, the poles are -2 zeta a and -zeta a (1 -+ i sqrt(1/zeta^2
    - 1)), a = sqrt(omega_r^2 + b v_r^2): the error decays at zeta a."""
    zeta, b = 0.7, 2.0
    r = simulate(SamsonTracker(zeta=zeta, b=b), "circle", CIRCLE_START, 20.0)
    norm = np.sqrt(sum(e**2 for e in robot_errors(r)))
    window = r.t >= 5
    rate = -np.polyfit(r.t[window], np.log(norm[window]), 1)[0]
    assert rate == pytest.approx(zeta * np.hypot(OMEGA_R, np.sqrt(b) * V_R), rel=0.05)


@pytest.mark.parametrize("reference", ["circle", "reverse"])
def test_samson_lyapunov_function_decreases_as_derived(reference):
    """V = (e_x^2 + e_y^2) / 2 + e_theta^2 / (2 b) has V' = -k e_x^2 - (k / b) e_theta^2,
    k = 2 zeta sqrt(omega_r^2 + b v_r^2): the factor sin e_theta / e_theta is what cancels
    the cross term v_r e_y sin e_theta."""
    zeta, b = 0.7, 2.0
    r = simulate(SamsonTracker(zeta=zeta, b=b), reference, CIRCLE_START, 8.0)
    ex, ey, eth = robot_errors(r)
    v_r = np.hypot(r.reference.vx, r.reference.vy)
    k = 2 * zeta * np.sqrt(r.reference.omega**2 + b * v_r**2)
    V = (ex**2 + ey**2) / 2 + eth**2 / (2 * b)
    predicted = -k * ex**2 - k / b * eth**2
    measured = np.gradient(V, r.t)[1:-1]
    assert np.abs(measured - predicted[1:-1]).max() < 1e-3 * np.abs(predicted).max()


@pytest.mark.parametrize("reference", ["circle", "reverse"])
def test_morin_samson_lyapunov_function_decreases_as_derived(reference):
    """With (x~, y~) = R(-theta_r)(p - p_r) and theta~ = theta - theta_r, V = (x~^2 + y~^2)
    / 2 + tan^2 theta~ / (2 k2) has V' = -k1 |v_r| (x~ + y~ tan theta~)^2 - (k3/k2) |v_r|
    tan^2 theta~, for a forward (circle) and a backward (reverse) reference alike."""
    tr = MorinSamsonTracker()
    k1, k2, k3 = (tr.gains[k] for k in ("k1", "k2", "k3"))
    r = simulate(tr, reference, CIRCLE_START, 8.0)
    x, y, th = r.q.T
    xr, yr, thr = r.reference.pose.T
    c, s = np.cos(thr), np.sin(thr)
    xt, yt = c * (x - xr) + s * (y - yr), c * (y - yr) - s * (x - xr)
    tan = np.tan(th - thr)
    speed = np.hypot(r.reference.vx, r.reference.vy)
    V = (xt**2 + yt**2) / 2 + tan**2 / (2 * k2)
    predicted = -k1 * speed * (xt + yt * tan) ** 2 - k3 / k2 * speed * tan**2
    measured = np.gradient(V, r.t)[1:-1]
    assert np.abs(measured - predicted[1:-1]).max() < 1e-3 * np.abs(predicted).max()
    assert np.diff(V).max() < 1e-12
    assert V[-1] < 1e-2 * V[0]


def test_dixon_tracks_a_circle_to_its_ball():
    """The error tends to the oscillator's circle |(e_theta, e_x)| = eps1, so the position
    and heading errors end within eps1, and do not vanish."""
    tr = DixonTracker()
    eps1 = tr.gains["eps1"]
    assert eps1 == pytest.approx(0.9 * tr.precision)
    r = simulate(tr, "circle", CIRCLE_START, 15.0, rate=100)
    ex, _, eth = robot_errors(r)
    late = r.t >= 10
    assert r.errors.position[late].max() < eps1 + 1e-3
    assert np.abs(r.errors.heading[late]).max() < eps1 + 1e-3
    assert np.hypot(ex, eth)[late] == pytest.approx(eps1, abs=1e-3)


# --- a reference standing still ----------------------------------------------------------


@pytest.mark.parametrize("cls", CLASSICAL)
def test_classical_trackers_do_not_regulate_a_lateral_offset(cls):
    """With v_r = omega_r = 0 and only a lateral error, every feedback term vanishes: the
    robot does not move and the error stays the initial offset (the seed's claim)."""
    r = simulate(cls(), "still", STILL_START, 10.0, rate=100)
    assert r.errors.position[-1] == pytest.approx(0.3, abs=1e-9)
    assert np.abs(r.commanded).max() < 1e-9


@pytest.mark.parametrize("eps1", [0.18, 0.05])
def test_dixon_regulates_a_lateral_offset_to_its_ball(eps1):
    # the paper's claim is for the kinematic model: at eps1 = 0.05 the law asks up to 7.7 m/s
    # of a wheel, the default robot's are clipped to 1.95 m/s, and the ball is not reached
    r = simulate(DixonTracker(kinematic(), eps1=eps1), "still", STILL_START, 15.0, rate=100)
    ex, _, eth = robot_errors(r)
    assert r.errors.position[-1] < eps1 + 1e-3 < 0.3
    assert np.abs(r.errors.heading[-1]) < eps1 + 1e-3
    assert np.hypot(ex, eth)[-1] == pytest.approx(eps1, abs=1e-3)


# --- Dixon's Lyapunov function and oscillator --------------------------------------------


@pytest.mark.parametrize(("reference", "q0"), [("circle", CIRCLE_START),
                                               ("still", STILL_START)])
def test_dixon_lyapunov_identity_along_a_run(reference, q0):
    """w = 2 e_y - e_theta e_x, z~ = (e_theta, e_x) - z_d: V = (w^2 + |z~|^2) / 2 has
    V' = -k1 w^2 - k2 |z~|^2 exactly, and |z_d(t)| = delta_d(t) = alpha0 exp(-alpha1 t)
    + eps1."""
    tr = DixonTracker(kinematic())  # the identity is the kinematic model's: no clipping
    g = tr.gains
    r = simulate(tr, reference, q0, 6.0)
    ex, ey, eth = robot_errors(r)
    w = 2 * ey - eth * ex
    zt2 = (eth - r.alpha[:, 0]) ** 2 + (ex - r.alpha[:, 1]) ** 2
    V = (w**2 + zt2) / 2
    predicted = -g["k1"] * w**2 - g["k2"] * zt2
    measured = np.gradient(V, r.t)[1:-1]
    assert np.abs(measured - predicted[1:-1]).max() < 1e-4 * np.abs(predicted).max()
    delta = g["alpha0"] * np.exp(-g["alpha1"] * r.t) + g["eps1"]
    np.testing.assert_allclose(np.hypot(*r.alpha.T), delta, rtol=1e-6)
    assert V[-1] < 1e-8 * V[0]


def test_dixon_oscillator_starts_as_close_to_the_error_as_its_radius_allows():
    """|z_d(0)| = delta_d(0) and |z(0) - z_d(0)| = | |z(0)| - delta_d(0) |, the least a
    point of that circle can be from z(0); with z(0) = 0 any point of the circle will do."""
    tr = DixonTracker()
    radius = tr.gains["alpha0"] + tr.gains["eps1"]
    r = simulate(tr, "circle", np.array([CIRCLE_START, [0.0, 0.3, 0.0]]), 0.1, rate=100)
    ex, _, eth = (e[0] for e in robot_errors(r))
    zd = r.alpha[0]
    np.testing.assert_allclose(np.hypot(*zd.T), radius)
    np.testing.assert_allclose(np.hypot(eth - zd[:, 0], ex - zd[:, 1]),
                               np.abs(np.hypot(eth, ex) - radius), atol=1e-12)


def test_dixon_oscillator_clock_starts_with_the_run():
    """delta_d counts from the run's start: on a reference that does not change, a run
    started at t = 5 is the run started at t = 0, shifted; a reset tracker repeats it."""
    tr = DixonTracker()
    first = simulate(tr, "still", STILL_START, 4.0, rate=100, t0=0.0)
    later = simulate(tr, "still", STILL_START, 4.0, rate=100, t0=5.0)
    np.testing.assert_allclose(later.q, first.q, atol=1e-12)
    tr.reset()
    ref = first.reference
    for i in range(3):
        w = tr.step(first.t[i], first.q[i], ref.as_array()[i])
        np.testing.assert_allclose(w, first.commanded[i], atol=1e-12)


# --- batches and bad input ---------------------------------------------------------------


@pytest.mark.parametrize("cls", ALL)
def test_a_batch_is_its_single_runs(cls):
    q0 = np.array([CIRCLE_START, [0.2, 0.1, -0.2]])
    batch = simulate(cls(), "circle", q0, 3.0, rate=100)
    for i in range(2):
        single = simulate(cls(), "circle", q0[i], 3.0, rate=100)
        np.testing.assert_allclose(batch.q[:, i], single.q, atol=1e-10)
        np.testing.assert_allclose(batch.alpha[:, i], single.alpha, atol=1e-10)


@pytest.mark.parametrize(("cls", "gain"), [
    (KanayamaTracker, "kx"), (KanayamaTracker, "ky"), (KanayamaTracker, "kth"),
    (SamsonTracker, "zeta"), (SamsonTracker, "b"),
    (MorinSamsonTracker, "k1"), (MorinSamsonTracker, "k2"), (MorinSamsonTracker, "k3"),
    (DixonTracker, "k1"), (DixonTracker, "k2"), (DixonTracker, "alpha0"),
    (DixonTracker, "alpha1"), (DixonTracker, "eps1"),
])
@pytest.mark.parametrize("value", [0.0, -1.0, float("nan")])
def test_a_non_positive_gain_is_refused(cls, gain, value):
    with pytest.raises(ParameterError, match=gain):
        cls(**{gain: value})


@pytest.mark.parametrize("cls", ALL)
def test_a_car_is_refused(cls):
    with pytest.raises(ParameterError, match="unicycle"):
        cls(Car())


def test_morin_samson_refuses_a_heading_error_of_a_right_angle():
    # The law's domain, for the kinematic model: at a right angle (cos = 6e-17 in floats)
    # the law asks for v ~ 1e16 and the robot leaves the domain at the first sample. A
    # limited robot's clipped command keeps it inside, so the run is not refused.
    with pytest.raises(DomainError, match="pi/2"):
        simulate(MorinSamsonTracker(kinematic()), "circle", [0.0, 0.0, np.pi / 2], 1.0,
                 rate=100)


def test_morin_samson_initial_check_refuses_exactly_a_right_angle():
    # cos(pi/2) is 6e-17 > 0 in floats: the check compares the angle itself
    with pytest.raises(DomainError, match="pi/2"):
        MorinSamsonTracker(kinematic()).check_initial([0.0, 0.0, np.pi / 2], [0.0, 0.0, 0.0])
    MorinSamsonTracker(kinematic()).check_initial([0.0, 0.0, 1.5], [0.0, 0.0, 0.0])
