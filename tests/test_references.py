"""Reference motions: velocities are the derivatives of the poses, each built-in moves as its
name says, CSV files round-trip, and bad files or times are refused with a clear message."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from transverse.errors import InputFileError, NonFiniteError, ParameterError
from transverse.references import BUILTIN_REFERENCES, Reference, ReferenceState, reference

# Central differences with h = 1e-5 err by h^2/6 |p'''| (< 1e-9 for these gentle motions)
# plus rounding eps |p| / h (< 1e-9 for |p| < 30 m); 1e-7 leaves a wide margin and is still
# far below any genuine mismatch, such as a wrong factor in an analytic velocity.
H = 1e-5
DERIVATIVE_TOL = 1e-7


def sample_times(ref, n=3001, horizon=60.0):
    """Times across the reference's range, kept h away from its ends."""
    end = ref.t0 + (horizon if ref.duration is None else ref.duration)
    return np.linspace(ref.t0 + 10 * H, end - 10 * H, n)


def interval(t, lo, hi):
    return (t >= lo) & (t <= hi)


@pytest.fixture(scope="module", params=BUILTIN_REFERENCES)
def builtin(request):
    return Reference.builtin(request.param)


def test_velocity_is_the_time_derivative_of_the_pose(builtin):
    t = sample_times(builtin)
    numerical = (builtin.pose(t + H) - builtin.pose(t - H)) / (2 * H)
    np.testing.assert_allclose(builtin.velocity(t), numerical, rtol=0, atol=DERIVATIVE_TOL)


def test_heading_is_continuous(builtin):
    # A 2 pi wrap between samples would be a jump far beyond max |omega| dt.
    t = sample_times(builtin)
    state = builtin.at(t)
    bound = np.abs(state.omega).max() * (t[1] - t[0]) * 1.01 + 1e-12
    assert np.abs(np.diff(state.theta)).max() <= bound


def test_evaluation_broadcasts_over_any_shape_of_times(builtin):
    t = np.linspace(0.5, 9.5, 20).reshape(4, 5)
    state = builtin.at(t)
    assert state.pose.shape == state.velocity.shape == (4, 5, 3)
    assert state.body_velocity.shape == (4, 5, 3)
    assert state.x.shape == (4, 5)
    np.testing.assert_allclose(state.pose[2, 3], builtin.pose(t[2, 3]))
    assert builtin.at(1.0).pose.shape == (3,)


@pytest.mark.parametrize("name", ["line", "circle", "figure8", "zigzag"])
def test_tangent_references_move_forward_along_their_heading(name):
    body = Reference.builtin(name).at(np.linspace(0.0, 60.0, 2001)).body_velocity
    np.testing.assert_allclose(body[..., 1], 0.0, atol=1e-12)
    assert body[..., 0].min() > 0.05


def test_reverse_drives_backwards_along_its_heading():
    body = Reference.builtin("reverse").at(np.linspace(0.0, 30.0, 101)).body_velocity
    np.testing.assert_allclose(body, np.tile([-0.3, 0.0, 0.0], (101, 1)), atol=1e-15)


def test_sideways_moves_perpendicular_to_its_heading():
    body = Reference.builtin("sideways", speed=0.2).at(np.linspace(0.0, 30.0, 101)).body_velocity
    np.testing.assert_allclose(body[..., 0], 0.0, atol=1e-15)
    np.testing.assert_allclose(body[..., 1], 0.2)


def test_spin_turns_on_the_spot():
    state = Reference.builtin("spin", omega=-0.7, x=1.0, y=2.0).at(np.linspace(0.0, 30.0, 101))
    np.testing.assert_allclose(state.pose[..., :2], np.tile([1.0, 2.0], (101, 1)))
    np.testing.assert_allclose(state.velocity[..., :2], 0.0)
    np.testing.assert_allclose(state.omega, -0.7)


def test_still_has_zero_velocity_and_a_fixed_pose():
    state = Reference.builtin("still", x=1.0, y=-1.0, theta=0.3).at(np.linspace(0, 30, 11))
    np.testing.assert_array_equal(state.velocity, 0.0)
    np.testing.assert_allclose(state.pose, np.tile([1.0, -1.0, 0.3], (11, 1)))


def test_circle_stays_on_its_circle_at_its_speed():
    state = Reference.builtin("circle", radius=1.5, speed=0.3).at(np.linspace(0, 100, 1001))
    np.testing.assert_allclose(np.hypot(state.x, state.y - 1.5), 1.5, atol=1e-12)
    np.testing.assert_allclose(np.hypot(state.vx, state.vy), 0.3)
    np.testing.assert_allclose(state.omega, 0.3 / 1.5)
    np.testing.assert_allclose(state.pose[0], [0.0, 0.0, 0.0], atol=1e-15)


def test_figure8_traces_its_lissajous_curve():
    state = Reference.builtin("figure8", a=3.0, b=1.0, period=20.0).at(np.linspace(0, 40, 801))
    s = np.arcsin(np.clip(state.x / 3.0, -1, 1))
    np.testing.assert_allclose(state.y**2, (np.sin(2 * s) / 2) ** 2, atol=1e-12)
    assert np.ptp(state.x) == pytest.approx(6.0) and np.ptp(state.y) == pytest.approx(1.0)


def test_zigzag_swings_by_its_amplitude_once_per_wavelength():
    ref = Reference.builtin("zigzag", speed=0.5, amplitude=0.8, wavelength=2.0)
    y = ref.at(np.array([0.0, 1.0, 2.0, 3.0, 4.0])).y  # x = 0, 0.5, 1, 1.5, 2 m
    np.testing.assert_allclose(y, [0.0, 0.8, 0.0, -0.8, 0.0], atol=1e-12)


def test_stop_and_go_alternates_smooth_moves_and_exact_stops():
    ref = Reference.builtin("stop-and-go", distance=2.0, move_time=4.0, stop_time=1.0)
    t = np.linspace(0.0, 25.0, 25001)
    state = ref.at(t)
    stopped = interval(t, 4.0, 5.0) | interval(t, 9.0, 10.0)
    np.testing.assert_array_equal(state.vx[stopped], 0.0)
    assert state.vx[interval(t, 5.5, 8.5)].min() > 0.1
    # Each move covers the distance; the acceleration is bounded, so the velocity is
    # continuous (no jump between neighbouring samples beyond max|a| dt).
    np.testing.assert_allclose(ref.at(np.array([5.0, 10.0, 25.0])).x, [2.0, 4.0, 10.0])
    accel = 2.0 / 4.0**2 * 60 * (np.sqrt(3) / 18)  # max of the quintic's second derivative
    assert np.abs(np.diff(state.vx)).max() <= accel * (t[1] - t[0]) * 1.01
    np.testing.assert_array_equal(state.pose[..., 1:], 0.0)


def test_tour_contains_each_phase():
    ref = Reference.builtin("tour")
    assert ref.duration == pytest.approx(40.0)
    t = np.linspace(0.0, ref.duration, 4001)
    body = ref.at(t).body_velocity
    v, lateral, omega = body[..., 0], body[..., 1], body[..., 2]
    still = np.all(body == 0.0, axis=-1)
    sideways = (np.abs(lateral) > 0.1) & (v == 0) & (omega == 0)
    spinning = (np.abs(omega) > 0.1) & (v == 0) & (lateral == 0)
    looping = (v > 0.1) & (np.abs(omega) > 0.1)
    straight = (v > 0.1) & (omega == 0)
    for phase in (still, straight, sideways, spinning, looping):
        assert np.count_nonzero(phase) > 100  # more than 1 s of each
    assert still[0] and still[-1]
    # The phases come in order: still, straight, stop, sideways, spin, loop, stop.
    first = [np.argmax(p) for p in (straight, sideways, spinning, looping)]
    assert first == sorted(first)
    assert np.any(still[first[0] : first[1]])
    # The loop is a full circle: the heading gains 2 pi while looping.
    dt = t[1] - t[0]
    assert np.sum(omega[looping]) * dt == pytest.approx(2 * np.pi, rel=0.05)


def test_tour_pose_is_the_integral_of_its_body_twist():
    ref = Reference.builtin("tour")

    def rhs(t, q):
        twist = ref.at(t).body_velocity
        c, s = np.cos(q[2]), np.sin(q[2])
        return [c * twist[0] - s * twist[1], s * twist[0] + c * twist[1], twist[2]]

    t = np.linspace(0.0, ref.duration, 81)
    sol = solve_ivp(rhs, (0, ref.duration), [0, 0, 0], t_eval=t, rtol=1e-11, atol=1e-12,
                    method="DOP853")
    np.testing.assert_allclose(ref.pose(t), sol.y.T, atol=1e-8)


def test_body_twist_segments_turn_and_move_exactly_despite_blending():
    segments = [(2.0, 0, 0, 0), (3.0, 0, 0, 0.5), (1.0, 0, 0, 0), (2.0, 0.4, 0, 0)]
    ref = Reference.from_body_twist(segments, blend=0.8, start=(1.0, 2.0, 0.1), name="test")
    assert ref.duration == 8.0 and ref.name == "test"
    end = ref.pose(8.0)
    heading = 0.1 + 0.5 * 3.0  # the turning segment's omega * duration
    assert end[2] == pytest.approx(heading, abs=1e-13)
    # The stop keeps the blends apart, so the drive is straight: 0.4 m/s * 2 s along heading.
    np.testing.assert_allclose(end[:2], [1.0 + 0.8 * np.cos(heading), 2.0 + 0.8 * np.sin(heading)],
                               atol=1e-12)
    with pytest.raises(ParameterError, match=r"segment 1 lasts 0\.5 s"):
        Reference.from_body_twist([(2.0, 0, 0, 0), (0.5, 0, 0, 1)], blend=1.0)


def test_reference_state_array_round_trip():
    a = np.random.default_rng(0).normal(size=(2, 3, 6))
    state = ReferenceState.from_array(a)
    np.testing.assert_array_equal(state.as_array(), a)
    assert state.omega.shape == (2, 3)
    body = state.body_velocity
    # The body frame is a rotation: speed and turn rate are unchanged.
    np.testing.assert_allclose(np.hypot(body[..., 0], body[..., 1]), np.hypot(a[..., 3], a[..., 4]))
    np.testing.assert_array_equal(body[..., 2], a[..., 5])


# --- CSV ------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["tour", "figure8", "stop-and-go"])
def test_csv_round_trip_is_exact(tmp_path, name):
    ref = Reference.builtin(name)
    t = np.sort(np.random.default_rng(1).uniform(0.0, 40.0, 300))
    path = tmp_path / "ref.csv"
    ref.to_csv(path, t)
    back = Reference.from_csv(path)
    assert back.t0 == t[0] and back.t_end == t[-1]
    np.testing.assert_allclose(back.at(t).as_array(), ref.at(t).as_array(), rtol=0, atol=1e-12)


def test_csv_without_velocities_estimates_them_from_the_poses(tmp_path):
    ref = Reference.builtin("circle")
    t = np.arange(0.0, 30.0, 0.05)  # 20 Hz
    pose = ref.pose(t)
    pose[:, 2] = np.angle(np.exp(1j * pose[:, 2]))  # wrapped, as a logger may write it
    path = tmp_path / "poses.csv"
    np.savetxt(path, np.column_stack([t, pose]), delimiter=",", header="t,x,y,theta", comments="")
    back = Reference.from_csv(path)
    inner = t[(t > 1.0) & (t < 29.0)]
    exact, estimate = ref.velocity(inner), back.velocity(inner)
    np.testing.assert_allclose(np.linalg.norm(estimate - exact, axis=-1), 0.0, atol=0.01 * 0.5)
    # theta was unwrapped: it is continuous and matches the circle's.
    np.testing.assert_allclose(back.pose(inner), ref.pose(inner), atol=1e-6)
    # Pose and velocity come from one spline, so they agree.
    numerical = (back.pose(inner + H) - back.pose(inner - H)) / (2 * H)
    np.testing.assert_allclose(estimate, numerical, atol=DERIVATIVE_TOL)


def test_csv_of_a_still_pose_without_velocities_is_still(tmp_path):
    path = tmp_path / "still.csv"
    path.write_text("t,x,y,theta\n" + "".join(f"{k},1.5,-2,0.25\n" for k in range(6)))
    np.testing.assert_allclose(Reference.from_csv(path).velocity(np.linspace(0, 5, 11)), 0.0,
                               atol=1e-12)


def test_csv_columns_in_any_order_with_comments_and_spaces(tmp_path):
    path = tmp_path / "ref.csv"
    path.write_text("# made by hand\ntheta, t, y, x, omega, vx, vy\n\n0, 0, 0, 0, 0, 1, 0\n"
                    "# halfway\n0, 2, 0, 2, 0, 1, 0\n")
    ref = Reference.from_csv(path)
    np.testing.assert_allclose(ref.pose(1.0), [1.0, 0.0, 0.0])
    np.testing.assert_allclose(ref.velocity(1.0), [1.0, 0.0, 0.0])


def test_csv_end_time_is_accepted_despite_rounding(tmp_path):
    path = tmp_path / "ref.csv"
    path.write_text("t,x,y,theta,vx,vy,omega\n0.1,0,0,0,0,0,0\n0.7,0,0,0,0,0,0\n")
    ref = Reference.from_csv(path)
    assert ref.pose(ref.t0 + ref.duration).shape == (3,)


GOOD_HEADER = "t,x,y,theta\n"
FIVE_ROWS = "".join(f"{k},0,0,0\n" for k in range(5))


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("", "empty"),
        ("# only a comment\n\n", "empty or has only comments"),
        ("t,x,y\n" + "0,0,0\n" * 5, r"line 1: missing required column\(s\) theta"),
        ("x,y\n0,0\n", r"missing required column\(s\) t, theta"),
        ("t,x,y,theta,speed\n", r"line 1: unknown column\(s\) 'speed'"),
        ("t,x,y,theta,x\n", "x appear more than once"),
        ("#\nt,x,y,theta,vx,vy\n", "line 2: .*has vx, vy but not omega"),
        (GOOD_HEADER + "0,0,0,0\n1,abc,0,0\n" + FIVE_ROWS,
         r"line 3: column 'x': 'abc' is not a number"),
        (GOOD_HEADER + "0,0,0,0\n# c\n1,0,,0\n", r"line 4: column 'y': '' is not a number"),
        (GOOD_HEADER + "0,0,0,0\n1,0,0,nan\n" + FIVE_ROWS,
         r"line 3: column 'theta': 'nan' is not finite"),
        (GOOD_HEADER + "0,inf,0,0\n" + FIVE_ROWS, r"line 2: column 'x': 'inf' is not finite"),
        (GOOD_HEADER + "0,0,0,0\n1,0,0\n", r"line 3: expected 4 values .*got 3"),
        (GOOD_HEADER + "0,0,0,0\n1,0,0,0\n1,0,0,0\n2,0,0,0\n3,0,0,0\n",
         r"line 4: t = 1 does not increase .*strictly increasing"),
        ("# x\n" + GOOD_HEADER + "0,0,0,0\n2,0,0,0\n1,0,0,0\n3,0,0,0\n4,0,0,0\n",
         r"line 5: t = 1 does not increase from the previous row's t = 2"),
        (GOOD_HEADER + "0,0,0,0\n1,0,0,0\n2,0,0,0\n3,0,0,0\n", "4 data rows; at least 5"),
        ("t,x,y,theta,vx,vy,omega\n0,0,0,0,0,0,0\n", "1 data rows; at least 2"),
        (GOOD_HEADER, "0 data rows"),
    ],
)
def test_bad_csv_is_refused_with_one_clear_line(tmp_path, content, message):
    path = tmp_path / "bad.csv"
    path.write_text(content)
    with pytest.raises(InputFileError, match=message) as info:
        Reference.from_csv(path)
    assert str(path) in str(info.value) and "\n" not in str(info.value)


def test_missing_csv_is_refused(tmp_path):
    path = tmp_path / "nowhere.csv"
    with pytest.raises(InputFileError, match=r"nowhere\.csv: file not found"):
        Reference.from_csv(path)
    with pytest.raises(InputFileError, match="file not found"):
        reference(str(path))


def test_to_csv_refuses_unsorted_times_and_writes_nothing(tmp_path):
    path = tmp_path / "out.csv"
    with pytest.raises(ParameterError, match="strictly increasing"):
        Reference.builtin("line").to_csv(path, [0.0, 2.0, 1.0])
    with pytest.raises(ParameterError, match="after the end"):
        Reference.builtin("tour").to_csv(path, [0.0, 50.0])
    assert not path.exists()


# --- times and names ------------------------------------------------------------------------


def test_times_outside_a_finite_reference_are_refused():
    ref = Reference.builtin("tour")
    with pytest.raises(ParameterError, match=r"t = 41 .*'tour'.*\[0, 40\]"):
        ref.at(np.array([1.0, 41.0]))
    with pytest.raises(ParameterError, match=r"t = -0.5 is before the start"):
        ref.pose(-0.5)
    ref.at(np.array([0.0, 40.0]))  # both ends are inside


def test_times_before_an_unending_reference_starts_are_refused():
    with pytest.raises(ParameterError, match=r"t = -1 .*'circle'.*t >= 0"):
        Reference.builtin("circle").velocity(-1.0)
    with pytest.raises(NonFiniteError, match="time"):
        Reference.builtin("circle").at(np.nan)


def test_unknown_builtin_lists_the_valid_names():
    with pytest.raises(ParameterError, match="'octagon'") as info:
        Reference.builtin("octagon")
    assert all(name in str(info.value) for name in BUILTIN_REFERENCES)


@pytest.mark.parametrize(
    ("name", "params", "message"),
    [
        ("circle", {"radus": 1.0}, "no parameter radus; its parameters are radius, speed"),
        ("circle", {"radius": -1.0}, "radius"),
        ("line", {"speed": float("nan")}, "speed"),
        ("spin", {"omega": 0.0}, "non-zero omega"),
        ("zigzag", {"rounding": 1.0}, r"rounding must be in \(0, 1\)"),
        ("tour", {"speed": 1.0}, r"its parameters are \(none\)"),
    ],
)
def test_bad_builtin_parameters_are_refused(name, params, message):
    with pytest.raises(ParameterError, match=message):
        Reference.builtin(name, **params)


def test_reference_accepts_a_name_or_a_csv_path(tmp_path):
    assert reference("spin", omega=1.0).velocity(0.0)[2] == 1.0
    path = tmp_path / "spin.csv"
    reference("spin").to_csv(path, np.linspace(0.0, 1.0, 5))
    assert reference(path).name == "spin"
    with pytest.raises(ParameterError, match="no parameters"):
        reference(path, omega=1.0)


def test_plot_draws_the_path(builtin):
    ax = builtin.plot(t=np.linspace(0.0, 20.0, 50))
    drawn = np.column_stack(ax.lines[0].get_data())
    np.testing.assert_allclose(drawn, builtin.pose(np.linspace(0.0, 20.0, 50))[:, :2])
    plt.close(ax.figure)
