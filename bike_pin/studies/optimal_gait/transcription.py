"""The transcription: Radau IIA collocation of the reduced dynamics, and the collocated :class:`Trajectory`.

The state is ``y = (q, v)`` (13 + 4).  The eight independent coordinates and the four speeds are
differential states, collocated on ``q_dot = Gamma v``, ``v_dot = E + F tau``; the five dependent
coordinates ``(gamma, x_f, y_f, theta_f, phi_f)`` are algebraic, fixed by ``f(q) = 0`` at every
collocation point (an index-1 DAE: ``df/dq_dep`` is regular).  Radau's last point is the
interval's end, so the end node carries the constraint too.  The torques are continuous,
piecewise linear between the nodes.  The dynamics are the compiled backend's CasADi Functions
(:func:`dynamics_functions`); the per-point functions and the derivatives IPOPT needs are
compiled to C once and cached (:func:`point_functions`).
"""
from __future__ import annotations

import functools
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...kinematics import DEPENDENT_CONFIG
from ...model import BicycleModel
from .settings import OptimizeError

#: Radau IIA collocation degree (order 2d - 1 = 5 at the nodes).
DEGREE = 3


def casadi_module():
    """The ``casadi`` module, or :class:`OptimizeError` saying how to install it."""
    try:
        import casadi
    except ImportError:  # pragma: no cover - casadi is a dependency
        raise OptimizeError("the gait optimization needs casadi: pip install casadi") from None
    return casadi


def dynamics_functions(model: BicycleModel):
    """The exact dynamics as ``casadi.Function`` objects, parameters bound.

    Returns the object of :func:`bike_pin.compiled.casadi_functions`:
    attributes ``rhs(q, v, tau) -> (qdot, vdot)`` and ``holonomic(q) ->
    (r, J_dep)`` (q in ``model.q_names`` order) are what the optimizer uses.
    """
    try:
        from ...compiled import casadi_functions
    except ImportError as exc:  # pragma: no cover - part of the package
        raise OptimizeError(f"the gait optimization needs bike_pin.compiled: {exc}") from None
    from ...compiled import BuildError

    try:
        return casadi_functions(model)
    except BuildError as exc:
        raise OptimizeError(f"the gait optimization needs the compiled backend's CasADi functions: {exc}") from None


def _cache_dir() -> Path:
    """``<bike_pin build cache>/optimize`` (the compiled backend's cache directory)."""
    from ...compiled import cache_dir

    return Path(cache_dir()) / "optimize"


def model_rhs(model: BicycleModel, functions):
    """``(q, v, tau) -> (qdot, vdot)`` of this model as a ``casadi.Function``: Eq. 9 with its resistance.

    ``functions.rhs`` for a conservative model (the seed's equations, as before the resistance),
    the first two outputs of ``functions.drhs`` for a dissipative one
    (:attr:`bike_pin.model.BicycleModel.dissipative`).
    """
    if not model.dissipative:
        return functions.rhs
    ca = casadi_module()
    q = ca.MX.sym("q", model.nq)
    v = ca.MX.sym("v", model.n_speeds)
    tau = ca.MX.sym("tau", model.n_tau)
    out = functions.drhs(q, v, tau)
    return ca.Function("rhs_resistance", [q, v, tau], [out[0], out[1]], ["q", "v", "tau"], ["qdot", "vdot"])


def contact_function(model: BicycleModel, functions):
    """``(q, v, tau) -> c[6]``: the exact contact forces [N] as a ``casadi.Function``.

    ``c`` in the order of :data:`bike_pin.dynamics.CONTACT_ROWS` (normal rear, front;
    longitudinal rear, front; lateral rear, front): the third output of ``functions.drhs``, the
    constrained dynamics with this model's resistance, the same forces as
    :func:`bike_pin.contact_forces` (symbolic, so their derivatives are exact).
    """
    ca = casadi_module()
    q = ca.MX.sym("q", model.nq)
    v = ca.MX.sym("v", model.n_speeds)
    tau = ca.MX.sym("tau", model.n_tau)
    return ca.Function("contact", [q, v, tau], [functions.drhs(q, v, tau)[2]], ["q", "v", "tau"], ["c"])


def point_functions(model: BicycleModel, functions, compile: bool = True):
    """Per-point dynamics ``f(y, u) = (q_dot, v_dot)`` and constraints ``r(y) = f(q)`` for the NLP.

    ``y = (q, v)``; the dynamics are :func:`model_rhs` (with the model's resistance).  With
    ``compile`` (and a C compiler), the functions and
    exactly the derivatives IPOPT's exact-Hessian iteration needs (the
    Jacobian, the reverse sweep and its Jacobian, which is the Hessian of
    ``lambda^T f`` next to ``J^T``) are generated as C by CasADi, compiled
    once and cached (keyed by the serialized expressions); CasADi's own
    derivatives of the map of each point function then call this code.
    Without a compiler the interpreted expressions are used (same results,
    tens of times slower), with a warning.  With resistance, the resistance vector is an input
    of the compiled code (bound here): one build serves every resistance of a bicycle.
    """
    ca = casadi_module()
    nq, ns, nt = model.nq, model.n_speeds, model.n_tau
    y = ca.SX.sym("y", nq + ns)
    u = ca.SX.sym("u", nt)
    r = functions.holonomic(y[:nq])[0]
    hp = ca.Function("bkp_h", [y], [r], ["y"], ["r"])
    # a namespace whose own rhs already carries the resistance (the periodic gait's cruise_functions, with
    # the contact forces appended to vdot) has no parametric drhs: its rhs is the point function
    if not model.dissipative or getattr(functions, "parametric", None) is None:
        qd, vd = functions.rhs(y[:nq], y[nq:], u)
        fp = ca.Function("bkp_f", [y, u], [ca.vertcat(qd, vd)], ["y", "u"], ["f"])
        return tuple(_compiled(ca, [fp, hp], "points", compile))
    rv = ca.SX.sym("r", len(functions.r))
    out = functions.parametric["drhs"](y[:nq], y[nq:], u, ca.DM(functions.p), rv)
    fpr = ca.Function("bkp_fr", [y, u, rv], [ca.vertcat(out[0], out[1])], ["y", "u", "r"], ["f"])
    fpr, hp = _compiled(ca, [fpr, hp], "points", compile)
    return _bind_resistance(ca, fpr, functions.r, "bkp_f", model), hp


def contact_point_function(model: BicycleModel, functions, compile: bool = True):
    """Per-point contact forces ``c(y, u)`` [N] (:func:`contact_function`), compiled as :func:`point_functions`.

    The resistance vector is an input of the compiled code (one build per bicycle), bound here.
    """
    ca = casadi_module()
    nq, ns, nt = model.nq, model.n_speeds, model.n_tau
    y = ca.SX.sym("y", nq + ns)
    u = ca.SX.sym("u", nt)
    rv = ca.SX.sym("r", len(functions.r))
    c = functions.parametric["drhs"](y[:nq], y[nq:], u, ca.DM(functions.p), rv)[2]
    cpr = ca.Function("bkp_cr", [y, u, rv], [c], ["y", "u", "r"], ["c"])
    cpr = _compiled(ca, [cpr], "contact", compile)[0]
    return _bind_resistance(ca, cpr, functions.r, "bkp_c", model)


def _bind_resistance(ca, F, r, name: str, model: BicycleModel):
    """``F(y, u, r)`` as ``(y, u) -> F(y, u, r)`` with this resistance vector ``r`` fixed."""
    y = ca.MX.sym("y", model.nq + model.n_speeds)
    u = ca.MX.sym("u", model.n_tau)
    return ca.Function(name, [y, u], [F(y, u, ca.DM(np.asarray(r, dtype=float)))], ["y", "u"], [F.name_out(0)])


def _compiled(ca, fns: list, stem: str, compile: bool) -> list:
    """``fns`` and their derivatives as C, compiled once into the cache (:func:`point_functions`)."""
    if not compile:
        return fns
    import hashlib
    import os
    import shutil
    import subprocess
    import tempfile

    cc = shutil.which(os.environ.get("CC", "gcc")) or shutil.which("cc")
    if cc is None:
        warnings.warn("no C compiler found: the gait optimization runs on interpreted expressions (slow)",
                      RuntimeWarning, stacklevel=3)
        return fns
    key = hashlib.sha256(("".join(F.serialize() for F in fns) + ca.__version__).encode()).hexdigest()[:20]
    d = _cache_dir()
    lib = d / f"{stem}_{key}.so"
    if not lib.exists():
        d.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(dir=d) as tmp:
            cg = ca.CodeGenerator(f"{stem}.c", {"with_header": False})
            for F in fns:
                adj = F.reverse(1)
                for G in (F, F.jacobian(), adj, adj.jacobian()):
                    cg.add(G)
            cg.generate(tmp + os.sep)
            out = os.path.join(tmp, f"{stem}.so")
            run = subprocess.run([cc, "-O1", "-shared", "-fPIC", os.path.join(tmp, f"{stem}.c"), "-o", out, "-lm"],
                                 capture_output=True, text=True)
            if run.returncode != 0:
                warnings.warn(f"compiling the NLP point functions failed ({run.stderr.strip()[:200]}); "
                              "using interpreted expressions (slow)", RuntimeWarning, stacklevel=3)
                return fns
            os.replace(out, lib)  # atomic: concurrent builds of the same key cannot corrupt it
    return [ca.external(F.name(), str(lib)) for F in fns]


@functools.lru_cache(maxsize=8)
def radau_coefficients(degree: int = DEGREE):
    """Radau IIA points ``c`` (with 0 prepended) and the derivative matrix ``C``.

    ``C[j, r]`` is the derivative at point ``r`` of the Lagrange basis
    polynomial of point ``j`` (on the unit interval), so the collocation
    equations read ``sum_j C[j, r] y_j = h f(y_r)``, r = 1..d.
    """
    ca = casadi_module()
    tau = np.array([0.0] + list(ca.collocation_points(degree, "radau")))
    C = np.zeros((degree + 1, degree + 1))
    for j in range(degree + 1):
        p = np.poly1d([1.0])
        for r in range(degree + 1):
            if r != j:
                p *= np.poly1d([1.0, -tau[r]]) / (tau[j] - tau[r])
        dp = np.polyder(p)
        for r in range(degree + 1):
            C[j, r] = dp(tau[r])
    return tau, C


def lagrange_basis(tau: np.ndarray, s: float) -> np.ndarray:
    """The Lagrange basis over the points ``tau`` (an interval's start and Radau points) at fraction ``s``."""
    L = np.ones(len(tau))
    for j in range(len(tau)):
        for r in range(len(tau)):
            if r != j:
                L[j] *= (s - tau[r]) / (tau[j] - tau[r])
    return L


def friction_fractions(points: int, degree: int = DEGREE) -> np.ndarray:
    """Fractions of an interval in (0, 1] where the friction constraints hold, increasing.

    The Radau points tau_1..tau_d and ``points`` more evenly inside each gap between consecutive
    points of (0, tau_1, ..., tau_d): with 1, the midpoints.  The interval's start is the previous
    interval's last Radau point (the first interval's is the start of the run, constrained apart).
    """
    tau_c, _ = radau_coefficients(degree)
    inner = [a + (b - a) * j / (points + 1) for a, b in zip(tau_c[:-1], tau_c[1:]) for j in range(1, points + 1)]
    return np.sort(np.concatenate([tau_c[1:], inner]))


def state_indices(model: BicycleModel):
    """``(dep, ind, diff)``: indices in ``y = (q, v)``.

    Of the dependent coordinates (algebraic), the independent ones, and the differential states
    (the independent coordinates and all speeds).
    """
    nq, ns = model.nq, model.n_speeds
    dep = [model.idx[n] for n in DEPENDENT_CONFIG]
    ind = [i for i in range(nq) if i not in dep]
    diff = ind + list(range(nq, nq + ns))
    return dep, ind, diff


def forward_speed_row(model: BicycleModel) -> np.ndarray:
    """The forward speed as a row of the speeds: ``V = row @ v`` (:meth:`BicycleModel.forward_speed` is linear).

    The NLP's objective and end-speed bound take ``V(T)`` through it, so the one definition of
    the forward speed holds in the symbolic problem too.
    """
    return np.asarray(model.forward_speed(np.eye(model.n_speeds)), dtype=float)


# ---------------------------------------------------------------------------
# Trajectories
# ---------------------------------------------------------------------------
@dataclass
class Trajectory:
    """A collocated trajectory: state at every collocation point, torques at the nodes.

    Attributes
    ----------
    duration : float
        ``T`` [s].
    y0 : ndarray, shape (nq + n_speeds,)
        Initial state ``(q, v)``.
    Y : ndarray, shape (N * d, nq + n_speeds)
        State at the collocation points, interval by interval.
    U : ndarray, shape (N + 1, n_tau)
        Torques at the nodes [N m]; linear in between.
    """

    duration: float
    y0: np.ndarray
    Y: np.ndarray
    U: np.ndarray
    degree: int = DEGREE

    @property
    def N(self) -> int:
        return self.U.shape[0] - 1

    @property
    def h(self) -> float:
        return self.duration / self.N

    @property
    def t_nodes(self) -> np.ndarray:
        return np.linspace(0.0, self.duration, self.N + 1)

    @property
    def y_nodes(self) -> np.ndarray:
        """State at the nodes, shape (N + 1, nq + n_speeds)."""
        return np.vstack([self.y0, self.Y[self.degree - 1::self.degree]])

    def t_points(self) -> np.ndarray:
        """Times of the collocation points, shape (N * d,) [s]."""
        tau, _ = radau_coefficients(self.degree)
        return (np.arange(self.N)[:, None] * self.h + tau[1:][None, :] * self.h).ravel()

    def t_friction(self, points: int) -> np.ndarray:
        """Times [s] of the friction points after the start (:func:`friction_fractions`), shape (N * m,)."""
        s = friction_fractions(points, self.degree)
        return ((np.arange(self.N)[:, None] + s[None, :]) * self.h).ravel()

    def locate(self, t: float):
        """``(k, s)``: the interval ``k`` that holds ``t`` and the fraction ``s`` of it (clamped to [0, T])."""
        x = min(max(t / self.h, 0.0), float(self.N))
        k = min(int(x), self.N - 1)
        return k, x - k

    def u(self, t: float) -> np.ndarray:
        """Torques at ``t`` [N m] (piecewise linear)."""
        k, s = self.locate(t)
        return (1.0 - s) * self.U[k] + s * self.U[k + 1]

    def resample(self, nodes: int) -> Trajectory:
        """The same trajectory on ``nodes`` intervals: states from the collocation polynomials, torques linear.

        A coarse optimum as the warm start of a finer mesh (:attr:`OptimizeSettings.coarse_nodes
        <bike_pin.studies.optimal_gait.OptimizeSettings>`); ``y0`` is kept.
        """
        tau_c, _ = radau_coefficients(self.degree)
        h = self.duration / nodes
        tp = (np.arange(nodes)[:, None] * h + tau_c[1:][None, :] * h).ravel()
        Y = np.array([self.y(t) for t in tp])
        U = np.array([self.u(t) for t in np.linspace(0.0, self.duration, nodes + 1)])
        return Trajectory(self.duration, self.y0.copy(), Y, U, self.degree)

    def y(self, t: float) -> np.ndarray:
        """State at ``t`` from the collocation polynomial of its interval."""
        k, s = self.locate(t)
        tau, _ = radau_coefficients(self.degree)
        L = lagrange_basis(tau, s)
        start = self.y0 if k == 0 else self.Y[k * self.degree - 1]
        pts = np.vstack([start, self.Y[k * self.degree:(k + 1) * self.degree]])
        return L @ pts


def trajectory_from_run(model: BicycleModel, res, duration: float, nodes: int, limits,
                        degree: int = DEGREE) -> Trajectory:
    """Sample a simulated run at the collocation points (the warm start), its torques clipped at ``limits``."""
    if res.t[-1] < duration - 1e-9:
        raise OptimizeError(f"the warm-start run ends at {res.t[-1]:.3g} s, before T = {duration} s")
    tau_c, _ = radau_coefficients(degree)
    h = duration / nodes
    tp = (np.arange(nodes)[:, None] * h + tau_c[1:][None, :] * h).ravel()
    y = np.hstack([res.q, res.v])
    Y = np.column_stack([np.interp(tp, res.t, y[:, i]) for i in range(y.shape[1])])
    tn = np.linspace(0.0, duration, nodes + 1)
    U = np.column_stack([np.interp(tn, res.t, res.tau[:, i]) for i in range(res.tau.shape[1])])
    U = np.clip(U, -np.asarray(limits), np.asarray(limits))
    return Trajectory(duration, y[0].copy(), Y, U, degree)


def constraint_residuals(model: BicycleModel, traj: Trajectory, functions=None) -> dict[str, float]:
    """Largest collocation-defect and holonomic residuals of a trajectory (numerically)."""
    fns = dynamics_functions(model) if functions is None else functions
    rhs = model_rhs(model, fns)
    N, d = traj.N, traj.degree
    nq = model.nq
    dep, ind, diff = state_indices(model)
    tau_c, C = radau_coefficients(d)
    worst_dyn = 0.0
    worst_hol = 0.0
    for k in range(N):
        start = traj.y0 if k == 0 else traj.Y[k * d - 1]
        pts = np.vstack([start, traj.Y[k * d:(k + 1) * d]])
        for r in range(1, d + 1):
            t = (k + tau_c[r]) * traj.h
            u = traj.u(t)
            qd, vd = rhs(pts[r, :nq], pts[r, nq:], u)
            f = np.concatenate([np.asarray(qd).ravel(), np.asarray(vd).ravel()])
            lhs = C[:, r] @ pts
            worst_dyn = max(worst_dyn, float(np.max(np.abs((lhs / traj.h - f)[diff]))))
            rr = np.asarray(fns.holonomic(pts[r, :nq])[0]).ravel()
            worst_hol = max(worst_hol, float(np.max(np.abs(rr))))
    return {"dynamics": worst_dyn, "holonomic": worst_hol}


__all__ = ["DEGREE", "Trajectory", "casadi_module", "constraint_residuals", "contact_function",
           "contact_point_function", "dynamics_functions", "forward_speed_row", "friction_fractions",
           "lagrange_basis", "model_rhs", "point_functions",
           "radau_coefficients", "state_indices", "trajectory_from_run"]
