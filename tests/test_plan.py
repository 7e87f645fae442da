"""Section 6: a point plan among obstacles made feasible by one closed-loop integration.

Every property is checked on the recorded world-frame motion, independently of the planner,
the tracker and the verification module: footprints against the raw obstacles with shapely
at every recorded sample, the no-slip constraints from finite differences, the goal from the
last row.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import shapely
from mcap.reader import make_reader

from transverse import cli
from transverse.errors import ParameterError
from transverse.planning import Map, footprint_radius, plan, timed_reference, verify_motion
from transverse.planning.curves import TRANSITION, dubins_path
from transverse.planning.timing import STEER_RATE_SHARE
from transverse.vehicles import Unicycle, make_vehicle

MAPS = Path(__file__).resolve().parents[1] / "examples" / "maps"
PRECISION = 0.2


def lateral_slip(vehicle, t, q):
    """Max lateral speed of every axle midpoint that must not slip, from finite differences."""
    if vehicle.kind == "car":
        # rear axle: -x' sin th + y' cos th = 0, and th' = v tan(steer) / L is checked via
        # the front axle midpoint's lateral speed in the front wheels' frame
        x, y, th, phi = q.T
        L = vehicle.wheelbase
        fx, fy = x + L * np.cos(th), y + L * np.sin(th)
        dt = np.diff(t)
        mid = lambda a: (a[1:] + a[:-1]) / 2  # noqa: E731
        rear = -np.diff(x) / dt * np.sin(mid(th)) + np.diff(y) / dt * np.cos(mid(th))
        head = mid(th) + mid(phi)
        front = -np.diff(fx) / dt * np.sin(head) + np.diff(fy) / dt * np.cos(head)
        return max(np.abs(rear).max(), np.abs(front).max())
    x, y, th = q.T
    dt = np.diff(t)
    mth = (th[1:] + th[:-1]) / 2
    return np.abs(-np.diff(x) / dt * np.sin(mth) + np.diff(y) / dt * np.cos(mth)).max()


@pytest.fixture(scope="module", params=[
    ("narrow-passage.json", "unicycle"), ("narrow-passage.json", "car"),
    ("corridor.json", "unicycle"), ("corridor.json", "car"),
    ("maze.yaml", "unicycle"), ("maze.yaml", "car"),
], ids=lambda p: f"{p[1]}-{p[0].split('.')[0]}")
def planned(request):
    name, vehicle = request.param
    world = Map.load(MAPS / name)
    return world, plan(world, world.suggested["start"], world.suggested["goal"], vehicle,
                       precision=PRECISION)


def test_the_motion_is_collision_free_on_the_raw_map(planned):
    world, result = planned
    run = result.run
    polys = shapely.polygons(np.stack(run.vehicle.outlines(run.q), axis=1).reshape(-1, 4, 2))
    assert not shapely.intersects(polys, world.union).any()
    xmin, ymin, xmax, ymax = world.bounds
    assert shapely.contains(shapely.box(xmin, ymin, xmax, ymax), polys).all()
    assert result.verification.collision_free
    # the clearance at every recorded row is at least the reported one (taken at the
    # checked rows) minus the corner travel between checked rows
    true = shapely.distance(polys, world.union).reshape(len(run.t), -1).min(axis=1).min()
    assert true >= (result.verification.min_clearance
                    - result.verification.travel_between_checks)
    assert result.verification.min_clearance > 0


def test_the_motion_is_admissible_and_reaches_the_goal(planned):
    world, result = planned
    run = result.run
    # 100 Hz rows (the plan's control rate): a unicycle's chord lies along its mid heading
    # exactly for held controls; a car's front axle turns at theta'' = v steer_rate /
    # (L cos^2 steer) within a row, which leaves the chord rule a lateral speed of about
    # |u theta''| dt^2 / 12, below 5e-4 m/s even at the car's limits (2 m/s, 4 rad/s, 0.6)
    assert lateral_slip(run.vehicle, run.t, run.q) < 1e-3
    end = run.tracked[-1]
    goal = np.asarray(world.suggested["goal"])
    assert np.hypot(*(end[:2] - goal[:2])) <= PRECISION
    m = result.metrics()
    assert m["goal_reached"] and m["collision_free"] and m["held"]
    # within the vehicle's limits at every sample, by design (no command clipped)
    assert all(count == 0 for count in m["limit_violations"].values())
    limits = run.vehicle.limits
    bound = {"v": limits.max_speed, "omega": limits.max_turn_rate,
             "steer_rate": limits.max_steer_rate}
    for name, peak in m["max_abs_controls"].items():
        assert peak <= bound[name] * (1 + 1e-9)
    if run.vehicle.kind == "car":
        # a car cannot carry a turn on the spot: its plan is a Dubins path, driven forward
        # (backing up only inside the tube, as it settles onto it)
        assert m["route"] == "dubins"
        backwards = -np.minimum(run.controls[:-1, 0], 0.0) @ np.diff(run.t)
        assert backwards <= PRECISION
        assert np.abs(run.q[:, 3]).max() <= limits.max_steer
    # What the safety argument needs, over the whole run: the tracked point stays within
    # precision + margin of the plan, which kept footprint + precision + margin clear.
    assert m["max_deviation_from_plan"] <= PRECISION + result.margin
    # The guarantee: after the transient (the initial z of the angle grid's best point
    # decays as e^-t; 5 s) the tracking error is within the precision.
    after = run.t >= 5.0
    assert run.errors.position[after].max() <= PRECISION
    json.dumps(m)


def test_the_plan_keeps_footprint_precision_and_margin_from_the_obstacles(planned):
    world, result = planned
    curve = result.path.polyline(0.01)
    clearance = world.clearance(curve)
    radius = footprint_radius(result.vehicle) + PRECISION + 0.1
    assert result.inflation == pytest.approx(radius)
    assert clearance.min() >= radius * (1 - 2e-3)  # inflation polygons: 0.12 % conservative


def test_timed_plan_velocity_is_the_derivative_of_its_pose():
    ref, path = timed_reference([[0, 0], [3, 0], [3, 2], [6, 4]], start_heading=1.0,
                                goal_heading=-0.5, speed=0.8, accel=0.5, lateral_accel=0.4)
    t = np.linspace(0, ref.t_end, 40001)
    st = ref.at(t)
    h = t[1] - t[0]
    # velocity, except at the arcs' ends where the turn rate jumps (curvature 0 -> 1/r):
    # compare the pose's increments with the trapezoid integral of the velocity
    increments = np.diff(st.pose, axis=0)
    integral = (st.velocity[1:] + st.velocity[:-1]) / 2 * h
    mismatch = np.abs(increments - integral).max(axis=1)
    # a step straddling a jump of omega by J is off by at most J h / 2 in theta, and only
    # the steps at the arcs' ends straddle one (2 arcs here: 4 jumps)
    jumps = np.abs(np.diff(st.velocity[:, 2]))
    assert np.count_nonzero(mismatch > 1e-6) <= 4
    assert np.all(mismatch <= jumps * h / 2 + 1e-6)
    speed = np.hypot(st.velocity[:, 0], st.velocity[:, 1])
    assert speed.max() <= 0.8 + 1e-9
    # tangent heading: omega = curvature * speed, so the lateral acceleration is speed * |omega|
    assert np.all(speed * np.abs(st.velocity[:, 2]) <= 0.4 + 1e-9)
    assert st.pose[0] == pytest.approx([0, 0, 1.0])
    assert st.pose[-1] == pytest.approx([6, 4, -0.5])
    assert np.all(path.radii > 0)


@pytest.mark.parametrize("kind", ["unicycle", "car"])
def test_a_timed_plan_keeps_its_share_of_the_vehicles_limits(kind):
    vehicle = make_vehicle(kind)
    share = 0.5
    ref, _ = timed_reference([[0, 0], [3, 0], [3, 2], [6, 4], [6.3, 4.1]], speed=5.0,
                             accel=5.0, lateral_accel=5.0, corner_radius=1.0,
                             vehicle=vehicle, share=share)
    h = 1e-3
    t = np.arange(0.0, ref.t_end, h)
    st = ref.at(t)
    v = np.hypot(st.velocity[:, 0], st.velocity[:, 1])
    omega = st.velocity[:, 2]
    lim = vehicle.limits
    # curvature-continuous turns: the turn rate never jumps (a jump would ask an infinite
    # wheel acceleration or steering rate); without a jump |d omega| <= peak |omega'| h
    assert np.abs(np.diff(omega)).max() < 0.05
    slack = 1 + 1e-6
    if kind == "unicycle":
        d = lim.wheel_track / 2
        wheels = np.stack([v + omega * d, v - omega * d])
        assert np.abs(wheels).max() <= share * lim.max_wheel_speed * slack
        assert np.abs(np.diff(wheels, axis=1)).max() / h <= share * lim.max_wheel_accel * 1.01
        assert np.abs(omega).max() <= share * lim.max_turn_rate * slack
    else:
        assert v.max() <= share * lim.max_speed * slack
        assert np.abs(np.diff(v)).max() / h <= share * lim.max_accel * 1.01
        moving = v > 1e-6
        steer = np.arctan(vehicle.wheelbase * omega[moving] / v[moving])
        rate = np.abs(np.diff(steer)) / np.diff(t[moving])
        assert rate.max() <= STEER_RATE_SHARE * share * lim.max_steer_rate * 1.01


def test_a_dubins_path_joins_its_states_with_continuous_curvature():
    rng = np.random.default_rng(3)
    radius = 1.3
    states = np.array([[0, 0, 0], [6, 2, 1.0], [4, 7, 3.0], [-1, 5, -2.0], [0.5, 0.5, 0.2]])
    states[1:, :2] += rng.uniform(-0.5, 0.5, (4, 2))
    path = dubins_path(states, radius, TRANSITION)
    s = np.linspace(0.0, path.length, 400001)
    point, heading, kappa = path.evaluate(s)
    assert point[0] == pytest.approx(states[0, :2]) and point[-1] == pytest.approx(
        states[-1, :2], abs=1e-9)
    assert (heading[-1] - states[-1, 2] + np.pi) % (2 * np.pi) - np.pi == pytest.approx(
        0.0, abs=1e-9)
    ds = s[1] - s[0]
    # the tangent is the derivative of the point (the clothoids' quadrature is exact)
    mid = (heading[1:] + heading[:-1]) / 2
    chord = np.diff(point, axis=0) / ds
    assert np.abs(chord - np.stack([np.cos(mid), np.sin(mid)], axis=-1)).max() < 1e-6
    # continuous curvature, peaking at about 1 / ((1 - transition) radius)
    assert np.abs(np.diff(kappa)).max() <= np.abs(path.curvature_rates).max() * ds * 1.001
    assert path.peak_curvature <= 1.0 / ((1 - TRANSITION) * radius) * 1.01
    # every state is on the path, with its heading
    for q in states[1:-1]:
        k = np.argmin(np.hypot(*(point - q[:2]).T))
        assert np.hypot(*(point[k] - q[:2])) < 0.1 * radius
    # a small turn between two straights takes more of them (no stop for a kink); the
    # Dubins words' micro-turns at the path's ends, where it is at rest, cannot
    kink = dubins_path(np.array([[0, 0, 0], [4, 0.0, 0.02], [8, 0.08, 0.0]]), radius)
    inner = (kink.starts > 1.0) & (kink.starts < 7.0)
    assert np.abs(kink.curvature_rates[inner]).max() < 5.0


@pytest.mark.parametrize("waypoints, what", [
    ([[0, 0], [1, 0], [2, 0], [3, 0], [3, 2]], "collinear vertices are no corners"),
    ([[0, 0], [2.003, 0], [2.003, 3]], "an arc shorter than the speed grid"),
    ([[1, 1], [1.004, 1]], "a 4 mm path"),
])
def test_timing_edge_cases(waypoints, what):
    ref, path = timed_reference(waypoints, speed=1.0, accel=1.0, lateral_accel=1.0,
                                corner_radius=0.001 if "arc" in what else 0.5)
    assert 0 < ref.t_end < 60
    t = np.linspace(0, ref.t_end, 200001)
    st = ref.at(t)
    speed = np.hypot(st.velocity[:, 0], st.velocity[:, 1])
    assert np.all(speed * np.abs(st.velocity[:, 2]) <= 1.0 + 1e-9), what
    moving = speed > 1e-9
    # the reference never stops between its start and its end (no stop at a false corner)
    first, last = np.argmax(moving), len(moving) - 1 - np.argmax(moving[::-1])
    assert moving[first:last + 1].all(), what
    if "collinear" in what:
        assert len(path.radii) == 1


def test_a_fast_turn_between_two_rows_is_seen():
    # held (v, omega) = (1, 2 pi) for 1 s: a full circle of radius 0.16 m through the box,
    # though the two rows are the same pose
    box = shapely.box(0.0, 0.4, 0.2, 0.6)
    q = [[0, 0, 0], [0, 0, 2 * np.pi]]
    controls = np.array([[1.0, 2 * np.pi], [1.0, 2 * np.pi]])
    check = verify_motion(Unicycle(), [0, 1], q, box, (-5, -5, 5, 5), controls=controls)
    assert not check.collision_free
    assert check.travel_between_checks > 2 * np.pi * 0.16


def test_a_footprint_outside_the_map_has_no_clearance():
    from transverse.planning import footprint_clearance

    assert footprint_clearance(Unicycle(), [[30, 30, 0], [10, 10, 0]], None,
                               (0, 0, 20, 20)).tolist()[0] == 0.0


def test_a_motion_through_an_obstacle_is_not_certified():
    box = shapely.box(2.0, -0.5, 2.5, 0.5)
    t = np.linspace(0, 4, 4001)
    q = np.stack([t, 0 * t, 0 * t], axis=1)  # straight through the box
    check = verify_motion(Unicycle(), t, q, box, (-1, -2, 6, 2))
    assert not check.collision_free and check.min_clearance == 0
    passing = np.stack([t, 0 * t - 1.2, 0 * t], axis=1)
    check = verify_motion(Unicycle(), t, passing, box, (-1, -2, 6, 2))
    assert check.collision_free and 0 < check.min_clearance < 0.5


@pytest.mark.parametrize("start, goal, message", [
    ((8.0, 1.0, 0.0), (14.0, 6.0, 0.0), "start (8, 1) is 0 m from an obstacle"),
    ((2.0, 2.0, 0.0), (20.0, 6.0, 0.0), "goal (20, 6) is outside the map"),
    ((2.0, 2.0, 0.0), (14.0, 6.0), "goal must be three finite numbers"),
])
def test_bad_start_or_goal(start, goal, message):
    world = Map.load(MAPS / "narrow-passage.json")
    with pytest.raises(ParameterError, match=message.replace("(", r"\(").replace(")", r"\)")):
        plan(world, start, goal, "unicycle")


def test_no_path_is_a_clear_error():
    walled = Map((0, 0, 10, 4), [shapely.box(4.5, 0, 5.5, 4)], name="walled")
    with pytest.raises(ParameterError, match="no path"):
        plan(walled, (1, 2, 0), (9, 2, 0), "unicycle", time_limit=0.1)


@pytest.mark.parametrize("kind, params", [
    ("unicycle", {}), ("car", {}), ("unicycle-trailers", {"hitches": [0.6]}),
    ("unicycle-trailers", {"hitches": [0.6, 0.4]}), ("car-trailers", {"hitches": [0.6]}),
])
def test_the_footprint_disc_covers_the_vehicle_in_any_configuration(kind, params):
    veh = make_vehicle(kind, **params)
    q = np.zeros((20000, veh.dim))
    q[:, 2:] = np.random.default_rng(5).uniform(-1.55, 1.55, (20000, veh.dim - 2))
    corners = np.concatenate(veh.outlines(q), axis=1)
    reach = np.linalg.norm(corners - veh.tracked_pose(q)[:, None, :2], axis=-1).max()
    radius = footprint_radius(veh)
    assert reach <= radius + 1e-12
    assert reach > radius - 0.01  # and the bound is nearly attained: not wastefully large


def plan_cli(*args) -> int:
    """``transverse plan ARGS`` in this process: its exit status."""
    try:
        return cli.main(["plan", *map(str, args)])
    except SystemExit as exc:  # argparse's own errors exit rather than return
        return exc.code


def test_cli_plan(tmp_path):
    # The one run through the installed entry point, in its own process.
    proc = subprocess.run([sys.executable, "-m", "transverse.cli", "plan", "--map",
                           str(MAPS / "narrow-passage.json"), "--vehicle", "car", "--format",
                           "mcap", "--out", str(tmp_path)], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert {p.name for p in tmp_path.iterdir()} == {"trajectory.csv", "metrics.json",
                                                    "plan.png", "run.mcap"}
    # the recording has the map (tests/test_bags.py checks the rest of its channels)
    with open(tmp_path / "run.mcap", "rb") as stream:
        summary = make_reader(stream).get_summary()
    channels = {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}
    assert channels["/map"] == "nav_msgs/msg/OccupancyGrid"
    assert channels["/vehicle/pose"] == "geometry_msgs/msg/PoseStamped"
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["collision_free"] and m["goal_reached"] and m["vehicle"]["type"] == "car"
    assert m["rate"] == 100  # the default control rate
    assert m["limits"] == make_vehicle("car").limits.as_dict()  # a small car's
    assert set(m["limit_violations"]) == set(m["limits"])
    header = (tmp_path / "trajectory.csv").read_text().splitlines()[0].split(",")
    assert header[:7] == ["t", "x", "y", "theta", "steer", "v", "steer_rate"]
    assert header[-1] == "bound"
    assert "collision-free" in proc.stdout


@pytest.mark.parametrize("args, message", [
    (["--map", "missing.json"], "missing.json"),
    (["--map", MAPS / "corridor.json", "--start", "1,2"], "--start must be three"),
    (["--map", MAPS / "corridor.json", "--start", "-5,2,0"], "outside the map"),
    (["--map", MAPS / "corridor.json", "--precision", "0"], "--precision must be a positive"),
    (["--map", MAPS / "corridor.json", "--wheelbase", "0.4"], "--wheelbase applies to"),
    (["--map", MAPS / "corridor.json", "--planner", "astar"], "astar"),
    (["--map", MAPS / "corridor.json", "--max-steer", "0.5"],
     "--max-steer 0.5 does not apply to --vehicle unicycle"),
    (["--map", MAPS / "corridor.json", "--vehicle", "car", "--max-steer", "2"],
     "--max-steer must be below pi/2"),
])
def test_cli_plan_bad_input(tmp_path, capsys, args, message):
    out = tmp_path / "out"
    status = plan_cli(*args, "--out", out)
    stderr = capsys.readouterr().err
    assert status == 2, stderr
    assert message in stderr and stderr.strip().count("\n") == 0
    assert not out.exists()


MALFORMED = {
    "bad.json": ('{"bounds": [0, 0, 10, 5], "obstacles": [', "bad.json"),
    "short.json": ('{"bounds": [0, 0, 10, 5], "obstacles": [{"polygon": [[1, 1], [2, 2]]}]}',
                   "at least 3"),
    "bounds.json": ('{"bounds": [0, 0, 10], "obstacles": []}', "bounds"),
    "noimage.yaml": ("image: nothere.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\n"
                     "occupied_thresh: 0.65\nfree_thresh: 0.2\n", "nothere.pgm"),
    "resolution.yaml": ("image: maze.pgm\nresolution: -1\norigin: [0, 0, 0]\nnegate: 0\n"
                        "occupied_thresh: 0.65\nfree_thresh: 0.2\n", "resolution"),
}


@pytest.mark.parametrize("name", MALFORMED)
def test_cli_malformed_map(tmp_path, capsys, name):
    text, message = MALFORMED[name]
    (tmp_path / name).write_text(text)
    status = plan_cli("--map", tmp_path / name, "--start", "1,1,0", "--goal", "2,2,0", "--out",
                      tmp_path / "out")
    stderr = capsys.readouterr().err
    assert status == 2, stderr
    assert message in stderr and stderr.strip().count("\n") == 0
    assert "Traceback" not in stderr
    assert not (tmp_path / "out").exists()


def test_cli_start_in_collision_and_unreachable_goal(tmp_path, capsys):
    walled = tmp_path / "walled.json"
    walled.write_text(json.dumps({"bounds": [0, 0, 10, 4],
                                  "obstacles": [{"polygon": [[4.5, 0], [5.5, 0], [5.5, 4],
                                                             [4.5, 4]]}]}))
    status = plan_cli("--map", walled, "--start", "5,2,0", "--goal", "9,2,0", "--out",
                      tmp_path / "a")
    assert status == 2 and "start (5, 2) is 0 m from an obstacle" in capsys.readouterr().err
    status = plan_cli("--map", walled, "--start", "1,2,0", "--goal", "9,2,0", "--time-limit",
                      "0.1", "--out", tmp_path / "b")
    stderr = capsys.readouterr().err
    assert status == 2 and "no path exists" in stderr
    assert stderr.strip().count("\n") == 0
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()
