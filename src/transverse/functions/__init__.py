"""Transverse functions on the torus and their certificates."""

from .base import SymbolicTransverseFunction, TransverseFunction
from .certify import Certificate, certify, control_gain, transversality_matrix
from .chain import (
    ChainTransverseFunction,
    CoefficientSearch,
    chain_transverse_function,
    search_coefficients,
    stored_coefficients,
)

__all__ = [
    "Certificate",
    "ChainTransverseFunction",
    "CoefficientSearch",
    "SymbolicTransverseFunction",
    "TransverseFunction",
    "certify",
    "chain_transverse_function",
    "control_gain",
    "search_coefficients",
    "stored_coefficients",
    "transversality_matrix",
]
