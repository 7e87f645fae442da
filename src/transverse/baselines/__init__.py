"""Classical unicycle trackers, with the transverse trackers' interface, for comparison.

See docs/mathematics.md section 8 and ``transverse compare``.
"""

from .base import BaselineTracker, RobotFrameTracker, robot_frame_errors
from .dixon import DixonTracker
from .kanayama import KanayamaTracker
from .morin_samson import MorinSamsonTracker
from .mpc import MPCSolverError, MPCTracker
from .samson import SamsonTracker

__all__ = ["BaselineTracker", "DixonTracker", "KanayamaTracker", "MPCSolverError",
           "MPCTracker", "MorinSamsonTracker", "RobotFrameTracker", "SamsonTracker",
           "robot_frame_errors"]
