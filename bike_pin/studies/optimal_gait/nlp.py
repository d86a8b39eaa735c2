"""The NLP: the transcribed optimal-gait problem, solved by IPOPT with exact derivatives.

Maximize ``V(T)`` (the forward speed at the end node) minus a small torque regularization,
subject to the collocation equations and the holonomic constraints at every collocation point
(:mod:`~bike_pin.studies.optimal_gait.transcription`), the state and torque bounds of
:class:`~bike_pin.studies.optimal_gait.settings.OptimizeSettings` and the end-speed bound
``V(T) >= end_speed_factor * v_c`` (io-phi-rho's critical speed,
:func:`bike_pin.analysis.io_phi_rho_critical_speed`) and, with a friction coefficient, the friction
path constraints at the start, every collocation point and points between them (:func:`friction_constraints`).  The
dynamics are the model's, with its resistance.  IPOPT uses the exact Hessian of the
Lagrangian: CasADi differentiates the expression graphs of the dynamics.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ...analysis import io_phi_rho_critical_speed
from ...model import BicycleModel
from ...util import signals
from .proof import handover_contact_function
from .settings import EVERY_RANGE, OptimizeError, OptimizeSettings
from .transcription import (
    DEGREE,
    Trajectory,
    casadi_module,
    contact_point_function,
    dynamics_functions,
    forward_speed_row,
    friction_fractions,
    lagrange_basis,
    point_functions,
    radau_coefficients,
    state_indices,
)

#: Scales of the torque regularization [N m]: the objective carries
#: ``TORQUE_WEIGHT * int (tau_d/s_d)^2 + (tau_r/s_r)^2 dt`` [m/s], which keeps
#: the unlimited problem bounded and costs below 1e-3 m/s of speed.  A numerical scale of the
#: objective, not a limit (the limits are the settings').
TORQUE_SCALE = (50.0, 150.0)
TORQUE_WEIGHT = 2e-5
#: IPOPT options of a solve warm-started from a coarse optimum (:attr:`OptimizeSettings.coarse_nodes`).
#: The default start, barrier parameter 0.1 and the adaptive update, throws such a start away: on the
#: docs' friction case (12 s, 300 intervals, mu = 0.8) the resampled 75-interval optimum, V(T) = 4.61 m/s,
#: fell to the least end speed, 0.70 m/s, in 8 iterations, and the solve crept back up (2.95 m/s after
#: 190).  Started at 1e-5 and decreased monotonically (Fiacco-McCormick), the barrier keeps it: the
#: violation is 3.6e-3 after 10 iterations at 4.46 m/s, and V(T) passes 5 m/s after about 100.
WARM_START_OPTIONS = {"ipopt.mu_strategy": "monotone", "ipopt.mu_init": 1e-5}


@dataclass
class SolverStats:
    """IPOPT's outcome: return status, success, iterations, wall time [s], objective, largest violation."""

    status: str
    success: bool
    iterations: int
    wall_s: float
    objective: float
    max_violation: float


class _Progress:
    """IPOPT iteration callback: one line per block of ``every`` iterations."""

    def __init__(self, ca, nx, ng, lbg, ubg, every, emit):
        self.ca, self.every, self.emit = ca, every, emit
        self.lbg, self.ubg = lbg, ubg
        self.iter = 0
        self.t0 = time.perf_counter()
        outer = self

        class Cb(ca.Callback):
            def __init__(self):
                ca.Callback.__init__(self)
                self.construct("opt_progress", {})

            def get_n_in(self):
                return ca.nlpsol_n_out()

            def get_n_out(self):
                return 1

            def get_name_in(self, i):
                return ca.nlpsol_out(i)

            def get_name_out(self, i):
                return "ret"

            def get_sparsity_in(self, i):
                n = ca.nlpsol_out(i)
                if n == "f":
                    return ca.Sparsity.scalar()
                if n in ("x", "lam_x"):
                    return ca.Sparsity.dense(nx)
                if n in ("g", "lam_g"):
                    return ca.Sparsity.dense(ng)
                return ca.Sparsity(0, 0)

            def eval(self, arg):
                outer.iter += 1
                if outer.iter % outer.every == 0:
                    g = np.asarray(arg[ca.nlpsol_out().index("g")]).ravel()
                    viol = float(np.max(np.maximum(np.maximum(outer.lbg - g, g - outer.ubg), 0.0))) if g.size else 0.0
                    outer.emit(outer.iter, float(arg[ca.nlpsol_out().index("f")]), viol,
                               time.perf_counter() - outer.t0)
                return [0]

        self.callback = Cb()


def check_every(every) -> int:
    """``every`` (IPOPT iterations per progress line) checked against :data:`EVERY_RANGE`.

    Raises
    ------
    OptimizeError
        Not an integer in the range.
    """
    if isinstance(every, bool) or not (isinstance(every, (int, np.integer)) and EVERY_RANGE.contains(every)):
        raise OptimizeError(f"every must be an integer {EVERY_RANGE.text()}, got {every!r}")
    return int(every)


def end_speed_min(model: BicycleModel, settings: OptimizeSettings) -> float:
    """The least speed at T [m/s]: ``end_speed_factor`` times io-phi-rho's critical speed.

    Raises
    ------
    OptimizeError
        io-phi-rho has no critical speed for this model (:func:`bike_pin.analysis.io_phi_rho_critical_speed`).
    """
    vc = io_phi_rho_critical_speed(model)
    if vc is None:
        raise OptimizeError(f"io-phi-rho has no critical speed on the grid for params {model.params.name!r}")
    return settings.end_speed_factor * float(vc)


def friction_constraints(model: BicycleModel, settings: OptimizeSettings, functions, y0, Ycol, U,
                         compile: bool = True):
    """The friction path constraints at the start, at every friction point and at T: ``(g, lower bounds)``.

    The friction points of each interval are at the fractions of
    :func:`~bike_pin.studies.optimal_gait.transcription.friction_fractions`: its
    Radau collocation points and, with :attr:`OptimizeSettings.friction_points` = m, m more evenly
    inside each gap between consecutive points of (0, tau_1, tau_2, tau_3), where the state is the
    interval's collocation polynomial (the Lagrange basis over its start and Radau points, as
    :meth:`~bike_pin.studies.optimal_gait.transcription.Trajectory.y`) and the torque is linear
    between the nodes (:meth:`~bike_pin.studies.optimal_gait.transcription.Trajectory.u`).  And at T
    once more with the torque of io-phi-rho, which takes over there
    (:func:`~bike_pin.studies.optimal_gait.proof.handover_contact_function`).  The constraints'
    columns are in time order: the start, then interval by interval (:func:`friction_times`), then the
    handover.

    With ``W`` the weight, ``n = N / W`` and ``t = |tangential| / W`` per wheel (rear, front), from
    the exact contact forces (:func:`~bike_pin.studies.optimal_gait.transcription.contact_point_function`):
    ``n >= min_normal_force / W`` (no lift-off) and ``(mu' n)^2 - t^2 >= 0`` with
    ``mu' = friction_headroom * friction``; together they are ``|tangential| <= mu' N`` with ``N > 0``,
    smooth everywhere (the norm's square, no square root at zero tangential force).
    """
    ca = casadi_module()
    W = model.params.total_mass * model.params.gravity
    mu = settings.friction_headroom * settings.friction
    cp = contact_point_function(model, functions, compile=compile)
    d = DEGREE
    N = U.shape[1] - 1
    tau_c, _ = radau_coefficients(d)
    ends = Ycol[:, d - 1::d]
    starts = ca.horzcat(y0, ends[:, :N - 1])
    basis = [starts] + [Ycol[:, j::d] for j in range(d)]
    Ys, Us = [], []
    for s in friction_fractions(settings.friction_points):
        hit = np.flatnonzero(np.abs(tau_c[1:] - s) < 1e-14)
        if hit.size:  # a collocation point: its own state
            Ys.append(basis[1 + hit[0]])
        else:
            L = lagrange_basis(tau_c, s)
            Ys.append(sum(float(L[j]) * basis[j] for j in range(d + 1)))
        Us.append((1.0 - s) * U[:, :N] + s * U[:, 1:])
    M = len(Ys)
    ny, nt = Ycol.shape[0], U.shape[0]
    # stacked per interval and reshaped column-major: column k * M + m is interval k's point m
    Yf = ca.reshape(ca.vertcat(*Ys), ny, N * M)
    Uf = ca.reshape(ca.vertcat(*Us), nt, N * M)
    Yc = ca.horzcat(y0, Yf)
    Uc = ca.horzcat(U[:, 0], Uf)
    # and the end state under the torque of the law that takes over at T (the handover's jump)
    c = ca.horzcat(cp.map(Yc.shape[1])(Yc, Uc), handover_contact_function(model, settings, functions)(Ycol[:, -1]))
    c = c / W
    n = c[0:2, :]
    t2 = c[2:4, :] ** 2 + c[4:6, :] ** 2
    g = ca.vertcat(ca.vec(n), ca.vec(mu ** 2 * n ** 2 - t2))
    m = Yc.shape[1] + 1
    lb = np.concatenate([np.full(2 * m, settings.min_normal_force / W), np.zeros(2 * m)])
    return g, lb


def friction_times(settings: OptimizeSettings) -> np.ndarray:
    """Times [s] of the friction constraints' columns: 0, then every friction point of every interval, then T.

    The last column is T again, with the handover's torque (:func:`friction_constraints`).
    """
    h = settings.duration / settings.nodes
    s = friction_fractions(settings.friction_points)
    inner = ((np.arange(settings.nodes)[:, None] + s[None, :]) * h).ravel()
    return np.concatenate([[0.0], inner, [settings.duration]])


def run_ipopt(ca, name: str, x, J, g, x0, xbounds, gbounds, settings, *, options: dict | None = None,
              progress=None, every=None) -> tuple[np.ndarray, SolverStats]:
    """Solve ``min J(x)`` s.t. ``lbg <= g(x) <= ubg``, ``lbx <= x <= ubx`` with IPOPT from ``x0``.

    The one IPOPT call of the optimal and the periodic gait: the house defaults (``settings.max_iter``,
    ``settings.tol``, adaptive barrier, gradient-based scaling, silent), ``options`` (CasADi ``nlpsol``
    options, e.g. :data:`WARM_START_OPTIONS`) over them, an optional ``progress`` callback every
    ``every`` iterations. Returns the primal solution and its :class:`SolverStats` (the largest bound or
    constraint violation measured on the solution itself).
    """
    (lbx, ubx), (lbg, ubg) = xbounds, gbounds
    opts = {"ipopt.max_iter": int(settings.max_iter), "ipopt.tol": settings.tol, "ipopt.print_level": 0,
            "print_time": False, "ipopt.sb": "yes", "ipopt.mu_strategy": "adaptive",
            "ipopt.nlp_scaling_method": "gradient-based"}
    opts.update(options or {})
    cb = None
    if progress is not None:
        cb = _Progress(ca, x.shape[0], g.shape[0], lbg, ubg, every, progress)
        opts["iteration_callback"] = cb.callback
    solver = ca.nlpsol(name, "ipopt", {"x": x, "f": J, "g": g}, opts)
    mark = len(signals.RECEIVED)
    wall0 = time.perf_counter()
    sol = solver(x0=x0, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
    wall = time.perf_counter() - wall0
    # Ctrl-C or kill during the solve: raised in the progress callback, CasADi caught it and returned
    # (NonIpopt_Exception_Thrown); the command stops as on any other interrupt
    signals.raise_if_interrupted(mark)
    st = solver.stats()
    xs = np.asarray(sol["x"]).ravel()
    gs = np.asarray(sol["g"]).ravel()
    viol = float(max(np.max(np.maximum(np.maximum(lbg - gs, gs - ubg), 0.0)),
                     np.max(np.maximum(np.maximum(lbx - xs, xs - ubx), 0.0))))
    stats = SolverStats(status=str(st.get("return_status", "")), success=bool(st.get("success", False)),
                        iterations=int(st.get("iter_count", -1)), wall_s=wall,
                        objective=float(sol["f"]), max_violation=viol)
    return xs, stats


def solve_ocp(model: BicycleModel, settings: OptimizeSettings, warm: Trajectory, functions=None,
              v_min: float | None = None, progress=None, every: int = 10, compile: bool = True,
              ipopt_options: dict | None = None):
    """Transcribe and solve the optimal-gait problem (module docstring).

    Parameters
    ----------
    model : BicycleModel
    settings : OptimizeSettings
    warm : Trajectory
        Warm start (and its ``y0`` is the fixed initial state); must have
        ``settings.nodes`` intervals.
    functions : object, optional
        CasADi Functions ``rhs``, ``drhs``, ``holonomic`` (default :func:`dynamics_functions`).
    v_min : float, optional
        Least end speed [m/s] (default :func:`end_speed_min`).
    progress : callable ``(iteration, objective, max_violation, wall_s)``, optional
        Called every ``every`` IPOPT iterations (:data:`EVERY_RANGE`).
    compile : bool
        Compile the per-point functions to C (:func:`point_functions`).
    ipopt_options : dict, optional
        CasADi ``nlpsol`` options over the defaults (e.g. :data:`WARM_START_OPTIONS`).

    Returns
    -------
    (Trajectory, SolverStats)
    """
    ca = casadi_module()
    if progress is not None:
        every = check_every(every)
    fns = dynamics_functions(model) if functions is None else functions
    N, d = settings.nodes, DEGREE
    if warm.N != N:
        raise OptimizeError(f"warm start has {warm.N} intervals, settings ask for {N}")
    nq, ns, nt = model.nq, model.n_speeds, model.n_tau
    ny = nq + ns
    dep, ind, diff = state_indices(model)
    T = settings.duration
    h = T / N
    tau_c, C = radau_coefficients(d)
    if v_min is None:
        v_min = end_speed_min(model, settings)

    Ycol = ca.MX.sym("Y", ny, N * d)
    U = ca.MX.sym("U", nt, N + 1)
    y0 = ca.DM(warm.y0)
    ends = Ycol[:, d - 1::d]
    starts = ca.horzcat(y0, ends[:, :N - 1])
    # torques at the collocation points: linear between the nodes
    P = np.zeros((N + 1, N * d))
    for k in range(N):
        for r in range(d):
            P[k, k * d + r] = 1.0 - tau_c[r + 1]
            P[k + 1, k * d + r] = tau_c[r + 1]
    Ucol = ca.mtimes(U, ca.sparsify(ca.DM(P)))
    fp, hp = point_functions(model, fns, compile=compile)
    f_all = fp.map(N * d)(Ycol, Ucol)
    g_col = []
    for r in range(1, d + 1):
        lhs = C[0, r] * starts
        for j in range(1, d + 1):
            lhs = lhs + C[j, r] * Ycol[:, j - 1::d]
        res_r = lhs - h * f_all[:, r - 1::d]
        g_col.append(res_r[diff, :])
    r_hol = hp.map(N * d)(Ycol)
    g = ca.vertcat(ca.vec(ca.vertcat(*g_col)), ca.vec(r_hol))
    ng_eq = g.shape[0]
    lbg = [np.zeros(ng_eq)]
    ubg = [np.zeros(ng_eq)]
    # end state: the forward speed V(T) (the model's definition, linear in v) above v_min
    yT = Ycol[:, -1]
    V_T = ca.mtimes(ca.sparsify(ca.DM(forward_speed_row(model))).T, yT[nq:])
    g = ca.vertcat(g, V_T)
    lbg.append([v_min])
    ubg.append([np.inf])
    if settings.friction is not None:
        g_c, lb_c = friction_constraints(model, settings, fns, y0, Ycol, U, compile)
        g = ca.vertcat(g, g_c)
        lbg.append(lb_c)
        ubg.append(np.full(lb_c.size, np.inf))
    lbg, ubg = np.concatenate(lbg), np.concatenate(ubg)

    # objective: -V(T) plus the small torque regularization (trapezoid over the nodes)
    sc = np.array(TORQUE_SCALE)
    w = np.full(N + 1, h)
    w[0] = w[-1] = h / 2
    Us = U / ca.DM(sc)
    reg = TORQUE_WEIGHT * ca.sum2(ca.sum1(Us ** 2) * ca.DM(w).T)
    J = -V_T + reg

    x = ca.vertcat(ca.vec(Ycol), ca.vec(U))
    lbY = np.full((ny, N * d), -np.inf)
    ubY = np.full((ny, N * d), np.inf)
    for name, bound in (("phi_r", settings.max_roll), ("delta", settings.max_steer), ("rho", settings.max_lean)):
        lbY[model.idx[name]], ubY[model.idx[name]] = -bound, bound
    for name, bound in (("delta", settings.max_steer_rate), ("rho", settings.max_lean_rate)):
        lbY[nq + model.v_names.index(name)], ubY[nq + model.v_names.index(name)] = -bound, bound
    for name, bound in (("delta", settings.end_steer), ("phi_r", settings.end_roll), ("rho", settings.end_lean)):
        i = model.idx[name]
        lbY[i, -1], ubY[i, -1] = max(lbY[i, -1], -bound), min(ubY[i, -1], bound)
    for name, bound in (("phi_r", settings.end_roll_rate), ("rho", settings.end_lean_rate),
                        ("delta", settings.end_steer_rate)):
        i = nq + model.v_names.index(name)
        lbY[i, -1], ubY[i, -1] = max(lbY[i, -1], -bound), min(ubY[i, -1], bound)
    lim = settings.torque_limits * settings.headroom
    lbU = np.tile(-lim[:, None], (1, N + 1))
    ubU = np.tile(lim[:, None], (1, N + 1))
    lbx = np.concatenate([lbY.ravel(order="F"), lbU.ravel(order="F")])
    ubx = np.concatenate([ubY.ravel(order="F"), ubU.ravel(order="F")])
    x0 = np.concatenate([warm.Y.T.ravel(order="F"), np.clip(warm.U, -lim, lim).T.ravel(order="F")])
    x0 = np.clip(x0, lbx, ubx)

    xs, stats = run_ipopt(ca, "optimal_gait", x, J, g, x0, (lbx, ubx), (lbg, ubg), settings,
                          options=ipopt_options, progress=progress, every=every)
    nY = ny * N * d
    Y = xs[:nY].reshape((N * d, ny))
    Uo = xs[nY:].reshape((N + 1, nt))
    traj = Trajectory(T, warm.y0.copy(), Y, Uo, d)
    return traj, stats


__all__ = ["EVERY_RANGE", "TORQUE_SCALE", "TORQUE_WEIGHT", "WARM_START_OPTIONS", "SolverStats", "check_every",
           "end_speed_min", "friction_constraints", "friction_times", "run_ipopt", "solve_ocp"]
