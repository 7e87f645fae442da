"""Nonlinear model-predictive tracking of the unicycle, built with CasADi.

The strongest classical peer of a transverse-function tracker: at every control step it
solves, over a horizon of N steps of dt seconds, the optimal-control problem

    min  sum_{k=0}^{N-1} [ w_u |u_k - u_r,k|^2 + w_du |u_k - u_{k-1}|^2 ]
       + sum_{k=1}^{N} c_k [ w_p |p_k - p_r,k|^2 + w_th (1 - cos(theta_k - theta_r,k)) ]
    s.t. x_{k+1} = RK4(x_k, u_k, dt),  x_0 = q,  |v_k| <= v_max,  |omega_k| <= omega_max,
         |C u_k| <= b,  |D (u_k - u_{k-1})| <= e dt_k,

with c_k = 1 and c_N = ``terminal`` (the terminal cost), u_{-1} the control applied at the
previous step (on a run's first step, the reference's feedforward), |C u| <= b the
vehicle's limits on the controls beyond the box (a differential drive's wheel-speed diamond
|v +- omega track / 2| <= max_wheel_speed), |D u'| <= e its acceleration limits (max_accel,
max_turn_accel, the wheels' max_wheel_accel) with dt_k = dt between the horizon's
intervals and the time since the previous step for u_0 (none on a run's first step), and
u_r = (a_r, omega_r)
the reference's forward speed and turn rate (the sideways part b_r of a reference that
slides is beyond the unicycle, as for every baseline); it applies u_0 until the next step
(receding horizon). The problem is posed by multiple shooting (the states at the nodes are
unknowns, tied by the RK4 steps as constraints), which keeps the NLP well-conditioned; it
is built once, with the initial state and the reference preview as parameters, and
warm-started from the previous solution shifted in time.

The preview of the reference over the horizon is what makes MPC MPC; it is the fair use of
it, and it is more information than the transverse trackers get (the reference at time t
only).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence

import casadi as ca
import numpy as np

from .._validate import as_batch, check_finite, positive
from ..errors import ParameterError, TransverseError
from ..references import Reference, body_twist
from ..vehicles import Vehicle
from .base import BaselineTracker

__all__ = ["MPCSolverError", "MPCTracker"]

#: the unknowns of one shooting interval: u_k = (v, omega), then x_{k+1} = (x, y, theta)
_BLOCK = 5
#: largest violation of the shooting constraints accepted in a solution (m or rad)
_FEASIBLE = 1e-7

# Solver settings, measured on the built-in references at N = 20 (see the report of the MPC
# baseline). The default, Ipopt on the exact Hessian, never failed there, saturated or not,
# at 1-2.5 ms a step. An SQP method on the Gauss-Newton Hessian (the cost is a sum of
# squares) with CasADi's active-set QP solver qrqp takes 4-5 times less on a reference the
# robot can follow, but where the bounds saturate or the residuals stay large (a reference
# faster than max_speed, or one that slides sideways) Gauss-Newton converges only linearly:
# it then runs out of iterations at up to 150 ms a step. Its dual tolerance is loose for the
# same reason. The exact Hessian with SQP needs convexifying and fails from cold starts.
_SOLVERS: dict[str, dict] = {
    "sqpmethod": {
        "qpsol": "qrqp",
        "qpsol_options": {"print_iter": False, "print_header": False, "print_info": False,
                          "error_on_fail": False},
        "max_iter": 100,
        "tol_pr": 1e-8,
        "tol_du": 1e-4,
        "print_header": False,
        "print_iteration": False,
        "print_status": False,
        "print_time": False,
    },
    "ipopt": {
        "ipopt.print_level": 0,
        "ipopt.sb": "yes",
        "ipopt.max_iter": 200,
        "ipopt.tol": 1e-8,
        "ipopt.warm_start_init_point": "yes",
        "ipopt.warm_start_bound_push": 1e-9,
        "ipopt.warm_start_bound_frac": 1e-9,
        "ipopt.warm_start_slack_bound_push": 1e-9,
        "ipopt.warm_start_slack_bound_frac": 1e-9,
        "ipopt.warm_start_mult_bound_push": 1e-9,
        "ipopt.mu_init": 1e-4,
        "print_time": False,
    },
}


class MPCSolverError(TransverseError):
    """The MPC's optimiser failed on the first step of a run, with no earlier plan to fall
    back on (see :class:`MPCTracker`)."""


class MPCTracker(BaselineTracker):
    """Nonlinear MPC for the unicycle: multiple shooting, RK4, hard input bounds.

    See the module docstring for the optimal-control problem. One problem per robot: it
    tracks one robot, and refuses a batch.

    Parameters
    ----------
    reference : Reference or str
        The reference to track, or a built-in reference's name; the MPC previews it over its
        horizon (times past the end of a finite reference are taken at its end). It must be
        the reference the run follows: :meth:`start` checks that their poses agree.
    vehicle, precision
        See :class:`~transverse.baselines.base.BaselineTracker`.
    horizon : int
        Number N of shooting intervals, >= 1.
    dt : float
        Their length, seconds: the horizon spans N dt (1 s by default). It need not equal
        the control period; the warm start shifts by the whole intervals elapsed.
    max_speed, max_turn_rate : float
        Hard bounds on |v| (m/s) and |omega| (rad/s), besides the vehicle's limits: the
        vehicle's ``max_speed`` and ``max_turn_rate`` bound them further, its wheel-speed
        and acceleration limits are constraints of the horizon problem too (see the module
        docstring), and the command applied is within all of them exactly.
    weights : (float, float, float, float)
        (w_p, w_th, w_u, w_du): position error (per m^2), heading error (per unit of
        1 - cos, i.e. about w_th / 2 per rad^2 near zero), control deviation from the
        reference's feedforward (v_r, omega_r), control change between steps. Each term is
        summed over the horizon's steps. Non-negative; w_p must be positive.
    terminal : float
        Factor c_N >= 1 on the state terms at the horizon's end.
    solver : {"ipopt", "sqpmethod"}
        The CasADi NLP solver: "ipopt" (interior point, the reliable one) or "sqpmethod"
        (SQP with qrqp QPs: 4-5 times faster on a reference the robot can follow, but it
        fails at steps where the bounds saturate or the reference cannot be followed).
    hessian : {"exact", "gauss-newton"}, optional
        The Hessian of the Lagrangian given to the solver: the exact one (the default for
        Ipopt) or the Gauss-Newton 2 J'J of the cost's residuals (positive semi-definite;
        the default for SQP, which converges badly on the exact one, regularised).
    solver_options : dict, optional
        Options merged over this module's defaults for that solver (CasADi's names,
        e.g. ``{"max_iter": 10}`` or ``{"ipopt.tol": 1e-6}``).

    Attributes
    ----------
    failures : int
        Steps of the current run at which the solver failed and the previous plan, shifted,
        was applied instead.
    solve_times : list of float
        Seconds spent in the solver at each step of the current run.
    iterations : list of int
        Solver iterations at each step of the current run.

    Raises
    ------
    ParameterError
        For a bad parameter, or a vehicle that is not a unicycle.
    MPCSolverError
        From a control step, if the solver fails on the first step of a run.

    Notes
    -----
    The controller's state is its warm start (the previous plan and its multipliers) and the
    previous control; it is kept in the object, not in ``alpha`` (``n_angles = 0``): a plan
    does not integrate as an angle does. :meth:`reset` and :meth:`start` clear it.

    The horizon problem is nonconvex and the solver local, and the local minima show. Beside
    a ``still`` reference, the plan u = 0 is a strict local minimum for every lateral offset
    below about 0.14 m (N = 20, dt = 0.05, default weights; 0.25 m at N = 10, 0.07 m at
    N = 40): there a manoeuvre does not pay off within one horizon, so the robot parks
    beside the reference for good (Brockett's obstruction, as a dead zone). From a larger
    offset it manoeuvres, and parks inside that zone. Started facing away from a circle
    with tight bounds, it may drive the circle in reverse (heading error pi), which the
    weak default heading weight makes a local minimum.
    """

    name = "mpc"
    citation = "nonlinear MPC (multiple shooting, RK4), e.g. Rawlings, Mayne & Diehl 2017"
    sampled_only = True

    def __init__(self, reference: Reference | str, vehicle: Vehicle | None = None,
                 precision: float = 0.2, *, horizon: int = 20, dt: float = 0.05,
                 max_speed: float = 2.0, max_turn_rate: float = 4.0,
                 weights: Sequence[float] = (10.0, 1.0, 0.1, 0.1), terminal: float = 10.0,
                 solver: str = "ipopt", hessian: str | None = None,
                 solver_options: Mapping | None = None) -> None:
        if isinstance(reference, str):
            reference = Reference.builtin(reference)
        if not isinstance(reference, Reference):
            raise ParameterError(f"reference must be a Reference or a built-in name, "
                                 f"got {reference!r}")
        self.reference = reference
        if isinstance(horizon, bool) or not isinstance(horizon, int | np.integer) \
                or horizon < 1:
            raise ParameterError(f"horizon must be an integer >= 1, got {horizon!r}")
        self.horizon = int(horizon)
        self.dt = positive(dt, "dt")
        self.weights = _weights(weights)
        self.terminal = positive(terminal, "terminal")
        if self.terminal < 1.0:
            raise ParameterError(f"terminal must be >= 1, got {terminal!r}")
        if solver not in _SOLVERS:
            raise ParameterError(f"unknown solver {solver!r}; solvers are "
                                 f"{', '.join(_SOLVERS)}")
        self.solver = solver
        if hessian is None:
            hessian = "gauss-newton" if solver == "sqpmethod" else "exact"
        if hessian not in ("gauss-newton", "exact"):
            raise ParameterError(f"hessian must be 'gauss-newton' or 'exact', got {hessian!r}")
        self.hessian = hessian
        self.solver_options = {**_SOLVERS[solver], **dict(solver_options or {})}
        speed, turn = positive(max_speed, "max_speed"), positive(max_turn_rate, "max_turn_rate")
        self._plan = None  # reset() may run before the NLP exists
        super().__init__(vehicle, precision)
        limits = self.vehicle.limits
        self.bounds = {"v": min(speed, limits.max_speed or math.inf),
                       "omega": min(turn, limits.max_turn_rate or math.inf)}
        names = self.vehicle.control_names
        C, b = limits.control_rows(names)
        boxed = np.count_nonzero(C, axis=1) == 1  # the box is the bounds above
        self._rows, self._rhs = C[~boxed], b[~boxed]  # the diamond of the wheels, if any
        self._rate_rows, self._rate_rhs = limits.rate_rows(names)
        self.gains = {"horizon": self.horizon, "dt": self.dt,
                      **dict(zip(("w_position", "w_heading", "w_controls", "w_rate"),
                                 self.weights, strict=True)),
                      "terminal": self.terminal, "max_speed": self.bounds["v"],
                      "max_turn_rate": self.bounds["omega"], "solver": self._solver_text()}
        self._build()

    # --- the NLP, built once --------------------------------------------------------------
    def _build(self) -> None:
        N, h = self.horizon, self.dt
        w_p, w_th, w_u, w_du = self.weights
        x = ca.SX.sym("x", 3)
        u = ca.SX.sym("u", 2)

        def f(s, c):
            return ca.vertcat(c[0] * ca.cos(s[2]), c[0] * ca.sin(s[2]), c[1])

        k1 = f(x, u)
        k2 = f(x + h / 2 * k1, u)
        k3 = f(x + h / 2 * k2, u)
        k4 = f(x + h * k3, u)
        rk4 = ca.Function("rk4", [x, u], [x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)])

        w = ca.SX.sym("w", _BLOCK * N)
        q0 = ca.SX.sym("q0", 3)
        pose = ca.SX.sym("pose", 3, N)  # reference at nodes 1..N
        u_ref = ca.SX.sym("u_ref", 2, N)
        u_prev = ca.SX.sym("u_prev", 2)
        blocks = ca.reshape(w, _BLOCK, N)
        U, X = blocks[:2, :], blocks[2:, :]
        C, D = ca.DM(self._rows), ca.DM(self._rate_rows)
        # The cost as a sum of squares r'r, which gives the Gauss-Newton Hessian 2 J'J:
        # 1 - cos(e) = |(cos th - cos th_r, sin th - sin th_r)|^2 / 2 exactly.
        residuals, gaps = [], []
        state, last = q0, u_prev
        for k in range(N):
            uk, xk = U[:, k], X[:, k]
            # Per interval, one block of constraints: the shooting gap (= 0), the limits'
            # rows on u_k and on its change (two-sided bounds, set per call in _g_bounds);
            # in blocks, the multipliers of a warm start shift with the plan.
            gaps.append(ca.vertcat(xk - rk4(state, uk), ca.mtimes(C, uk),
                                   ca.mtimes(D, uk - last)))
            c = self.terminal if k == N - 1 else 1.0
            th, th_r = xk[2], pose[2, k]
            residuals += [math.sqrt(c * w_p) * (xk[:2] - pose[:2, k]),
                          math.sqrt(c * w_th / 2) * ca.vertcat(ca.cos(th) - ca.cos(th_r),
                                                               ca.sin(th) - ca.sin(th_r)),
                          math.sqrt(w_u) * (uk - u_ref[:, k]),
                          math.sqrt(w_du) * (uk - last)]
            state, last = xk, uk
        r = ca.vertcat(*residuals)
        g = ca.vertcat(*gaps)
        p = ca.vertcat(q0, ca.vec(pose), ca.vec(u_ref), u_prev)
        nlp = {"x": w, "p": p, "f": ca.sumsqr(r), "g": g}
        options = dict(self.solver_options)
        if self.hessian == "exact" and self.solver == "sqpmethod":
            # the exact Hessian is indefinite away from the reference; a QP needs it convex
            options.setdefault("convexify_strategy", "regularize")
        if self.hessian == "gauss-newton":
            lam_f, lam_g = ca.SX.sym("lam_f"), ca.SX.sym("lam_g", g.numel())
            jac = ca.jacobian(r, w)
            hess = 2 * lam_f * ca.mtimes(jac.T, jac)
            if self.solver == "ipopt":  # it takes the upper triangle only
                hess = ca.triu(hess)
            options["hess_lag"] = ca.Function(
                "gauss_newton", [w, p, lam_f, lam_g], [hess],
                ["x", "p", "lam_f", "lam_g"], ["hess_gamma_x_x"])
        self._nlp = ca.nlpsol("mpc", self.solver, nlp, options)
        bound = np.array([self.bounds["v"], self.bounds["omega"], np.inf, np.inf, np.inf])
        self._ubx = np.tile(bound, N)
        self._lbx = -self._ubx
        self._g_block = 3 + len(self._rhs) + len(self._rate_rhs)

    def _g_bounds(self, elapsed: float | None) -> tuple[np.ndarray, np.ndarray]:
        """(lbg, ubg): the gaps zero, |C u_k| <= b, |D (u_k - u_{k-1})| <= e dt_k with dt_k
        the time since the previous command for k = 0 (unbounded on a run's first step)."""
        rate = np.tile(self._rate_rhs * self.dt, (self.horizon, 1))
        rate[0] = np.inf if elapsed is None else self._rate_rhs * elapsed
        ub = np.hstack([np.zeros((self.horizon, 3)),
                        np.tile(self._rhs, (self.horizon, 1)), rate])
        lb = -ub
        return lb.ravel(), ub.ravel()

    # --- the controller's state -----------------------------------------------------------
    def reset(self, alpha=None) -> None:
        super().reset(alpha)
        self._forget()

    def _forget(self) -> None:
        self._plan = None  # (t, w, lam_x, lam_g) of the last solved step
        self._u_last = None
        self._t_last = None  # time of the last command (None: a run's first step)
        self.failures = 0
        self.solve_times: list[float] = []
        self.iterations: list[int] = []

    def start(self, t, q, ref_pose) -> None:
        """Begin a run: check that it is one robot on this tracker's reference; forget the
        previous run's plan."""
        _one_robot(q)
        own = self.reference.at(self._preview_times(float(t), 0)[0]).pose
        given = np.asarray(ref_pose, dtype=float).reshape(-1, 3)[0]
        gap = np.abs(own - given)
        gap[2] = abs((gap[2] + np.pi) % (2 * np.pi) - np.pi)
        if np.max(gap) > 1e-6 * max(1.0, float(np.max(np.abs(given)))):
            raise ParameterError(
                f"the run's reference is at {given.round(6).tolist()} at t = {float(t):g} but "
                f"this MPC was built to preview {self.reference.name!r}, at "
                f"{own.round(6).tolist()}; build the MPC with the run's reference")
        self._forget()

    # --- one control step -----------------------------------------------------------------
    def evaluate(self, t, q, alpha, pose, twist):
        # pose and twist are the reference at t only; the MPC uses its own preview instead.
        if np.ndim(t) != 0:
            raise ParameterError("the MPC tracker computes one control step at a time; "
                                 "give a scalar time t")
        t = float(t)
        q = np.asarray(q, dtype=float)
        x0 = _one_robot(q)
        times = self._preview_times(t, self.horizon)
        ref = self.reference.at(times)
        twist_r = body_twist(ref.pose, ref.velocity)
        u_ref = twist_r[:, (0, 2)]  # (a_r, omega_r): the forward part, as for every baseline
        if self._u_last is None:
            self._u_last = self._within(u_ref[0])
        elapsed = None if self._t_last is None else t - self._t_last
        p = np.concatenate([x0, ref.pose[1:].ravel(), u_ref[:-1].ravel(), self._u_last])
        guess = self._guess(t, x0, u_ref)
        lbg, ubg = self._g_bounds(elapsed)
        args = {"p": p, "lbx": self._lbx, "ubx": self._ubx, "lbg": lbg, "ubg": ubg,
                "x0": guess[0]}
        if guess[1] is not None:
            args["lam_x0"], args["lam_g0"] = guess[1], guess[2]
        tic = time.perf_counter()
        sol = self._nlp(**args)
        self.solve_times.append(time.perf_counter() - tic)
        stats = self._nlp.stats()
        self.iterations.append(int(stats.get("iter_count", -1)))
        w = np.asarray(sol["x"], dtype=float).ravel()
        if self._converged(stats, sol, w):
            self._plan = (t, w, np.asarray(sol["lam_x"]).ravel(),
                          np.asarray(sol["lam_g"]).ravel())
            u = w[:2]
        elif self._plan is not None:
            # The shifted previous plan is feasible for the bounds and was optimal one step
            # ago: a better fallback than an unconverged iterate, which may be anywhere.
            self.failures += 1
            u = guess[0][:2]
            self._plan = (t, guess[0], guess[1], guess[2])
        else:
            raise MPCSolverError(
                f"the MPC's {self.solver} failed on the first step (t = {t:g}, q = "
                f"{x0.round(4).tolist()}): {stats.get('return_status', 'unknown status')}; "
                f"try another solver, more iterations or a longer horizon")
        # the solver meets the constraints to its tolerance, the command meets them exactly
        u = self._within(u, elapsed)
        self._u_last, self._t_last = u, t
        return u.reshape(*q.shape[:-1], 2), np.zeros((*q.shape[:-1], 0))

    def _converged(self, stats, sol, w) -> bool:
        if not np.isfinite(w).all():
            return False
        if stats["success"]:
            return True
        # SQP stops so when its QP step vanishes: with a positive definite (Gauss-Newton)
        # Hessian that is a KKT point, e.g. a stationary plan u = 0 of a symmetric problem;
        # it is a solution if it meets the dynamics.
        return (stats.get("return_status") == "Search_Direction_Becomes_Too_Small"
                and self.hessian == "gauss-newton"
                and float(np.max(np.abs(np.asarray(sol["g"])))) < _FEASIBLE)

    def _preview_times(self, t: float, n: int) -> np.ndarray:
        times = t + self.dt * np.arange(n + 1)
        if self.reference.t_end is not None:
            times = np.minimum(times, self.reference.t_end)
        return times

    def _clip(self, u) -> np.ndarray:
        bv, bw = self.bounds["v"], self.bounds["omega"]
        return np.array([min(max(u[0], -bv), bv), min(max(u[1], -bw), bw)])

    def _within(self, u, elapsed: float | None = None) -> np.ndarray:
        """u moved exactly into the constraints: clipped to the box, shrunk along itself
        into |C u| <= b, then, after ``elapsed`` seconds, moved from the previous command
        towards it only as far as |D (u - u_last)| <= e elapsed allows. Both polytopes are
        convex and hold 0 and the previous command, so the last step keeps the first."""
        u = self._clip(u)
        if len(self._rhs):
            load = np.max(np.abs(self._rows @ u) / self._rhs)
            if load > 1:
                u = u / load
        if elapsed is not None and len(self._rate_rhs):
            change = u - self._u_last
            load = np.max(np.abs(self._rate_rows @ change) / (self._rate_rhs * elapsed))
            if load > 1:
                u = self._u_last + change / load
        return u

    def _guess(self, t, x0, u_ref):
        """Initial point for the solver: the previous plan shifted by the whole intervals
        elapsed since it, its tail held; on a first step, the feedforward rolled out."""
        N = self.horizon
        if self._plan is None:
            u = np.clip(u_ref[:-1], -self._ubx[:2], self._ubx[:2])
            return _rollout(x0, u, self.dt), None, None
        t_plan, w, lam_x, lam_g = self._plan
        shift = min(N, max(0, round((t - t_plan) / self.dt)))
        w = _shift(w.reshape(N, _BLOCK), shift)
        # The plan's states were for the state predicted, not the one measured: roll its
        # controls out from the measured state so that the guess meets the dynamics.
        w = _rollout(x0, w[:, :2], self.dt)
        lam_x = _shift(lam_x.reshape(N, _BLOCK), shift).ravel()
        lam_g = _shift(lam_g.reshape(N, self._g_block), shift).ravel()
        return w, lam_x, lam_g

    # --- reporting ------------------------------------------------------------------------
    def _constraints_text(self) -> list[str]:
        """The vehicle's limits beyond the box, as the horizon problem states them."""
        lim = self.vehicle.limits
        out = []
        if len(self._rhs):
            out.append(f"|v +- omega {lim.wheel_track / 2:g}| <= {lim.max_wheel_speed:g} m/s")
        for name, what in (("max_accel", "|v'|"), ("max_turn_accel", "|omega'|")):
            if getattr(lim, name) is not None:
                out.append(f"{what} <= {getattr(lim, name):g}")
        if lim.max_wheel_accel is not None:
            out.append(f"|v' +- omega' {lim.wheel_track / 2:g}| <= {lim.max_wheel_accel:g} "
                       f"m/s^2")
        return out

    def _solver_text(self) -> str:
        name = self.solver
        if name == "sqpmethod":
            name += f"/{self.solver_options.get('qpsol', 'qpoases')}"
        return f"{name}, {self.hessian} Hessian"

    def describe(self) -> dict:
        """Horizon, step, weights, bounds and solver, as recorded in ``metrics.json``."""
        return {"controller": self.name, "law": self.citation, "horizon": self.horizon,
                "dt": self.dt,
                "weights": dict(zip(("position", "heading", "controls", "control_rate"),
                                    self.weights, strict=True)),
                "terminal": self.terminal,
                "bounds": {"v": self.bounds["v"], "omega": self.bounds["omega"]},
                "constraints": self._constraints_text(),
                "solver": self._solver_text(),
                "failures": self.failures}


def _weights(weights) -> tuple[float, float, float, float]:
    try:
        values = tuple(float(v) for v in weights)
    except (TypeError, ValueError):
        raise ParameterError(f"weights must be 4 numbers (position, heading, controls, "
                             f"control rate), got {weights!r}") from None
    if len(values) != 4:
        raise ParameterError(f"weights must be 4 numbers (position, heading, controls, "
                             f"control rate), got {len(values)}")
    check_finite(np.array(values), "weights")
    if min(values) < 0 or values[0] <= 0:
        raise ParameterError(f"weights must be >= 0 with a positive position weight, "
                             f"got {values}")
    return values


def _one_robot(q) -> np.ndarray:
    """The single configuration in q, (3,); ParameterError for a batch."""
    q = as_batch(q, 3, "configuration q")
    flat = q.reshape(-1, 3)
    if len(flat) != 1:
        raise ParameterError(f"the MPC tracker controls one robot, got a batch of "
                             f"{len(flat)} (q of shape {q.shape}): an MPC solves one "
                             f"optimisation problem per robot; build one tracker per robot")
    return flat[0]


def _shift(a: np.ndarray, shift: int) -> np.ndarray:
    """Rows of a moved up by ``shift``, the last row repeated into the tail."""
    if shift == 0:
        return a.copy()
    return np.concatenate([a[shift:], np.repeat(a[-1:], shift, axis=0)])


def _rollout(x0: np.ndarray, u: np.ndarray, h: float) -> np.ndarray:
    """The decision vector [u_0, x_1, u_1, x_2, ...] of controls u (N, 2) applied from x0,
    by the same RK4 step as the NLP's."""
    out = np.empty((len(u), _BLOCK))
    x, y, th = x0
    for k, (v, om) in enumerate(u):
        # RK4 on the unicycle: th advances linearly, so its stages are explicit
        t1, t2, t4 = th, th + h / 2 * om, th + h * om
        c = (math.cos(t1) + 4 * math.cos(t2) + math.cos(t4)) / 6
        s = (math.sin(t1) + 4 * math.sin(t2) + math.sin(t4)) / 6
        x, y, th = x + h * v * c, y + h * v * s, t4
        out[k] = (v, om, x, y, th)
    return out.ravel()
