"""Trains (a unicycle or a car pulling trailers): kinematics, the flat-output chart, tracking.

The chart is derived symbolically (docs/mathematics.md section 7) and plugged into the same
tracker as the other vehicles; nothing here is trailer-specific controller code.
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest

import transverse as tv
from transverse.report import default_initial
from transverse.vehicles import CarTrailers, Limits, UnicycleTrailers


def random_train_configurations(veh, count, rng, spread=0.6):
    """Configurations in the chart's domain: the last trailer's heading relative to the
    reference, every hitch angle (and the steering) inside (-spread, spread)."""
    q = np.zeros((count, veh.dim))
    q[:, :2] = rng.uniform(-1, 1, (count, 2))
    heading = rng.uniform(-spread, spread, count)
    for i in reversed(veh.heading_indices):  # from the last trailer up to the tractor
        q[:, i] = heading
        heading = heading + rng.uniform(-spread, spread, count)
    if veh._tractor_steer is not None:
        q[:, veh._tractor_steer] = rng.uniform(-spread, spread, count)
    return q


TRAINS = [UnicycleTrailers([0.6]), UnicycleTrailers([0.6, 0.45]), CarTrailers(0.5, [0.6]),
          UnicycleTrailers([0.6, 0.5, 0.4]), CarTrailers(0.5, [0.6, 0.45])]


@pytest.mark.parametrize("veh", TRAINS, ids=lambda v: f"{v.kind}-{v.n_trailers}")
def test_flat_output_chart_identities(veh):
    """L_g1 z_k = z_{k-1} L_g1 z_1 and L_g2 z_k = 0 for k >= 3 (chain form), dz2 depends on
    the second input (assignable), and z_{n-1} = tan(theta_N - theta_r)."""
    ch = veh.chart()
    assert ch.n == veh.n_trailers + (3 if veh.kind == "unicycle-trailers" else 4)
    q = random_train_configurations(veh, 200, np.random.default_rng(veh.n_trailers))
    DB = ch.jacobian(q) @ veh.B(q)  # (L_g1 z_k, L_g2 z_k)
    x = ch.phi(q)
    np.testing.assert_allclose(DB[:, 2:, 0], x[:, 1:-1] * DB[:, :1, 0],
                               rtol=1e-10, atol=1e-13 * np.abs(DB).max())
    # zero up to rounding relative to the size of the chart's derivatives
    np.testing.assert_allclose(DB[:, 2:, 1], 0.0, atol=1e-13 * np.abs(DB).max())
    assert np.abs(DB[:, 1, 1]).min() > 1e-3  # u2 reaches the second input
    assert np.abs(DB[:, 0, 0]).min() > 1e-3  # u1 = L_g1 x_N v != 0 away from jack-knife
    last = veh.heading_indices[-1]
    np.testing.assert_allclose(x[:, -2], np.tan(q[:, last]), rtol=1e-12)
    np.testing.assert_allclose(x[:, [0, -1]], veh.tracked_pose(q)[:, :2], atol=1e-14)


@pytest.mark.parametrize("veh", TRAINS, ids=lambda v: f"{v.kind}-{v.n_trailers}")
def test_train_kinematics_match_the_hitch_model(veh):
    """rhs equals B(q) w, and every axle's velocity is along its own heading."""
    rng = np.random.default_rng(5)
    q = random_train_configurations(veh, 50, rng)
    w = rng.uniform(-1, 1, (50, 2))
    np.testing.assert_allclose(veh.rhs(q, w), np.einsum("...ij,...j->...i", veh.B(q), w),
                               atol=1e-14)
    h = 1e-6
    axles_plus, axles_minus = veh.axles(q + h * veh.rhs(q, w)), veh.axles(q - h * veh.rhs(q, w))
    th = [q[:, 2], *(q[:, i] for i in veh.heading_indices[1:])]
    for i in range(veh.n_trailers + 1):
        vel = (axles_plus[i] - axles_minus[i]) / (2 * h)
        lateral = -vel[:, 0] * np.sin(th[i]) + vel[:, 1] * np.cos(th[i])
        np.testing.assert_allclose(lateral, 0.0, atol=1e-8)


def test_jack_knifed_and_inconsistent_starts_are_refused():
    tracker = tv.Tracker.for_vehicle(UnicycleTrailers([0.6]), 0.3)
    with pytest.raises(tv.DomainError, match="jack-knifed"):
        tv.simulate(tracker, "line", [0.0, 0.0, 0.0, 1.8], 1.0)
    with pytest.raises(tv.TransverseError, match="trailing dimension 4"):
        tv.simulate(tracker, "line", [0.0, 0.0, 0.0], 1.0)
    for bad in ([], [0.6, 0.0], [-1.0], "abc"):
        with pytest.raises(tv.ParameterError):
            UnicycleTrailers(bad)


#: the trains the tracking tests run: the theory's kinematic model, controls unbounded and
#: instantaneous (the limited case is tested in tests/test_bounded.py)
KINEMATIC = Limits.unlimited()
ONE = UnicycleTrailers([0.6], limits=KINEMATIC)
TWO = UnicycleTrailers([0.6, 0.6], limits=KINEMATIC)
CAR_ONE = CarTrailers(0.5, [0.6], limits=KINEMATIC)
TRACKING = [  # (train, reference, precision)
    *((ONE, name, 0.3) for name in ("still", "line", "circle", "sideways")),
    *((TWO, name, 0.3) for name in ("still", "line", "circle")),
    # Sideways, the lateral rate of the last axle has to come from the loop of f alone, and
    # at n = 5 its turning rate grows like 1/precision^3 (bench_trailers --effort): ~200
    # rad/s at precision 1 m, ~1600 at 0.5 m, beyond what a 1 kHz sampled loop can hold.
    (TWO, "sideways", 1.0),
    *((CAR_ONE, name, 0.5) for name in ("still", "line", "circle")),
    (CAR_ONE, "sideways", 1.0),
]


@cache
def train_tracker(veh, precision):
    """One tracker per (train object, precision): the module's trains are shared, so runs of
    one train reuse its derived chart. It is designed for the 1 kHz loop the tests run."""
    return tv.Tracker.for_vehicle(veh, precision, rate=1000.0)


@pytest.mark.parametrize(("veh", "ref_name", "precision"), TRACKING,
                         ids=lambda v: f"{v.kind}-{v.n_trailers}" if hasattr(v, "kind") else str(v))
def test_a_train_tracks_within_precision_sampled_at_1kHz(veh, ref_name, precision):
    """The last axle tracks the reference (any reference) in a world-frame simulation of the
    whole train, sampled at 1 kHz; every no-slip constraint (each axle's, and the car's
    front wheels') holds on the recorded motion (exact arcs for a unicycle tractor; the
    other chords deviate at second order in the 1 ms spacing, relative to the speed); and
    no hitch angle (nor the steering) reaches pi/2."""
    tracker = train_tracker(veh, precision)
    ref = tv.Reference.builtin(ref_name)
    p0 = ref.at(0.0).pose
    q0 = np.array([p0[0] + 0.7, p0[1] - 0.1, *[p0[2] + 0.1] * (veh.dim - 2)])
    if isinstance(veh, CarTrailers):
        q0[3] = 0.0
    res = tv.simulate(tracker, ref, q0, 20.0, rate=1000.0)
    assert res.errors.position[res.t >= 10.0].max() <= precision
    np.testing.assert_allclose(res.tracked, veh.tracked_pose(res.q))
    residual = np.abs(veh.constraint_residual(res.t, res.q))
    speed = max(1.0, np.abs(res.controls[:, 0]).max())
    axles = veh.n_trailers + 1
    assert residual[:, :axles].max() <= 1e-2 * speed  # m/s, every axle's lateral velocity
    if isinstance(veh, CarTrailers):
        # rad/s, theta' - v tan(steer) / L, relative to the car's turning rate: in the
        # transient it turns at up to ~80 rad/s with the steering moving ~0.1 rad per period,
        # so the run's peak scales the check; after it, the steady turning rate does.
        turning = np.abs(res.controls[:, 0] * np.tan(res.q[:, 3])) / veh.wheelbase
        assert residual[:, axles:].max() <= 1e-2 * max(1.0, turning.max())
        late = res.t[:-1] >= 10.0
        assert residual[late, axles:].max() <= 1e-2 * max(1.0, turning[1:][late].max())
    assert np.abs(veh.hitch_angles(res.q)).max() < np.pi / 2
    assert not veh.domain_violation(res.q).any()


@pytest.mark.parametrize("ref_name", ["still", "line", "circle"])
def test_a_train_started_inside_its_tube_is_held_by_the_first_tube(ref_name):
    """From a start inside the target tube (last axle 0.14 m off), the n = 5 train's 1 kHz
    loop blew up within 0.2 s when the first tube was the target one (first_tube=1,
    measured when the default was changed): the angles had to travel to their steady state
    through badly conditioned points with the reference's motion measured in the small
    tube. The default first tube for n >= 5, three times the target, holds, and the bound
    after the transient is the same."""
    veh = TWO
    ref = tv.Reference.builtin(ref_name)
    q0 = default_initial(veh, ref.at(0.0).pose, offset=(0.1, -0.1, 0.1))
    tracker = train_tracker(veh, 0.3)
    assert tracker.first_tube == 3.0
    res = tv.simulate(tracker, ref, q0, 20.0, rate=1000.0)
    assert res.errors.position[res.t >= 10.0].max() <= 0.3
    assert not veh.domain_violation(res.q).any()


def test_the_constraint_check_sees_a_skid():
    """The residual is not blind: a train pushed sideways, or a car whose heading turns
    against its steering, shows residuals of the order of the speed."""
    t = np.linspace(0.0, 1.0, 1001)
    for veh in (UnicycleTrailers([0.6, 0.6]), CarTrailers(0.5, [0.6])):
        q = np.zeros((len(t), veh.dim))
        q[:, 0] = 0.5 * t
        assert np.abs(veh.constraint_residual(t, q)).max() < 1e-12  # straight ahead: none
        skid = q.copy()
        skid[:, 1] = 0.3 * t  # everything slides at 0.3 m/s
        assert np.abs(veh.constraint_residual(t, skid)[:, 0]).min() == pytest.approx(0.3)
        if isinstance(veh, CarTrailers):
            steer = q.copy()
            steer[:, 3] = 0.4  # steered, but the heading does not turn
            assert np.abs(veh.constraint_residual(t, steer)[:, -1]).min() == pytest.approx(
                0.5 * np.tan(0.4) / 0.5)
