"""The optimal periodic gait: collocation over ONE gait period of the model with resistance, solved by IPOPT.

Decision variables: the period ``T``, the state ``y0 = (q, v)`` at ``t = 0``, the state at the
``N d`` Radau IIA points (:mod:`~bike_pin.studies.optimal_gait.transcription`: degree 3, ``N``
equal intervals of ``T / N``), the torques at the ``N`` nodes (piecewise linear, periodic:
``tau(T) = tau(0)``), the mean speed ``V`` and one slack ``p_i >= 0`` per input and point.

Constraints, at every collocation point: the collocation equations of the reduced dynamics
**with resistance** (:attr:`bike_pin.compiled.CasadiFunctions.drhs`), the holonomic constraints
(also at ``t = 0``), the bounds of roll, steer, lean, steer and lean rates and torques,
``p_i >= tau_i omega_i`` (``omega = (delta_dot, rho_dot)``), the normal forces at least
``min_normal_force`` and, with ``friction``, ``long^2 + lat^2 <= MU^2 normal^2`` at both wheels
(the exact contact forces of ``drhs``, the same as :func:`bike_pin.contact_forces`).

Periodicity: ``y(T) = y(0)`` on every independent coordinate and speed except the distance
travelled (``x_r`` and the wheel angles ``psi_r``, ``psi_f``): heading ``theta_r`` and lateral
position ``y_r`` are periodic, so the mean path is straight, along ``x``.  The gauges: ``x_r(0) =
y_r(0) = psi_r(0) = psi_f(0) = 0`` (translation and wheel angles) and ``phi_r(0) = 0`` (the time
origin: a period starts where the roll crosses zero).  The mean speed is ``V = x_r(T) / T``.

Mean positive power ``P+ = (1/T) int sum_i max(tau_i omega_i, 0) dt``, per input (a muscle's
negative work is not another's positive work), smoothed by the slacks: ``P+ = (1/T) int sum_i p_i
dt`` (Radau quadrature) at the optimum, where ``p_i = max(tau_i omega_i, 0)`` at the points.  The
reported power is the dense integral of the optimum's polynomials (:func:`trajectory_positive_power`);
the quadrature's (``nlp_power``) sees the sign of the power at the points only.

* ``speed`` problem: ``V`` fixed, minimize ``P+``;
* ``max_power`` problem: ``P+ <= P``, maximize ``V``.

Both carry a torque regularization below :data:`PERIODIC_REG_W` [W] at the human limits and a
torque-rate one (:data:`PERIODIC_RATE_REG_W`, :data:`TORQUE_RISE_TIME`), a few mW for a smooth gait.
``sinusoid=True`` adds ``delta(t_k) = a sin(2 pi t_k / T + phase)`` at the ``N`` nodes ``t_k``
(the steer between them follows the dynamics with linear torques: within interpolation error of the
sinusoid, reported as ``sinusoid_deviation``), ``a`` and ``phase`` decision variables: the best
sinusoidal steer of the same problem (same limits), a feasible point of the general one.
"""
from __future__ import annotations

import types
from dataclasses import dataclass

import numpy as np

from ...analysis.energetics import split_work
from ...kinematics import complete_configuration
from ...model import BicycleModel
from .cruise_settings import CruiseSettings
from .nlp import SolverStats, run_ipopt
from .settings import OptimizeError
from .transcription import (
    DEGREE,
    Trajectory,
    casadi_module,
    friction_fractions,
    lagrange_basis,
    point_functions,
    radau_coefficients,
    state_indices,
)

#: Weight of the torque regularization [W]: ``PERIODIC_REG_W * mean((tau_d / tau_d_max)^2 + (tau_r /
#: tau_r_max)^2)`` joins the objective; at most 2e-4 W, far below any gait's power.
PERIODIC_REG_W = 1e-4
#: Points of the dense evaluation of a period's mean positive power (:func:`trajectory_positive_power`).
DENSE_SAMPLES = 4000
#: Weight of the torque-rate regularization [W]: ``PERIODIC_RATE_REG_W * mean((tau_dot_i
#: TORQUE_RISE_TIME / tau_i_max)^2)``; for a torque of half its limit at 1.5 Hz, 2e-3 W.
PERIODIC_RATE_REG_W = 1e-2
#: Time scale of the torque-rate regularization [s]: a torque rising to its limit in 0.1 s (a
#: brisk human motion).
TORQUE_RISE_TIME = 0.1
#: Coordinates periodic over the gait period (with every speed); the others are the distance travelled.
PERIODIC_COORDS = ("y_r", "theta_r", "phi_r", "delta", "rho")
#: Coordinates fixed at ``t = 0`` (gauges: translation, wheel angles, time origin at a roll zero crossing).
GAUGE_COORDS = ("x_r", "y_r", "psi_r", "psi_f", "phi_r")
#: Rows of the contact output of ``drhs`` per wheel: (normal, longitudinal, lateral); the output is
#: ``(N_rear, N_front, long_rear, long_front, lat_rear, lat_front)`` (as :func:`bike_pin.contact_forces`).
CONTACT_ROWS = {"rear": (0, 2, 4), "front": (1, 3, 5)}


def cruise_functions(functions):
    """Namespaces for the transcription from the compiled backend's ``drhs`` (dynamics with resistance).

    Returns ``(dyn, aug)``: ``dyn.rhs(q, v, tau) -> (qdot, vdot)`` (with resistance) and ``holonomic``,
    for :func:`~bike_pin.studies.optimal_gait.transcription.constraint_residuals` and the tracking
    law's linearization; ``aug.rhs -> (qdot, [vdot; contact])``, so that
    :func:`~bike_pin.studies.optimal_gait.transcription.point_functions` compiles the dynamics and the
    six contact forces of a collocation point in one function (with their exact derivatives).
    """
    ca = casadi_module()
    d = functions.drhs
    q = ca.MX.sym("q", d.sparsity_in(0))
    v = ca.MX.sym("v", d.sparsity_in(1))
    tau = ca.MX.sym("tau", d.sparsity_in(2))
    qd, vd, contact, _ = d(q, v, tau)
    rhs = ca.Function("cruise_rhs", [q, v, tau], [qd, vd], ["q", "v", "tau"], ["qdot", "vdot"])
    aug = ca.Function("cruise_aug", [q, v, tau], [qd, ca.vertcat(vd, contact)], ["q", "v", "tau"],
                      ["qdot", "vdot_contact"])
    return (types.SimpleNamespace(rhs=rhs, holonomic=functions.holonomic, drhs=d),
            types.SimpleNamespace(rhs=aug, holonomic=functions.holonomic))


def radau_weights(degree: int = DEGREE) -> np.ndarray:
    """Radau IIA quadrature weights ``b_r`` on the unit interval (the integrals of the Lagrange basis of the points)."""
    tau, _ = radau_coefficients(degree)
    c = tau[1:]
    b = np.zeros(degree)
    for j in range(degree):
        p = np.poly1d([1.0])
        for r in range(degree):
            if r != j:
                p *= np.poly1d([1.0, -c[r]]) / (c[j] - c[r])
        P = np.polyint(p)
        b[j] = P(1.0) - P(0.0)
    return b


@dataclass
class PeriodicGait:
    """One period of a gait: the collocated trajectory and what the NLP reports of it.

    Attributes
    ----------
    trajectory : Trajectory
        One period (``duration`` = period); ``U`` has ``N + 1`` rows, the last equal to the first.
    speed : float
        Mean speed ``x_r(T) / T`` [m/s].
    power : float
        Mean positive power [W] of the collocated period (its polynomials, :func:`trajectory_positive_power`):
        what the gait does, and what the proof compares with.
    nlp_power : float
        The NLP's mean positive power [W]: the slacks' Radau quadrature, ``max(tau_i omega_i, 0)`` at the
        collocation points only; the optimizer may hide negative power between them, so it can be below
        ``power`` (by 2 % with 12 nodes per period, less with more nodes).
    power_points : ndarray, shape (N d, n_tau)
        ``tau_i omega_i`` at the collocation points [W].
    contact : ndarray, shape (N d, 6)
        Contact forces at the collocation points [N] (:data:`CONTACT_ROWS`).
    amplitude, phase : float or None
        The sinusoid's (``sinusoid=True``), else None.
    periodicity_residual : float
        Largest ``|y(T) - y(0)|`` of the periodic states.
    sinusoid_deviation : float or None
        Largest ``|delta - a sin(2 pi t / T + phase)|`` at the collocation points [rad] (``sinusoid=True``).
    """

    trajectory: Trajectory
    speed: float
    power: float
    nlp_power: float
    power_points: np.ndarray
    contact: np.ndarray
    stats: SolverStats
    amplitude: float | None = None
    phase: float | None = None
    periodicity_residual: float = float("nan")
    sinusoid_deviation: float | None = None

    @property
    def period(self) -> float:
        return self.trajectory.duration


def guess_period(model: BicycleModel, settings: CruiseSettings, speed: float | None = None) -> Trajectory:
    """A naive warm start: straight upright rolling at the speed, the steer a sinusoid, no torque.

    The roll, lean and their rates are zero; the NLP finds the orbit the dynamics allow.
    """
    N, d = settings.nodes, DEGREE
    T = settings.period_guess
    V = settings.start_speed if speed is None else float(speed)
    a = settings.amplitude_guess
    tau_c, _ = radau_coefficients(d)
    tp = np.concatenate([[0.0], (np.arange(N)[:, None] * T / N + tau_c[1:][None, :] * T / N).ravel()])
    data = model.create_data()
    Rr, Rf = model.params.rear_wheel.radius, model.params.front_wheel.radius
    w = 2 * np.pi / T
    rows = []
    q_prev = None
    for t in tp:
        q = complete_configuration(model, data, x_r=V * t, psi_r=-V * t / Rr, psi_f=-V * t / Rf,
                                   delta=a * np.sin(w * t), q_guess=q_prev)
        q_prev = q
        v = np.zeros(model.n_speeds)
        v[model.v_names.index("psi_r")] = -V / Rr
        v[model.v_names.index("delta")] = a * w * np.cos(w * t)
        rows.append(np.concatenate([q, v]))
    Y = np.array(rows)
    return Trajectory(T, Y[0], Y[1:], np.zeros((N + 1, model.n_tau)), d)


def between_point_fractions(points: int, degree: int = DEGREE) -> np.ndarray:
    """The fractions of an interval strictly between its start and Radau points where friction also holds."""
    tau_c, _ = radau_coefficients(degree)
    s = friction_fractions(points, degree)
    return np.array([x for x in s if np.min(np.abs(tau_c[1:] - x)) > 1e-14])


def _between_points_contact(ca, fp, points: int, Y0, Ycol, U, ny: int, N: int):
    """The six contact forces at :func:`between_point_fractions` of every interval, shape (6, N m).

    The state is the interval's collocation polynomial (Lagrange basis over its start and Radau
    points, as :meth:`Trajectory.y`), the torque linear between its nodes (node N is node 0), as at
    the collocation points; columns interval by interval.
    """
    d = DEGREE
    tau_c, _ = radau_coefficients(d)
    ends = Ycol[:, d - 1::d]
    basis = [ca.horzcat(Y0, ends[:, :N - 1])] + [Ycol[:, j::d] for j in range(d)]
    U_next = ca.horzcat(U[:, 1:], U[:, :1])
    Ys, Us = [], []
    for s in between_point_fractions(points, d):
        L = lagrange_basis(tau_c, s)
        Ys.append(sum(float(L[j]) * basis[j] for j in range(d + 1)))
        Us.append((1.0 - s) * U + s * U_next)
    m = len(Ys)
    Yb = ca.reshape(ca.vertcat(*Ys), ny, N * m)
    Ub = ca.reshape(ca.vertcat(*Us), U.shape[0], N * m)
    return fp.map(N * m)(Yb, Ub)[ny:ny + 6, :]


def resample_period(trajectory: Trajectory, nodes: int) -> Trajectory:
    """A period on ``nodes`` intervals from another's polynomials (a coarse solution as a fine warm start)."""
    return trajectory.resample(nodes)


def solve_periodic(model: BicycleModel, settings: CruiseSettings, warm: Trajectory, functions, *,
                   sinusoid: bool = False, compile: bool = True, ipopt_options: dict | None = None) -> PeriodicGait:
    """Transcribe and solve one gait period (module docstring).

    Parameters
    ----------
    model : BicycleModel
        With its resistance (the dynamics are ``functions.drhs``'s).
    settings : CruiseSettings
    warm : Trajectory
        Warm start with ``settings.nodes`` intervals (its ``duration``: the period's start value).
    functions : CasadiFunctions
        :func:`bike_pin.compiled.casadi_functions` of ``model``.
    sinusoid : bool
        Restrict the steer to a sinusoid (amplitude, phase and period decision variables).
    ipopt_options : dict, optional
        Further IPOPT options (e.g. ``{"print_level": 5}``), without the ``ipopt.`` prefix.

    Returns
    -------
    PeriodicGait
    """
    ca = casadi_module()
    N, d = settings.nodes, DEGREE
    if warm.N != N:
        raise OptimizeError(f"warm start has {warm.N} intervals, settings ask for {N}")
    nq, ns, nt = model.nq, model.n_speeds, model.n_tau
    ny = nq + ns
    dep, ind, diff = state_indices(model)
    tau_c, C = radau_coefficients(d)
    b = radau_weights(d)
    _, aug = cruise_functions(functions)
    fp, hp = point_functions(model, aug, compile=compile)
    M = N * d

    Tv = ca.MX.sym("T")
    Vv = ca.MX.sym("V")
    Y0 = ca.MX.sym("Y0", ny)
    Ycol = ca.MX.sym("Y", ny, M)
    U = ca.MX.sym("U", nt, N)
    Pp = ca.MX.sym("P", nt, M)
    extra = []
    if sinusoid:
        amp = ca.MX.sym("a")
        phase = ca.MX.sym("phase")
        extra = [amp, phase]
    h = Tv / N
    ends = Ycol[:, d - 1::d]
    starts = ca.horzcat(Y0, ends[:, :N - 1])
    # torques at the points: linear between the nodes, node N is node 0 (periodic)
    Pm = np.zeros((N, M))
    for k in range(N):
        for r in range(d):
            Pm[k, k * d + r] += 1.0 - tau_c[r + 1]
            Pm[(k + 1) % N, k * d + r] += tau_c[r + 1]
    Ucol = ca.mtimes(U, ca.sparsify(ca.DM(Pm)))
    out = fp.map(M)(Ycol, Ucol)
    f_all = out[:ny, :]
    contact = out[ny:ny + 6, :]
    g, lbg, ubg = [], [], []

    def add(expr, lo, hi):
        g.append(ca.vec(expr))
        n = int(np.prod(expr.shape))
        lbg.append(np.broadcast_to(np.asarray(lo, float), (n,)).copy() if np.ndim(lo) == 0 else np.asarray(lo, float))
        ubg.append(np.broadcast_to(np.asarray(hi, float), (n,)).copy() if np.ndim(hi) == 0 else np.asarray(hi, float))

    for r in range(1, d + 1):
        lhs = C[0, r] * starts
        for j in range(1, d + 1):
            lhs = lhs + C[j, r] * Ycol[:, j - 1::d]
        res_r = lhs - h * f_all[:, r - 1::d]
        add(res_r[diff, :], 0.0, 0.0)
    add(hp.map(M)(Ycol), 0.0, 0.0)
    add(hp(Y0), 0.0, 0.0)
    # periodicity of the shape, heading, lateral position and every speed
    per = [model.idx[n] for n in PERIODIC_COORDS] + list(range(nq, ny))
    yT = Ycol[:, -1]
    add(yT[per] - Y0[per], 0.0, 0.0)
    # mean speed: distance along the mean path per period
    add(yT[model.idx["x_r"]] - Vv * Tv, 0.0, 0.0)
    # positive power slacks: p_i >= tau_i omega_i
    iw = [nq + model.v_names.index(n) for n in model.tau_names]
    Pin = Ucol * Ycol[iw, :]
    add(Pp - Pin, 0.0, np.inf)
    # normal forces and friction, at the collocation points and, with a friction limit, between them
    contacts = [contact]
    if settings.friction is not None and settings.friction_points > 0:
        contacts.append(_between_points_contact(ca, fp, settings.friction_points, Y0, Ycol, U, ny, N))
    mu = None if settings.friction is None else settings.friction_headroom * settings.friction
    for c in contacts:
        for rows in CONTACT_ROWS.values():
            n_, lo_, la_ = (c[i, :] for i in rows)
            add(n_, settings.min_normal_force, np.inf)
            if mu is not None:
                add(mu ** 2 * n_ ** 2 - lo_ ** 2 - la_ ** 2, 0.0, np.inf)
    if sinusoid:
        # at the nodes 0 .. N - 1 (node N is node 0 by periodicity): one condition per steer-torque
        # value; at every collocation point the steer would be over-determined (3 N conditions on
        # the steer's dynamics, N torques), and IPOPT finds no point that satisfies them all
        idl = model.idx["delta"]
        s_nodes = 2 * np.pi * np.arange(N) / N
        nodes_delta = ca.horzcat(Y0[idl], ends[idl, :N - 1])
        add(nodes_delta - amp * ca.sin(ca.DM(s_nodes).T + phase), 0.0, 0.0)
    wq = np.tile(b, N) / N  # (1/T) int over the period = sum of w_q at the points
    mean_power = ca.sum1(ca.mtimes(Pp, ca.DM(wq)))
    if settings.problem == "max_power":
        add(mean_power, -np.inf, settings.max_power)
    lim = settings.torque_limits * settings.headroom
    lim_full = ca.DM(settings.torque_limits)
    reg = PERIODIC_REG_W * ca.sum1(ca.mtimes((U / lim_full) ** 2, ca.DM(np.full(N, 1.0 / N))))
    # torque rates, scaled by the limit over TORQUE_RISE_TIME: damps the node-to-node zigzag of the
    # torques (nearly invisible at the nodes, so otherwise nearly free) that slows IPOPT down
    dU = (ca.horzcat(U[:, 1:], U[:, :1]) - U) / h * TORQUE_RISE_TIME / lim_full
    reg = reg + PERIODIC_RATE_REG_W * ca.sum1(ca.mtimes(dU ** 2, ca.DM(np.full(N, 1.0 / N))))
    J = (mean_power if settings.problem == "speed" else -Vv) + reg

    x = ca.vertcat(Tv, Vv, Y0, ca.vec(Ycol), ca.vec(U), ca.vec(Pp), *extra)
    lbY = np.full((ny, M), -np.inf)
    ubY = np.full((ny, M), np.inf)
    for name, bound in (("phi_r", settings.max_roll), ("delta", settings.max_steer), ("rho", settings.max_lean)):
        lbY[model.idx[name]], ubY[model.idx[name]] = -bound, bound
    for name, bound in (("delta", settings.max_steer_rate), ("rho", settings.max_lean_rate)):
        lbY[nq + model.v_names.index(name)], ubY[nq + model.v_names.index(name)] = -bound, bound
    lb0, ub0 = lbY[:, 0].copy(), ubY[:, 0].copy()
    for name in GAUGE_COORDS:
        lb0[model.idx[name]] = ub0[model.idx[name]] = 0.0
    if settings.problem == "speed":
        lbV = ubV = float(settings.speed)
    else:
        lbV, ubV = 0.0, np.inf
    lbx = [[settings.min_period, lbV], lb0, lbY.ravel(order="F"), np.tile(-lim, N), np.zeros(nt * M)]
    ubx = [[settings.max_period, ubV], ub0, ubY.ravel(order="F"), np.tile(lim, N), np.full(nt * M, np.inf)]
    # the warm start
    T0 = float(warm.duration)
    Yw = warm.Y
    x_end = float(Yw[-1, model.idx["x_r"]])
    V0 = float(settings.speed) if settings.problem == "speed" else max(x_end / T0, 1e-3)
    Uw = np.clip(warm.U[:N], -lim, lim)
    Ucw = Uw.T @ Pm
    Pw = np.maximum(Ucw * Yw[:, iw].T, 0.0)
    x0 = [[T0, V0], warm.y0, Yw.T.ravel(order="F"), Uw.T.ravel(order="F"), Pw.ravel(order="F")]
    if sinusoid:
        a0, ph0 = _fit_sinusoid(warm, model)
        lbx.append([-settings.max_steer, -np.inf])
        ubx.append([settings.max_steer, np.inf])
        x0.append([a0, ph0])
    lbx, ubx, x0 = (np.concatenate([np.ravel(np.asarray(z, float)) for z in zz]) for zz in (lbx, ubx, x0))
    x0 = np.clip(x0, lbx, ubx)
    G = ca.vertcat(*g)
    lbg, ubg = np.concatenate(lbg), np.concatenate(ubg)

    xs, stats = run_ipopt(ca, "periodic_gait", x, J, G, x0, (lbx, ubx), (lbg, ubg), settings,
                          options={f"ipopt.{k}": v for k, v in (ipopt_options or {}).items()})
    T, V = xs[0], xs[1]
    i = 2
    y0 = xs[i:i + ny]
    i += ny
    Y = xs[i:i + ny * M].reshape((M, ny))
    i += ny * M
    Uo = xs[i:i + nt * N].reshape((N, nt))
    i += nt * N
    Po = xs[i:i + nt * M].reshape((M, nt))
    i += nt * M
    amp_o, ph_o = (float(xs[i]), float(xs[i + 1])) if sinusoid else (None, None)
    dev = None
    if sinusoid:
        s_pts = 2 * np.pi * (np.arange(N)[:, None] + tau_c[1:][None, :]).ravel() / N
        dev = float(np.max(np.abs(Y[:, model.idx["delta"]] - amp_o * np.sin(s_pts + ph_o))))
    traj = Trajectory(float(T), y0, Y, np.vstack([Uo, Uo[:1]]), d)
    ucol = (Uo.T @ Pm).T
    power_points = ucol * Y[:, iw]
    cf = np.asarray(fp.map(M)(Y.T, ucol.T)).T[:, ny:ny + 6]
    per_res = float(np.max(np.abs(Y[-1, per] - y0[per])))
    return PeriodicGait(trajectory=traj, speed=float(V), power=trajectory_positive_power(model, traj),
                        nlp_power=float(np.sum(Po.T @ wq)), power_points=power_points,
                        contact=cf, stats=stats, amplitude=amp_o, phase=ph_o, periodicity_residual=per_res,
                        sinusoid_deviation=dev)


def positive_work(model: BicycleModel, t: np.ndarray, tau: np.ndarray, v: np.ndarray) -> float:
    """Positive input work ``int sum_i max(tau_i omega_i, 0) dt`` over the samples [J].

    ``tau``: shape (n, n_tau) [N m]; ``v``: the speeds, shape (n, n_speeds) [rad/s].  Per input, the
    power is linear between the samples and split where it changes sign
    (:func:`bike_pin.analysis.energetics.split_work`, the cruise scenario's accounting).
    """
    iw = [model.v_names.index(n) for n in model.tau_names]
    P = np.asarray(tau) * np.asarray(v)[:, iw]
    return float(sum(split_work(t, P[:, i])[0] for i in range(P.shape[1])))


def trajectory_positive_power(model: BicycleModel, trajectory: Trajectory, samples: int = DENSE_SAMPLES) -> float:
    """Mean positive power of a collocated period [W]: its polynomials on ``samples`` + 1 points (trapezoid)."""
    t = np.linspace(0.0, trajectory.duration, samples + 1)
    Y = np.array([trajectory.y(s) for s in t])
    U = np.array([trajectory.u(s) for s in t])
    return positive_work(model, t, U, Y[:, model.nq:]) / trajectory.duration


def _fit_sinusoid(traj: Trajectory, model: BicycleModel):
    """Amplitude and phase of the first harmonic of the steer of ``traj`` (least squares on its points)."""
    t = np.concatenate([[0.0], traj.t_points()])
    dl = np.concatenate([[traj.y0[model.idx["delta"]]], traj.Y[:, model.idx["delta"]]])
    w = 2 * np.pi / traj.duration
    A = np.column_stack([np.sin(w * t), np.cos(w * t)])
    (s, c), *_ = np.linalg.lstsq(A, dl, rcond=None)
    return float(np.hypot(s, c)), float(np.arctan2(c, s))


def steer_harmonics(gait: PeriodicGait, model: BicycleModel, n: int = 5) -> list[float]:
    """Amplitudes [rad] of the steer's first ``n`` harmonics over the period (least squares on the points)."""
    tr = gait.trajectory
    t = tr.t_points()
    dl = tr.Y[:, model.idx["delta"]]
    w = 2 * np.pi / tr.duration
    cols = [np.ones_like(t)]
    for k in range(1, n + 1):
        cols += [np.sin(k * w * t), np.cos(k * w * t)]
    coef, *_ = np.linalg.lstsq(np.column_stack(cols), dl, rcond=None)
    return [float(np.hypot(coef[2 * k - 1], coef[2 * k])) for k in range(1, n + 1)]


__all__ = ["CONTACT_ROWS", "DENSE_SAMPLES", "GAUGE_COORDS", "PERIODIC_COORDS", "PERIODIC_RATE_REG_W", "PERIODIC_REG_W",
           "TORQUE_RISE_TIME", "PeriodicGait", "between_point_fractions",
           "cruise_functions", "guess_period", "positive_work", "radau_weights", "resample_period", "solve_periodic",
           "steer_harmonics", "trajectory_positive_power"]
