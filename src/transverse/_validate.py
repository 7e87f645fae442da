"""Input checks shared by the numerical modules and the command line: shape, finiteness,
positivity, strict number parsing, and the ranges the code can handle."""

from __future__ import annotations

import math
import re

import numpy as np

from .errors import NonFiniteError, ParameterError, ShapeError


def as_floats(value, name: str) -> np.ndarray:
    """``value`` as a float array, or :class:`ShapeError` naming ``name`` (numpy's "could
    not convert string to float" names nothing)."""
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ShapeError(f"{name} must be an array of numbers, got {value!r}") from None


def as_batch(value, trailing: int, name: str) -> np.ndarray:
    """Return ``value`` as a float array whose last axis has length ``trailing``.

    Raises :class:`ShapeError` for a wrong trailing shape and :class:`NonFiniteError` for NaN
    or infinity, naming ``name`` and the offending value.
    """
    arr = as_floats(value, name)
    if arr.ndim == 0 or arr.shape[-1] != trailing:
        raise ShapeError(
            f"{name} must have trailing dimension {trailing}, got shape {arr.shape}"
        )
    check_finite(arr, name)
    return arr


def check_finite(arr: np.ndarray, name: str) -> None:
    """Raise :class:`NonFiniteError` naming the first non-finite entry of ``arr``."""
    if not np.isfinite(arr).all():
        bad = np.argwhere(~np.isfinite(arr))[0]
        where = tuple(int(i) for i in bad)
        raise NonFiniteError(f"{name} contains {arr[where]!r} at index {where}")


def positive(value, name: str) -> float:
    """Return ``value`` as a float, raising :class:`ParameterError` unless finite and > 0."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a positive number, got {value!r}") from None
    if not np.isfinite(v) or v <= 0:
        raise ParameterError(f"{name} must be a positive number, got {value!r}")
    return v


# --- ranges: what the code can do -------------------------------------------------------
# Every ceiling below is checked before any work, and stated in the message that refuses a
# value beyond it (docs/formats.md, "Input ranges").

#: largest |x|, |y| of a position (initial configuration, start, goal, reference, map), m.
#: A double resolves 2e-10 m at 1e6 m, far below MIN_PRECISION; further out the chart's
#: trigonometry and the integrator's steps lose the digits the precision needs (a start at
#: 1e300 m never ends its transient)
MAX_COORDINATE = 1e6
#: largest |angle| of a configuration or a reference heading, rad: a double resolves 1e-10
#: rad there, and an unwrapped heading of a day's spinning stays below it
MAX_ANGLE = 1e6
#: the precision range, m: below 1e-6 m the tube's dilations approach the rounding of the
#: coordinates (a run asked for 1e-300 m never ends); above 1e3 m the tube is wider than any
#: map or reference the tool is meant for (1e308 m overflows in the tube's sizing)
MIN_PRECISION = 1e-6
MAX_PRECISION = 1e3
#: the fastest control rate, Hz: a period of 10 us, beyond which no actuator is driven
#: (the physics steps at 1 kHz)
MAX_RATE = 1e5
#: the most control steps (or output rows of a continuous run) one run may take: 24 h at
#: 100 Hz or 1 h at 1 kHz fit; more would take hours and more memory than a run holds
MAX_CONTROL_STEPS = 1e7

# A decimal number as a user types it: digits, an optional point and exponent. Not Python's
# float() syntax, which also takes "1_0" (as 10), "nan", "inf" and "infinity".
_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")


def is_decimal(text: str) -> bool:
    """Whether ``text`` is a decimal number as a user types it (not ``1_0``, ``0x1``)."""
    return _NUMBER.fullmatch(str(text).strip()) is not None


def parse_number(text: str, name: str) -> float:
    """The finite decimal number ``text`` (strict: no ``1_0``, ``nan``, ``inf``).

    Parameters
    ----------
    text : str
        What the user typed.
    name : str
        The option or argument, for the message.

    Raises
    ------
    ParameterError
        Naming ``name`` and ``text``, if it is not a decimal number or beyond the range of
        a double (``1e400``).
    """
    stripped = str(text).strip()
    if not is_decimal(stripped):
        raise ParameterError(f"{name} must be a finite decimal number, got {text!r}")
    value = float(stripped)
    if not math.isfinite(value):
        raise ParameterError(f"{name}: {text!r} is beyond the range of a double")
    return value


def parse_numbers(text: str, name: str, form: str = "numbers separated by commas",
                  count: int | None = None) -> list[float]:
    """A comma-separated list of finite decimal numbers (see :func:`parse_number`).

    ``form`` describes the list (``"x,y,theta"``) in the message; ``count``, if given, is
    the number of values it must have.
    """
    parts = str(text).split(",")
    values = []
    for i, part in enumerate(parts, start=1):
        try:
            values.append(parse_number(part, name))
        except ParameterError:
            raise ParameterError(f"{name} must be {form}; value {i} of {text!r} is not a "
                                 f"finite decimal number") from None
    if count is not None and len(values) != count:
        raise ParameterError(f"{name} must be {count} numbers {form}, got {len(values)} in "
                             f"{text!r}")
    return values


def finite(value, name: str) -> float:
    """``value`` as a finite float, or :class:`ParameterError` naming ``name``."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a finite number, got {value!r}") from None
    if not math.isfinite(v):
        raise ParameterError(f"{name} must be a finite number, got {value!r}")
    return v


def check_at_most(value: float, ceiling: float, name: str, unit: str, why: str) -> float:
    """Return ``value`` unless |value| > ``ceiling``: then :class:`ParameterError` naming
    ``name``, the value and the ceiling with its reason ``why``."""
    if abs(value) > ceiling:
        reason = f" ({why})" if why else ""
        raise ParameterError(f"{name} {value:g} {unit} is beyond the ceiling {ceiling:g} "
                             f"{unit}{reason}")
    return value


def check_precision(value: float, name: str = "precision",
                    ceiling: float = MAX_PRECISION, why: str = "") -> float:
    """A precision in [MIN_PRECISION, ``ceiling``] m (``why`` says where a smaller ceiling
    than MAX_PRECISION comes from), or :class:`ParameterError` stating the range."""
    value = positive(value, name)
    if not MIN_PRECISION <= value <= ceiling:
        reason = why or "what the tube's sizing resolves in double precision"
        raise ParameterError(f"{name} {value:g} m is outside [{MIN_PRECISION:g}, "
                             f"{ceiling:g}] m ({reason})")
    return value


def check_steps(duration: float, rate: float, what: str = "") -> int:
    """The number of control steps ``duration * rate``, refused unless in
    [1, MAX_CONTROL_STEPS]; ``what`` names the flags in the message."""
    steps = duration * rate
    what = what or f"duration {duration:g} s at {rate:g} Hz"
    if steps < 1:
        raise ParameterError(f"{what} gives {steps:.3g} control steps: a run needs at "
                             f"least one (duration * rate >= 1)")
    if steps > MAX_CONTROL_STEPS:
        count = f"{steps:.3g}" if math.isfinite(steps) else "more than 1e308"
        raise ParameterError(f"{what} gives {count} control steps, beyond the ceiling "
                             f"{MAX_CONTROL_STEPS:.0e} per run")
    return math.floor(steps + 1e-9)
