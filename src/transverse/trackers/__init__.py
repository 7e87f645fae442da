"""Trackers: a vehicle, a transverse function and a feedback law, for real control loops.

``Tracker.for_vehicle("car", precision=0.2)`` builds everything from the one number a user
cares about: the bound on the position error after the transient. The tracker picks the
dilations so that the tube of the transverse function has radius
``tube_fraction * precision`` around the reference point; the remaining fraction absorbs the
exponentially decaying error, whose end is the transient.

* :class:`~.base.Tracker`: the interface every tracker implements (classical baselines
  too), with the one sampled-data stepping rule (:meth:`~.base.Tracker.step`).
* :class:`~.chart.ChartTracker`: a chart puts the tracking error in (2, n) chain form
  (section 5) and Prop. 3's law (17) drives it.
* :class:`~.se2.SE2Tracker`: the unicycle on the group SE(2), global.

Both give the vehicle's own controls; the chart or group lives inside the controller only.
See docs/architecture.md.
"""

from . import factory  # registers the factory behind Tracker.for_vehicle
from .base import Tracker
from .chart import ChartTracker
from .factory import tracker_for_reference
from .feasibility import Feasibility
from .sampling import predict_pose, reference_arrays
from .se2 import SE2Tracker
from .transverse import TransverseTracker

__all__ = ["ChartTracker", "Feasibility", "SE2Tracker", "Tracker", "TransverseTracker",
           "factory", "predict_pose", "reference_arrays", "tracker_for_reference"]
