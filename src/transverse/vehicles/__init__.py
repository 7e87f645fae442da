"""Vehicles in the world frame and their charts to chain form."""

import inspect

from .base import Vehicle
from .car import Car
from .chart import Chart
from .limits import Limits
from .trailers import CarTrailers, UnicycleTrailers
from .unicycle import Unicycle

__all__ = ["CHARTS", "Car", "CarTrailers", "Chart", "Limits", "Unicycle", "UnicycleTrailers",
           "Vehicle", "make_vehicle", "vehicle_parameters"]

VEHICLES = {"unicycle": Unicycle, "car": Car, "unicycle-trailers": UnicycleTrailers,
            "car-trailers": CarTrailers}

#: the charts (and the unicycle's SE(2) group) a tracker can use, by vehicle, the default
#: first; a train's "local" is an alias of its "flat"
CHARTS = {"unicycle": ("se2", "local", "global"), "car": ("local",),
          "unicycle-trailers": ("flat", "local"), "car-trailers": ("flat", "local")}


def vehicle_parameters(kind: str) -> tuple[str, ...]:
    """The keyword parameters of the vehicle ``kind``'s constructor."""
    signature = inspect.signature(VEHICLES[kind])
    return tuple(name for name, p in signature.parameters.items()
                 if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY))


def make_vehicle(kind: str, **params) -> Vehicle:
    """A vehicle by its command-line name ("unicycle", "car", "unicycle-trailers",
    "car-trailers"), with its parameters."""
    from ..errors import ParameterError

    try:
        cls = VEHICLES[kind]
    except KeyError:
        raise ParameterError(f"unknown vehicle {kind!r}; vehicles are "
                             f"{', '.join(VEHICLES)}") from None
    accepted = vehicle_parameters(kind)
    unknown = sorted(set(params) - set(accepted))
    if unknown:
        raise ParameterError(f"a {kind} has no parameter {', '.join(unknown)}; its "
                             f"parameters are {', '.join(accepted)}")
    return cls(**params)
