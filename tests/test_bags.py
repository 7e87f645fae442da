"""ROS 2 bags in (``Reference.from_bag``) and MCAP recordings out (``Result.to_mcap``).

The bags are written by ``rosbags`` itself, with both storage plugins, and hold a known
motion: a circle (radius 2 m at 0.5 m/s, counterclockwise from the origin heading 2.5 rad,
so that the heading passes pi) sampled at 20 Hz for 4 s, with stamps starting at a clock
time (as a real bag's do). The recordings are read back with the ``mcap`` reader and the ROS 2
decoder, as Foxglove reads them.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

import transverse as tv
from transverse import cli
from transverse.errors import InputFileError, ParameterError, TransverseError

TYPES = get_typestore(Stores.ROS2_HUMBLE)
RADIUS, SPEED, RATE, DURATION = 2.0, 0.5, 20.0, 4.0
HEADING = 2.5  # rad at the start: the heading passes pi, where a quaternion's yaw wraps
# a clock time with a fractional second, so that the shift to t = 0 is exercised
START_NS = 1_700_000_000 * 10**9 + 123_456_789
STORAGES = {"sqlite3": StoragePlugin.SQLITE3, "mcap": StoragePlugin.MCAP}
TYPE_NAMES = {"path": "nav_msgs/msg/Path", "odometry": "nav_msgs/msg/Odometry",
              "pose": "geometry_msgs/msg/PoseStamped", "tf": "tf2_msgs/msg/TFMessage"}


def circle(t):
    """Pose and velocity of the circle at times t, (..., 3) each."""
    th = HEADING + SPEED / RADIUS * t
    pose = np.stack([RADIUS * (np.sin(th) - np.sin(HEADING)),
                     RADIUS * (np.cos(HEADING) - np.cos(th)), th], axis=-1)
    velocity = np.stack([SPEED * np.cos(th), SPEED * np.sin(th), np.full_like(t, SPEED / RADIUS)],
                        axis=-1)
    return pose, velocity


# --- writing bags ---------------------------------------------------------------------------

def _msg(name, *args):
    return TYPES.types[name](*args)


def _header(ns: int, frame: str):
    return _msg("std_msgs/msg/Header", _msg("builtin_interfaces/msg/Time", ns // 10**9,
                                            ns % 10**9), frame)


def _pose(x, y, yaw):
    return _msg("geometry_msgs/msg/Pose", _msg("geometry_msgs/msg/Point", x, y, 0.0),
                _msg("geometry_msgs/msg/Quaternion", 0.0, 0.0, math.sin(yaw / 2),
                     math.cos(yaw / 2)))


def _stamps(n: int) -> list[int]:
    return [START_NS + round(i * 1e9 / RATE) for i in range(n)]


def _messages(kind: str, stamps: list[int], poses: np.ndarray) -> list[tuple[int, object]]:
    """(record time, message) of a topic of ``kind`` holding the timed poses."""
    # record times (the order the bag keeps) are later than the stamps and jittered, so
    # that a reader taking them for the stamps would be seen
    record = [START_NS + round(i * 1e9 / RATE) + 5_000_000 + 1_000_000 * (i % 3)
              for i in range(len(stamps))]
    if kind == "path":
        poses_msgs = [_msg("geometry_msgs/msg/PoseStamped", _header(s, "map"), _pose(*p))
                      for s, p in zip(stamps, poses, strict=True)]
        # an earlier, shorter plan first: the last message is the one read
        early = _msg("nav_msgs/msg/Path", _header(stamps[0], "map"), poses_msgs[:7])
        last = _msg("nav_msgs/msg/Path", _header(stamps[0], "map"), poses_msgs)
        return [(record[0], early), (record[-1], last)]
    out = []
    zero_twist = _msg("geometry_msgs/msg/TwistWithCovariance", _msg(
        "geometry_msgs/msg/Twist", _msg("geometry_msgs/msg/Vector3", 9.0, 9.0, 9.0),
        _msg("geometry_msgs/msg/Vector3", 9.0, 9.0, 9.0)), np.zeros(36))
    for r, s, (x, y, yaw) in zip(record, stamps, poses, strict=True):
        if kind == "odometry":
            # a twist that disagrees with the poses: it must not be used
            message = _msg("nav_msgs/msg/Odometry", _header(s, "odom"), "base_link",
                           _msg("geometry_msgs/msg/PoseWithCovariance", _pose(x, y, yaw),
                                np.zeros(36)), zero_twist)
        elif kind == "pose":
            message = _msg("geometry_msgs/msg/PoseStamped", _header(s, "map"),
                           _pose(x, y, yaw))
        else:
            def transform(child, px, py, pyaw, s=s):
                q = _pose(px, py, pyaw).orientation
                return _msg("geometry_msgs/msg/TransformStamped", _header(s, "odom"), child,
                            _msg("geometry_msgs/msg/Transform",
                                 _msg("geometry_msgs/msg/Vector3", px, py, 0.0), q))
            # another frame in the same messages, which must not be mixed in
            message = _msg("tf2_msgs/msg/TFMessage", [transform("laser", 5.0, 5.0, 1.0),
                                                      transform("base_link", x, y, yaw)])
        out.append((r, message))
    return out


def write_bag(folder: Path, topics: dict[str, tuple[str, list[tuple[int, object]]]],
              storage: str = "sqlite3") -> Path:
    """A rosbag2 folder with ``{topic: (kind, [(record time, message), ...])}``."""
    with Writer(folder, version=9, storage_plugin=STORAGES[storage]) as writer:
        for topic, (kind, messages) in topics.items():
            name = TYPE_NAMES.get(kind, kind)
            connection = writer.add_connection(topic, name, typestore=TYPES)
            for record, message in messages:
                writer.write(connection, record, TYPES.serialize_cdr(message, name))
    return folder


def sampled_circle() -> tuple[list[int], np.ndarray]:
    """The stamps (ns) and poses of the circle's samples, the heading wrapped to (-pi, pi]."""
    stamps = _stamps(round(DURATION * RATE) + 1)
    pose, _ = circle((np.array(stamps) - START_NS) / 1e9)
    pose[:, 2] = (pose[:, 2] + np.pi) % (2 * np.pi) - np.pi  # as a quaternion gives it back
    return stamps, pose


def circle_bag(folder: Path, kind: str, storage: str = "sqlite3") -> Path:
    """A bag whose topic /ref of ``kind`` holds the circle, and a String topic /chatter."""
    stamps, pose = sampled_circle()
    chatter = [(stamps[0], _msg("std_msgs/msg/String", "hello"))]
    return write_bag(folder, {"/ref": (kind, _messages(kind, stamps, pose)),
                              "/chatter": ("std_msgs/msg/String", chatter)}, storage)


# --- reading them back ------------------------------------------------------------------------

@pytest.mark.parametrize("storage", STORAGES)
@pytest.mark.parametrize("kind", TYPE_NAMES)
def test_bag_reads_back_the_motion(tmp_path, kind, storage):
    bag = circle_bag(tmp_path / "run", kind, storage)
    frame = "base_link" if kind == "tf" else None
    ref = tv.Reference.from_bag(bag, "/ref", frame=frame)
    assert ref.t0 == 0.0  # the first stamp is t = 0
    assert ref.t_end == pytest.approx(DURATION, abs=1e-9)
    assert ref.name == "run:/ref" + (":base_link" if frame else "")
    t = np.linspace(0.0, DURATION, 1001)
    state, (pose, velocity) = ref.at(t), circle(t)
    # Clean samples: the smoothing spline nearly interpolates, its error 2e-5 m at most
    # (near the ends, where the natural boundary condition bends it); 1e-4 leaves room.
    np.testing.assert_allclose(state.pose[:, :2], pose[:, :2], atol=1e-4)
    # the heading is unwrapped: continuous through pi, not wrapped to (-pi, pi]
    np.testing.assert_allclose(state.theta, pose[:, 2], atol=1e-4)
    # The velocity is the spline's derivative: within 1e-6 away from the ends, and within
    # 5e-3 m/s over the first and last second, where the boundary condition costs accuracy.
    inner = (t > 1.0) & (t < DURATION - 1.0)
    np.testing.assert_allclose(state.velocity[inner], velocity[inner], atol=1e-6)
    np.testing.assert_allclose(state.velocity, velocity, atol=5e-3)


def test_bag_reference_is_the_csv_reference(tmp_path):
    """The same samples make the same reference from a bag as from a CSV: one code path."""
    bag = circle_bag(tmp_path / "run", "pose")
    stamps, pose = sampled_circle()
    t = (np.array(stamps) - START_NS) / 1e9
    # the yaw the bag holds: that of the quaternion written, as the reader computes it
    qz, qw = np.sin(pose[:, 2] / 2), np.cos(pose[:, 2] / 2)
    pose[:, 2] = np.arctan2(2 * (qw * qz), qw**2 - qz**2)
    csv = tmp_path / "ref.csv"
    np.savetxt(csv, np.column_stack([t, pose]), delimiter=",", header="t,x,y,theta",
               comments="", fmt="%.17g")
    times = np.linspace(0, DURATION, 77)
    a, b = tv.Reference.from_bag(bag, "/ref").at(times), tv.Reference.from_csv(csv).at(times)
    np.testing.assert_array_equal(a.pose, b.pose)
    np.testing.assert_array_equal(a.velocity, b.velocity)


def test_bag_file_inside_the_folder_is_read(tmp_path):
    bag = circle_bag(tmp_path / "run", "odometry", "mcap")
    (file,) = bag.glob("*.mcap")
    ref = tv.Reference.from_bag(file, "/ref")
    np.testing.assert_allclose(ref.pose(3.5), circle(np.array(3.5))[0], atol=1e-4)
    assert ref.pose(3.5)[2] > np.pi


# --- the bad-input contract -------------------------------------------------------------------

def _refused(error, match, path, topic="/ref", frame=None):
    with pytest.raises(error, match=match) as info:
        tv.Reference.from_bag(path, topic, frame=frame)
    assert isinstance(info.value, TransverseError)
    assert "\n" not in str(info.value)  # one line, as the command line prints it
    return str(info.value)


def test_missing_bag(tmp_path):
    _refused(InputFileError, r"nowhere: no such bag", tmp_path / "nowhere")


def test_folder_that_is_not_a_bag(tmp_path):
    (tmp_path / "empty").mkdir()
    _refused(InputFileError, r"empty: not a readable ROS 2 bag", tmp_path / "empty")
    (tmp_path / "notes.txt").write_text("hello")
    _refused(InputFileError, r"notes\.txt: not a readable ROS 2 bag", tmp_path / "notes.txt")


@pytest.mark.parametrize("storage", STORAGES)
@pytest.mark.parametrize("keep", [0.0, 0.5, 0.9])
def test_truncated_bag(tmp_path, storage, keep):
    bag = circle_bag(tmp_path / "run", "pose", storage)
    (file,) = [p for p in bag.iterdir() if p.suffix in (".db3", ".mcap")]
    data = file.read_bytes()
    file.write_bytes(data[:int(len(data) * keep)])
    _refused(InputFileError, r"run: not a readable ROS 2 bag", bag)


def test_missing_topic_lists_the_topics(tmp_path):
    bag = circle_bag(tmp_path / "run", "odometry")
    text = _refused(ParameterError, r"topic '/odom' is not in the bag", bag, "/odom")
    assert "/ref (nav_msgs/msg/Odometry)" in text and "/chatter (std_msgs/msg/String)" in text
    _refused(ParameterError, r"no topic given; its pose topics: /ref", bag, None)


def test_wrong_type_names_it_and_the_supported_ones(tmp_path):
    bag = circle_bag(tmp_path / "run", "pose")
    text = _refused(ParameterError, r"topic /chatter has type std_msgs/msg/String, which is "
                                    r"not a pose", bag, "/chatter")
    assert all(name in text for name in TYPE_NAMES.values())


def test_tf_frame_contract(tmp_path):
    bag = circle_bag(tmp_path / "run", "tf")
    text = _refused(ParameterError, r"no transform to child frame 'base_footprint'", bag,
                    frame="base_footprint")
    assert "base_link (in odom), laser (in odom)" in text
    _refused(ParameterError, r"choose a child frame .*base_link \(in odom\)", bag)
    other = circle_bag(tmp_path / "odom", "odometry")
    _refused(ParameterError, r"frame 'base_link' applies only to a tf2_msgs/msg/TFMessage",
             other, frame="base_link")


def _poses_bag(folder, stamps, poses=None, kind="pose"):
    poses = np.zeros((len(stamps), 3)) if poses is None else poses
    return write_bag(folder, {"/ref": (kind, _messages(kind, stamps, poses))})


def test_too_few_poses(tmp_path):
    _refused(InputFileError, r"topic /ref: 4 messages; at least 5 timed poses",
             _poses_bag(tmp_path / "few", _stamps(4)))
    _refused(InputFileError, r"topic /ref: 4 poses of the Path",
             _poses_bag(tmp_path / "few_path", _stamps(4), kind="path"))
    # a topic recorded with no message at all
    empty = write_bag(tmp_path / "empty", {"/ref": ("path", []), "/tf": ("tf", [])})
    _refused(InputFileError, r"topic /ref: 0 poses of the Path", empty)
    _refused(ParameterError, r"no transform to child frame 'base_link'; its child frames: "
                             r"none", empty, "/tf", "base_link")


def test_stamps_not_increasing(tmp_path):
    stamps = _stamps(8)
    stamps[5] = stamps[3]
    _refused(InputFileError, r"the stamp of pose 5 \(1700000000\.273456789 s\) does not "
                             r"increase from that of pose 4", _poses_bag(tmp_path / "back",
                                                                          stamps))


def test_untimed_path(tmp_path):
    _refused(InputFileError, r"every header stamp is zero.*untimed",
             _poses_bag(tmp_path / "plan", [0] * 8, kind="path"))


def test_poses_in_several_frames_or_without_rotation(tmp_path):
    stamps = _stamps(6)
    messages = _messages("pose", stamps, np.zeros((6, 3)))
    messages[2][1].header.frame_id = "odom"
    bag = write_bag(tmp_path / "mixed", {"/ref": ("pose", messages)})
    _refused(InputFileError, r"several frames \('map', 'odom'\)", bag)
    messages = _messages("pose", stamps, np.zeros((6, 3)))
    q = messages[4][1].pose.orientation
    q.x = q.y = q.z = q.w = 0.0
    _refused(InputFileError, r"pose 4 has a zero quaternion",
             write_bag(tmp_path / "zero", {"/ref": ("pose", messages)}))


def test_cli_refuses_a_bad_bag_in_one_line(tmp_path, capsys):
    bag = circle_bag(tmp_path / "run", "pose")
    for args in (["--topic", "/odom"], []):
        status = cli.main(["track", "--vehicle", "unicycle", "--reference-bag", str(bag),
                           *args, "--out", str(tmp_path / "out")])
        err = capsys.readouterr().err
        assert status == 2
        assert err.count("\n") == 1 and err.startswith("transverse track: error: ")
        assert "Traceback" not in err
    assert not (tmp_path / "out").exists()
    status = cli.main(["track", "--vehicle", "unicycle", "--reference", "line", "--topic",
                       "/ref", "--out", str(tmp_path / "out")])
    assert status == 2
    assert "--topic and --frame apply to --reference-bag" in capsys.readouterr().err


def test_unreadable_copy_is_refused_not_crashed(tmp_path):
    """A bag folder whose metadata names a storage file that is gone."""
    bag = circle_bag(tmp_path / "run", "pose", "mcap")
    for file in bag.glob("*.mcap"):
        file.unlink()
    _refused(InputFileError, r"run: not a readable ROS 2 bag", bag)


# --- MCAP recordings --------------------------------------------------------------------------

SINGLE_TOPICS = {"/reference/pose": "geometry_msgs/msg/PoseStamped",
                 "/reference/path": "nav_msgs/msg/Path",
                 "/tube": "visualization_msgs/msg/Marker",
                 "/tf": "tf2_msgs/msg/TFMessage"}
ROBOT_TOPICS = {"/vehicle/pose": "geometry_msgs/msg/PoseStamped",
                "/vehicle/tracked_pose": "geometry_msgs/msg/PoseStamped",
                "/vehicle/footprint": "visualization_msgs/msg/Marker",
                "/controls": "std_msgs/msg/Float64MultiArray",
                "/controls/commanded": "std_msgs/msg/Float64MultiArray",
                "/errors": "std_msgs/msg/Float64MultiArray"}


def read_mcap(path: Path) -> tuple[dict[str, str], dict[str, list]]:
    """{topic: schema name} and {topic: [(log time, decoded message), ...]} of a recording,
    read as Foxglove does: the mcap reader with the ROS 2 decoder, in log-time order."""
    with open(path, "rb") as stream:
        reader = make_reader(stream, validate_crcs=True, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        schemas = {c.topic: summary.schemas[c.schema_id].name
                   for c in summary.channels.values()}
        assert all(c.message_encoding == "cdr" for c in summary.channels.values())
        messages = {topic: [] for topic in schemas}
        for _, channel, message, decoded in reader.iter_decoded_messages(log_time_order=True):
            messages[channel.topic].append((message.log_time, decoded))
    return schemas, messages


def stamp(header) -> int:
    return header.stamp.sec * 10**9 + header.stamp.nanosec


def yaw(q) -> float:
    return math.atan2(2 * q.w * q.z, q.w**2 - q.z**2)


def wrapped(angles) -> np.ndarray:
    return np.angle(np.exp(1j * np.asarray(angles)))


def check_poses(messages, poses: np.ndarray, stamps: np.ndarray) -> None:
    got = np.array([[m.pose.position.x, m.pose.position.y, yaw(m.pose.orientation)]
                    for _, m in messages])
    np.testing.assert_array_equal(got[:, :2], poses[:, :2])
    # theta goes through sin and cos of its half: a few rounding units, on the circle
    np.testing.assert_allclose(wrapped(got[:, 2] - poses[:, 2]), 0.0, atol=1e-14)
    assert [stamp(m.header) for _, m in messages] == stamps.tolist()
    assert all(m.header.frame_id == "world" for _, m in messages)


def check_arrays(messages, values: np.ndarray, label: str) -> None:
    assert all(m.layout.dim[0].label == label for _, m in messages)
    np.testing.assert_array_equal(np.array([m.data for _, m in messages]), values)


@pytest.fixture(scope="module")
def line_run():
    """A unicycle on ``line`` for 2 s at 50 Hz, off the reference at the start."""
    ref = tv.Reference.builtin("line")
    tracker = tv.Tracker.for_vehicle("unicycle", 0.3, rate=50)
    return tv.simulate(tracker, ref, [-0.4, 0.3, 0.4], 2.0, rate=50, midpoint=True)


def test_mcap_recording_holds_the_run(tmp_path, line_run):
    res = line_run
    res.to_mcap(tmp_path / "run.mcap")
    schemas, messages = read_mcap(tmp_path / "run.mcap")
    assert schemas == {**SINGLE_TOPICS, **ROBOT_TOPICS}
    with open(tmp_path / "run.mcap", "rb") as stream:
        (metadata,) = make_reader(stream).iter_metadata()
    assert metadata.name == "transverse"
    assert metadata.metadata["vehicle"] == "unicycle" and metadata.metadata["robots"] == "1"
    stamps = np.round(res.t * 1e9).astype(np.int64)
    n = len(res.t)
    for topic, found in messages.items():
        assert len(found) == (1 if topic == "/reference/path" else n), topic
        if len(found) > 1:
            times = [log for log, _ in found]
            assert times == stamps.tolist()  # log time = header stamp: strictly increasing
            assert np.all(np.diff(times) > 0)
    check_poses(messages["/vehicle/pose"], res.q[:, :3], stamps)
    check_poses(messages["/vehicle/tracked_pose"], res.tracked, stamps)
    check_poses(messages["/reference/pose"], res.reference.pose, stamps)
    check_arrays(messages["/controls"], res.controls, "v,omega")
    check_arrays(messages["/controls/commanded"], res.commanded, "v,omega")
    check_arrays(messages["/errors"], np.column_stack([res.errors.position, res.errors.heading,
                                                       res.bound()]),
                 "position,heading,bound")
    tube = [m for _, m in messages["/tube"]]
    assert all(m.type == 3 and m.header.frame_id == "world" for m in tube)  # CYLINDER
    np.testing.assert_array_equal([m.scale.x / 2 for m in tube], res.bound())
    np.testing.assert_array_equal([[m.pose.position.x, m.pose.position.y] for m in tube],
                                  res.reference.pose[:, :2])
    # the footprint: the outlines' edges, as point pairs
    polygons = res.vehicle.outlines(res.q[-1])
    last = messages["/vehicle/footprint"][-1][1]
    assert last.type == 5  # LINE_LIST
    assert len(last.points) == 2 * sum(len(p) for p in polygons)
    body = polygons[0]
    np.testing.assert_array_equal([[p.x, p.y] for p in last.points[:2 * len(body):2]], body)
    np.testing.assert_array_equal([[p.x, p.y] for p in last.points[1:2 * len(body):2]],
                                  np.roll(body, -1, axis=0))
    # /tf: the vehicle's and the reference's frames in world, at every sample
    for k, (_, message) in enumerate(messages["/tf"]):
        frames = {tr.child_frame_id: tr for tr in message.transforms}
        assert set(frames) == {"base_link", "reference"}
        assert all(tr.header.frame_id == "world" and stamp(tr.header) == stamps[k]
                   for tr in message.transforms)
        base = frames["base_link"].transform
        assert (base.translation.x, base.translation.y) == tuple(res.q[k, :2])
        assert wrapped(yaw(base.rotation) - res.q[k, 2]) == pytest.approx(0.0, abs=1e-14)
    path = messages["/reference/path"][0][1]
    assert len(path.poses) == n
    assert path.poses[-1].pose.position.x == res.reference.pose[-1, 0]


def test_mcap_batch_has_one_namespace_per_robot(tmp_path):
    ref = tv.Reference.builtin("circle")
    tracker = tv.Tracker.for_vehicle("car", 0.4, rate=50)
    q0 = np.array([[-0.3, 0.2, 0.2, 0.0], [0.3, -0.2, -0.2, 0.0]])
    res = tv.simulate(tracker, ref, q0, 1.0, rate=50)
    res.to_mcap(tmp_path / "batch.mcap")
    schemas, messages = read_mcap(tmp_path / "batch.mcap")
    assert set(schemas) == set(SINGLE_TOPICS) | {f"/robot{i}{topic}" for i in range(2)
                                                 for topic in ROBOT_TOPICS}
    stamps = np.round(res.t * 1e9).astype(np.int64)
    for i in range(2):
        check_poses(messages[f"/robot{i}/vehicle/pose"], res.q[:, i, :3], stamps)
        check_arrays(messages[f"/robot{i}/controls"], res.controls[:, i], "v,steer_rate")
        check_arrays(messages[f"/robot{i}/errors"],
                     np.column_stack([res.errors.position[:, i], res.errors.heading[:, i],
                                      res.bound()]), "position,heading,bound")
    frames = {tr.child_frame_id for tr in messages["/tf"][0][1].transforms}
    assert frames == {"reference", "robot0/base_link", "robot1/base_link"}


def test_mcap_train_has_a_frame_per_trailer(tmp_path):
    ref = tv.Reference.builtin("line")
    tracker = tv.Tracker.for_vehicle("unicycle-trailers", 0.5, rate=50, hitches=[0.5, 0.4])
    from transverse.report import default_initial

    q0 = default_initial(tracker.vehicle, ref.pose(0.0))
    res = tv.simulate(tracker, ref, q0, 0.5, rate=50)
    res.to_mcap(tmp_path / "train.mcap")
    _, messages = read_mcap(tmp_path / "train.mcap")
    frames = {tr.child_frame_id: tr.transform for tr in messages["/tf"][-1][1].transforms}
    assert set(frames) == {"base_link", "trailer_1", "trailer_2", "reference"}
    last = frames["trailer_2"]
    # the last trailer is the tracked body
    assert (last.translation.x, last.translation.y) == pytest.approx(tuple(res.tracked[-1, :2]),
                                                                     abs=1e-15)


def test_mcap_map_is_an_occupancy_grid(tmp_path, line_run):
    import shapely

    from transverse.mcap_recording import write_mcap
    from transverse.planning.maps import Map

    world = Map((0.0, -1.0, 4.0, 1.0), [shapely.box(1.0, 0.0, 2.0, 0.5)], name="box")
    write_mcap(line_run, tmp_path / "plan.mcap", world=world)
    schemas, messages = read_mcap(tmp_path / "plan.mcap")
    assert schemas["/map"] == "nav_msgs/msg/OccupancyGrid"
    ((log, grid),) = messages["/map"]
    assert log == round(line_run.t[0] * 1e9)
    info = grid.info
    assert (info.width, info.height) == (80, 40)
    assert info.resolution == pytest.approx(0.05)
    assert (info.origin.position.x, info.origin.position.y) == (0.0, -1.0)
    cells = np.array(grid.data).reshape(info.height, info.width)  # row 0 at the origin
    occupied = np.argwhere(cells == 100)
    assert set(np.unique(cells)) == {0, 100}
    # exactly the cells of the box x in [1, 2], y in [0, 0.5]: columns 20-39, rows 20-29
    assert occupied[:, 1].min() == 20 and occupied[:, 1].max() == 39
    assert occupied[:, 0].min() == 20 and occupied[:, 0].max() == 29
    assert len(occupied) == 20 * 10


def test_mcap_refuses_negative_times(tmp_path):
    t = np.linspace(-1.0, 1.0, 21)
    csv = tmp_path / "ref.csv"
    np.savetxt(csv, np.column_stack([t, 0.3 * t, 0 * t, 0 * t]), delimiter=",",
               header="t,x,y,theta", comments="")
    ref = tv.Reference.from_csv(csv)
    tracker, _ = tv.tracker_for_reference("unicycle", ref, 0.3, duration=0.5, rate=20)
    res = tv.simulate(tracker, ref, [-0.4, 0.2, 0.1], 0.5, rate=20)
    with pytest.raises(ParameterError, match=r"times >= 0 .* starts at t = -1 s"):
        res.to_mcap(tmp_path / "run.mcap")


def test_cli_tracks_a_bag_and_records_mcap(tmp_path):
    bag = circle_bag(tmp_path / "run", "tf", "mcap")
    out = tmp_path / "out"
    status = cli.main(["track", "--vehicle", "unicycle", "--reference-bag", str(bag),
                       "--topic", "/ref", "--frame", "base_link", "--duration", "2",
                       "--rate", "50", "--precision", "0.3", "--format", "mcap",
                       "--out", str(out)])
    assert status == 0
    assert {p.name for p in out.iterdir()} == {"trajectory.csv", "metrics.json",
                                               "tracking.png", "run.mcap"}
    traj = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1)
    ref = tv.Reference.from_bag(bag, "/ref", frame="base_link")
    # the run follows the bag's reference (t from 0 at the first stamp) ...
    np.testing.assert_allclose(traj[:, 9:12], ref.pose(traj[:, 0]), atol=1e-12)
    _, messages = read_mcap(out / "run.mcap")
    # ... and the recording holds every row of the trajectory
    assert len(messages["/vehicle/pose"]) == len(traj) == 101
