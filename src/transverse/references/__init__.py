"""Reference motions: a moving frame (x, y, theta) in the plane, as a function of time.

A reference is a point P_r = (x, y) with a heading theta whose velocities (x', y', theta')
are **independent**: it need not be admissible for any vehicle, so it may slide sideways,
turn on the spot or stand still (docs/mathematics.md, reference frame B_r). Every evaluation
broadcasts over times of any shape.

Sources of references:

- built-ins with analytic poses and exact analytic velocities (:meth:`Reference.builtin`);
- a body-frame twist profile, integrated once (:meth:`Reference.from_body_twist`), of which
  the built-in ``tour`` is one instance;
- a CSV file in the format of docs/formats.md (:meth:`Reference.from_csv`);
- a topic of a ROS 2 bag: Path, Odometry, PoseStamped or a TF child frame
  (:meth:`Reference.from_bag`).
"""

from .builtin import BUILTIN_REFERENCES
from .reference import Reference, reference
from .state import ReferenceState, body_twist

__all__ = ["BUILTIN_REFERENCES", "Reference", "ReferenceState", "body_twist", "reference"]
