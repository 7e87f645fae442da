"""Vehicles in the world frame and their charts to chain form."""

from .base import Vehicle
from .car import Car
from .chart import Chart
from .limits import Limits
from .trailers import CarTrailers, UnicycleTrailers
from .unicycle import Unicycle

__all__ = ["Car", "CarTrailers", "Chart", "Limits", "Unicycle", "UnicycleTrailers", "Vehicle",
           "make_vehicle"]

VEHICLES = {"unicycle": Unicycle, "car": Car, "unicycle-trailers": UnicycleTrailers,
            "car-trailers": CarTrailers}


def make_vehicle(kind: str, **params) -> Vehicle:
    """A vehicle by its command-line name ("unicycle", "car", "unicycle-trailers",
    "car-trailers"), with its parameters."""
    from ..errors import ParameterError

    try:
        cls = VEHICLES[kind]
    except KeyError:
        raise ParameterError(f"unknown vehicle {kind!r}; vehicles are "
                             f"{', '.join(VEHICLES)}") from None
    return cls(**params)
