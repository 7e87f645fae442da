"""Kanayama, Kimura, Miyazaki and Noguchi's tracking law (ICRA 1990)."""

from __future__ import annotations

import numpy as np

from .._validate import positive
from .base import RobotFrameTracker

__all__ = ["KanayamaTracker"]


class KanayamaTracker(RobotFrameTracker):
    """v = v_r cos e_theta + Kx e_x,  omega = omega_r + v_r (Ky e_y + Kth sin e_theta).

    Kanayama et al., "A stable tracking control method for an autonomous mobile robot",
    ICRA 1990 (docs/mathematics.md section 8). Locally exponentially stable on a reference with
    v_r > 0; with v_r = 0 the lateral and heading feedback vanish.

    Parameters
    ----------
    vehicle, precision
        See :class:`~transverse.baselines.base.BaselineTracker`.
    kx, ky, kth : float
        The paper's gains: Kx = 10 /s, Ky = 64 /m^2, Kth = 16 /m (critically damped,
        Kth = 2 sqrt(Ky)).
    """

    name = "kanayama"
    citation = "Kanayama et al., ICRA 1990"

    def __init__(self, vehicle=None, precision: float = 0.2, *, kx: float = 10.0,
                 ky: float = 64.0, kth: float = 16.0) -> None:
        self.gains = {"kx": positive(kx, "kx"), "ky": positive(ky, "ky"),
                      "kth": positive(kth, "kth")}
        super().__init__(vehicle, precision)

    def _law(self, t, e, v_r, om_r, state):
        ex, ey, eth = e
        g = self.gains
        v = v_r * np.cos(eth) + g["kx"] * ex
        om = om_r + v_r * (g["ky"] * ey + g["kth"] * np.sin(eth))
        return v, om
