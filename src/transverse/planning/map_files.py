"""Map files: the JSON format of docs/formats.md and ROS ``map_server`` occupancy grids.

The readers behind :meth:`Map.from_json <transverse.planning.Map.from_json>` and
:meth:`Map.from_ros <transverse.planning.Map.from_ros>` (docs/formats.md):

- JSON: ``{"bounds": [xmin, ymin, xmax, ymax], "obstacles": [{"polygon": [[x, y], ...]},
  {"circle": [x, y, r]}]}``; optional ``"start"`` and ``"goal"`` poses ``[x, y, theta]``
  are kept in :attr:`Map.suggested`, and any other key is ignored (:func:`read_json`).
- ROS ``map_server``: a YAML file naming a PGM or PNG occupancy grid (:func:`read_ros`).

Every problem with a file is an :class:`~transverse.errors.InputFileError` of one line naming
the file.
"""

from __future__ import annotations

import json
import math
import os
import re
from collections.abc import Callable
from pathlib import Path
from typing import NoReturn

import numpy as np
import shapely
import yaml
from PIL import Image, UnidentifiedImageError
from shapely import affinity
from shapely.geometry.base import BaseGeometry

from .._validate import MAX_ANGLE, MAX_COORDINATE
from ..errors import InputFileError
from .map_values import (
    CIRCUMSCRIBE,
    QUAD_SEGS,
    SUGGESTED_KEYS,
    check_bounds,
    check_pose,
    number,
    numbers,
)

__all__ = ["read_json", "read_ros"]

_ROS_REQUIRED = ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh")
_ROS_MODES = ("trinary", "scale", "raw")
# Below this |yaw| the grid is taken as axis-aligned, so that cell edges land exactly on
# origin + k * resolution rather than on a rotation's rounding of it.
_YAW_TOL = 1e-12
#: the range of a grid's cell size, m per cell: from a tenth of a millimetre (finer than
#: any range sensor's map) to a kilometre; 1e-300 would make the grid vanish in rounding
MIN_RESOLUTION = 1e-4
MAX_RESOLUTION = 1e3


def read_json(path: str | os.PathLike) -> dict:
    """Read a map in the JSON format of docs/formats.md.

    ``{"bounds": [xmin, ymin, xmax, ymax], "obstacles": [{"polygon": [[x, y], ...]},
    {"circle": [x, y, r]}, ...]}``. A polygon's last point may repeat its first. Optional
    ``"start"`` and ``"goal"`` ``[x, y, theta]`` go to :attr:`Map.suggested`, an optional
    ``"description"`` string to :attr:`Map.description`; other keys are ignored.

    Parameters
    ----------
    path : str or path-like
        The JSON file.

    Returns
    -------
    dict
        The :class:`~transverse.planning.Map`'s arguments (``bounds``, ``obstacles``,
        ``name``: the file's stem, ``suggested``, ``description``, ``source``).

    Raises
    ------
    InputFileError
        With one line naming the file and the problem: missing or unreadable file,
        invalid JSON (with its line and column), a missing ``bounds`` or ``obstacles``,
        bounds that are not 4 numbers with min < max, an obstacle that is not an object
        with exactly one of ``polygon`` and ``circle``, a polygon with fewer than 3
        distinct points, zero area or a self-intersection, a circle that is not
        ``[x, y, r]`` with r > 0, a non-finite number, a malformed start or goal.
    """
    path = Path(path)

    def fail(problem: str) -> NoReturn:
        raise InputFileError(f"{path}: {problem}")

    text = _read_text(path, fail)
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        fail(f"line {exc.lineno} column {exc.colno}: invalid JSON: {exc.msg}")
    if not isinstance(data, dict):
        fail(f"the top level must be a JSON object, got {_kind(data)}")
    for key in ("bounds", "obstacles"):
        if key not in data:
            fail(f"missing key {key!r}")
    bounds = check_bounds(data["bounds"], fail)
    if not isinstance(data["obstacles"], list):
        fail(f"'obstacles' must be a list, got {_kind(data['obstacles'])}")
    obstacles = [_json_obstacle(item, f"obstacles[{i}]", fail)
                 for i, item in enumerate(data["obstacles"])]
    suggested = {key: check_pose(data[key], key, fail)
                 for key in SUGGESTED_KEYS if key in data}
    description = data.get("description")
    return {"bounds": bounds, "obstacles": obstacles, "name": path.stem,
            "suggested": suggested,
            "description": description if isinstance(description, str) else None,
            "source": path}


def read_ros(path: str | os.PathLike, *, unknown_is_obstacle: bool = True) -> dict:
    """Read a ROS ``map_server`` map: a YAML file and the occupancy image it names.

    The YAML needs ``image`` (a path relative to the YAML's folder, or absolute),
    ``resolution`` (metres per cell), ``origin`` ``[x, y, yaw]`` (the pose of the
    lower-left corner of the lower-left cell), ``negate`` (0 or 1), ``occupied_thresh``
    and ``free_thresh``; ``mode`` (``trinary``, the default, ``scale`` or ``raw``) is
    optional. Extra ``start`` and ``goal`` ``[x, y, theta]`` keys, which ROS ignores, go
    to :attr:`Map.suggested`.

    The image (PGM, binary P5 or plain P2, or PNG; anything Pillow reads) has row 0 at
    the top, i.e. at the largest y. A pixel's level v (the mean of its colour channels;
    full scale F = 255, or 65535 for a 16-bit image) gives the occupancy probability
    ``p = (F - v) / F``, or ``p = v / F`` with ``negate``. As in ``map_server``, a cell
    is occupied if ``p > occupied_thresh``, free if ``p < free_thresh``, and unknown in
    between; in ``scale`` mode a transparent pixel is unknown too; in ``raw`` mode the
    value ``round(255 v / F)`` is the occupancy in percent (above 100: unknown;
    ``negate`` ignored, as in ROS 2's map_server) and is compared with the thresholds.

    **Unknown cells are obstacles** by default: the planner must not send a vehicle
    where nobody has looked. Pass ``unknown_is_obstacle=False`` to treat them as free.

    Occupied cells become boxes with exact cell edges at ``origin + k * resolution``:
    runs of cells along each image row, runs of equal span in consecutive rows merged,
    then one :func:`shapely.union_all`. A non-zero yaw rotates the grid about the
    origin; the map's bounds are then the axis-aligned box around the rotated grid, and
    the parts of that box outside the grid are obstacles too (nothing is known there).

    Parameters
    ----------
    path : str or path-like
        The YAML file.
    unknown_is_obstacle : bool, optional
        Whether cells between the thresholds are obstacles (default) or free.

    Returns
    -------
    dict
        The :class:`~transverse.planning.Map`'s arguments, named after the YAML's stem,
        with ``resolution``.

    Raises
    ------
    InputFileError
        With one line naming the file and the problem: missing or unreadable YAML or
        image, invalid YAML (with its line), a missing key, resolution <= 0, an origin
        that is not 3 numbers, negate not 0 or 1, a threshold outside [0, 1],
        ``free_thresh >= occupied_thresh``, an unknown mode, a malformed start or goal,
        an image format that is not a grey, colour or 16-bit grey image.
    """
    path = Path(path)

    def fail(problem: str) -> NoReturn:
        raise InputFileError(f"{path}: {problem}")

    text = _read_text(path, fail)
    try:
        data = yaml.load(text, Loader=_StrictLoader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = "" if mark is None else f"line {mark.line + 1} column {mark.column + 1}: "
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        fail(f"{where}invalid YAML: {problem}")
    if not isinstance(data, dict):
        fail(f"a ROS map YAML must be a mapping of keys, got {_kind(data)}")
    missing = [key for key in _ROS_REQUIRED if key not in data]
    if missing:
        fail(f"missing key{'s' if len(missing) > 1 else ''} {', '.join(missing)}")

    image = data["image"]
    if not isinstance(image, str) or not image.strip():
        fail(f"'image' must be a file name, got {image!r}")
    resolution = number(data["resolution"], "resolution", fail, strings=True)
    if resolution <= 0:
        fail(f"resolution must be > 0 metres per cell, got {data['resolution']!r}")
    if not MIN_RESOLUTION <= resolution <= MAX_RESOLUTION:
        fail(f"resolution {resolution:g} m per cell is outside [{MIN_RESOLUTION:g}, "
             f"{MAX_RESOLUTION:g}] m")
    origin = data["origin"]
    if not isinstance(origin, list) or len(origin) != 3:
        fail(f"origin must be [x, y, yaw], got {origin!r}")
    ox, oy, yaw = (number(v, "origin", fail, strings=True) for v in origin)
    for name, v, ceiling in (("x", ox, MAX_COORDINATE), ("y", oy, MAX_COORDINATE),
                             ("yaw", yaw, MAX_ANGLE)):
        if abs(v) > ceiling:
            fail(f"origin: {name} = {v:g} is beyond the ceiling |{name}| <= {ceiling:g}")
    negate = data["negate"]
    if negate not in (0, 1) or isinstance(negate, float):
        fail(f"negate must be 0 or 1, got {negate!r}")
    occupied = number(data["occupied_thresh"], "occupied_thresh", fail, strings=True)
    free = number(data["free_thresh"], "free_thresh", fail, strings=True)
    for key, value in (("occupied_thresh", occupied), ("free_thresh", free)):
        if not 0.0 <= value <= 1.0:
            fail(f"{key} must be in [0, 1], got {data[key]!r}")
    if free >= occupied:
        fail(f"free_thresh ({data['free_thresh']!r}) must be below occupied_thresh "
             f"({data['occupied_thresh']!r})")
    mode = data.get("mode", "trinary")
    if mode not in _ROS_MODES:
        fail(f"mode must be one of {', '.join(_ROS_MODES)}, got {mode!r}")
    suggested = {key: check_pose(data[key], key, fail, strings=True)
                 for key in SUGGESTED_KEYS if key in data}

    # An absolute image path replaces the folder when joined.
    level, full, opaque = _read_levels(path.parent / image, fail)
    if mode == "raw":
        value = np.rint(level * (255.0 / full))
        p = value / 100.0
        known = value <= 100
    else:
        p = level / full if negate else (full - level) / full
        known = opaque if mode == "scale" else np.ones_like(opaque)
    blocked = known & (p > occupied)
    if unknown_is_obstacle:
        blocked |= ~known | ((p >= free) & (p <= occupied))

    rows, cols = blocked.shape
    width, height = cols * resolution, rows * resolution
    reach = max(abs(ox), abs(oy)) + math.hypot(width, height)
    if reach > MAX_COORDINATE:
        fail(f"the grid ({cols} x {rows} cells of {resolution:g} m from the origin "
             f"({ox:g}, {oy:g})) reaches {reach:.3g} m, beyond the ceiling "
             f"{MAX_COORDINATE:g} m")
    rotated = abs(yaw) > _YAW_TOL
    # Cell edges are computed once as offset + k * resolution, so neighbouring boxes
    # share bit-identical edges and the union merges them without slivers.
    x0, y0 = (0.0, 0.0) if rotated else (ox, oy)
    union = _occupied_boxes(blocked, resolution, x0, y0)
    if rotated:
        c, s = math.cos(yaw), math.sin(yaw)
        grid = affinity.affine_transform(
            shapely.box(0.0, 0.0, width, height), [c, -s, s, c, ox, oy])
        bounds = grid.bounds
        union = affinity.affine_transform(union, [c, -s, s, c, ox, oy])
        union = shapely.union_all([union, shapely.box(*bounds).difference(grid)])
    else:
        bounds = (ox, oy, ox + width, oy + height)
    description = data.get("description")
    return {"bounds": bounds,
            "obstacles": list(shapely.get_parts(union)) if not union.is_empty else [],
            "name": path.stem, "suggested": suggested,
            "description": description if isinstance(description, str) else None,
            "resolution": resolution, "source": path}


# --- helpers ----------------------------------------------------------------------------------


class _StrictLoader(yaml.SafeLoader):
    """PyYAML's safe loader with decimal numbers only.

    YAML 1.1 also reads ``1_0`` as 10, ``0x10`` as 16, ``010`` as 8 and ``1:30`` as 90; a
    map file that says so is a mistake to name, not a number to guess. Those stay strings,
    which :func:`~.map_values.number` refuses with the value.
    """


_INT, _FLOAT = "tag:yaml.org,2002:int", "tag:yaml.org,2002:float"
_StrictLoader.yaml_implicit_resolvers = {
    first: [(tag, regexp) for tag, regexp in resolvers if tag not in (_INT, _FLOAT)]
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()}
_StrictLoader.add_implicit_resolver(_INT, re.compile(r"^[-+]?(?:0|[1-9][0-9]*)$"),
                                    list("-+0123456789"))
_StrictLoader.add_implicit_resolver(
    _FLOAT, re.compile(r"^(?:[-+]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][-+]?[0-9]+)?"
                       r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$"),
    list("-+0123456789."))


def _kind(value) -> str:
    """JSON/YAML name of a value's type, for messages."""
    names = {dict: "an object", list: "a list", str: "a string", bool: "a boolean",
             type(None): "null", int: "a number", float: "a number"}
    return names.get(type(value), type(value).__name__)


def _read_text(path: Path, fail: Callable[[str], NoReturn]) -> str:
    try:
        return path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        fail("file not found")
    except IsADirectoryError:
        fail("is a folder, not a map file")
    except UnicodeDecodeError:
        fail("not a text file (not UTF-8)")
    except OSError as exc:
        fail(f"cannot read the file ({exc.strerror or exc})")


def _json_obstacle(item, what: str, fail: Callable[[str], NoReturn]) -> BaseGeometry:
    if not isinstance(item, dict):
        fail(f"{what} must be an object such as {{\"polygon\": [[x, y], ...]}} or "
             f"{{\"circle\": [x, y, r]}}, got {_kind(item)}")
    kinds = [k for k in ("polygon", "circle") if k in item]
    if len(kinds) != 1:
        if kinds:
            fail(f"{what} has both 'polygon' and 'circle'; give one per obstacle")
        unknown = ", ".join(repr(k) for k in item) or "no key"
        fail(f"{what}: unknown obstacle kind {unknown} (expected 'polygon' or 'circle')")
    if kinds[0] == "circle":
        x, y, r = numbers(item["circle"], 3, f"{what} (circle)", "[x, y, r]", fail)
        if r <= 0:
            fail(f"{what} (circle): radius must be > 0, got {item['circle'][2]!r}")
        return shapely.Point(x, y).buffer(r * CIRCUMSCRIBE, quad_segs=QUAD_SEGS)
    where = f"{what} (polygon)"
    points = item["polygon"]
    if not isinstance(points, list):
        fail(f"{where} must be a list of [x, y] points, got {_kind(points)}")
    coords = [tuple(numbers(p, 2, f"{where} point {j}", "[x, y]", fail))
              for j, p in enumerate(points)]
    if len(coords) > 1 and coords[0] == coords[-1]:
        coords.pop()
    if len(set(coords)) < 3:
        fail(f"{where} needs at least 3 distinct points, got {len(set(coords))}")
    # The hull, not the polygon: a bow-tie's signed halves cancel to zero area too.
    if shapely.MultiPoint(coords).convex_hull.area == 0:
        fail(f"{where} has zero area (its points are collinear)")
    polygon = shapely.Polygon(coords)
    if not polygon.is_valid:
        reason = shapely.is_valid_reason(polygon)
        match = re.fullmatch(r"Self-intersection\[(\S+) (\S+)\]", reason)
        if match:
            fail(f"{where} is self-intersecting at "
                 f"({float(match[1]):g}, {float(match[2]):g})")
        fail(f"{where} is not a valid polygon: {reason}")
    return polygon


def _read_levels(path: Path,
                 fail: Callable[[str], NoReturn]) -> tuple[np.ndarray, float, np.ndarray]:
    """Grey level of each pixel (mean of its colour channels), the full scale (255 or 65535),
    and whether each pixel is opaque; row 0 at the top."""
    if path.is_dir():
        fail(f"image {path} is a folder, not an image file")
    if not path.is_file():
        fail(f"image file {path} not found")
    try:
        with Image.open(path) as image:
            image.load()
            if image.mode == "P":
                image = image.convert("RGBA" if "transparency" in image.info else "RGB")
            elif image.mode == "1":
                image = image.convert("L")
            mode = image.mode
            pixels = np.asarray(image)
    except (UnidentifiedImageError, OSError, ValueError) as exc:
        fail(f"cannot read image file {path} ({exc})")
    if mode in ("L", "LA", "RGB", "RGBA"):
        full = 255.0
    elif mode in ("I", "I;16", "I;16B", "I;16L"):
        # Pillow scales 16-bit PGMs (any maxval above 255) to a full scale of 65535.
        full = 65535.0
    else:
        fail(f"image file {path}: unsupported pixel format {mode!r} "
             "(use a grey or colour PGM/PNG)")
    if pixels.size == 0:
        fail(f"image file {path} has no pixels")
    pixels = pixels.astype(float)
    if pixels.ndim == 2:
        pixels = pixels[..., None]
    has_alpha = mode in ("LA", "RGBA")
    colour = pixels[..., :-1] if has_alpha else pixels
    opaque = pixels[..., -1] >= full if has_alpha else np.ones(pixels.shape[:2], dtype=bool)
    # map_server averages the colour channels rather than weighting them as luma does.
    return colour.mean(axis=-1), full, opaque


def _occupied_boxes(blocked: np.ndarray, resolution: float, x0: float,
                    y0: float) -> BaseGeometry:
    """Union of the blocked cells of an image-ordered grid as few boxes, world coordinates.

    Runs of blocked cells along each row are found at once with a difference along the
    rows; runs covering the same columns in consecutive rows are then merged into one box,
    so a wall 1 cell thick and n long costs one box whichever way it runs.
    """
    rows = blocked.shape[0]
    if not blocked.any():
        return shapely.Polygon()
    padded = np.pad(blocked, ((0, 0), (1, 1))).astype(np.int8)
    step = np.diff(padded, axis=1)
    # nonzero walks row-major, so the k-th start and the k-th end belong to the same run.
    row, start = np.nonzero(step == 1)
    _, end = np.nonzero(step == -1)
    order = np.lexsort((row, end, start))
    row, start, end = row[order], start[order], end[order]
    new = np.ones(row.size, dtype=bool)
    new[1:] = (start[1:] != start[:-1]) | (end[1:] != end[:-1]) | (row[1:] != row[:-1] + 1)
    first = np.flatnonzero(new)
    top = row[first]
    bottom = np.maximum.reduceat(row, first)
    # Image row i spans world y from y0 + (rows - i - 1) * res to y0 + (rows - i) * res.
    xmin = x0 + start[first] * resolution
    xmax = x0 + end[first] * resolution
    ymin = y0 + (rows - 1 - bottom) * resolution
    ymax = y0 + (rows - top) * resolution
    return shapely.union_all(shapely.box(xmin, ymin, xmax, ymax))
