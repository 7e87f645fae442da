"""Trackers driving robots in the MuJoCo physics engine (issue 7).

The kinematic trackers of :mod:`transverse.trackers` run here on simulated robots with
mass, tyre friction, motors of finite torque and speed, a steering servo of finite rate,
and optionally measurement noise, measurement and control delays and a slippery floor::

    import transverse as tv
    from transverse import physics

    tracker = tv.Tracker.for_vehicle(physics.vehicle_for("unicycle"), 0.2)
    result = physics.run(tracker, "circle", duration=30, rate=100, noise=0.01)
    result.metrics()["max_position_error"], result.slip

The tracker's vehicle carries the robot's limits, read from the MJCF's actuators
(:func:`vehicle_for`, :func:`model_limits`); :func:`run` refuses a vehicle that allows more.

Models (``models/*.xml``): ``diffdrive`` (the unicycle: two driven wheels and a caster)
and ``car`` (rear-wheel drive through an open differential, turntable steering). The
result is a :class:`PhysicsResult`, a :class:`~transverse.simulate.Result` with the
measured poses and wheel slip added, so metrics, CSV and plots work as for a kinematic run.
"""

from .loop import run
from .model import MODEL_DIR, MODELS, load_model, model_path
from .result import PhysicsResult
from .robots import CarRobot, DiffDriveRobot, Robot, model_limits, robot_for, vehicle_for
from .robustness import robustness_table

__all__ = ["MODELS", "MODEL_DIR", "CarRobot", "DiffDriveRobot", "PhysicsResult", "Robot",
           "load_model", "model_limits", "model_path", "robot_for", "robustness_table", "run",
           "vehicle_for"]
