"""transverse: transverse-function feedback control of nonholonomic vehicles.

After P. Morin and C. Samson, "Practical stabilization of a class of nonlinear systems.
Application to chain systems and mobile robots".
"""

from importlib.metadata import PackageNotFoundError, version

from .errors import (
    DimensionError,
    DomainError,
    InputFileError,
    NonFiniteError,
    NotHurwitzError,
    NotTransverseError,
    ParameterError,
    SchedulerError,
    ShapeError,
    TransverseError,
)
from .feedback import ChainLaw, FeedbackLaw, SaturatedLaw, TransverseLaw
from .functions import (
    Certificate,
    ChainTransverseFunction,
    SymbolicTransverseFunction,
    TransverseFunction,
    certify,
    chain_transverse_function,
    control_gain,
    search_coefficients,
    transversality_matrix,
)
from .functions.se2 import SE2TransverseFunction
from .lie import LarcResult, larc, lie_bracket
from .references import BUILTIN_REFERENCES, Reference, ReferenceState, reference
from .simulate import Result, TrackingErrors, simulate
from .sweep import sweep
from .systems import ChainSystem, ControlAffineSystem
from .trackers import (
    ChartTracker,
    Feasibility,
    SE2Tracker,
    Tracker,
    TransverseTracker,
    tracker_for_reference,
)
from .vehicles import (
    Car,
    CarTrailers,
    Chart,
    Limits,
    Unicycle,
    UnicycleTrailers,
    Vehicle,
    make_vehicle,
)


def __getattr__(name):
    # heavy optional subpackages (MuJoCo, OMPL) load on first use, not on import transverse
    if name in ("physics", "planning", "baselines", "compare"):
        import importlib

        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


try:
    __version__ = version("transverse")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0.0.0"

__all__ = [
    "BUILTIN_REFERENCES",
    "Car",
    "CarTrailers",
    "Certificate",
    "ChainLaw",
    "ChainSystem",
    "ChainTransverseFunction",
    "Chart",
    "ChartTracker",
    "ControlAffineSystem",
    "DimensionError",
    "DomainError",
    "Feasibility",
    "FeedbackLaw",
    "InputFileError",
    "LarcResult",
    "Limits",
    "NonFiniteError",
    "NotHurwitzError",
    "NotTransverseError",
    "ParameterError",
    "Reference",
    "ReferenceState",
    "Result",
    "SE2Tracker",
    "SE2TransverseFunction",
    "SaturatedLaw",
    "SchedulerError",
    "ShapeError",
    "SymbolicTransverseFunction",
    "Tracker",
    "TrackingErrors",
    "TransverseError",
    "TransverseFunction",
    "TransverseLaw",
    "TransverseTracker",
    "Unicycle",
    "UnicycleTrailers",
    "Vehicle",
    "__version__",
    "certify",
    "chain_transverse_function",
    "control_gain",
    "larc",
    "lie_bracket",
    "make_vehicle",
    "reference",
    "search_coefficients",
    "simulate",
    "sweep",
    "tracker_for_reference",
    "transversality_matrix",
]
