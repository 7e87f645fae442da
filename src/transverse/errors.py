"""One exception hierarchy for every input the library refuses.

Every error is raised at the boundary where the bad value enters, and its message names the
offending value, so that a user reading one line knows what to change.
"""

from __future__ import annotations

__all__ = [
    "DimensionError",
    "DomainError",
    "InputFileError",
    "NonFiniteError",
    "NotHurwitzError",
    "NotTransverseError",
    "ParameterError",
    "SchedulerError",
    "ShapeError",
    "TransverseError",
]


class TransverseError(ValueError):
    """Base class of every error raised by :mod:`transverse` for bad input."""


class ParameterError(TransverseError):
    """A scalar parameter is outside its domain (eps <= 0, a non-positive gain, ...)."""


class DimensionError(TransverseError):
    """A dimension is not supported (a chain system with n < 3, ...)."""


class ShapeError(TransverseError):
    """An array has the wrong trailing shape."""


class NonFiniteError(TransverseError):
    """A state, angle or time contains NaN or infinity."""


class NotHurwitzError(TransverseError):
    """A gain matrix that must be Hurwitz-stable has an eigenvalue with Re >= 0."""


class NotTransverseError(TransverseError):
    """A function fails the transversality condition (1) for the given control fields."""


class DomainError(TransverseError):
    """A configuration is outside the domain of a chart or of a vehicle model.

    For example a car with |steer| >= pi/2, or a heading error |theta - theta_r| >= pi/2 for
    a chart that needs it below pi/2.
    """


class InputFileError(TransverseError):
    """A user-supplied file (reference CSV, map) is missing, unreadable or malformed."""


class SchedulerError(TransverseError):
    """A sweep's Dask scheduler address is malformed or cannot be reached."""
