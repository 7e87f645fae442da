"""Maps: a rectangle of the plane with obstacles, read from JSON or a ROS occupancy grid.

A :class:`Map` is the world the planner of section 6 searches and the collision checks use:
axis-aligned bounds ``(xmin, ymin, xmax, ymax)`` (walls: everything outside them is blocked)
and obstacles as shapely geometries. Their union is kept as one *prepared* geometry, so that
point queries over large batches (:meth:`Map.is_free`) cost one GEOS call per point.

The two file formats (docs/formats.md), JSON (:meth:`Map.from_json`) and ROS
``map_server`` YAML + PGM/PNG (:meth:`Map.from_ros`), are read by :mod:`.map_files`.

Circles are stored as 64-gons drawn *around* the circle (their edges touch it), not inside
it, so that every query errs on the safe side by at most 0.12 % of the radius. For the same
reason :meth:`Map.inflated` buffers by slightly more than the radius asked.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any, NoReturn

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from .._validate import as_batch
from ..errors import InputFileError, ParameterError
from .map_files import read_json, read_ros
from .map_values import (
    CIRCUMSCRIBE,
    QUAD_SEGS,
    SUGGESTED_KEYS,
    Bounds,
    Pose,
    check_bounds,
    check_pose,
)

__all__ = ["Map"]



class Map:
    """Bounds and obstacles in the plane, with vectorised free-space queries.

    Parameters
    ----------
    bounds : sequence of 4 floats
        ``(xmin, ymin, xmax, ymax)`` in metres, ``xmin < xmax`` and ``ymin < ymax``. The
        region outside is blocked: :meth:`is_free` and :meth:`clearance` treat the bounds'
        edges as walls.
    obstacles : shapely geometry or iterable of them, optional
        Valid, non-empty geometries (polygons usually; lines and points are allowed and
        act as thin walls and posts). They may overlap each other and the bounds' edges.
    name : str, optional
        For messages, plots and :meth:`describe`.
    suggested : mapping, optional
        Suggested ``"start"`` and/or ``"goal"`` poses ``(x, y, theta)``.
    description : str, optional
        Free text about the map (what it tests, its gaps).
    resolution : float, optional
        Cell size of the occupancy grid the map was read from, metres; ``None`` otherwise.
    source : path-like, optional
        The file the map was read from.

    Attributes
    ----------
    bounds : tuple of 4 floats
    obstacles : tuple of shapely geometries
        As given (for a ROS map: the connected pieces of the occupied cells).
    union : shapely geometry
        Union of the obstacles, prepared for fast repeated queries; empty if there are none.
    suggested : dict
        ``{"start": (x, y, theta), "goal": (x, y, theta)}``, the keys that were given.
    inflation : float
        The radius this map was inflated by (:meth:`inflated`), 0 for a map as read.

    Raises
    ------
    ParameterError
        For bounds that are not 4 finite numbers with min < max, an obstacle that is not a
        valid non-empty shapely geometry, or a malformed suggested pose.
    """

    def __init__(self, bounds: Sequence[float], obstacles: BaseGeometry | Iterable[BaseGeometry]
                 = (), *, name: str = "map", suggested: Mapping[str, Sequence[float]] | None
                 = None, description: str | None = None, resolution: float | None = None,
                 source: str | os.PathLike | None = None, inflation: float = 0.0) -> None:
        self.bounds: Bounds = check_bounds(bounds, _parameter_error)
        if isinstance(obstacles, BaseGeometry):
            obstacles = [obstacles]
        try:
            items = list(obstacles)
        except TypeError:
            raise ParameterError(
                f"obstacles must be shapely geometries, got {obstacles!r}") from None
        for i, geometry in enumerate(items):
            if not isinstance(geometry, BaseGeometry):
                raise ParameterError(f"obstacle {i} is not a shapely geometry: {geometry!r}")
            if geometry.is_empty:
                raise ParameterError(f"obstacle {i} is an empty geometry")
            if not geometry.is_valid:
                raise ParameterError(f"obstacle {i} is not a valid geometry: "
                                     f"{shapely.is_valid_reason(geometry)}")
        self.obstacles: tuple[BaseGeometry, ...] = tuple(items)
        self.union: BaseGeometry = shapely.union_all(items) if items else shapely.Polygon()
        shapely.prepare(self.union)
        self.name = str(name)
        self.suggested: dict[str, Pose] = {}
        for key, pose in (suggested or {}).items():
            if key not in SUGGESTED_KEYS:
                raise ParameterError(f"suggested poses are 'start' and 'goal', got {key!r}")
            self.suggested[key] = check_pose(pose, key, _parameter_error)
        self.description = description
        self.resolution = resolution
        self.source = None if source is None else Path(source)
        self.inflation = float(inflation)

    def __repr__(self) -> str:
        xmin, ymin, xmax, ymax = self.bounds
        return (f"Map({self.name!r}, bounds=({xmin:g}, {ymin:g}, {xmax:g}, {ymax:g}), "
                f"{len(self.obstacles)} obstacles)")

    # --- construction from files ------------------------------------------------------------

    @classmethod
    def load(cls, path: str | os.PathLike) -> Map:
        """Read a map, choosing the format from the file's extension.

        Parameters
        ----------
        path : str or path-like
            ``.json`` for :meth:`from_json`, ``.yaml`` or ``.yml`` for :meth:`from_ros`
            (case-insensitive).

        Raises
        ------
        InputFileError
            For any other extension, and for everything the two readers refuse.
        """
        if not isinstance(path, str | os.PathLike):
            raise ParameterError(f"path must be the path of a map file, got {path!r}")
        path = Path(path)
        suffix = path.suffix.lower()
        if suffix == ".json":
            return cls.from_json(path)
        if suffix in (".yaml", ".yml"):
            return cls.from_ros(path)
        raise InputFileError(f"{path}: unknown map format {path.suffix or '(no extension)'!r}"
                             " (expected .json, or .yaml/.yml for a ROS map)")

    @classmethod
    def from_json(cls, path: str | os.PathLike) -> Map:
        """Read a map in the JSON format of docs/formats.md (:func:`.map_files.read_json`).

        Parameters
        ----------
        path : str or path-like
            The JSON file.

        Returns
        -------
        Map
            Named after the file's stem.

        Raises
        ------
        InputFileError
            With one line naming the file and the problem.
        """
        return cls(**read_json(path))

    @classmethod
    def from_ros(cls, path: str | os.PathLike, *, unknown_is_obstacle: bool = True) -> Map:
        """Read a ROS ``map_server`` map: a YAML file and the occupancy image it names.

        The format, and why **unknown cells are obstacles** by default:
        :func:`.map_files.read_ros`.

        Parameters
        ----------
        path : str or path-like
            The YAML file.
        unknown_is_obstacle : bool, optional
            Whether cells between the thresholds are obstacles (default) or free.

        Returns
        -------
        Map
            Named after the YAML's stem, with :attr:`resolution` set.

        Raises
        ------
        InputFileError
            With one line naming the file and the problem.
        """
        return cls(**read_ros(path, unknown_is_obstacle=unknown_is_obstacle))

    # --- queries ----------------------------------------------------------------------------

    def is_free(self, points, radius: float = 0.0) -> np.ndarray:
        """Whether a disc of ``radius`` centred at each point touches nothing.

        True where the point is strictly inside the bounds shrunk by ``radius`` and at a
        distance strictly greater than ``radius`` from every obstacle; equivalently where
        ``clearance(points) > radius``. Monotone in ``radius``: free for r implies free for
        every smaller r.

        Parameters
        ----------
        points : array_like, shape (..., 2)
            x, y in metres, any leading batch shape.
        radius : float, optional
            Radius of the disc, metres, >= 0 (the footprint's radius plus the tracking
            precision and a margin, for a vehicle tracked within that precision).

        Returns
        -------
        ndarray of bool, shape (...)

        Raises
        ------
        ShapeError, NonFiniteError
            For points not of shape (..., 2) or not finite.
        ParameterError
            For a negative or non-finite radius.
        """
        r = _non_negative(radius, "radius")
        pts = as_batch(points, 2, "points")
        flat = pts.reshape(-1, 2)
        x, y = flat[:, 0], flat[:, 1]
        xmin, ymin, xmax, ymax = self.bounds
        free = (x > xmin + r) & (x < xmax - r) & (y > ymin + r) & (y < ymax - r)
        if not self.union.is_empty:
            inside = np.flatnonzero(free)
            if r == 0.0:
                hit = shapely.intersects_xy(self.union, x[inside], y[inside])
            else:
                hit = shapely.dwithin(self.union, shapely.points(flat[inside]), r)
            free[inside] = ~hit
        return free.reshape(pts.shape[:-1])

    def clearance(self, geometry_or_points) -> float | np.ndarray:
        """Distance to the nearest obstacle or edge of the bounds; 0 if touching or outside.

        Parameters
        ----------
        geometry_or_points : shapely geometry or array_like, shape (..., 2)
            A geometry (a path as a LineString, a footprint as a Polygon, ...) or points.

        Returns
        -------
        float or ndarray, shape (...)
            For a geometry, its smallest distance to the raw (not inflated) obstacles and to
            the bounds' edges, 0 if it touches an obstacle or is not inside the bounds. For
            points, that distance for each point.

        Raises
        ------
        ParameterError
            For an empty geometry.
        ShapeError, NonFiniteError
            For points not of shape (..., 2) or not finite.
        """
        xmin, ymin, xmax, ymax = self.bounds
        if isinstance(geometry_or_points, BaseGeometry):
            geometry = geometry_or_points
            if geometry.is_empty:
                raise ParameterError("clearance of an empty geometry is undefined")
            region = shapely.box(xmin, ymin, xmax, ymax)
            if not shapely.contains_properly(region, geometry):
                return 0.0
            walls = float(shapely.distance(region.exterior, geometry))
            if self.union.is_empty:
                return walls
            return min(walls, float(shapely.distance(self.union, geometry)))
        pts = as_batch(geometry_or_points, 2, "points")
        flat = pts.reshape(-1, 2)
        x, y = flat[:, 0], flat[:, 1]
        walls = np.minimum.reduce([x - xmin, xmax - x, y - ymin, ymax - y])
        distance = np.maximum(walls, 0.0)
        if not self.union.is_empty:
            distance = np.minimum(distance, shapely.distance(self.union, shapely.points(flat)))
        return distance.reshape(pts.shape[:-1])

    def inflated(self, radius: float) -> Map:
        """The map seen by the centre of a disc of ``radius``: C-space of a round robot.

        Obstacles are buffered by ``radius`` (round corners) and the bounds shrunk by it, so
        that ``m.inflated(r).is_free(p)`` implies ``m.is_free(p, r)``: the buffer's arcs are
        polygons drawn around the true arcs (see the module notes), so the inflated map is
        never more permissive, and is stricter by at most 0.12 % of ``radius``.

        Parameters
        ----------
        radius : float
            Metres, >= 0.

        Returns
        -------
        Map
            With :attr:`inflation` increased by ``radius``; suggested poses are kept.

        Raises
        ------
        ParameterError
            For a negative or non-finite radius, or one that leaves no room inside the
            bounds (2 radius >= the bounds' width or height).
        """
        r = _non_negative(radius, "radius")
        bounds = self._shrunk_bounds(r)
        if r == 0.0 or self.union.is_empty:
            obstacles: list[BaseGeometry] = list(self.obstacles)
        else:
            grown = shapely.buffer(self.union, r * CIRCUMSCRIBE, quad_segs=QUAD_SEGS)
            obstacles = list(shapely.get_parts(grown))
        return Map(bounds, obstacles, name=f"{self.name} inflated by {r:g} m",
                   suggested=self.suggested, description=self.description,
                   resolution=self.resolution, source=self.source,
                   inflation=self.inflation + r)

    def free_space(self, radius: float = 0.0) -> BaseGeometry:
        """The region where a disc of ``radius`` can be centred: shrunk bounds minus grown
        obstacles.

        Parameters
        ----------
        radius : float, optional
            Metres, >= 0.

        Returns
        -------
        shapely Polygon or MultiPolygon
            Possibly empty, possibly in several pieces (then no path joins them). Its
            boundary belongs to the obstacles: :meth:`is_free` is False there.

        Raises
        ------
        ParameterError
            As :meth:`inflated`.
        """
        inflated = self.inflated(radius)
        region = shapely.box(*inflated.bounds)
        if inflated.union.is_empty:
            return region
        return shapely.difference(region, inflated.union)

    # --- reporting --------------------------------------------------------------------------

    def describe(self) -> dict[str, Any]:
        """A JSON-ready summary: name, source, bounds, size, obstacle count and areas, etc.

        Returns
        -------
        dict
            ``name``, ``source`` (str or None), ``bounds``, ``size`` ([width, height]),
            ``obstacles`` (count), ``obstacle_area`` (m^2 inside the bounds),
            ``free_area``, ``free_fraction``, ``resolution`` (None unless read from an
            occupancy grid), ``inflation``, ``suggested`` (lists), ``description``.
        """
        xmin, ymin, xmax, ymax = self.bounds
        region = shapely.box(xmin, ymin, xmax, ymax)
        total = region.area
        blocked = 0.0 if self.union.is_empty else shapely.intersection(region, self.union).area
        return {
            "name": self.name,
            "source": None if self.source is None else str(self.source),
            "bounds": list(self.bounds),
            "size": [xmax - xmin, ymax - ymin],
            "obstacles": len(self.obstacles),
            "obstacle_area": blocked,
            "free_area": total - blocked,
            "free_fraction": (total - blocked) / total,
            "resolution": self.resolution,
            "inflation": self.inflation,
            "suggested": {key: list(pose) for key, pose in self.suggested.items()},
            "description": self.description,
        }

    def plot(self, ax, *, radius: float | None = None, suggested: bool = True,
             color: str = "0.35"):
        """Draw the bounds and the obstacles (holes included) on a matplotlib Axes.

        Parameters
        ----------
        ax : matplotlib.axes.Axes
            Drawn on; nothing touches pyplot's global state.
        radius : float, optional
            Also shade the margin of that radius around the obstacles and inside the
            bounds: where a disc of ``radius`` cannot be centred.
        suggested : bool, optional
            Mark the suggested start (circle) and goal (star) with heading arrows.
        color : str, optional
            Obstacles' colour.

        Returns
        -------
        matplotlib.axes.Axes
            ``ax``, with equal aspect and limits set to the bounds.
        """
        from matplotlib.patches import Rectangle

        xmin, ymin, xmax, ymax = self.bounds
        region = shapely.box(xmin, ymin, xmax, ymax)
        if radius is not None and _non_negative(radius, "radius") > 0:
            blocked = shapely.difference(region, self.free_space(radius))
            _draw(ax, blocked, facecolor=color, alpha=0.2, edgecolor="none")
        if not self.union.is_empty:
            _draw(ax, shapely.intersection(self.union, region), facecolor=color,
                  edgecolor=color, linewidth=0.5)
        ax.add_patch(Rectangle((xmin, ymin), xmax - xmin, ymax - ymin, fill=False,
                               edgecolor="k", linewidth=1.5))
        if suggested:
            arrow = 0.04 * max(xmax - xmin, ymax - ymin)
            for key, marker, colour in (("start", "o", "C2"), ("goal", "*", "C3")):
                if key in self.suggested:
                    x, y, th = self.suggested[key]
                    ax.plot([x], [y], marker=marker, color=colour, markersize=9, label=key,
                            linestyle="none")
                    ax.annotate("", (x + arrow * math.cos(th), y + arrow * math.sin(th)),
                                (x, y), arrowprops={"arrowstyle": "->", "color": colour})
        pad = 0.02 * max(xmax - xmin, ymax - ymin)
        ax.set_xlim(xmin - pad, xmax + pad)
        ax.set_ylim(ymin - pad, ymax + pad)
        ax.set_aspect("equal")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        return ax

    def _shrunk_bounds(self, r: float) -> Bounds:
        xmin, ymin, xmax, ymax = self.bounds
        if 2 * r >= min(xmax - xmin, ymax - ymin):
            raise ParameterError(
                f"radius {r:g} m leaves no free space inside the bounds of {self.name!r} "
                f"({xmax - xmin:g} x {ymax - ymin:g} m)")
        return (xmin + r, ymin + r, xmax - r, ymax - r)


# --- helpers ----------------------------------------------------------------------------------


def _parameter_error(problem: str) -> NoReturn:
    raise ParameterError(problem)


def _non_negative(value, name: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number >= 0, got {value!r}") from None
    if not math.isfinite(v) or v < 0:
        raise ParameterError(f"{name} must be a number >= 0, got {value!r}")
    return v


def _draw(ax, geometry: BaseGeometry, **style) -> None:
    """Add polygons (with their holes) as patches, lines and points as plain artists."""
    from matplotlib.patches import PathPatch
    from matplotlib.path import Path as MplPath

    colour = style.get("facecolor", "k")
    for part in shapely.get_parts(geometry):
        if isinstance(part, shapely.GeometryCollection):  # nested collections: rare
            _draw(ax, part, **style)
        elif isinstance(part, shapely.Polygon):
            # Exterior counter-clockwise, holes clockwise: matplotlib's non-zero winding
            # rule then leaves the holes (a maze's rooms) unfilled.
            part = shapely.orient_polygons(part, exterior_cw=False)
            rings = [part.exterior, *part.interiors]
            vertices = np.concatenate([np.asarray(ring.coords) for ring in rings])
            codes = np.concatenate([
                [MplPath.MOVETO] + [MplPath.LINETO] * (len(ring.coords) - 2)
                + [MplPath.CLOSEPOLY] for ring in rings])
            ax.add_patch(PathPatch(MplPath(vertices, codes), **style))
        elif isinstance(part, shapely.LineString):
            xy = np.asarray(part.coords)
            ax.plot(xy[:, 0], xy[:, 1], color=colour, linewidth=1.5)
        elif isinstance(part, shapely.Point):
            ax.plot([part.x], [part.y], marker=".", color=colour)
