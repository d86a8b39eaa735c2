"""Stability analysis against forward speed, open and closed loop (seed Sec. 2.5, 3).

Open loop uses the Eq. 10 matrices of :func:`bike_pin.linear.linearize`.
Closed loop substitutes a control law into the *nonlinear* reduced
dynamics and linearizes the resulting vector field about upright
straight-ahead motion at speed ``v``.  Two routes give that linearization:

* :func:`closed_loop_jacobian`: central differences (Richardson
  extrapolation) of the nonlinear closed-loop vector field, configurations
  completed by Newton's method; ~6 ms per speed;
* :func:`closed_loop_matrix`: exact, from the Eq. 10 matrices: the laws
  vanish at upright, so the closed-loop Jacobian is ``A + B dtau/dx`` with
  ``dtau/dx`` from the open-loop Jacobian (:func:`linear_feedback_gain`);
  ~30 us per speed.  Used by the sweeps; the tests check it against the
  first route.

The rear-wheel angle ``psi_r`` is cyclic and its speed decouples at
upright: both only contribute zero eigenvalues, which are excluded from
the stability verdict (``excluded_modes`` in the output says so).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Dict, Optional, Sequence, Tuple

import numpy as np

from .contracts import check_speed
from .dynamics import reduced_terms
from .kinematics import project_configuration, reference_configuration
from .linear import FD_STEP, LinearModel, linearize, mode_sweep, open_loop_mode_sweep, stable_intervals
from .model import BicycleModel, build_model

EXCLUDED = "psi_r and psi_r_dot excluded: psi_r is cyclic and its speed decouples at upright (zero eigenvalues)"


def closed_loop_jacobian(model: BicycleModel, law: Optional[Callable], speed: float,
                         step: float = FD_STEP) -> np.ndarray:
    """Linearization of the closed-loop nonlinear vector field at upright, speed ``speed``.

    State ``x = (q_d, v)`` without ``psi_r``/``psi_r_dot``: e.g.
    ``(phi_r, delta, rho, phi_r_dot, delta_dot, rho_dot)``.

    Parameters
    ----------
    law : callable ``(t, q, v, terms) -> tau`` or None
        Evaluated at ``t = 0``.
    speed : float
        Forward speed [m/s].

    Returns
    -------
    ndarray, shape (2m, 2m)
    """
    speed = check_speed(speed)
    data = model.create_data()
    q0 = reference_configuration(model)
    names = [n for n in model.v_names if n != "psi_r"]
    iq = np.array([model.idx[n] for n in names])
    iv = np.array([model.v_names.index(n) for n in names])
    m = len(names)
    v0 = np.zeros(model.n_speeds)
    v0[model.v_names.index("psi_r")] = -speed / model.params.rear_wheel.radius

    def field(x):
        q = q0.copy()
        q[iq] += x[:m]
        q = project_configuration(model, data, q, polish=True)
        v = v0.copy()
        v[iv] += x[m:]
        terms = reduced_terms(model, data, q, v)
        tau = np.zeros(model.n_tau) if law is None else np.asarray(law(0.0, q, v, terms), float)
        vdot = terms.accelerations(tau)
        return np.concatenate([v[iv], vdot[iv]])

    J = np.zeros((2 * m, 2 * m))
    for j in range(2 * m):
        def d(h):
            e = np.zeros(2 * m)
            e[j] = h
            return (field(e) - field(-e)) / (2 * h)

        J[:, j] = (4 * d(step / 2) - d(step)) / 3
    return J


# ---------------------------------------------------------------------------
# Closed loop: exact linearization from the Eq. 10 matrices (fast route)
# ---------------------------------------------------------------------------
@dataclass(frozen=True)
class IOSpec:
    """An input-output linearizing law described by its outputs, inputs and gains.

    Enough for the closed-loop linearization on any :class:`LinearModel`
    (also one that has no Pinocchio model behind it, e.g. the seed's
    printed matrices).  :class:`~bike_pin.control.IOLinearizingLaw` has the
    same attributes and can be used in its place.

    Attributes
    ----------
    outputs, inputs : tuple of str
    Kp, Kd : ndarray, shape (p, p)
        [1/s^2], [1/s].
    """

    outputs: Tuple[str, ...]
    inputs: Tuple[str, ...]
    Kp: np.ndarray
    Kd: np.ndarray


def io_spec(name: str, Kp=None, Kd=None) -> IOSpec:
    """:class:`IOSpec` of a registered controller (:data:`~bike_pin.control.IO_CONTROLLERS`).

    ``Kp``, ``Kd`` default to the law's defaults; validated like the law's.
    """
    from .control.gains import GainError, check_gain_matrix
    from .control.io_linearization import DEFAULT_KD, DEFAULT_KP, IO_CONTROLLERS

    try:
        outputs, inputs = IO_CONTROLLERS[name]
    except KeyError:
        raise GainError(f"unknown controller {name!r}; valid: {', '.join(IO_CONTROLLERS)}") from None
    p = len(outputs)
    return IOSpec(outputs, inputs, check_gain_matrix("Kp", DEFAULT_KP if Kp is None else Kp, p),
                  check_gain_matrix("Kd", DEFAULT_KD if Kd is None else Kd, p))


def linear_feedback_gain(lin: LinearModel, law, speed: float) -> np.ndarray:
    """Jacobian ``d tau / d x`` of a control law at upright, speed ``speed``.

    State ``x = (q, q_dot)`` without ``psi_r`` (the order of
    ``lin.state_space(speed, include_cyclic=False)``).

    * State feedback ``tau = -K X_r`` (Eq. 13; ``law.K``): ``-K`` permuted
      from the seed's order ``X_r = (q_dot, q)``.
    * Input-output linearization (Eq. 11-12; ``law.outputs, inputs, Kp,
      Kd``): ``u = F_z^{-1} (w - E_z)`` vanishes at upright, so
      ``du = F_z^{-1} (dw - dE_z)`` with ``F_z = B_a[z, u]`` and
      ``dE_z = A_a[z, :] dx``, where ``(A_a, B_a)`` are the acceleration rows
      of the open-loop state space (``dF_z`` multiplies ``w - E_z = 0``).

    Because the Eq. 10 matrices are the linearization of the nonlinear
    reduced dynamics, ``A + B linear_feedback_gain(...)`` *is* the
    linearization of the nonlinear closed loop, without finite differences.

    Returns
    -------
    ndarray, shape (n_tau, 2m)
    """
    from .control.gains import GainError

    A, B, names = lin.state_space(speed, include_cyclic=False)
    m = len(names) // 2
    if hasattr(law, "K"):
        K = np.asarray(law.K, dtype=float)
        xr = [n + "_dot" for n in names[:m]] + list(names[:m])
        if K.shape != (B.shape[1], 2 * m):
            raise GainError(f"K must have shape ({B.shape[1]}, {2 * m}) for X_r = {xr}, got {K.shape}")
        perm = [xr.index(n) for n in names]
        return -K[:, perm]
    if all(hasattr(law, a) for a in ("outputs", "inputs", "Kp", "Kd")):
        iz = [names.index(o) for o in law.outputs]
        iu = [lin.tau_names.index(u) for u in law.inputs]
        p = len(iz)
        W = np.zeros((p, 2 * m))
        W[:, iz] = -np.asarray(law.Kp, float)
        W[:, [m + i for i in iz]] = -np.asarray(law.Kd, float)
        Fz = B[np.ix_([m + i for i in iz], iu)]
        Kx = np.zeros((B.shape[1], 2 * m))
        Kx[iu] = np.linalg.solve(Fz, W - A[[m + i for i in iz]])
        return Kx
    raise GainError(f"no linearization known for the law {law!r}: need attributes K or outputs/inputs/Kp/Kd")


def closed_loop_matrix(lin: LinearModel, law, speed: float) -> np.ndarray:
    """Closed-loop ``A + B dtau/dx`` at speed ``speed`` [m/s] (exact; see :func:`linear_feedback_gain`).

    ``law=None`` gives the open loop.  Returns shape (2m, 2m), state
    ``(q, q_dot)`` without ``psi_r``; agrees with :func:`closed_loop_jacobian`
    (finite differences of the nonlinear closed loop) to its truncation error.
    """
    A, B, _ = lin.state_space(speed, include_cyclic=False)
    if law is None:
        return A
    return A + B @ linear_feedback_gain(lin, law, speed)


def _sorted(ev: np.ndarray) -> np.ndarray:
    return ev[np.lexsort((ev.imag, ev.real))]


def closed_loop_modes(lin: LinearModel, law, speed: float) -> Dict[str, np.ndarray]:
    """Eigenvalues of an input-output linearized loop split into output poles and zero dynamics.

    The outputs obey ``z_ddot = -K_p z - K_d z_dot`` whatever the other
    states do, so the closed-loop matrix is block triangular: the output
    poles are the eigenvalues of the ``(z, z_dot)`` block (the designed
    ones) and the zero dynamics those of the remaining block (motion with
    ``z = z_dot = 0``).

    Returns
    -------
    dict
        ``output`` shape (2p,), ``zero_dynamics`` shape (2m - 2p,) [1/s],
        each sorted by real part.
    """
    Acl = closed_loop_matrix(lin, law, speed)
    _, _, names = lin.state_space(speed, include_cyclic=False)
    m = len(names) // 2
    iz = [names.index(o) for o in law.outputs]
    zi = iz + [m + i for i in iz]
    rest = [i for i in range(2 * m) if i not in zi]
    return {"output": _sorted(np.linalg.eigvals(Acl[np.ix_(zi, zi)])),
            "zero_dynamics": _sorted(np.linalg.eigvals(Acl[np.ix_(rest, rest)]))}


def _eig_function(lin: LinearModel, law):
    def eig(v):
        return _sorted(np.linalg.eigvals(closed_loop_matrix(lin, law, v)))

    return eig


def _open_loop(model: BicycleModel):
    lin = linearize(model)

    def eig(v):
        return lin.eigenvalues(v, include_cyclic=False)

    eig.lin = lin
    eig.sweep = lambda speeds: open_loop_mode_sweep(lin, speeds)
    return eig


def _io_factory(name: str):
    def factory(model: BicycleModel):
        from .control.io_linearization import make_io_law

        law = make_io_law(model, name)
        lin = linearize(model)
        eig = _eig_function(lin, law)
        eig.modes = lambda v: closed_loop_modes(lin, law, v)
        eig.law, eig.lin = law, lin
        return eig

    factory.__doc__ = f"Closed-loop eigenvalue function of {name} (default gains)."
    return factory


def pole_placement_law(model: BicycleModel, poles: Sequence[complex] = None, design_speed: float = 0.0):
    """The seed's balancing law (Sec. 3.2): gain placed at ``design_speed`` and then fixed.

    Returns
    -------
    (StateFeedbackLaw, LinearModel)
    """
    from .control.gains import GainError
    from .control.pole_placement import SEED_POLES, StateFeedbackLaw, design_pole_placement

    if not model.has_rider and poles is None:
        raise GainError(f"pole-placement with the seed poles {SEED_POLES} needs a leaning rider (6 states); "
                        f"params {model.params.name!r} have none: give 4 poles")
    lin = linearize(model)
    K = design_pole_placement(lin, SEED_POLES if poles is None else poles, speed=design_speed)
    return StateFeedbackLaw(model, K), lin


def _pole_placement(model: BicycleModel):
    law, lin = pole_placement_law(model)
    eig = _eig_function(lin, law)
    eig.law, eig.lin = law, lin
    return eig


#: controller name -> factory(model) -> eigenvalue function of speed (sorted by real part).
#: The closed-loop entries linearize the nonlinear closed loop exactly
#: (:func:`closed_loop_matrix`); IO entries also carry ``.modes(v)``.
CONTROLLER_ANALYSES: Dict[str, Callable] = {
    "open": _open_loop,
    "io-phi-rho": _io_factory("io-phi-rho"),
    "io-phi-delta": _io_factory("io-phi-delta"),
    "io-rho": _io_factory("io-rho"),
    "pole-placement": _pole_placement,
}


def stability_analysis(params, speeds, controller: str = "open") -> dict:
    """Eigenvalues against speed and the stable speed intervals (Fig. 3-6).

    Parameters
    ----------
    params : BicycleParams or str
    speeds : array_like, shape (N,)
        Forward speeds [m/s]; one value is allowed.
    controller : str
        A key of :data:`CONTROLLER_ANALYSES`: ``open``; ``io-phi-rho``,
        ``io-phi-delta``, ``io-rho`` (Sec. 3.1, default gains
        ``K_p = 16``, ``K_d = 8``: output poles at -4 1/s); ``pole-placement``
        (Sec. 3.2, seed poles placed at v = 0, gain fixed).

    Returns
    -------
    dict
        ``params, controller, speeds, eigenvalues`` (N arrays of complex,
        sorted by real part), ``stable_intervals`` (``[v_lo, v_hi]`` refined
        to 1e-10 m/s, ``None`` for an end outside the range),
        ``excluded_modes``; with two or more speeds ``modes`` (branches
        tracked across speed: ``name`` -- ``weave``, ``capsize``, ``caster``,
        ``lean`` for the open loop, ``mode k`` for a closed loop -- and
        ``eigenvalues`` per speed), ``critical_speeds`` (mode -> zero
        crossings of its real part) and ``crossings``
        (:class:`~bike_pin.linear.ModeSweep`); the stable intervals come
        from those crossings, so a window narrower than the grid step is
        found.  IO controllers add ``output_poles`` and ``zero_dynamics``
        (N arrays each).
    """
    from .control.gains import GainError

    if controller not in CONTROLLER_ANALYSES:
        raise GainError(f"unknown controller {controller!r}; valid: {', '.join(CONTROLLER_ANALYSES)}")
    model = build_model(params)
    eig = CONTROLLER_ANALYSES[controller](model)
    speeds = np.atleast_1d(np.asarray(speeds, dtype=float))
    if speeds.ndim != 1 or speeds.size == 0 or not np.all(np.isfinite(speeds)):
        raise ValueError(f"speeds must be a non-empty 1-D array of finite values, got {speeds!r}")
    evs = [eig(v) for v in speeds]

    def max_re(v):
        return float(np.max(eig(v).real))

    if speeds.size > 1:
        # modes tracked across speed; each branch's zero crossings refined (bike_pin.linear.mode_sweep)
        sweep = eig.sweep(speeds) if hasattr(eig, "sweep") else mode_sweep(eig, speeds)
        intervals = sweep.stable_intervals
    else:
        sweep = None
        intervals = [[None, None]] if max_re(speeds[0]) < 0 else []
    out = {"params": model.params.name, "controller": controller, "speeds": speeds,
           "eigenvalues": evs, "stable_intervals": intervals, "excluded_modes": EXCLUDED}
    if sweep is not None:
        out["modes"] = sweep.modes()
        out["critical_speeds"] = sweep.critical_speeds()
        out["crossings"] = sweep.crossings
    if hasattr(eig, "modes"):
        modes = [eig.modes(v) for v in speeds]
        out["output_poles"] = [md["output"] for md in modes]
        out["zero_dynamics"] = [md["zero_dynamics"] for md in modes]
    return out


# ---------------------------------------------------------------------------
# Critical speeds (Sec. 3.1.1, 3.1.3)
# ---------------------------------------------------------------------------
#: Grid on which the sign changes of the largest real part are bracketed
#: before Brent's method refines them to 1e-10 m/s [m/s].
CRITICAL_SPEED_GRID = np.linspace(0.0, 10.0, 1001)


def _as_linear(params_or_lin) -> LinearModel:
    if isinstance(params_or_lin, LinearModel):
        return params_or_lin
    return linearize(build_model(params_or_lin))


def critical_speeds(params_or_lin, speeds: Sequence[float] = None) -> Dict[str, dict]:
    """Critical speeds of the IO-linearized loops by root finding.

    Parameters
    ----------
    params_or_lin : BicycleParams, str or LinearModel
        A parameter set (linearized here) or Eq. 10 matrices (e.g. the
        seed's printed ones).
    speeds : array_like, optional
        Bracketing grid (default :data:`CRITICAL_SPEED_GRID`, 0-10 m/s).

    Returns
    -------
    dict
        ``io-phi-rho``: ``v_c`` (root of the largest closed-loop real part)
        and ``v_c_formula = sqrt(-K0_phi_delta / K2_phi_delta)``: with
        ``phi_r = rho = 0`` the zero dynamics are the roll row
        ``M_phi_delta delta_ddot + v C1_phi_delta delta_dot + (K0_phi_delta
        + v^2 K2_phi_delta) delta = 0``, whose stiffness changes sign there;
        ``io-rho``: ``v_c1``, ``v_c2`` (ends of the stable interval: rho
        locked, the zero dynamics are the rigid-rider bicycle's).  The
        critical speeds do not depend on ``K_p``, ``K_d`` (they only move the
        output poles).  ``None`` where no crossing lies on the grid.
    """
    from .control.gains import GainError

    lin = _as_linear(params_or_lin)
    if "rho" not in lin.names:
        raise GainError("the IO controllers need a leaning rider; this model has none")
    grid = CRITICAL_SPEED_GRID if speeds is None else np.asarray(speeds, float)
    out: Dict[str, dict] = {}
    for name in ("io-phi-rho", "io-rho"):
        spec = io_spec(name)

        def max_re(v, spec=spec):
            return float(np.max(np.linalg.eigvals(closed_loop_matrix(lin, spec, v)).real))

        iv = stable_intervals(max_re, grid)
        out[name] = {"stable_intervals": iv}
    i, j = lin.index("phi_r"), lin.index("delta")
    k0, k2 = lin.K0[i, j], lin.K2[i, j]
    iv = out["io-phi-rho"]["stable_intervals"]
    out["io-phi-rho"]["v_c"] = iv[0][0] if iv else None
    out["io-phi-rho"]["v_c_formula"] = float(np.sqrt(-k0 / k2)) if k0 * k2 < 0 else None
    iv = out["io-rho"]["stable_intervals"]
    out["io-rho"]["v_c1"] = iv[0][0] if iv else None
    out["io-rho"]["v_c2"] = iv[0][1] if iv else None
    return out


# ---------------------------------------------------------------------------
# Zero dynamics of io-phi-delta (Sec. 3.1.2, Fig. 5a)
# ---------------------------------------------------------------------------
@dataclass
class ZeroDynamicsResult:
    """Motion of the rider with ``phi_r = delta = 0`` held exactly.

    Attributes
    ----------
    t : ndarray, shape (N,)
        [s].
    rho, rho_dot : ndarray, shape (N,)
        [rad], [rad/s].
    psi_r_dot : ndarray, shape (N,)
        Rear-wheel rate [rad/s].
    tau : ndarray, shape (N, 2)
        ``(tau_delta, tau_rho)`` that hold the outputs [N m].
    """

    t: np.ndarray
    rho: np.ndarray
    rho_dot: np.ndarray
    psi_r_dot: np.ndarray
    tau: np.ndarray


class _ZeroDynamics:
    """Exact zero dynamics of outputs ``(phi_r, delta)``.

    With ``phi_r = delta = 0`` and their rates and accelerations zero, the
    four rows of Eq. 9, ``M~ v_dot + C~ + N~ = B~ tau``, are linear in the
    four unknowns ``(psi_r_ddot, rho_ddot, tau_delta, tau_rho)``.  The
    frame stays upright and straight, so the configuration is the upright
    one with the lean ``rho`` (the other coordinates are cyclic there).
    """

    def __init__(self, model: BicycleModel):
        from .control.gains import GainError

        if not model.has_rider:
            raise GainError(f"the zero dynamics of io-phi-delta need a leaning rider; "
                            f"params {model.params.name!r} have none")
        self.model = model
        self.data = model.create_data()
        self.q0 = reference_configuration(model)
        self.i_rho = model.idx["rho"]
        self.j = {n: model.v_names.index(n) for n in model.v_names}

    def solve(self, rho: float, rho_dot: float, psi_r_dot: float):
        """``(rho_ddot, psi_r_ddot, tau)`` at a state of the zero dynamics."""
        m, j = self.model, self.j
        q = self.q0.copy()
        q[self.i_rho] = rho
        v = np.zeros(m.n_speeds)
        v[j["psi_r"]], v[j["rho"]] = psi_r_dot, rho_dot
        t = reduced_terms(m, self.data, q, v)
        S = np.column_stack([t.M_tilde[:, j["psi_r"]], t.M_tilde[:, j["rho"]], -t.B_tilde])
        x = np.linalg.solve(S, -(t.C_tilde + t.N_tilde))
        return x[1], x[0], x[2:]

    def rhs(self, _t, y):
        rdd, pdd, _ = self.solve(y[0], y[1], y[2])
        return np.array([y[1], rdd, pdd])


def zero_dynamics_phi_delta(model: BicycleModel, rho0: float = 0.3, rho_dot0: float = 0.0,
                            t_end: float = 10.0, speed: float = 0.0, dt_out: float = 0.01,
                            rtol: float = 1e-10, atol: float = 1e-12) -> ZeroDynamicsResult:
    """Integrate the exact zero dynamics of ``io-phi-delta`` (Sec. 3.1.2, Fig. 5a).

    Parameters
    ----------
    model : BicycleModel
        With a leaning rider.
    rho0, rho_dot0 : float
        Initial lean [rad] and lean rate [rad/s] (seed: 0.3, 0).
    t_end : float
        [s].
    speed : float
        Initial forward speed [m/s] (``psi_r_dot = -speed / R_rw``).
    dt_out : float
        Output period [s].
    rtol, atol : float
        DOP853 tolerances.

    Returns
    -------
    ZeroDynamicsResult
    """
    from scipy.integrate import solve_ivp

    zd = _ZeroDynamics(model)
    y0 = [rho0, rho_dot0, -speed / model.params.rear_wheel.radius]
    n = int(round(t_end / dt_out)) + 1
    t_eval = np.linspace(0.0, t_end, n)
    sol = solve_ivp(zd.rhs, (0.0, t_end), y0, method="DOP853", t_eval=t_eval, rtol=rtol, atol=atol)
    if not sol.success:
        raise RuntimeError(f"zero-dynamics integration failed: {sol.message}")
    tau = np.array([zd.solve(r, rd, p)[2] for r, rd, p in sol.y.T])
    return ZeroDynamicsResult(t=sol.t, rho=sol.y[0], rho_dot=sol.y[1], psi_r_dot=sol.y[2], tau=tau)


def zero_dynamics_jacobian(model: BicycleModel, rho_eq: float, step: float = FD_STEP) -> np.ndarray:
    """Linearization of the ``io-phi-delta`` zero dynamics at rest with lean ``rho_eq``.

    ``d/dt (rho, rho_dot) = J (rho - rho_eq, rho_dot)``, central differences
    with one Richardson step (as :func:`bike_pin.linear.linearize`).
    ``rho_eq = 0`` (rider upright) is a saddle, ``rho_eq = pi`` (hanging
    down) a centre.

    Returns
    -------
    ndarray, shape (2, 2)
    """
    zd = _ZeroDynamics(model)

    def f(dr, drd):
        return zd.solve(rho_eq + dr, drd, 0.0)[0]

    def deriv(k, h):
        e = np.zeros(2)
        e[k] = h
        return (f(*e) - f(*(-e))) / (2 * h)

    a = [(4 * deriv(k, step / 2) - deriv(k, step)) / 3 for k in range(2)]
    return np.array([[0.0, 1.0], [a[0], a[1]]])
