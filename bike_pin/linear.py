"""Linear model about upright, straight-ahead motion (Eq. 10) and its stability.

``M q_ddot + v C1 q_dot + (K0 + v^2 K2) q = B tau`` for
``q = (phi_r, psi_r, delta[, rho])``, forward speed ``v`` [m/s] (rear wheel
spinning at ``psi_r_dot = -v / R_rw``).  ``K0`` includes gravity.

The matrices are derived from the nonlinear reduced dynamics (Eq. 9):
``M = M~`` at upright and ``B = B~``; ``C~`` is exactly quadratic and ``N~``
independent of the speeds, so ``C1 = dC~/dv`` and ``K2 = dC~/dq`` at
``v = 1 m/s`` and ``K0 = dN~/dq`` hold exactly.  Two routes differentiate
the residual ``C~ + N~`` along the constraint manifold:

* ``"exact"`` (compiled backend): CasADi's algorithmic derivatives of the
  generated expressions (:func:`bike_pin.compiled.casadi_functions`); the
  dependent coordinates follow the independent ones through the implicit
  function theorem on the holonomic constraints,
  ``dq_dep/dq_d = -(df/dq_dep)^{-1} df/dq_d``;
* ``"finite-difference"``: central differences with one Richardson
  extrapolation (error O(h^4)); every perturbed configuration is completed
  by Newton's method on the holonomic constraints.  Kept as the
  cross-check of the exact route and for the numpy backend.

Sign conventions (seed frame, x forward, y left, z up): positive roll
``phi_r`` and lean ``rho`` tilt to the left; positive steer ``delta`` turns
the front wheel to the right; forward motion has ``psi_r_dot < 0``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import List, Optional, Sequence, Tuple

import numpy as np

from .contracts import check_speed
from .dynamics import reduced_terms
from .kinematics import project_configuration, reference_configuration
from .model import BicycleModel, ModelError

#: Finite-difference step for the configuration derivatives [rad]; with one
#: Richardson step the truncation error is ~h^4 ~ 1e-12, round-off ~eps/h.
FD_STEP = 2e-3
#: Largest finite-difference step accepted [rad]: beyond, the linearization is no longer local.
FD_STEP_MAX = 0.1


@dataclass(frozen=True)
class LinearModel:
    """Eq. 10 matrices of a model, in the order ``names``.

    Attributes
    ----------
    names : tuple of str
        ``(phi_r, psi_r, delta[, rho])``.
    M, C1, K0, K2 : ndarray, shape (n, n)
        Mass [kg m^2], velocity [kg m], stiffness [N m] and speed-squared
        stiffness [kg] matrices.
    B : ndarray, shape (n, n_tau)
        Input matrix for ``(tau_delta[, tau_rho])``.
    tau_names : tuple of str
    """

    names: Tuple[str, ...]
    M: np.ndarray
    C1: np.ndarray
    K0: np.ndarray
    K2: np.ndarray
    B: np.ndarray
    tau_names: Tuple[str, ...]

    def index(self, name: str) -> int:
        return self.names.index(name)

    def state_space(self, speed: float, include_cyclic: bool = True):
        """First-order system ``x_dot = A x + B u`` with ``x = (q, q_dot)``.

        Parameters
        ----------
        speed : float
            Forward speed [m/s], within ``+-bike_pin.contracts.SPEED_LIMIT``.
        include_cyclic : bool
            If False, drop ``psi_r`` and ``psi_r_dot``: ``psi_r`` is cyclic
            and its speed decouples at upright, so both only add zero
            eigenvalues.

        Returns
        -------
        A : ndarray, shape (2m, 2m)
        B : ndarray, shape (2m, n_tau)
        names : list of str
            State names, ``q`` entries then ``<name>_dot``.
        """
        speed = check_speed(speed)
        keep = list(range(len(self.names)))
        if not include_cyclic:
            keep = [i for i, n in enumerate(self.names) if n != "psi_r"]
        ix = np.ix_(keep, keep)
        M = self.M[ix]
        C = speed * self.C1[ix]
        K = self.K0[ix] + speed ** 2 * self.K2[ix]
        Bq = self.B[keep]
        m = len(keep)
        A = np.zeros((2 * m, 2 * m))
        A[:m, m:] = np.eye(m)
        A[m:, :m] = -np.linalg.solve(M, K)
        A[m:, m:] = -np.linalg.solve(M, C)
        B = np.zeros((2 * m, Bq.shape[1]))
        B[m:] = np.linalg.solve(M, Bq)
        names = [self.names[i] for i in keep]
        return A, B, names + [n + "_dot" for n in names]

    def eigenvalues(self, speed: float, include_cyclic: bool = True) -> np.ndarray:
        """Eigenvalues of the first-order system at ``speed``, sorted by real part [1/s]."""
        A, _, _ = self.state_space(speed, include_cyclic)
        ev = np.linalg.eigvals(A)
        return ev[np.lexsort((ev.imag, ev.real))]

    def cyclic_coupling(self) -> float:
        """Largest coupling of ``psi_r`` to the other coordinates (relative); ~0 at upright."""
        i = self.index("psi_r")
        others = [j for j in range(len(self.names)) if j != i]
        num = max(np.max(np.abs(X[i, others])) + np.max(np.abs(X[others, i]))
                  for X in (self.M, self.C1, self.K0, self.K2))
        return float(num / max(np.max(np.abs(self.M)), 1e-300))

    def to_dict(self) -> dict:
        return {
            "coordinates": list(self.names),
            "M": self.M.tolist(), "C1": self.C1.tolist(), "K0": self.K0.tolist(),
            "K2": self.K2.tolist(), "B": self.B.tolist(), "inputs": list(self.tau_names),
        }


def _speeds(model: BicycleModel, speed: float) -> np.ndarray:
    v = np.zeros(model.n_speeds)
    v[model.v_names.index("psi_r")] = -speed / model.params.rear_wheel.radius
    return v


#: Routes of :func:`linearize`.
LINEARIZATION_METHODS = ("exact", "finite-difference")


def linearize(model: BicycleModel, speed: float = 0.0, step: float = FD_STEP,
              method: Optional[str] = None) -> LinearModel:
    """Eq. 10 about upright straight-ahead motion, from the nonlinear model.

    Parameters
    ----------
    model : BicycleModel
    speed : float
        Unused by the matrices (they are speed independent); accepted so that
        ``linearize(model, v).eigenvalues(v)`` reads naturally.  Checked as every
        speed is (within ``+-bike_pin.contracts.SPEED_LIMIT`` [m/s]).
    step : float
        Finite-difference step [rad] (``method="finite-difference"``), in ``(0, FD_STEP_MAX]``.
    method : {"exact", "finite-difference"}, optional
        Default: exact where the model has the compiled backend.

    Returns
    -------
    LinearModel
    """
    check_speed(speed)
    if isinstance(step, bool) or not isinstance(step, (int, float, np.floating)) or not 0 < step <= FD_STEP_MAX:
        raise ModelError(f"step must be a number in (0, {FD_STEP_MAX:g}] rad, got {step!r}")
    if method is None:
        method = "exact" if model.compiled is not None else "finite-difference"
    if method not in LINEARIZATION_METHODS:
        raise ModelError(f"unknown linearization method {method!r}; valid: {', '.join(LINEARIZATION_METHODS)}")
    if method == "exact":
        return _linearize_exact(model)
    data = model.create_data()
    q0 = reference_configuration(model)
    n = model.n_speeds
    v1 = _speeds(model, 1.0)  # 1 m/s: C1 = dC~/dv, K2 = dC~/dq there
    t0 = reduced_terms(model, data, q0, np.zeros(n))
    M = t0.M_tilde.copy()
    B = t0.B_tilde.copy()

    def at_q(dq: np.ndarray):
        q = q0.copy()
        q[model.idx_d] += dq
        q = project_configuration(model, data, q, polish=True)
        t = reduced_terms(model, data, q, v1)
        return t.C_tilde.copy(), t.N_tilde.copy()

    def at_v(dv: np.ndarray):
        return reduced_terms(model, data, q0, v1 + dv).C_tilde.copy()

    def central(fun, j, h):
        e = np.zeros(n)
        e[j] = h
        fp, fm = fun(e), fun(-e)
        if isinstance(fp, tuple):
            return tuple((a - b) / (2 * h) for a, b in zip(fp, fm))
        return (fp - fm) / (2 * h)

    def richardson(fun, j):
        d1 = central(fun, j, step)
        d2 = central(fun, j, step / 2)
        if isinstance(d1, tuple):
            return tuple((4 * b - a) / 3 for a, b in zip(d1, d2))
        return (4 * d2 - d1) / 3

    K0 = np.zeros((n, n))
    K2 = np.zeros((n, n))
    C1 = np.zeros((n, n))
    for j in range(n):
        dC, dN = richardson(at_q, j)
        K2[:, j] = dC
        K0[:, j] = dN
        # C~ is a quadratic form in v: the central difference is exact
        C1[:, j] = central(at_v, j, 1e-2)
    return LinearModel(names=model.v_names, M=M, C1=C1, K0=K0, K2=K2, B=B, tau_names=model.tau_names)


def _linearize_exact(model: BicycleModel) -> LinearModel:
    """Eq. 10 from the algorithmic derivatives of the compiled expressions."""
    if model.compiled is None:
        raise ModelError("the exact linearization needs the compiled backend (build_model(..., backend='compiled'))")
    import casadi as ca

    from .kinematics import DEPENDENT_CONFIG

    fns = model.compiled.casadi_functions()
    nq, n = model.nq, model.n_speeds
    qs, vs = ca.MX.sym("q", nq), ca.MX.sym("v", n)
    _, Mt, bias, Bt = fns.terms(qs, vs)
    r, _ = fns.holonomic(qs)
    lin = ca.Function("lin", [qs, vs], [Mt, Bt, ca.jacobian(bias, qs), ca.jacobian(bias, vs), ca.jacobian(r, qs)])
    q0 = reference_configuration(model)
    v1 = _speeds(model, 1.0)
    M, B, Jq0, _, Jr = (np.array(x) for x in lin(q0, np.zeros(n)))
    _, _, Jq1, Jv1, _ = (np.array(x) for x in lin(q0, v1))
    # q(q_d) on the manifold: dq_dep/dq_d = -(df/dq_dep)^{-1} df/dq_d, the rest fixed
    dep = [model.idx[c] for c in DEPENDENT_CONFIG]
    Q = np.zeros((nq, n))
    Q[model.idx_d, np.arange(n)] = 1.0
    Q[dep] = -np.linalg.solve(Jr[:, dep], Jr[:, model.idx_d])
    K0 = Jq0 @ Q
    K2 = Jq1 @ Q - K0
    return LinearModel(names=model.v_names, M=M, C1=Jv1, K0=K0, K2=K2, B=B, tau_names=model.tau_names)


def eigenvalue_sweep(lin: LinearModel, speeds: Sequence[float], include_cyclic: bool = False) -> np.ndarray:
    """Eigenvalues at each speed, shape (len(speeds), 2m), each row sorted by real part."""
    return np.array([lin.eigenvalues(v, include_cyclic) for v in speeds])


def max_real_part(lin: LinearModel, speed: float) -> float:
    """Largest real part of the (non-cyclic) eigenvalues at ``speed`` [1/s]."""
    return float(np.max(lin.eigenvalues(speed, include_cyclic=False).real))


def stable_intervals(fun, speeds: Sequence[float], xtol: float = 1e-10) -> List[List[Optional[float]]]:
    """Speed intervals where ``fun(v) < 0`` (``fun``: largest real part).

    The sign changes on the grid ``speeds`` are refined by Brent's method to
    ``xtol`` [m/s]; an interval that is still stable at an end of the grid
    gets ``None`` there.
    """
    from scipy.optimize import brentq

    speeds = np.asarray(speeds, dtype=float)
    vals = np.array([fun(v) for v in speeds])
    stable = vals < 0
    out: List[List[Optional[float]]] = []
    lo: Optional[float] = None if stable[0] else None
    inside = bool(stable[0])
    start: Optional[float] = None
    for i in range(1, len(speeds)):
        if stable[i] != stable[i - 1]:
            root = brentq(fun, speeds[i - 1], speeds[i], xtol=xtol, rtol=4 * np.finfo(float).eps)
            if stable[i]:
                start = root
                inside = True
            else:
                out.append([start, root])
                start = None
                inside = False
    if inside:
        out.append([start, None])
    return out


# ---------------------------------------------------------------------------
# Modes tracked across speed, their zero crossings and the stable intervals
# ---------------------------------------------------------------------------
#: Deepest bisection of a speed step while tracking eigenvalues (a step of 0.5 m/s is cut to
#: ~2 mm/s at most); below that the nearest-neighbour assignment is taken as it is.
TRACK_MAX_DEPTH = 8
#: A step is ambiguous when an eigenvalue's nearest successor is not at least this much nearer
#: than its second nearest: the step is then bisected.
TRACK_AMBIGUITY = 0.5

#: Names of the open-loop modes (Meijaard et al. 2007, Sec. 7; the rider's lean mode when there is one).
MODE_NAMES = ("weave", "capsize", "caster", "lean")


@dataclass(frozen=True)
class ModeSweep:
    """Eigenvalues tracked across speed as continuous branches (modes).

    Attributes
    ----------
    speeds : ndarray, shape (N,)
        [m/s].
    branches : ndarray, shape (N, n), complex
        Column ``j`` is one eigenvalue followed continuously in speed [1/s].
    names : tuple of str, length n
        Mode of each branch (``weave``, ``capsize``, ``caster``, ``lean``, or
        ``mode k`` where no name applies); a complex pair shares its name.
    crossings : list of dict
        Zero crossings of a branch's real part: ``speed`` [m/s] (refined by
        Brent's method), ``mode``, ``branch``, ``direction`` (``"stabilizes"``
        when the real part turns negative with increasing speed, else
        ``"destabilizes"``).
    stable_intervals : list of [lo, hi]
        Speeds where every real part is negative; ``None`` for an end that is
        still stable at the end of the grid.
    """

    speeds: np.ndarray
    branches: np.ndarray
    names: Tuple[str, ...]
    crossings: List[dict]
    stable_intervals: List[List[Optional[float]]]

    def modes(self) -> List[dict]:
        """One entry per branch: ``name`` and ``eigenvalues`` ``[[re, im], ...]`` per speed."""
        return [{"name": self.names[j], "eigenvalues": [[float(e.real), float(e.imag)] for e in self.branches[:, j]]}
                for j in range(self.branches.shape[1])]

    def critical_speeds(self) -> dict:
        """Mode name -> sorted speeds where its real part crosses zero [m/s]."""
        out: dict = {}
        for c in self.crossings:
            lst = out.setdefault(c["mode"], [])
            if not any(abs(c["speed"] - s) < 1e-8 for s in lst):
                lst.append(c["speed"])
        return {k: sorted(v) for k, v in out.items()}


def _assign(prev: np.ndarray, new: np.ndarray):
    """Order ``new`` to follow ``prev`` (minimum total distance); also report whether it was ambiguous."""
    from scipy.optimize import linear_sum_assignment

    dist = np.abs(prev[:, None] - new[None, :])
    rows, cols = linear_sum_assignment(dist)
    order = cols[np.argsort(rows)]
    d1 = dist[np.arange(len(prev)), order]
    srt = np.sort(dist, axis=1)
    d2 = srt[:, 1] if dist.shape[1] > 1 else np.full(len(prev), np.inf)
    scale = max(1.0, float(np.max(np.abs(new))))
    # a degenerate successor (two equal eigenvalues) is no ambiguity: either choice is the same value
    degenerate = np.abs(d2 - srt[:, 0]) <= 1e-9 * scale
    ambiguous = bool(np.any((d1 > TRACK_AMBIGUITY * d2) & ~degenerate & (d1 > 1e-12 * scale)))
    return new[order], ambiguous


def track_eigenvalues(eig, speeds: Sequence[float], max_depth: int = TRACK_MAX_DEPTH) -> np.ndarray:
    """Eigenvalues at ``speeds`` ordered into continuous branches.

    Parameters
    ----------
    eig : callable ``v -> ndarray (n,)``
        Eigenvalues at speed ``v`` [1/s], any order.
    speeds : array_like, shape (N,)
        Increasing speeds [m/s].

    Returns
    -------
    ndarray, shape (N, n), complex
        Row ``k`` holds the eigenvalues at ``speeds[k]``, column ``j`` one branch:
        each step is matched to the previous one by minimum total distance
        and bisected (up to ``max_depth`` times) while that match is ambiguous.
    """
    speeds = np.asarray(speeds, dtype=float)
    first = np.asarray(eig(speeds[0]), dtype=complex)
    first = first[np.lexsort((first.imag, first.real))]
    out = [first]

    def step(va, ea, vb, depth):
        eb, amb = _assign(ea, np.asarray(eig(vb), dtype=complex))
        if amb and depth < max_depth:
            vm = 0.5 * (va + vb)
            em = step(va, ea, vm, depth + 1)
            return step(vm, em, vb, depth + 1)
        return eb

    for k in range(1, speeds.size):
        out.append(step(speeds[k - 1], out[-1], speeds[k], 0))
    return np.array(out)


def _branch_function(eig, va, ea, vb, eb):
    """Real part of the eigenvalue at ``v`` nearest to the branch's straight path from ``ea`` to ``eb``."""
    def f(v):
        s = (v - va) / (vb - va) if vb != va else 0.0
        target = ea + s * (eb - ea)
        e = np.asarray(eig(v), dtype=complex)
        return float(e[np.argmin(np.abs(e - target))].real)

    return f


def name_modes(lin: "LinearModel", speed: float, values: np.ndarray) -> Tuple[str, ...]:
    """Names of the open-loop eigenvalues ``values`` at ``speed`` from their eigenvectors.

    Rules (Meijaard et al. 2007, Sec. 7, extended by the rider): the pair
    whose eigenvectors move the rider's lean ``rho`` most (relative to the
    other angles) is the rider's ``lean`` mode; of the others, an
    oscillatory pair is the ``weave``, the most negative real eigenvalue
    the ``caster`` (steer dominated, fast) and the remaining real one the
    ``capsize`` (roll dominated, slow).  Meaningful at speeds where the
    weave oscillates (above ~1 m/s for common bicycles).

    Parameters
    ----------
    values : ndarray, shape (n,)
        Eigenvalues of ``lin.state_space(speed, include_cyclic=False)``.
    """
    A, _, names = lin.state_space(speed, include_cyclic=False)
    m = len(names) // 2
    w, V = np.linalg.eig(A)
    idx = [int(np.argmin(np.abs(w - x))) for x in values]
    out = [""] * len(values)
    free = list(range(len(values)))
    if "rho" in names:
        ir = names.index("rho")
        share = [np.abs(V[ir, idx[j]]) / max(np.linalg.norm(V[:m, idx[j]]), 1e-300) for j in free]
        for j in sorted(free, key=lambda j: -share[j])[:2]:
            out[j] = "lean"
        free = [j for j in free if not out[j]]
    cplx = [j for j in free if abs(values[j].imag) > 1e-9 * max(1.0, abs(values[j]))]
    if cplx:
        for j in sorted(cplx, key=lambda j: -abs(values[j].imag))[:2]:
            out[j] = "weave"
        free = [j for j in free if not out[j]]
    reals = sorted(free, key=lambda j: values[j].real)
    if len(reals) >= 1 and len(values) - len(free) >= 2:
        out[reals[0]] = "caster"
        if len(reals) >= 2:
            out[reals[-1]] = "capsize"
    k = 1
    for j in range(len(out)):
        if not out[j]:
            out[j] = f"mode {k}"
            k += 1
    return tuple(out)


def mode_sweep(eig, speeds: Sequence[float], names: Optional[Sequence[str]] = None,
               xtol: float = 1e-10) -> ModeSweep:
    """Modes tracked across ``speeds``, their zero crossings and the stable intervals.

    Unlike :func:`stable_intervals` (sign changes of the largest real part
    on the grid), every branch's real part is examined: a sign change
    between two grid speeds is refined by Brent's method, and a branch whose
    real part has a local extremum near a grid speed is searched for a dip
    through zero between its neighbours (``minimize_scalar``), so a stable
    window narrower than the grid step (the Browser's 4.21-4.34 m/s on a
    0.5 m/s grid) is found.  The stability of each piece between crossings
    is decided by the largest real part at its midpoint.

    Parameters
    ----------
    eig : callable ``v -> ndarray (n,)``
        Eigenvalues at speed ``v`` [1/s].
    speeds : array_like, shape (N,), N >= 2
        Increasing speeds [m/s].
    names : sequence of str, optional
        Name of each branch (``track_eigenvalues`` order); default ``mode k``.
    xtol : float
        Tolerance of the refined speeds [m/s].

    Returns
    -------
    ModeSweep
    """
    from scipy.optimize import brentq, minimize_scalar

    speeds = np.asarray(speeds, dtype=float)
    if speeds.ndim != 1 or speeds.size < 2 or np.any(np.diff(speeds) <= 0):
        raise ValueError("mode_sweep needs at least two increasing speeds")
    B = track_eigenvalues(eig, speeds)
    n = B.shape[1]
    names = tuple(names) if names is not None else tuple(f"mode {j + 1}" for j in range(n))
    re = B.real
    roots: List[dict] = []

    def add_root(v, j, direction):
        roots.append({"speed": float(v), "mode": names[j], "branch": j, "direction": direction})

    def refine(f, a, b):
        return brentq(f, a, b, xtol=xtol, rtol=4 * np.finfo(float).eps)

    for j in range(n):
        for k in range(1, speeds.size):
            a, b = speeds[k - 1], speeds[k]
            fa, fb = re[k - 1, j], re[k, j]
            if (fa < 0) != (fb < 0):
                f = _branch_function(eig, a, B[k - 1, j], b, B[k, j])
                ga, gb = f(a), f(b)
                if (ga < 0) != (gb < 0):
                    add_root(refine(f, a, b), j, "stabilizes" if fb < 0 else "destabilizes")
        # a dip through zero and back within one or two grid steps
        for k in range(1, speeds.size - 1):
            lo, mid, hi = re[k - 1, j], re[k, j], re[k + 1, j]
            is_min = mid >= 0 and mid <= lo and mid <= hi and lo >= 0 and hi >= 0
            is_max = mid < 0 and mid >= lo and mid >= hi and lo < 0 and hi < 0
            if not (is_min or is_max):
                continue
            a, b = speeds[k - 1], speeds[k + 1]
            f = _branch_function(eig, a, B[k - 1, j], b, B[k + 1, j])
            sgn = 1.0 if is_min else -1.0
            opt = minimize_scalar(lambda v: sgn * f(v), bounds=(a, b), method="bounded",
                                  options={"xatol": 1e-9})
            ve, fe = float(opt.x), f(float(opt.x))
            if (fe < 0) != (mid < 0):
                add_root(refine(f, a, ve), j, "stabilizes" if is_min else "destabilizes")
                add_root(refine(f, ve, b), j, "destabilizes" if is_min else "stabilizes")
    roots.sort(key=lambda r: (r["speed"], r["branch"]))

    def max_re(v):
        return float(np.max(np.asarray(eig(v)).real))

    cuts = sorted({speeds[0], speeds[-1], *[r["speed"] for r in roots]})
    merged: List[List[float]] = []
    for a, b in zip(cuts[:-1], cuts[1:]):
        if b - a <= 0:
            continue
        if max_re(0.5 * (a + b)) < 0:
            if merged and abs(merged[-1][1] - a) <= 10 * xtol:
                merged[-1][1] = b
            else:
                merged.append([a, b])
    intervals: List[List[Optional[float]]] = [
        [None if lo == speeds[0] and max_re(speeds[0]) < 0 else lo,
         None if hi == speeds[-1] and max_re(speeds[-1]) < 0 else hi] for lo, hi in merged]
    return ModeSweep(speeds=speeds, branches=B, names=names, crossings=roots, stable_intervals=intervals)


def open_loop_mode_sweep(lin: "LinearModel", speeds: Sequence[float], name_speed: Optional[float] = None,
                         xtol: float = 1e-10) -> ModeSweep:
    """:func:`mode_sweep` of the open loop with the modes named (:func:`name_modes`).

    The branches are named at ``name_speed`` (default: the larger of the
    grid's top speed and 6 m/s, where the weave of common bicycles
    oscillates and capsize and caster are real), tracked there from the
    top of the grid if it lies beyond it.
    """
    speeds = np.asarray(speeds, dtype=float)

    def eig(v):
        return lin.eigenvalues(v, include_cyclic=False)

    top = float(speeds[-1])
    v_name = max(top, 6.0) if name_speed is None else float(name_speed)
    if v_name > top:
        ext = np.concatenate([speeds, np.linspace(top, v_name, 41)[1:]])
        tracked = track_eigenvalues(eig, ext)
        at_name = tracked[-1]
    else:
        tracked = track_eigenvalues(eig, speeds)
        k = int(np.argmin(np.abs(speeds - v_name)))
        v_name, at_name = float(speeds[k]), tracked[k]
    names = name_modes(lin, v_name, at_name)
    return mode_sweep(eig, speeds, names=names, xtol=xtol)
