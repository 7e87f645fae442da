"""The tube's size as a state of the controller: it shrinks where the reference can be
followed exactly and grows where it cannot (docs/mathematics.md section 21).

An adaptive tracker's state is (alpha, rho): the torus angles and rho = log(r / r_T), the
tube's position radius r relative to the target r_T = tube_fraction * precision. The law
compensates the tube's known motion (df/dt at fixed alpha, docs/mathematics.md section 14),
so z' = s K z holds exactly whatever rho does; rho' is chosen each time from what the
reference and the vehicle's limits allow:

    rho' = -lambda_s m (rho - rho_min) + gamma (1 - m) (rho_cap - rho),
    m = m_adm m_auth m_on,

capped so that rho never passes rho_cap, the funnel's envelope (its first tube fits the
initial error and closes onto the target at the funnel's rate). m_adm in [0, 1] says how
admissible the reference's motion is for the vehicle (1: it can be followed exactly); m_auth
in [0, 1] how much of the feedback the limits leave (1: at least ``authority[1]`` of it, 0:
at most ``authority[0]``); m_on in [0, 1] whether the vehicle is on the tube (its error z
small against the tube). Where all are 1 the tube shrinks towards rho_min = log(floor);
where any is 0 it grows towards the cap. rho' is a continuous function of the
state and the reference: no switching.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._validate import positive
from ..errors import ParameterError

__all__ = ["SizeLaw", "admissibility", "authority", "on_tube_share", "size_floor", "size_rate"]


@dataclass(frozen=True)
class SizeLaw:
    """How an adaptive tube's log size rho moves (module docstring).

    Attributes
    ----------
    floor : float
        The smallest tube, as a share of the target's radius (default 1e-3).
    shrink_rate : float
        lambda_s (1/s): where the reference is admissible and the limits leave the feedback
        its authority, rho - rho_min decays at this rate.
    growth_rate : float
        gamma (1/s): where they do not, rho_cap - rho decays at this rate.
    authority : (float, float)
        The feedback's scale s below which the tube grows at the full rate, and above which
        it may shrink at the full rate.
    lateral_tolerance : float
        m/s: a reference sliding sideways at this speed counts as admissible by a factor
        e^-1 (m_adm = exp(-(b_r / tolerance)^2)).
    floor_periods, floor_speed : float
        The tube is never smaller than this many control periods of the reference's travel
        at its speed, or at ``floor_speed`` (m/s) if it is slower (:func:`size_floor`).
    """

    floor: float = 1e-3
    shrink_rate: float = 1.0
    growth_rate: float = 10.0
    authority: tuple[float, float] = (0.5, 0.9)
    lateral_tolerance: float = 0.02
    floor_periods: float = 2.0
    floor_speed: float = 0.5

    def __post_init__(self) -> None:
        positive(self.floor, "floor")
        if self.floor >= 1.0:
            raise ParameterError(f"floor is a share of the target tube, below 1; got "
                                 f"{self.floor!r}")
        positive(self.shrink_rate, "shrink_rate")
        positive(self.growth_rate, "growth_rate")
        positive(self.lateral_tolerance, "lateral_tolerance")
        positive(self.floor_periods, "floor_periods")
        positive(self.floor_speed, "floor_speed")
        lo, hi = self.authority
        if not 0.0 <= lo < hi <= 1.0:
            raise ParameterError(f"authority must be two scales 0 <= lo < hi <= 1, got "
                                 f"{self.authority!r}")

    @property
    def log_floor(self) -> float:
        """rho_min = log(floor)."""
        return math.log(self.floor)


def admissibility(twist: np.ndarray, tolerance: float) -> np.ndarray:
    """m_adm of a differential drive: exp(-(b_r / tolerance)^2), b_r the reference's
    lateral body velocity (any motion without it, spinning included, can be followed
    exactly by a unicycle). ``twist`` (..., 3) = (a_r, b_r, omega_r)."""
    b = np.asarray(twist, dtype=float)[..., 1] / tolerance
    return np.exp(-b * b)


def authority(scale_high: np.ndarray, law: SizeLaw) -> np.ndarray:
    """m_auth from the largest feedback scale the limits allow (negative: none)."""
    lo, hi = law.authority
    return np.clip((np.asarray(scale_high, dtype=float) - lo) / (hi - lo), 0.0, 1.0)


def on_tube_share(error: np.ndarray, radius: np.ndarray) -> np.ndarray:
    """m_on = 1 / (1 + (|z_p| / r)^2): the tube shrinks only under a vehicle that is on it
    (the position part of z small against the tube's radius r)."""
    ratio = np.asarray(error, dtype=float) / np.asarray(radius, dtype=float)
    return 1.0 / (1.0 + ratio * ratio)


def size_floor(twist, radius: float, rate: float, law: SizeLaw) -> np.ndarray:
    """rho_min: log of the larger of ``floor`` and ``floor_periods`` control periods of the
    reference's travel at max(|v_r|, ``floor_speed``), relative to the target radius
    ``radius`` (m). The angle's rest on an admissible reference has a basin about as wide
    as the tube is against r_T, and a sampled loop moves the reference by |v_r| / rate
    between samples; a reference that stops may start again."""
    twist = np.asarray(twist, dtype=float)
    speed = np.maximum(np.hypot(twist[..., 0], twist[..., 1]), law.floor_speed)
    travel = law.floor_periods * speed / rate
    return np.log(np.maximum(law.floor, travel / radius))


def size_rate(rho, floor, cap, cap_rate, m, law: SizeLaw, cap_gain: float) -> np.ndarray:
    """rho' (module docstring) for the log size ``rho``, its floor, the cap's value and
    rate, and the combined share m in [0, 1]; ``cap_gain`` (1/s) pulls rho back under a
    cap that closes faster than the law alone would follow."""
    rho = np.asarray(rho, dtype=float)
    floor = np.minimum(floor, cap)
    rate = (-law.shrink_rate * m * (rho - floor)
            + law.growth_rate * (1.0 - m) * (cap - rho))
    return np.minimum(rate, cap_rate + cap_gain * (cap - rho))
