"""ROS 2 bags as references: the timed poses of one topic, read with ``rosbags``.

:meth:`~transverse.references.Reference.from_bag` documents what is read and delegates to
:func:`read_bag`. No ROS installation is needed: ``rosbags`` reads rosbag2 folders of both
storage plugins (sqlite3 ``.db3`` and MCAP) and deserialises the messages itself, with the
definitions the bag carries (or ROS 2 Humble's for a bag that carries none).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputFileError, ParameterError, TransverseError
from .sampled import MIN_SAMPLES, motion_from_samples
from .state import Evaluator

__all__ = ["POSE_TYPES", "read_bag"]

PATH = "nav_msgs/msg/Path"
ODOMETRY = "nav_msgs/msg/Odometry"
POSE_STAMPED = "geometry_msgs/msg/PoseStamped"
TF = "tf2_msgs/msg/TFMessage"
#: the message types a reference can be read from
POSE_TYPES = (PATH, ODOMETRY, POSE_STAMPED, TF)


@dataclass(frozen=True)
class _Sample:
    """One timed pose as a message holds it: header stamp (ns), frame, position, rotation."""

    stamp: int
    frame_id: str
    x: float
    y: float
    quaternion: tuple[float, float, float, float]  # x, y, z, w


def read_bag(path: str | os.PathLike, topic: str | None, *, frame: str | None = None
             ) -> tuple[Evaluator, float, str]:
    """Read a topic's timed poses into a motion; see
    :meth:`~transverse.references.Reference.from_bag`.

    Parameters
    ----------
    path : str or path-like
        The rosbag2 folder, or its ``.db3`` or ``.mcap`` file.
    topic : str or None
        The topic; None is refused with the list of the bag's topics.
    frame : str, optional
        The child frame, for a ``tf2_msgs/msg/TFMessage`` topic (and only for one).

    Returns
    -------
    evaluate : callable
        ``evaluate(t) -> (pose, velocity)``, t in seconds since the first stamp.
    t_end : float
        The last stamp, seconds since the first.
    name : str
        ``"BAG:TOPIC"`` (``"BAG:TOPIC:FRAME"`` for a transform).

    Raises
    ------
    InputFileError
        For a missing or unreadable bag, and for poses that do not make a reference.
    ParameterError
        For a topic the bag does not have, of a type that is not a pose, or a frame that is
        missing, not on the topic, or given for a topic that is not a transform.
    """
    path = Path(path)
    msgtype, messages = _read_topic(path, topic, frame)
    where = f"{path}: topic {topic}" + (f", frame {frame}" if frame is not None else "")
    samples = _SAMPLES[msgtype](messages, frame, path, topic)
    t, pose = _timed_poses(samples, where, msgtype)
    name = f"{path.stem}:{topic}" + (f":{frame}" if frame is not None else "")
    return motion_from_samples(t, pose), float(t[-1]), name


def _read_topic(path: Path, topic: str | None, frame: str | None) -> tuple[str, list[Any]]:
    """The topic's type and its deserialised messages (for a Path, only the last)."""
    with _open(path) as reader:
        topics = {name: _normalised(info.msgtype) for name, info in reader.topics.items()}
        if topic is None or topic not in topics:
            problem = ("no topic given" if topic is None
                       else f"topic {topic!r} is not in the bag")
            raise ParameterError(f"{path}: {problem}; {_listing(topics)}")
        msgtype = topics[topic]
        if msgtype not in POSE_TYPES:
            raise ParameterError(
                f"{path}: topic {topic} has type {msgtype or '(several types)'}, which is not "
                f"a pose; supported types are {', '.join(POSE_TYPES)}; {_listing(topics)}")
        if frame is not None and msgtype != TF:
            raise ParameterError(f"{path}: frame {frame!r} applies only to a {TF} topic, and "
                                 f"topic {topic} is a {msgtype}")
        connections = reader.topics[topic].connections
        raws = [(c.msgtype, raw) for c, _, raw in reader.messages(connections=connections)]
        if msgtype == PATH:
            # a planner publishes a new Path each time it replans: the last one is in force
            raws = raws[-1:]
        messages = [reader.deserialize(raw, kind) for kind, raw in raws]
    if frame is None and msgtype == TF:
        raise ParameterError(f"{path}: topic {topic} is a {TF}: choose a child frame "
                             f"(frame, --frame); its child frames: {_children(messages)}")
    return msgtype, messages


@contextmanager
def _open(path: Path) -> Iterator[Any]:
    """An open ``AnyReader`` of the bag; any failure to read it as an InputFileError."""
    if not path.exists():
        raise InputFileError(f"{path}: no such bag (file or folder not found)")
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    if path.suffix == ".bag":  # AnyReader would read it as ROS 1, which is not offered
        raise InputFileError(f"{path}: a ROS 1 bag; give a ROS 2 bag (a rosbag2 folder, or "
                             f"its .db3 or .mcap file)")
    try:
        with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as reader:
            yield reader
    except TransverseError:
        raise
    except Exception as exc:
        # The readers underneath (sqlite through apsw, rosbags' MCAP parser, YAML, zstd,
        # CDR) raise unrelated types for a damaged or foreign file; only reading happens
        # in this block, so each of them means the same thing: not a readable bag.
        detail = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise InputFileError(f"{path}: not a readable ROS 2 bag (a rosbag2 folder, or its "
                             f".db3 or .mcap file): {detail}") from None


def _normalised(msgtype: str | None) -> str | None:
    """``pkg/msg/Name`` for ``pkg/Name`` too (ROS 1 style names in converted bags)."""
    if msgtype is None:
        return None
    parts = msgtype.split("/")
    return "/".join((parts[0], "msg", parts[1])) if len(parts) == 2 else msgtype


def _listing(topics: dict[str, str | None]) -> str:
    """The bag's topics, pose topics first, for an error message."""
    def show(names):
        return ", ".join(f"{n} ({topics[n] or 'several types'})" for n in names) or "none"

    poses = sorted(n for n, kind in topics.items() if kind in POSE_TYPES)
    others = sorted(n for n in topics if n not in poses)
    return f"its pose topics: {show(poses)}; other topics: {show(others)}"


def _children(messages) -> str:
    """The child frames of a TF topic's messages, with their parents, for a message."""
    frames = {f"{tr.child_frame_id} (in {tr.header.frame_id})"
              for message in messages for tr in message.transforms}
    return ", ".join(sorted(frames)) or "none"


def _pose_sample(header, pose, frame_id: str | None = None) -> _Sample:
    stamp = int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)
    p, q = pose.position, pose.orientation
    return _Sample(stamp, frame_id if frame_id is not None else header.frame_id,
                   float(p.x), float(p.y), (float(q.x), float(q.y), float(q.z), float(q.w)))


def _path_samples(messages, frame, path, topic) -> list[_Sample]:
    # a pose with no frame of its own is in the Path's (nav2 leaves them empty)
    return [_pose_sample(p.header, p.pose, p.header.frame_id or message.header.frame_id)
            for message in messages for p in message.poses]


def _odometry_samples(messages, frame, path, topic) -> list[_Sample]:
    return [_pose_sample(m.header, m.pose.pose) for m in messages]


def _pose_stamped_samples(messages, frame, path, topic) -> list[_Sample]:
    return [_pose_sample(m.header, m.pose) for m in messages]


def _tf_samples(messages, frame, path, topic) -> list[_Sample]:
    out = []
    for message in messages:
        for tr in message.transforms:
            # tf2 names have no leading '/'; ROS 1 and some bridges wrote one
            if tr.child_frame_id.lstrip("/") != frame.lstrip("/"):
                continue
            stamp = int(tr.header.stamp.sec) * 1_000_000_000 + int(tr.header.stamp.nanosec)
            p, q = tr.transform.translation, tr.transform.rotation
            out.append(_Sample(stamp, tr.header.frame_id, float(p.x), float(p.y),
                               (float(q.x), float(q.y), float(q.z), float(q.w))))
    if not out:
        raise ParameterError(f"{path}: topic {topic} has no transform to child frame "
                             f"{frame!r}; its child frames: {_children(messages)}")
    return out


_SAMPLES: dict[str, Callable[..., list[_Sample]]] = {
    PATH: _path_samples,
    ODOMETRY: _odometry_samples,
    POSE_STAMPED: _pose_stamped_samples,
    TF: _tf_samples,
}


def _timed_poses(samples: list[_Sample], where: str, msgtype: str
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Times (s since the first stamp) and poses (x, y, yaw), checked to make a reference."""
    what = "poses of the Path" if msgtype == PATH else "messages"
    if len(samples) < MIN_SAMPLES:
        raise InputFileError(f"{where}: {len(samples)} {what}; at least {MIN_SAMPLES} timed "
                             f"poses are needed for a reference")
    frames = sorted({s.frame_id for s in samples})
    if len(frames) > 1:
        raise InputFileError(f"{where}: the poses are in several frames "
                             f"({', '.join(repr(f) for f in frames)}); a reference needs one")
    stamps = np.array([s.stamp for s in samples], dtype=np.int64)
    if not stamps.any():
        hint = (" (a planner's Path is often untimed: time its poses before recording)"
                if msgtype == PATH else "")
        raise InputFileError(f"{where}: every header stamp is zero, so the {what} carry no "
                             f"time{hint}")
    bad = np.flatnonzero(np.diff(stamps) <= 0)
    if bad.size:
        i = int(bad[0]) + 1
        raise InputFileError(
            f"{where}: the stamp of pose {i} ({_seconds(stamps[i])} s) does not increase "
            f"from that of pose {i - 1} ({_seconds(stamps[i - 1])} s): header stamps must be "
            f"strictly increasing")
    xyq = np.array([(s.x, s.y, *s.quaternion) for s in samples])
    if not np.isfinite(xyq).all():
        i = int(np.flatnonzero(~np.isfinite(xyq).all(axis=1))[0])
        raise InputFileError(f"{where}: pose {i} is not finite")
    qx, qy, qz, qw = xyq[:, 2:].T
    norm = np.sqrt(qx**2 + qy**2 + qz**2 + qw**2)
    if not (norm > 0).all():
        i = int(np.argmin(norm))
        raise InputFileError(f"{where}: pose {i} has a zero quaternion, which is no rotation")
    # yaw of the rotation (z-y-x Euler); homogeneous in q, so a quaternion need not be unit
    yaw = np.arctan2(2 * (qw * qz + qx * qy), qw**2 + qx**2 - qy**2 - qz**2)
    # integer nanoseconds from the first stamp: exact, before the float division
    t = (stamps - stamps[0]) / 1e9
    return t, np.column_stack([xyq[:, 0], xyq[:, 1], yaw])


def _seconds(ns) -> str:
    """A stamp in seconds, to the nanosecond (a float of 1.7e9 s keeps only ~0.2 us)."""
    ns = int(ns)
    return f"{'-' if ns < 0 else ''}{abs(ns) // 10**9}.{abs(ns) % 10**9:09d}"
