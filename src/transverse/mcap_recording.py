"""Recordings Foxglove (and any ROS 2 tool) opens: a run as MCAP with ROS 2 message schemas.

:func:`write_mcap` writes a :class:`~transverse.simulate.Result` (and a plan's map) as an
MCAP file of CDR-encoded standard ROS 2 messages, each channel carrying the message
definition it was written with (ROS 2 Humble's, as ``rosbags`` generates them), so that a
viewer needs nothing installed to decode them. The channels, their schemas, fields and
frames are listed in docs/formats.md.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterator
from functools import cache

import numpy as np

from .errors import ParameterError

__all__ = ["FIXED_FRAME", "write_mcap"]

#: the fixed frame every pose, marker and transform is given in
FIXED_FRAME = "world"

POSE = "geometry_msgs/msg/PoseStamped"
ARRAY = "std_msgs/msg/Float64MultiArray"
MARKER = "visualization_msgs/msg/Marker"
TF = "tf2_msgs/msg/TFMessage"
PATH = "nav_msgs/msg/Path"
GRID = "nav_msgs/msg/OccupancyGrid"

# Marker constants (visualization_msgs/msg/Marker)
_CYLINDER, _LINE_LIST, _ADD = 3, 5, 0
_TUBE_HEIGHT = 0.01  # m: the tube is a disc in the plane, drawn barely thick
_LINE_WIDTH = 0.02  # m, of the footprint's outlines
_MAX_MAP_CELLS = 4_000_000  # an occupancy grid finer than this is coarsened
_DEFAULT_MAP_RESOLUTION = 0.05  # m, for a map that was not read from a grid


def write_mcap(result, path: str | os.PathLike, *, world=None) -> None:
    """Write ``result`` as an MCAP recording (ROS 2 profile, CDR, standard messages).

    One message per channel and sample of ``result.t``, stamped (header and log time) with
    t in nanoseconds; ``/map`` and ``/reference/path`` have one message, at the first time.
    Poses lie in the plane z = 0 of the frame ``world``, a heading theta as the quaternion
    (0, 0, sin(theta / 2), cos(theta / 2)). A batch of N robots has its per-robot channels
    under ``/robot0`` ... ``/robot{N-1}`` (``/robot0/vehicle/pose``) and its frames under
    ``robot0/`` ...; the reference, the tube and ``/tf`` are shared.

    Parameters
    ----------
    result : Result
        The run.
    path : str or path-like
        The ``.mcap`` file to write.
    world : Map, optional
        A plan's map, written on ``/map`` as an occupancy grid.

    Raises
    ------
    ParameterError
        If the run starts before t = 0: MCAP times are nanoseconds since the epoch, >= 0.
    """
    from mcap_ros2.writer import Writer

    t = np.asarray(result.t, dtype=float)
    if t[0] < 0:
        raise ParameterError(f"an MCAP recording needs times >= 0 (nanoseconds since the "
                             f"epoch); this run starts at t = {t[0]:g} s")
    stamps = [int(v) for v in np.round(t * 1e9).astype(np.int64)]
    with open(path, "wb") as stream:
        writer = Writer(stream)
        schemas = {name: writer.register_msgdef(name, _msgdef(name))
                   for name in (POSE, ARRAY, MARKER, TF, PATH, GRID)}
        writer.add_metadata("transverse", _metadata(result))
        first = stamps[0]
        if world is not None:
            writer.write_message("/map", schemas[GRID], _grid(world, first), log_time=first)
        writer.write_message("/reference/path", schemas[PATH],
                             _path(result.reference.pose, stamps), log_time=first)
        for topic, kind, message, stamp in _messages(result, stamps):
            writer.write_message(topic, schemas[kind], message, log_time=stamp)
        writer.finish()


def _messages(result, stamps: list[int]) -> Iterator[tuple[str, str, dict, int]]:
    """(topic, schema, message, log time) of every sample, in time order."""
    veh = result.vehicle
    batch = result.batch
    # every array as (T, N, ...), a single robot being a batch of one; lists for speed
    q = _robots(result.q, batch)
    tracked = _robots(result.tracked, batch)
    controls = _robots(result.controls, batch).tolist()
    commanded = _robots(result.commanded, batch).tolist()
    errors = np.stack([_robots(result.errors.position, batch),
                       _robots(result.errors.heading, batch)], axis=-1)
    bound = result.bound()
    column = np.broadcast_to(bound[:, None, None], (*errors.shape[:2], 1))
    errors = np.concatenate([errors, column], axis=-1).tolist()
    footprint = _edges(veh.outlines(q)).tolist()
    bodies = [(xy, q[..., i]) for xy, i in zip(veh.axles(q), veh.heading_indices, strict=True)]
    ref = result.reference.pose
    robots = range(q.shape[1])
    prefixes = [f"/robot{i}" if batch else "" for i in robots]
    frames = [f"robot{i}/" if batch else "" for i in robots]
    control_label = ",".join(veh.control_names)
    for k, stamp in enumerate(stamps):
        header = _header(stamp)
        x, y, th = (float(v) for v in ref[k])
        yield "/reference/pose", POSE, {"header": header, "pose": _pose(x, y, th)}, stamp
        yield "/tube", MARKER, _tube(header, x, y, float(bound[k])), stamp
        transforms = [_transform(header, "reference", x, y, th)]
        for i in robots:
            pre = prefixes[i]
            yield (f"{pre}/vehicle/pose", POSE,
                   {"header": header, "pose": _pose(*(float(v) for v in q[k, i, :3]))}, stamp)
            yield (f"{pre}/vehicle/tracked_pose", POSE,
                   {"header": header, "pose": _pose(*(float(v) for v in tracked[k, i]))},
                   stamp)
            yield f"{pre}/vehicle/footprint", MARKER, _lines(header, footprint[k][i]), stamp
            yield f"{pre}/controls", ARRAY, _array(controls[k][i], control_label), stamp
            yield (f"{pre}/controls/commanded", ARRAY,
                   _array(commanded[k][i], control_label), stamp)
            yield f"{pre}/errors", ARRAY, _array(errors[k][i], "position,heading,bound"), stamp
            for j, (xy, heading) in enumerate(bodies):
                child = frames[i] + ("base_link" if j == 0 else f"trailer_{j}")
                transforms.append(_transform(header, child, float(xy[k, i, 0]),
                                             float(xy[k, i, 1]), float(heading[k, i])))
        yield "/tf", TF, {"transforms": transforms}, stamp


def _robots(a: np.ndarray, batch: bool) -> np.ndarray:
    """(T, N, ...) for a batch's array, (T, 1, ...) for a single robot's."""
    a = np.asarray(a, dtype=float)
    return a if batch else a[:, None]


def _edges(outlines: list[np.ndarray]) -> np.ndarray:
    """Every polygon's edges as a LINE_LIST's point pairs, (..., 2 * edges, 2)."""
    pairs = [np.stack([p, np.roll(p, -1, axis=-2)], axis=-2).reshape(*p.shape[:-2], -1, 2)
             for p in outlines]
    return np.concatenate(pairs, axis=-2)


# --- messages, as the dicts the mcap_ros2 encoder takes ----------------------------------------

def _time(stamp: int) -> dict:
    return {"sec": stamp // 1_000_000_000, "nanosec": stamp % 1_000_000_000}


def _header(stamp: int, frame: str = FIXED_FRAME) -> dict:
    return {"stamp": _time(stamp), "frame_id": frame}


def _quaternion(theta: float) -> dict:
    return {"x": 0.0, "y": 0.0, "z": math.sin(theta / 2), "w": math.cos(theta / 2)}


def _pose(x: float, y: float, theta: float) -> dict:
    return {"position": {"x": x, "y": y, "z": 0.0}, "orientation": _quaternion(theta)}


def _transform(header: dict, child: str, x: float, y: float, theta: float) -> dict:
    return {"header": header, "child_frame_id": child,
            "transform": {"translation": {"x": x, "y": y, "z": 0.0},
                          "rotation": _quaternion(theta)}}


def _array(values: list[float], label: str) -> dict:
    # the one dimension's label names the entries, so a plot can be told which is which
    n = len(values)
    return {"layout": {"dim": [{"label": label, "size": n, "stride": n}], "data_offset": 0},
            "data": values}


def _marker(header: dict, ns: str, kind: int, pose: dict, scale: tuple[float, float, float],
            color: tuple[float, float, float, float], points: list[dict]) -> dict:
    """A Marker with every field given (the encoder cannot default arrays)."""
    return {
        "header": header, "ns": ns, "id": 0, "type": kind, "action": _ADD, "pose": pose,
        "scale": dict(zip("xyz", scale, strict=True)),
        "color": dict(zip("rgba", color, strict=True)),
        "lifetime": {"sec": 0, "nanosec": 0}, "frame_locked": False, "points": points,
        "colors": [], "texture_resource": "",
        "texture": {"header": header, "format": "", "data": b""}, "uv_coordinates": [],
        "text": "", "mesh_resource": "", "mesh_file": {"filename": "", "data": b""},
        "mesh_use_embedded_materials": False,
    }


def _tube(header: dict, x: float, y: float, bound: float) -> dict:
    """The disc of radius ``bound`` about the reference point: where the tracked body must
    stay after the transient."""
    return _marker(header, "tube", _CYLINDER, _pose(x, y, 0.0),
                   (2 * bound, 2 * bound, _TUBE_HEIGHT), (0.2, 0.7, 0.3, 0.3), [])


def _lines(header: dict, points: list[list[float]]) -> dict:
    return _marker(header, "footprint", _LINE_LIST, _pose(0.0, 0.0, 0.0),
                   (_LINE_WIDTH, 0.0, 0.0), (0.1, 0.3, 0.9, 1.0),
                   [{"x": px, "y": py, "z": 0.0} for px, py in points])


def _path(poses: np.ndarray, stamps: list[int]) -> dict:
    return {"header": _header(stamps[0]),
            "poses": [{"header": _header(s), "pose": _pose(*(float(v) for v in p))}
                      for s, p in zip(stamps, poses, strict=True)]}


def _grid(world, stamp: int) -> dict:
    """The map as an occupancy grid: a cell is occupied (100) where its centre is not free
    (inside an obstacle or outside the bounds), else free (0)."""
    xmin, ymin, xmax, ymax = world.bounds
    resolution = world.resolution or _DEFAULT_MAP_RESOLUTION
    resolution = max(resolution, math.sqrt((xmax - xmin) * (ymax - ymin) / _MAX_MAP_CELLS))
    width = max(1, math.ceil((xmax - xmin) / resolution - 1e-9))
    height = max(1, math.ceil((ymax - ymin) / resolution - 1e-9))
    cx = xmin + (np.arange(width) + 0.5) * resolution
    cy = ymin + (np.arange(height) + 0.5) * resolution
    centres = np.stack(np.meshgrid(cx, cy), axis=-1)  # row 0 at ymin, as the grid's data
    occupied = ~world.is_free(centres)
    return {"header": _header(stamp),
            "info": {"map_load_time": _time(stamp), "resolution": resolution,
                     "width": width, "height": height, "origin": _pose(xmin, ymin, 0.0)},
            "data": np.where(occupied, 100, 0).astype(np.int8).ravel().tolist()}


def _metadata(result) -> dict[str, str]:
    tracker = result.tracker
    return {"vehicle": result.vehicle.kind, "tracker": tracker.name,
            "controls": ",".join(result.vehicle.control_names),
            "precision": repr(tracker.precision), "message": result.message,
            "robots": str(result.q.shape[1] if result.batch else 1),
            "fixed_frame": FIXED_FRAME}


@cache
def _msgdef(name: str) -> str:
    """The ROS 2 message definition of ``name`` with its dependencies, as rosbag2 records
    it (the text Foxglove decodes the messages with)."""
    from rosbags.typesys import Stores, get_typestore

    text, _ = get_typestore(Stores.ROS2_HUMBLE).generate_msgdef(name, ros_version=2)
    return text
