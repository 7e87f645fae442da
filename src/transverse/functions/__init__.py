"""Transverse functions on the torus and their certificates."""

from .base import SymbolicTransverseFunction, TransverseFunction
from .certify import Certificate, certify, control_gain, transversality_matrix
from .chain import ChainTransverseFunction, chain_transverse_function, stored_coefficients
from .search import CoefficientSearch, search_coefficients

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
