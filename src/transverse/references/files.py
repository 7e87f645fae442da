"""Reference CSV files: reading, checking and writing.

:meth:`~transverse.references.Reference.from_csv` and
:meth:`~transverse.references.Reference.to_csv` document the format and the interpolation and
delegate to :func:`read_csv` and :func:`write_csv`.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from pathlib import Path
from typing import NoReturn

import numpy as np

from .._validate import MAX_ANGLE, MAX_COORDINATE, as_floats, is_decimal
from ..errors import InputFileError, ParameterError, ShapeError
from .sampled import MIN_SAMPLES, MIN_SAMPLES_WITH_VELOCITY, motion_from_samples
from .state import Evaluator, ReferenceState

__all__ = ["read_csv", "write_csv"]

_POSE_COLUMNS = ("t", "x", "y", "theta")
_VELOCITY_COLUMNS = ("vx", "vy", "omega")
_CSV_HEADER = ",".join(_POSE_COLUMNS + _VELOCITY_COLUMNS)
_MIN_ROWS_WITH_VELOCITY = MIN_SAMPLES_WITH_VELOCITY
_MIN_ROWS_WITHOUT_VELOCITY = MIN_SAMPLES

# What a reference file may hold (docs/formats.md, "Input ranges"): beyond these the
# splines' fits lose their digits (scipy's GCV fails on x = 1e308) or the motion is faster
# than any vehicle this tool models, so that nothing could follow it.
#: largest |t|, s: Unix times (1.7e9 s) fit, with a double's 2e-6 s resolution
MAX_TIME = 1e10
#: smallest step between rows' times, s (1 MHz), and in rounding units of t, so that the
#: differences the splines take keep at least three digits
MIN_TIME_STEP = 1e-6
MIN_TIME_STEP_ULPS = 1000
#: fastest reference, m/s (three times the speed of sound), and fastest turn, rad/s
MAX_REFERENCE_SPEED = 1e3
MAX_REFERENCE_TURN_RATE = 1e3
#: largest acceleration between rows, m/s^2 (1000 g), and turn acceleration, rad/s^2
MAX_REFERENCE_ACCEL = 1e4
MAX_REFERENCE_TURN_ACCEL = 1e5
#: the ceiling on each column's values, with its unit
_CEILINGS = {"t": (MAX_TIME, "s"), "x": (MAX_COORDINATE, "m"), "y": (MAX_COORDINATE, "m"),
             "theta": (MAX_ANGLE, "rad"), "vx": (MAX_REFERENCE_SPEED, "m/s"),
             "vy": (MAX_REFERENCE_SPEED, "m/s"), "omega": (MAX_REFERENCE_TURN_RATE, "rad/s")}


def read_csv(path: Path) -> tuple[Evaluator, float, float]:
    """Read a reference CSV into a motion; see :meth:`~transverse.references.Reference.from_csv`.

    Parameters
    ----------
    path : Path
        The CSV file.

    Returns
    -------
    evaluate : callable
        ``evaluate(t) -> (pose, velocity)``: the interpolating spline and its derivative.
    t0, t_end : float
        The first and last ``t`` of the file.

    Raises
    ------
    InputFileError
        For a file that cannot be read or breaks the format.
    """
    columns, data = _read_rows(path)
    t = data[:, columns.index("t")]
    pose = data[:, [columns.index(c) for c in _POSE_COLUMNS[1:]]]
    velocity = (data[:, [columns.index(c) for c in _VELOCITY_COLUMNS]] if "vx" in columns
                else None)
    evaluate = motion_from_samples(t, pose, velocity)
    return evaluate, float(t[0]), float(t[-1])


def write_csv(
    path: str | os.PathLike, t, states: Callable[[np.ndarray], ReferenceState], name: str
) -> None:
    """Write the ``t,x,y,theta,vx,vy,omega`` rows of ``states(t)``.

    Parameters
    ----------
    path : str or path-like
        Output file; nothing is written if ``t`` is refused.
    t : array_like, shape (n,)
        Strictly increasing times.
    states : callable
        ``states(t) -> ReferenceState``: the reference's
        :meth:`~transverse.references.Reference.at`.
    name : str
        The reference's name, written in the leading comment.

    Raises
    ------
    ShapeError
        If ``t`` is not a non-empty 1-D array.
    ParameterError
        If ``t`` is not strictly increasing.
    """
    times = as_floats(t, "t")
    if times.ndim != 1 or times.size == 0:
        raise ShapeError(f"t must be a non-empty 1-D array of times, got shape {times.shape}")
    if np.any(np.diff(times) <= 0):
        raise ParameterError("t must be strictly increasing to be written to a CSV")
    rows = np.column_stack([times, states(times).as_array()])
    np.savetxt(
        path,
        rows,
        fmt="%.17g",
        delimiter=",",
        header=f"# reference {name}\n{_CSV_HEADER}",
        comments="",
    )


def _read_rows(path: Path) -> tuple[list[str], np.ndarray]:
    """Parse and check a reference CSV; return its column names and data, (rows, columns)."""

    def fail(problem: str, line: int | None = None) -> NoReturn:
        where = f"{path}: " if line is None else f"{path}: line {line}: "
        raise InputFileError(where + problem)

    try:
        text = path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        fail("file not found")
    except IsADirectoryError:
        fail("is a folder, not a CSV file")
    except (OSError, UnicodeDecodeError) as exc:
        fail(f"cannot read the file ({exc})")

    lines = [
        (number, line.strip())
        for number, line in enumerate(text.splitlines(), start=1)
        if line.strip() and not line.lstrip().startswith("#")
    ]
    if not lines:
        fail("no header: the file is empty or has only comments")
    header_line, header = lines[0]
    columns = [name.strip() for name in header.split(",")]
    _check_columns(columns, lambda problem: fail(problem, header_line))

    rows = []
    for number, line in lines[1:]:
        fields = line.split(",")
        if len(fields) != len(columns):
            fail(f"expected {len(columns)} values ({','.join(columns)}), got {len(fields)}", number)
        row = []
        for column, field in zip(columns, fields, strict=True):
            try:
                value = float(field)
            except ValueError:
                fail(f"column {column!r}: {field.strip()!r} is not a number", number)
            if not math.isfinite(value):
                fail(f"column {column!r}: {field.strip()!r} is not finite", number)
            if not is_decimal(field):  # float() also reads 1_0 as 10
                fail(f"column {column!r}: {field.strip()!r} is not a decimal number", number)
            ceiling, unit = _CEILINGS[column]
            if abs(value) > ceiling:
                fail(f"column {column!r}: {field.strip()} is beyond the ceiling "
                     f"|{column}| <= {ceiling:g} {unit}", number)
            row.append(value)
        rows.append(row)

    needed = _MIN_ROWS_WITH_VELOCITY if "vx" in columns else _MIN_ROWS_WITHOUT_VELOCITY
    if len(rows) < needed:
        fail(
            f"{len(rows)} data rows; at least {needed} are needed "
            f"({_MIN_ROWS_WITH_VELOCITY} with velocity columns, "
            f"{_MIN_ROWS_WITHOUT_VELOCITY} without)"
        )
    data = np.array(rows)
    t = data[:, columns.index("t")]
    bad = np.flatnonzero(np.diff(t) <= 0)
    if bad.size:
        i = bad[0] + 1
        fail(
            f"t = {t[i]:.17g} does not increase from the previous row's t = {t[i - 1]:.17g} "
            "(t must be strictly increasing)",
            lines[1 + i][0],
        )
    _check_motion(columns, data, [number for number, _ in lines[1:]], fail)
    return columns, data


def _check_motion(columns: list[str], data: np.ndarray, line_numbers: list[int],
                  fail: Callable[[str, int], NoReturn]) -> None:
    """Refuse rows too close in time, a heading jump that unwrapping would fold away, and
    a motion between rows faster than the ceilings (MAX_REFERENCE_*), naming the line."""
    t = data[:, columns.index("t")]
    dt = np.diff(t)
    floor = np.maximum(MIN_TIME_STEP, MIN_TIME_STEP_ULPS * np.spacing(np.abs(t[1:])))
    bad = np.flatnonzero(dt < floor)
    if bad.size:
        i = bad[0] + 1
        fail(f"t = {t[i]:.17g} is only {dt[i - 1]:.3g} s after the previous row's: rows must "
             f"be at least {floor[i - 1]:.3g} s apart", line_numbers[i])
    theta = data[:, columns.index("theta")]
    jump = np.abs(np.diff(theta))
    # A jump beyond pi is read as a wrap of the heading (unwrapped), which is right only
    # where the file's heading is wrapped, to (-pi, pi] or [0, 2 pi).
    wrapped = (np.minimum(theta[1:], theta[:-1]) >= -np.pi - 1e-9) & (
        np.maximum(theta[1:], theta[:-1]) <= 2 * np.pi + 1e-9)
    bad = np.flatnonzero((jump > np.pi) & ~wrapped)
    if bad.size:
        i = bad[0] + 1
        fail(f"theta jumps by {theta[i] - theta[i - 1]:.4g} rad from the previous row: "
             f"more than pi, and not a wrap of (-pi, pi] or [0, 2 pi)", line_numbers[i])
    position = data[:, [columns.index("x"), columns.index("y")]]
    speed = np.hypot(*np.diff(position, axis=0).T) / dt
    turn = np.abs(np.diff(np.unwrap(theta))) / dt
    mid = (t[1:] + t[:-1]) / 2
    checks = [(speed, MAX_REFERENCE_SPEED, "moves at", "m/s"),
              (turn, MAX_REFERENCE_TURN_RATE, "turns at", "rad/s")]
    if len(t) > 2:
        between = np.diff(np.diff(position, axis=0) / dt[:, None], axis=0)
        checks += [(np.hypot(*between.T) / np.diff(mid), MAX_REFERENCE_ACCEL,
                    "accelerates at", "m/s^2"),
                   (np.abs(np.diff(np.diff(np.unwrap(theta)) / dt)) / np.diff(mid),
                    MAX_REFERENCE_TURN_ACCEL, "accelerates its turn at", "rad/s^2")]
    for value, ceiling, verb, unit in checks:
        bad = np.flatnonzero(value > ceiling)
        if bad.size:
            i = bad[0] + 1
            fail(f"the reference {verb} {value[bad[0]]:.3g} {unit} from the previous row: "
                 f"beyond the ceiling {ceiling:g} {unit}", line_numbers[i])


def _check_columns(columns: list[str], fail: Callable[[str], NoReturn]) -> None:
    allowed = _POSE_COLUMNS + _VELOCITY_COLUMNS
    repeated = sorted({c for c in columns if columns.count(c) > 1})
    if repeated:
        fail(f"column(s) {', '.join(repeated)} appear more than once")
    unknown = [c for c in columns if c not in allowed]
    if unknown:
        fail(
            f"unknown column(s) {', '.join(repr(c) for c in unknown)}; "
            f"allowed: {', '.join(allowed)}"
        )
    missing = [c for c in _POSE_COLUMNS if c not in columns]
    if missing:
        fail(f"missing required column(s) {', '.join(missing)} (header must have t,x,y,theta)")
    given = [c for c in _VELOCITY_COLUMNS if c in columns]
    if given and len(given) < len(_VELOCITY_COLUMNS):
        absent = [c for c in _VELOCITY_COLUMNS if c not in columns]
        fail(
            f"velocity columns must be all of vx, vy, omega or none; "
            f"has {', '.join(given)} but not {', '.join(absent)}"
        )
