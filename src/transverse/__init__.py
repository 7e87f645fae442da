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
    search_coefficients,
    transversality_matrix,
)
from .lie import LarcResult, larc, lie_bracket
from .systems import ChainSystem, ControlAffineSystem

try:
    __version__ = version("transverse")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0.0.0"

__all__ = [
    "Certificate",
    "ChainLaw",
    "ChainSystem",
    "ChainTransverseFunction",
    "ControlAffineSystem",
    "DimensionError",
    "DomainError",
    "FeedbackLaw",
    "InputFileError",
    "LarcResult",
    "NonFiniteError",
    "NotHurwitzError",
    "NotTransverseError",
    "ParameterError",
    "SaturatedLaw",
    "ShapeError",
    "SymbolicTransverseFunction",
    "TransverseError",
    "TransverseFunction",
    "TransverseLaw",
    "__version__",
    "certify",
    "chain_transverse_function",
    "larc",
    "lie_bracket",
    "search_coefficients",
    "transversality_matrix",
]
