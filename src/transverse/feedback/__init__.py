"""Feedback laws, pure functions (t, x, alpha) -> (u, alpha_dot): (4), Prop. 1, Prop. 3."""

from .base import FeedbackLaw, require_transverse
from .chain import ChainLaw, chain_shift, exp_shift
from .pinv import TransverseLaw
from .saturated import SaturatedLaw

__all__ = [
    "ChainLaw",
    "FeedbackLaw",
    "SaturatedLaw",
    "TransverseLaw",
    "chain_shift",
    "exp_shift",
    "require_transverse",
]
