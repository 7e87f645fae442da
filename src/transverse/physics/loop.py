"""The sampled-data loop of a tracker and a robot simulated by MuJoCo.

At each control sample the loop hands the tracker a measurement of the configuration
(the simulator's, plus Gaussian noise, taken ``measurement_delay`` earlier), calls
:meth:`Tracker.step` (by default with the hold, so that the controls are those of the
period's midpoint), turns the controls into actuator setpoints and has them take effect
``control_delay`` later; in between, MuJoCo steps on its own (``mj_step`` with ``nstep``,
so the physics costs no Python per step). Measurement samples, control samples and command
arrivals are events on the grid of physics steps; the loop steps from one event to the next.

Before the physics, the tracker's own kinematic loop runs on the reference (its vehicle
model, no physics): if after its transient it asks for more than the model's actuators
give (:data:`DEMAND_MARGIN` times: a classical tracker, whose commands are clipped), or,
within its vehicle's limits (a transverse tracker's commands never leave them), it does not
hold its bound and is not converging to it (ends beyond DEMAND_MARGIN x its bound, no
closer than after its transient), the reference is refused with the figures, rather than
run into saturation or a drift the physics cannot undo (a car asked to slide sideways:
within car.xml's limits no tube can carry it). The controller's initial angles are chosen
by :meth:`Tracker.initial_alpha_for` on the first measurement.

The tracker's vehicle must carry the robot's limits, read from the MJCF's actuators
(:attr:`Robot.limits`; build it with :func:`~transverse.physics.vehicle_for`): a tracker
keeps its commands within its vehicle's limits, so they are then within what the motors
give, and a vehicle that allows more than the model is refused. Saturation is still the
simulator's: setpoints go to MuJoCo unclipped, which clamps them to each actuator's
``ctrlrange``, and motor torques are limited by ``forcerange``.
"""

from __future__ import annotations

import math
import time
from os import PathLike

import mujoco
import numpy as np

from .._validate import as_batch, positive
from ..errors import DomainError, NonFiniteError, ParameterError, TransverseError
from ..judge import predicted_transient
from ..references import Reference
from ..simulate import TrackingErrors, simulate
from ..trackers import Tracker, reference_arrays
from .model import load_model, model_path
from .result import PhysicsResult
from .robots import robot_for

__all__ = ["run"]

SETTLE_TIME = 0.1
"""Seconds the robot rests on its wheels, motors holding still, before the run starts."""

HEADING_NOISE_PER_METRE = 1 / 0.5
"""Default heading noise (rad) per metre of position noise: noise / 0.5 m."""

DEMAND_MARGIN = 1.5
"""A reference is refused when the tracker's kinematic loop asks, after its transient, for
more than this multiple of an actuator's limit (speed, steering rate or angle, wheel rim
speed). Up to it, saturation in the simulator only slows the tracking down a little."""

KINEMATIC_RATE = 100.0
"""Hz, the highest control rate of the kinematic check (midpoint rule)."""


def run(tracker: Tracker, reference: Reference | str, model: str | PathLike = "auto",
        duration: float | None = None, rate: float = 100.0, *,
        physics_rate: float = 1000.0, noise: float = 0.0, heading_noise: float | None = None,
        steer_noise: float = 0.0, measurement_delay: float = 0.0, control_delay: float = 0.0,
        friction: float = 1.0, seed: int = 0, q0=None, t0: float | None = None,
        alpha0=None, midpoint: bool = True, check_demand: bool = True,
        check_limits: bool = True) -> PhysicsResult:
    """Run ``tracker`` on a MuJoCo robot following ``reference``.

    Parameters
    ----------
    tracker : Tracker
        For a unicycle (driving the diff-drive robot) or a car.
    reference : Reference or str
        The reference, or a built-in reference's name.
    model : str or path-like
        ``"auto"`` (the shipped model for the tracker's vehicle), ``"diffdrive"``, ``"car"``,
        or an MJCF file following the shipped models' names (see ``models/*.xml``). Its
        dimensions must match the tracker's vehicle (track width, wheelbase).
    duration : float, optional
        Seconds; default the reference's duration if finite, else 20.
    rate : float
        Control rate, Hz; ``physics_rate / rate`` must be a whole number.
    physics_rate : float
        Physics steps per second (the model's timestep is set to its inverse).
    noise : float
        Standard deviation of the position noise added to each measurement, metres.
    heading_noise : float, optional
        Standard deviation of the heading noise, radians; default ``noise / 0.5``.
    steer_noise : float
        Car: standard deviation of the steering angle's noise, radians (an encoder: 0).
    measurement_delay, control_delay : float
        Seconds, whole physics steps: the tracker at t sees the robot as it was at
        t - measurement_delay; its command takes effect at t + control_delay (the robot
        holds still, or keeps the last command, until then).
    friction : float
        Scale of the model's friction coefficients (1 nominal; 0.25 is a slippery floor).
    seed : int
        Seed of the noise; the run is deterministic for a given seed.
    q0 : array, optional
        Initial configuration; default the reference's initial pose (steer 0 for a car).
    t0 : float, optional
        Start time; default the reference's start.
    alpha0 : array, optional
        The controller's initial angles; default :meth:`Tracker.initial_alpha_for` on the
        first measurement.
    midpoint : bool
        Compute each sample's controls for the middle of its hold (``Tracker.step`` with
        ``hold=1 / rate``); False for those of the sample's time.
    check_demand : bool
        Run the tracker's kinematic loop first and refuse a reference it cannot follow
        within the model's actuator limits (see :data:`DEMAND_MARGIN`).
    check_limits : bool
        Refuse a tracker whose vehicle allows more than the model's limits
        (:meth:`Robot.check_vehicle`); False to drive the robot with a tracker built for
        other limits (and see the simulator saturate).

    Returns
    -------
    PhysicsResult

    Raises
    ------
    InputFileError
        The model file is missing, does not compile, or lacks an element the loop needs.
    ParameterError
        Bad settings, a model whose dimensions differ from the tracker's vehicle, a
        tracker's vehicle with looser limits than the model's, a reference faster than the
        model's motors can go, or one for which the tracker, on its kinematic model, asks
        for more than the actuators give after its transient or does not hold its bound
        within its limits (a car asked to move sideways).
    DomainError
        A chart tracker's measured configuration left its chart (heading error pi/2).
    NonFiniteError
        The simulation or the tracker produced NaN or infinity.
    """
    if isinstance(reference, str):
        reference = Reference.builtin(reference)
    veh = tracker.vehicle
    path = model_path(model, veh.kind)
    rate = positive(rate, "rate")
    physics_rate = positive(physics_rate, "physics_rate")
    n = _whole(physics_rate / rate, f"physics_rate / rate = {physics_rate:g} / {rate:g}")
    sigma = _noise(veh, noise, heading_noise, steer_noise)
    M = _steps(measurement_delay, physics_rate, "measurement_delay")
    D = _steps(control_delay, physics_rate, "control_delay")
    mj_model = load_model(path, timestep=1.0 / physics_rate, friction=friction)
    robot = robot_for(veh, mj_model, path)
    if check_limits:
        robot.check_vehicle(veh)

    start = float(reference.t0 if t0 is None else t0)
    if duration is None:
        duration = (20.0 if reference.duration is None
                    else reference.t0 + reference.duration - start)
    duration = positive(duration, "duration")
    if reference.duration is not None and start + duration > reference.t_end + 1e-9:
        raise ParameterError(f"duration {duration:g} s from t0 = {start:g} runs past the "
                             f"reference's end at t = {reference.t_end:g}")
    K = math.floor(duration * rate + 1e-9)
    if K < 1:
        raise ParameterError(f"duration {duration:g} s is shorter than one control period "
                             f"at {rate:g} Hz")
    t = start + np.arange(K + 1) / rate
    ref = reference.at(t)
    ref_rows = ref.as_array()
    pose, _ = reference_arrays(ref)
    demand = robot.check_reference(reference.name, t, np.hypot(ref.vx, ref.vy),
                                   ref.omega)

    if q0 is None:
        q0 = np.zeros(veh.dim)
        q0[:3] = pose[0]
    q0 = as_batch(q0, veh.dim, "initial configuration q0")
    if q0.ndim != 1:
        raise ParameterError(f"the physics loop runs one robot: q0 must be ({veh.dim},), "
                             f"got shape {q0.shape}")
    tracker.check_initial(q0, pose[0])
    kinematic = (_kinematic_check(tracker, reference, robot, q0, start, duration, rate)
                 if check_demand else None)
    if alpha0 is not None:
        alpha0 = as_batch(alpha0, tracker.n_states, "alpha0").copy()
        if alpha0.ndim != 1:
            raise ParameterError(f"alpha0 must be ({tracker.n_states},), got shape "
                                 f"{alpha0.shape}")
    tracker.reset()

    data = mujoco.MjData(mj_model)
    robot.place(data, q0)
    mujoco.mj_step(mj_model, data, nstep=round(SETTLE_TIME * physics_rate))
    rng = np.random.default_rng(seed)

    tic = time.perf_counter()
    if alpha0 is None:
        def first(q):
            return tracker.initial_alpha_for(reference, q, start)
    else:
        def first(q):
            return alpha0
    rec = _loop(tracker, robot, mj_model, data, t, ref_rows, pose, n, M, D, sigma, rng,
                float(q0[2]), first, 1.0 / rate if midpoint else None)
    q = robot.configurations(rec["qpos"], float(q0[2]))
    achieved, slip, lateral = robot.motion(rec["qpos"], rec["qvel"])
    wall = time.perf_counter() - tic - rec["setup_time"]

    finite = np.all(np.isfinite(rec["qpos"]), axis=1) & np.all(np.isfinite(rec["qvel"]), axis=1)
    if not finite.all():
        bad = int(np.argmin(finite))
        raise NonFiniteError(f"the MuJoCo simulation blew up at t = {t[bad]:.4g} s")
    _check_domain(tracker, rec["measured"], pose, t, rec["force"], robot)
    pos_err, head_err = tracker.errors(q, pose)
    settings = {"model": robot.describe(), "physics_rate": physics_rate,
                "noise": sigma.tolist(), "measurement_delay": M / physics_rate,
                "control_delay": D / physics_rate, "friction_scale": float(friction),
                "seed": seed, "reference_demand": demand, "midpoint": bool(midpoint),
                "kinematic_demand": kinematic}
    return PhysicsResult(
        t=t, q=q, controls=robot.delivered(rec["ctrl"]), reference=ref, alpha=rec["alpha"],
        errors=TrackingErrors(pos_err, head_err), tracked=veh.tracked_pose(q),
        tracker=tracker, rate=rate, commanded=rec["commanded"], wall_time=wall,
        control_time=rec["control_time"],
        message=(f"MuJoCo ({path.name}) at {physics_rate:g} Hz, control at {rate:g} Hz"
                 + _settings_text(sigma, M / physics_rate, D / physics_rate, friction)),
        measured=rec["measured"], achieved=achieved, slip=slip, lateral_slip=lateral,
        saturated=robot.clamped(rec["ctrl"]) | robot.at_torque_limit(rec["force"]),
        slip_names=robot.slip_names, lateral_slip_names=robot.lateral_slip_names,
        physics=settings,
        predicted_transient=predicted_transient(tracker, tracker.errors(q0, pose[0])[0],
                                                float(np.hypot(ref.vx[0], ref.vy[0]))))


def _loop(tracker, robot, model, data, t, ref_rows, pose, n, M, D, sigma, rng, heading,
          first, hold):
    """Step from event to event; returns the recorded rows.

    ``first(q)`` gives the controller's initial angles from the first measurement; ``hold``
    is passed to :meth:`Tracker.step`.

    Per control step only the tracker and a few copies run in Python; configurations,
    velocities and slip are computed afterwards from the copied ``qpos`` / ``qvel``.
    """
    K = len(t) - 1
    dim, m = tracker.vehicle.dim, tracker.vehicle.n_controls
    control_at = np.arange(K + 1) * n
    measure_at = np.maximum(control_at - M, 0)  # before the start the robot stood still
    arrive_at = control_at + D
    end = int(control_at[-1])
    qpos, qvel = np.empty((K + 1, model.nq)), np.empty((K + 1, model.nv))
    force, ctrl = np.empty((K + 1, model.nu)), np.empty((K + 1, model.nu))
    measured, commanded = np.empty((K + 1, dim)), np.empty((K + 1, m))
    alpha = np.empty((K + 1, tracker.n_states))
    noisy = bool(np.any(sigma > 0))
    pending, commands = [], []
    mi = ci = ai = 0
    clock, spent, setup = time.perf_counter, 0.0, 0.0
    s = 0
    while True:
        while mi <= K and measure_at[mi] == s:
            q = robot.measure(data, heading)
            heading = q[2]
            if noisy:
                q = q + sigma * rng.standard_normal(dim)
            pending.append(q)
            mi += 1
        control = ci <= K and control_at[ci] == s
        if control:
            measured[ci] = pending[ci]
            if ci == 0:  # the controller's one-off start, not part of the loop's rate
                tic = clock()
                tracker.reset(first(measured[0]))
                setup = clock() - tic
            tic = clock()
            w = tracker.step(t[ci], measured[ci], ref_rows[ci], hold)
            spent += clock() - tic
            if not (math.isfinite(w[0]) and math.isfinite(w[1])):
                _check_domain(tracker, measured[:ci + 1], pose[:ci + 1], t, force[:ci], robot)
                raise NonFiniteError(f"the {tracker.name} tracker returned {w} at "
                                     f"t = {t[ci]:.4g} s")
            commands.append(robot.setpoints(w))
            commanded[ci], alpha[ci] = w, tracker.alpha
        while ai < len(commands) and arrive_at[ai] == s:
            data.ctrl[:] = commands[ai]
            ai += 1
        if control:
            qpos[ci], qvel[ci] = data.qpos, data.qvel
            force[ci], ctrl[ci] = data.actuator_force, data.ctrl
            ci += 1
        if s >= end:
            break
        step_to = int(control_at[ci])
        if mi <= K:
            step_to = min(step_to, int(measure_at[mi]))
        if ai <= K:
            step_to = min(step_to, int(arrive_at[ai]))
        mujoco.mj_step(model, data, nstep=step_to - s)
        s = step_to
    return {"qpos": qpos, "qvel": qvel, "force": force, "ctrl": ctrl, "measured": measured,
            "commanded": commanded, "alpha": alpha, "control_time": spent / (K + 1),
            "setup_time": setup}


def _kinematic_check(tracker, reference, robot, q0, start, duration, rate) -> dict:
    """The tracker's kinematic loop on the reference; raise if it outruns the actuators.

    Returns the peaks of :meth:`Robot.demand` after its transient (fractions of the limits).
    """
    name = reference.name
    alpha0 = tracker.initial_alpha_for(reference, q0, start)
    try:
        kin = simulate(tracker, reference, q0, duration, rate=min(rate, KINEMATIC_RATE),
                       t0=start, alpha0=alpha0, midpoint=True)
    except TransverseError as exc:
        raise ParameterError(f"reference {name!r} is out of the {tracker.name} tracker's reach "
                             f"even on its kinematic model ({exc}); the robot cannot follow "
                             f"it") from None
    metrics = kin.metrics()
    # the demand after the predicted transient, or over the second half of a run shorter
    # than it (nothing judged: still, what it asks for matters)
    settled = kin.t[0] + (metrics["transient_time"] if metrics["max_position_error"] is not
                          None else (kin.t[-1] - kin.t[0]) / 2)
    after = kin.t >= settled
    peaks = {k: float(np.max(v)) for k, v in robot.demand(kin.q[after],
                                                          kin.commanded[after]).items()}
    beyond = f"reference {name!r} is beyond what {robot.path.name} can do for the " \
             f"{tracker.name} tracker at precision {tracker.precision:g} m: on its kinematic " \
             f"model, after its transient (t >= {settled:.3g} s), "
    if max(peaks.values()) > DEMAND_MARGIN:
        raise ParameterError(f"{beyond}it asks for {robot.demand_text(peaks)}; a larger "
                             f"precision or a slower reference asks less")
    # not held and not converging: beyond DEMAND_MARGIN x its bound at the end, and no
    # closer than where the transient ended (a short run from afar is still converging)
    error = np.asarray(kin.errors.position).reshape(len(kin.t), -1).max(axis=1)[after]
    bound = np.asarray(tracker.bound(kin.t[after]), dtype=float)
    if (not metrics["holds"] and metrics["max_position_error"] is not None
            and error[-1] > DEMAND_MARGIN * bound[-1]
            and error[-1] >= error[0]):
        raise ParameterError(
            f"{beyond}within its limits its error reaches {metrics['max_position_error']:.3g} "
            f"m against its bound {metrics['max_bound_after_transient']:.3g} m, asking for "
            f"{robot.demand_text(peaks)}; a larger precision or a slower reference asks less")
    return peaks


def _check_domain(tracker, measured, pose, t, force, robot) -> None:
    """Raise DomainError if the tracker was handed a configuration outside its domain (a
    chart's; a global tracker has none).

    Checked once, after the run (or at a failure), on all measurements together: outside
    the chart the tracker's output means nothing, and the first such time is the failure.
    """
    inside = np.asarray(tracker.in_domain(measured, pose)).reshape(-1)
    if inside.all():
        return
    k = int(np.argmin(inside))
    saturated = float(np.mean(robot.at_torque_limit(force[:k]).any(axis=1))) if k else 0.0
    raise DomainError(f"at t = {t[k]:.4g} s the measured {tracker.vehicle.kind} left the "
                      f"{tracker.name} chart's domain (a heading error of pi/2 or more): the "
                      f"robot could not follow (motors at their torque limit {saturated:.0%} "
                      f"of the time before)")


def _whole(value: float, what: str) -> int:
    k = round(value)
    if k < 1 or abs(value - k) > 1e-9 * max(1.0, value):
        raise ParameterError(f"{what} must be a whole number of physics steps per control "
                             f"step, got {value:g}")
    return int(k)


def _steps(delay, physics_rate: float, name: str) -> int:
    try:
        d = float(delay)
    except (TypeError, ValueError):
        d = math.nan
    if not math.isfinite(d) or d < 0:
        raise ParameterError(f"{name} must be a non-negative number of seconds, got {delay!r}")
    k = round(d * physics_rate)
    if abs(d * physics_rate - k) > 1e-6:
        raise ParameterError(f"{name} = {d:g} s is not a whole number of physics steps of "
                             f"{1 / physics_rate:g} s")
    return int(k)


def _noise(veh, noise, heading_noise, steer_noise) -> np.ndarray:
    def sd(value, name):
        try:
            v = float(value)
        except (TypeError, ValueError):
            v = math.nan
        if not math.isfinite(v) or v < 0:
            raise ParameterError(f"{name} must be a non-negative standard deviation, "
                                 f"got {value!r}")
        return v

    p = sd(noise, "noise")
    h = p * HEADING_NOISE_PER_METRE if heading_noise is None else sd(heading_noise,
                                                                    "heading_noise")
    sigma = [p, p, h]
    if veh.dim > 3:
        sigma.append(sd(steer_noise, "steer_noise"))
    elif steer_noise:
        raise ParameterError("steer_noise applies to a car")
    return np.array(sigma)


def _settings_text(sigma, meas_delay, ctrl_delay, friction) -> str:
    parts = []
    if sigma[0] or sigma[2]:
        parts.append(f"noise {sigma[0]:g} m / {sigma[2]:g} rad")
    if meas_delay:
        parts.append(f"measurement delay {meas_delay * 1e3:g} ms")
    if ctrl_delay:
        parts.append(f"control delay {ctrl_delay * 1e3:g} ms")
    if friction != 1.0:
        parts.append(f"friction x{friction:g}")
    return "; " + ", ".join(parts) if parts else ""
