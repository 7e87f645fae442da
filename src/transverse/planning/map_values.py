"""The values a map is made of, checked: numbers, bounds, poses, and how circles become
polygons. Shared by the map itself (:mod:`.maps`) and its file readers (:mod:`.map_files`)."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NoReturn

import numpy as np

from .._validate import MAX_ANGLE, MAX_COORDINATE, is_decimal

__all__ = ["CIRCUMSCRIBE", "QUAD_SEGS", "SUGGESTED_KEYS", "Bounds", "Pose", "check_bounds",
           "check_pose", "is_number", "number", "numbers"]

Bounds = tuple[float, float, float, float]
Pose = tuple[float, float, float]

# Segments per quarter circle for circles and buffers. With the polygon drawn around the
# circle, the excess is r (1 / cos(pi / 64) - 1) ~ 0.0012 r: negligible next to any tracking
# precision, and always on the side of declaring less space free.
QUAD_SEGS = 16
CIRCUMSCRIBE = 1.0 / math.cos(math.pi / (4 * QUAD_SEGS))
#: the poses a map may suggest
SUGGESTED_KEYS = ("start", "goal")
#: smallest side of a map, m: a hundredth of the smallest vehicle's footprint; a map this
#: small holds no motion, and a side of 1e-300 m is a mistake (a resolution typed wrong)
MIN_MAP_SIDE = 1e-3


def is_number(value) -> bool:
    # bool is an int in Python but true/false in a map file is a mistake, not a coordinate.
    return isinstance(value, int | float) and not isinstance(value, bool)


def number(value, what: str, fail: Callable[[str], NoReturn], *,
            strings: bool = False) -> float:
    if strings and isinstance(value, str) and is_decimal(value):
        # PyYAML (YAML 1.1) reads 5e-2 as a string; ROS's YAML parser reads it as a number.
        # Only a decimal: float() would also take "1_0", "nan" and "inf".
        value = float(value)
    if not is_number(value):
        fail(f"{what}: expected a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        fail(f"{what}: non-finite number {value!r}")
    return v


def numbers(value, count: int, what: str, form: str,
            fail: Callable[[str], NoReturn], *, strings: bool = False) -> list[float]:
    if not isinstance(value, list | tuple) or len(value) != count:
        fail(f"{what} must be {count} numbers {form}, got {value!r}")
    return [number(v, what, fail, strings=strings) for v in value]


def check_bounds(value, fail: Callable[[str], NoReturn]) -> Bounds:
    if isinstance(value, np.ndarray):
        value = value.tolist()
    xmin, ymin, xmax, ymax = numbers(value, 4, "bounds", "[xmin, ymin, xmax, ymax]", fail)
    for v in (xmin, ymin, xmax, ymax):
        if abs(v) > MAX_COORDINATE:
            fail(f"bounds: {v:g} is beyond the ceiling |x|, |y| <= {MAX_COORDINATE:g} m")
    if xmin >= xmax:
        fail(f"bounds: xmin ({xmin:g}) must be < xmax ({xmax:g})")
    if ymin >= ymax:
        fail(f"bounds: ymin ({ymin:g}) must be < ymax ({ymax:g})")
    if min(xmax - xmin, ymax - ymin) < MIN_MAP_SIDE:
        fail(f"bounds: the map is {xmax - xmin:g} x {ymax - ymin:g} m, below the smallest "
             f"side {MIN_MAP_SIDE:g} m")
    return (xmin, ymin, xmax, ymax)


def check_pose(value, key: str, fail: Callable[[str], NoReturn], *,
               strings: bool = False) -> Pose:
    """A pose [x, y, theta] within the ceilings; ``strings``: a YAML file's, whose numbers
    without a decimal point (1e-3) PyYAML leaves as strings."""
    if isinstance(value, np.ndarray):
        value = value.tolist()
    x, y, theta = numbers(value, 3, key, "[x, y, theta]", fail, strings=strings)
    for name, v, ceiling, unit in (("x", x, MAX_COORDINATE, "m"), ("y", y, MAX_COORDINATE, "m"),
                                   ("theta", theta, MAX_ANGLE, "rad")):
        if abs(v) > ceiling:
            fail(f"{key}: {name} = {v:g} is beyond the ceiling |{name}| <= {ceiling:g} {unit}")
    return (x, y, theta)
