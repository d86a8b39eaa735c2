"""Simulation of the reduced dynamics, in the manner of ``scipy.integrate.solve_ivp``.

The state is ``y = (q, v)``: all ``nq`` coordinates and the independent
speeds.  Each right-hand side evaluation first projects ``q`` on the
holonomic constraint manifold (Newton's method on the five dependent
coordinates, one iteration from the integrated guess), then evaluates
Eq. 9 there; ``q_dot = Gamma(q) v`` keeps the nonholonomic constraints.
The stored trajectory is the projected one.

Integration runs step by step with SciPy's ``OdeSolver`` classes (chosen
by name), so a run can report progress, stop on events (a fall, a
controller's own terminal condition), switch controllers at given times
(the solver restarts at each switch: a segment boundary) and keep what it
has computed when interrupted with Ctrl-C (or SIGTERM under
:class:`signals_as_interrupts`).

Every end of a run is a status, never an exception: ``finished``, ``fell``
or another terminal event, ``singular``, ``failed`` (any exception inside
the integration, with its message) and ``interrupted``; an unfinished run
records the segment that was running and its evaluations.  Arguments are
checked before any work (:class:`SimulationError`).
"""
from __future__ import annotations

import json
import os
import tempfile
import time
from dataclasses import dataclass, field
from typing import Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np
from scipy import integrate
from scipy.optimize import brentq

from .dynamics import energy, projected_state, reduced_terms_unchecked, rhs_jacobian
from .jsonable import to_jsonable
from .kinematics import (HOLONOMIC_TOL, max_holonomic_residual, project_configuration,
                         project_configuration_unchecked)
from .model import BicycleModel, ModelError
from .nullspace import SingularConstraintError

#: Integrators available by name (SciPy's explicit and implicit solvers).
METHODS = {"DOP853": integrate.DOP853, "RK45": integrate.RK45, "RK23": integrate.RK23,
           "Radau": integrate.Radau, "BDF": integrate.BDF, "LSODA": integrate.LSODA}

#: Default roll angle past which the bicycle counts as fallen [rad].
FALL_ANGLE = 1.0
#: Residual below which the integrated configuration is used as is [m, -].
PROJECTION_TOL = 1e-13


#: Most output samples a run may store (t_end / dt_out): bounds its memory (~1 kB a sample).
MAX_SAMPLES = 2_000_000


class SimulationError(ModelError):
    """Bad simulation input."""


class Interrupted(KeyboardInterrupt):
    """A termination signal turned into an interrupt (see :func:`signals_as_interrupts`).

    A run stopped by it ends with status ``"interrupted"``, as with Ctrl-C,
    and keeps what it computed.
    """

    def __init__(self, signum: int):
        import signal

        super().__init__(signal.Signals(signum).name)
        self.signum = signum
        self.signame = signal.Signals(signum).name


class signals_as_interrupts:
    """Context manager: raise :class:`Interrupted` on SIGINT, SIGTERM and SIGHUP (main thread only).

    Used by the CLI so that ``kill PID`` stops a run as Ctrl-C does: the
    computed part is kept and saved.  ``received`` holds the first signal
    number that arrived (or None).  Restores the previous handlers on exit.
    """

    def __init__(self, signums=None):
        import signal

        if signums is None:
            signums = [signal.SIGINT, signal.SIGTERM] + ([signal.SIGHUP] if hasattr(signal, "SIGHUP") else [])
        self.signums = list(signums)
        self.received: Optional[int] = None
        self._old: dict = {}

    def _handler(self, signum, frame):
        if self.received is None:
            self.received = signum
        raise Interrupted(signum)

    def __enter__(self):
        import signal
        import threading

        if threading.current_thread() is threading.main_thread():
            for sn in self.signums:
                self._old[sn] = signal.signal(sn, self._handler)
        return self

    def __exit__(self, *exc):
        import signal

        for sn, h in self._old.items():
            signal.signal(sn, h)
        self._old.clear()
        return False


def _check_positive(name: str, value, low: float = 0.0, high: float = float("inf")) -> float:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise SimulationError(f"{name} must be a number, got {value!r}")
    v = float(value)
    if not (np.isfinite(v) and low < v <= high):
        raise SimulationError(f"{name} must be in ({low:g}, {high:g}], got {value!r}")
    return v


class _Stop(Exception):
    def __init__(self, status: str, message: str):
        super().__init__(message)
        self.status = status
        self.message = message


@dataclass
class TerminalEvent:
    """A terminal condition: the run stops where ``fun(t, q, v)`` changes sign.

    Attributes
    ----------
    name : str
        Status the run ends with (``"fell"``, ``"steer_singular"``...).
    fun : callable ``(t, q, v) -> float``
    message : str
        Human-readable reason, formatted with ``t``.
    """

    name: str
    fun: Callable[[float, np.ndarray, np.ndarray], float]
    message: str = "event {name} at t = {t:.6g} s"


@dataclass
class Segment:
    """Run ``law`` until ``t_end`` [s] (``law(t, q, v, terms) -> tau`` or None for no input)."""

    t_end: float
    law: Optional[Callable] = None
    name: str = ""


@dataclass
class SimulationResult:
    """Result of :func:`simulate` (cf. ``scipy.integrate.OdeResult``).

    Attributes
    ----------
    t : ndarray, shape (N,)
        Output times [s].
    q : ndarray, shape (N, nq)
        Coordinates (seed order, projected on the holonomic constraints).
    v : ndarray, shape (N, n_speeds)
        Independent speeds [rad/s].
    qdot : ndarray, shape (N, nq)
        ``Gamma(q) v``.
    tau : ndarray, shape (N, n_tau)
        Inputs applied [N m].
    energy : ndarray, shape (N,)
        ``T + V`` [J].
    work : ndarray, shape (N,)
        Work done by the inputs since the start, integrated with the state
        (``W_dot = tau_delta delta_dot + tau_rho rho_dot``) [J]; the rolling
        constraints do no work, so ``energy - energy[0] == work``.
    holonomic_residual : ndarray, shape (N,)
        ``max |f(q)|`` of the stored configuration [m, -].
    nonholonomic_residual : ndarray, shape (N,)
        ``max |A_nh(q) q_dot|`` [m/s].
    projection_correction : float
        Largest change Newton's projection made to an integrated
        configuration (the drift the projection removed) [m, rad].
    status : str
        ``"finished"``, ``"fell"``, ``"interrupted"``, ``"singular"``,
        ``"failed"`` or a controller's event name (exit statuses of the CLI:
        0, 1, 130/143, 1, 3, 1).
    message : str
    success : bool
        True if the run reached its final time.
    t_event : float or None
        Time of the terminal event.
    rhs_evaluations : int
    wall_time_s : float
    segments : list of (name, t_start, t_end)
    q_names, v_names, tau_names : tuple of str
    meta : dict
        Scenario settings (JSON-serializable).
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    qdot: np.ndarray
    tau: np.ndarray
    energy: np.ndarray
    work: np.ndarray
    holonomic_residual: np.ndarray
    nonholonomic_residual: np.ndarray
    projection_correction: float
    status: str
    message: str
    success: bool
    t_event: Optional[float]
    rhs_evaluations: int
    wall_time_s: float
    segments: List[Tuple[str, float, float]]
    q_names: Tuple[str, ...]
    v_names: Tuple[str, ...]
    tau_names: Tuple[str, ...]
    meta: Dict = field(default_factory=dict)

    def coord(self, name: str) -> np.ndarray:
        """Time series of a coordinate by name, shape (N,)."""
        return self.q[:, self.q_names.index(name)]

    def speed(self, name: str) -> np.ndarray:
        """Time series of an independent speed by name, shape (N,)."""
        return self.v[:, self.v_names.index(name)]

    def build_model(self):
        """Rebuild the :class:`~bike_pin.model.BicycleModel` of this run.

        From the full parameter set stored in ``meta["params_set"]`` (every
        run records it), else from the preset named by ``meta["params"]``.
        """
        from .model import build_model
        from .params import params_from_dict

        meta = self.meta or {}
        if "params_set" in meta:
            return build_model(params_from_dict(meta["params_set"]))
        return build_model(meta.get("params", "seed"))

    def save(self, path) -> None:
        """Write an ``.npz`` file atomically (temporary file, then rename)."""
        arrays = dict(
            t=self.t, q=self.q, v=self.v, qdot=self.qdot, tau=self.tau, energy=self.energy, work=self.work,
            holonomic_residual=self.holonomic_residual, nonholonomic_residual=self.nonholonomic_residual,
            q_names=np.array(self.q_names), v_names=np.array(self.v_names),
            tau_names=np.array(self.tau_names),
        )
        info = dict(status=self.status, message=self.message, success=self.success,
                    t_event=self.t_event, rhs_evaluations=self.rhs_evaluations,
                    wall_time_s=self.wall_time_s, segments=self.segments,
                    projection_correction=self.projection_correction, meta=self.meta)
        arrays["info"] = np.array(json.dumps(info))
        atomic_write(path, lambda f: np.savez_compressed(f, **arrays))

    @classmethod
    def load(cls, path) -> "SimulationResult":
        """Read a file written by :meth:`save`."""
        with np.load(path, allow_pickle=False) as z:
            info = json.loads(str(z["info"]))
            kw = {k: z[k] for k in ("t", "q", "v", "qdot", "tau", "energy", "holonomic_residual",
                                    "nonholonomic_residual")}
            # files written before the input work was recorded have no 'work'
            kw["work"] = z["work"] if "work" in z.files else np.full(kw["t"].shape, np.nan)
            names = {k: tuple(str(x) for x in z[k]) for k in ("q_names", "v_names", "tau_names")}
        _check_loaded(kw, names, info)
        info["segments"] = [tuple(s) for s in info["segments"]]
        return cls(**kw, **names, **info)


class ResultFileError(ValueError):
    """A run file whose arrays or info do not fit together."""


_INFO_KEYS = ("status", "message", "success", "t_event", "rhs_evaluations", "wall_time_s", "segments",
              "projection_correction", "meta")


def _check_loaded(kw: dict, names: dict, info) -> None:
    """Shapes and keys of a loaded run: every array has one row per time stamp."""
    if not isinstance(info, dict):
        raise ResultFileError("its 'info' is not a JSON object")
    missing = [k for k in _INFO_KEYS if k not in info]
    import dataclasses

    known = {f.name for f in dataclasses.fields(SimulationResult)}
    extra = [k for k in info if k not in known]
    if missing or extra:
        raise ResultFileError(f"its 'info' lacks {missing} / has unknown {extra}")
    t = kw["t"]
    if t.ndim != 1:
        raise ResultFileError(f"t must be 1-D, got shape {t.shape}")
    N = t.shape[0]
    widths = {"q": len(names["q_names"]), "qdot": len(names["q_names"]), "v": len(names["v_names"]),
              "tau": len(names["tau_names"])}
    for k, w in widths.items():
        if kw[k].shape != (N, w):
            raise ResultFileError(f"{k} must have shape ({N}, {w}) for {N} time stamps, got {kw[k].shape}")
    for k in ("energy", "work", "holonomic_residual", "nonholonomic_residual"):
        if kw[k].shape != (N,):
            raise ResultFileError(f"{k} must have shape ({N},), got {kw[k].shape}")
    if not isinstance(info["status"], str) or not isinstance(info["segments"], list):
        raise ResultFileError("its status must be a string and its segments a list")


def check_output_path(path, what: str = "output") -> str:
    """Check, before any work, that ``path`` can be written; return it as a string.

    The parent directory must exist (it is never created here) and be
    writable; ``path`` must not be a directory nor an existing read-only file.

    Raises
    ------
    OutputPathError
        Naming ``what`` (e.g. ``"--out"``) and the user's path.
    """
    p = os.fspath(path)
    if not p:
        raise OutputPathError(f"{what}: empty file name")
    directory = os.path.dirname(os.path.abspath(p))
    if os.path.isdir(p):
        raise OutputPathError(f"{what} {p}: is a directory, expected a file name")
    if not os.path.isdir(directory):
        raise OutputPathError(f"{what} {p}: directory {directory} does not exist")
    if not os.access(directory, os.W_OK | os.X_OK):
        raise OutputPathError(f"{what} {p}: directory {directory} is not writable")
    if os.path.exists(p) and not os.access(p, os.W_OK):
        raise OutputPathError(f"{what} {p}: file exists and is not writable")
    return p


class OutputPathError(OSError):
    """An output path that cannot be written (checked before the work)."""


def atomic_write(path, writer: Callable) -> None:
    """Write ``path`` through ``writer(fileobj)`` into a temporary file, then rename.

    A crash or interrupt leaves either the old file or none, never a
    truncated one.  The temporary file has a unique name (``mkstemp``) in the
    same directory, so concurrent or killed writers never collide; it is
    removed on any failure.  The directory must exist: a missing one is an
    error naming ``path``, not silently created.
    """
    path = os.fspath(path)
    directory = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(directory):
        raise OutputPathError(f"cannot write {path}: directory {directory} does not exist")
    try:
        fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix="-" + os.path.basename(path), dir=directory)
    except OSError as exc:
        raise OutputPathError(f"cannot write {path}: {exc.strerror or exc}") from None
    # mkstemp creates 0600; give the file the permissions a plain open() would
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)
    try:
        try:
            with os.fdopen(fd, "wb") as f:
                writer(f)
                f.flush()
                os.fsync(f.fileno())
            os.replace(tmp, path)
        except OSError as exc:
            if isinstance(exc, OutputPathError):
                raise
            # name the user's path, not the temporary file
            raise OutputPathError(f"cannot write {path}: {exc.strerror or exc}") from None
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


class _Rhs:
    """The ODE right-hand side with projection, counting its evaluations.

    The state is ``y = (q, v, W)`` (``W``: the inputs' work).  One call of
    :func:`~bike_pin.dynamics.projected_state` projects ``q`` and evaluates
    Eq. 9 (a single C call with the compiled backend).
    """

    def __init__(self, model: BicycleModel, law):
        self.model = model
        self.data = model.create_data()
        self.law = law
        self.nfev = 0
        self.njev = 0
        self.max_correction = 0.0
        self.n = model.nq
        self.ny = model.nq + model.n_speeds
        self.zero_tau = np.zeros(model.n_tau)

    def project(self, y):
        q = y[: self.n]
        # returns at once (one residual evaluation) when q is already admissible
        qp = project_configuration_unchecked(self.model, self.data, q, tol=PROJECTION_TOL)
        self.max_correction = max(self.max_correction, float(np.max(np.abs(qp - q))))
        return qp, y[self.n:self.ny]

    def state(self, t, y):
        q, v, terms, corr = projected_state(self.model, self.data, y, PROJECTION_TOL)
        if corr > self.max_correction:
            self.max_correction = corr
        tau = self.zero_tau if self.law is None else np.asarray(self.law(t, q, v, terms), dtype=float)
        return q, v, terms, tau

    def __call__(self, t, y):
        self.nfev += 1
        _, _, terms, tau = self.state(t, y)
        # (q_dot, v_dot, W_dot): the last state is the inputs' work, W_dot = tau . q_dot of the
        # actuated coordinates
        return terms.derivative(tau)

    def jac(self, t, y):
        """``d y_dot / d y`` for the implicit integrators (Radau, BDF, LSODA).

        The Jacobian of Eq. 9 at the projected state with the input held at
        its current value (exact with the compiled backend, finite
        differences of the formula with the numpy one); the law's feedback
        and the projection are left out: the integrators' Newton iterations
        need a good Jacobian, not an exact one.
        """
        self.njev += 1
        q, v, _, tau = self.state(t, y)
        ny = self.ny
        J = rhs_jacobian(self.model, self.data, q, v, tau)
        full = np.zeros((ny + 1, ny + 1))
        full[:ny, :ny] = J[:, :ny]
        full[ny, :ny] = tau @ J[self.model.idx_tau, :ny]
        return full


#: Integrators that use a Jacobian of the right-hand side.
IMPLICIT_METHODS = ("Radau", "BDF", "LSODA")


def simulate(model: BicycleModel, q0: np.ndarray, v0: np.ndarray, t_end: float = None, *,
             segments: Optional[Sequence[Segment]] = None, law=None, method: str = "DOP853",
             rtol: float = 1e-9, atol: float = 1e-10, max_step: float = 0.05, dt_out: float = 0.01,
             fall_angle: float = FALL_ANGLE, events: Sequence[TerminalEvent] = (),
             progress: Optional[Callable[[float, float], None]] = None,
             meta: Optional[dict] = None) -> SimulationResult:
    """Integrate the reduced dynamics from ``(q0, v0)``.

    Parameters
    ----------
    model : BicycleModel
    q0 : ndarray, shape (nq,)
        Initial configuration; projected on the holonomic constraints.
    v0 : ndarray, shape (n_speeds,)
        Initial independent speeds [rad/s].
    t_end : float, optional
        Final time [s] for a single segment with input ``law``.
    segments : sequence of Segment, optional
        Controller schedule; each segment restarts the integrator.
    law : callable, optional
        ``law(t, q, v, terms) -> tau``; ``None`` for unforced motion.
    method : str
        A key of :data:`METHODS`.
    rtol, atol, max_step : float
        Passed to the SciPy solver.  ``max_step=np.inf`` saves 15 % of the
        evaluations of the seed propulsion run (final speed changed by
        2e-12 relative) but lets the trial stages of long steps reach
        far-off states: an unstable run's steps then probe steer angles past
        90 degrees, where ``A_k`` is nearly singular; the 0.05 s default
        keeps the trial states near the trajectory.
    dt_out : float
        Output sampling period [s].
    fall_angle : float
        ``|phi_r|`` past which the run stops with status ``"fell"`` [rad].
    events : sequence of TerminalEvent
        Further terminal conditions (a law may also carry its own in
        ``law.events``).
    progress : callable ``(t, t_end) -> None``, optional
        Called after every accepted step.

    Returns
    -------
    SimulationResult
        Its ``status`` tells how the run ended; a failure or an interrupt
        inside the integration is a status, not an exception.

    Raises
    ------
    SimulationError
        Bad arguments (checked before any work): unknown method, tolerances
        out of range (``rtol`` >= 100 eps, ``atol`` >= 1e-15, both <= 0.1),
        non-positive times or steps, more than :data:`MAX_SAMPLES` samples,
        an initial state of the wrong shape or not finite.
    """
    if method not in METHODS:
        raise SimulationError(f"unknown integrator {method!r}; valid: {', '.join(METHODS)}")
    if segments is None:
        if t_end is None:
            raise SimulationError("give t_end or segments")
        segments = [Segment(_check_positive("t_end", t_end), law, "main")]
    elif t_end is not None or law is not None:
        raise SimulationError("give either t_end (with law) or segments, not both")
    segments = list(segments)
    if not segments:
        raise SimulationError("segments is empty")
    for s in segments:
        if not isinstance(s, Segment):
            raise SimulationError(f"segments must be Segment objects, got {type(s).__name__}")
        _check_positive(f"end time of segment {s.name!r}", s.t_end)
        if s.law is not None and not callable(s.law):
            raise SimulationError(f"law of segment {s.name!r} is not callable")
    # rtol below 100 eps is clamped by SciPy; atol 0 lets a zero-crossing coordinate demand round-off accuracy
    rtol = _check_positive("rtol", rtol, 0.0, 0.1)
    if rtol < 100 * np.finfo(float).eps:
        raise SimulationError(f"rtol must be >= {100 * np.finfo(float).eps:.3g} (SciPy's floor), got {rtol!r}")
    atol = _check_positive("atol", atol, 0.0, 0.1)
    if atol < 1e-15:
        raise SimulationError(f"atol must be >= 1e-15, got {atol!r}")
    max_step = _check_positive("max_step", max_step)
    dt_out = _check_positive("dt_out", dt_out)
    fall_angle = _check_positive("fall_angle", fall_angle, 0.0, np.pi)
    n_samples = segments[-1].t_end / dt_out
    if n_samples > MAX_SAMPLES:
        raise SimulationError(f"the run would store {n_samples:.3g} samples (t_end / dt_out); "
                              f"at most {MAX_SAMPLES}: shorten it or raise dt_out")
    if progress is not None and not callable(progress):
        raise SimulationError(f"progress must be callable or None, got {type(progress).__name__}")
    q0 = np.asarray(q0, dtype=float)
    v0 = np.asarray(v0, dtype=float)
    if q0.shape != (model.nq,) or v0.shape != (model.n_speeds,):
        raise SimulationError(f"q0 must have shape ({model.nq},) and v0 ({model.n_speeds},), "
                              f"got {q0.shape} and {v0.shape}")
    if not (np.all(np.isfinite(q0)) and np.all(np.isfinite(v0))):
        raise SimulationError("initial state must be finite")
    wall0 = time.perf_counter()
    data = model.create_data()
    q0 = project_configuration(model, data, q0)
    i_phi = model.idx["phi_r"]
    fall = TerminalEvent("fell", lambda t, q, v: fall_angle - abs(q[i_phi]),
                         "the bicycle fell: |phi_r| reached {angle:.3g} rad at t = {t:.6g} s")

    out_t: List[float] = []
    out_y: List[np.ndarray] = []
    out_law: List = []
    seg_log: List[Tuple[str, float, float]] = []
    status, message, t_event = "finished", "", None
    nfev = 0
    max_corr = 0.0
    t0 = 0.0
    y = np.concatenate([q0, v0, [0.0]])
    next_out = 0.0
    t_final = segments[-1].t_end
    # the segment being integrated, its right-hand side and the last time reached in it
    cur = {"seg": None, "rhs": None, "t": 0.0, "logged": True}
    try:
        for seg in segments:
            if seg.t_end <= t0:
                continue
            rhs = _Rhs(model, seg.law)
            cur.update(seg=seg, rhs=rhs, t=t0, logged=False)
            evs = [fall] + list(events) + list(getattr(seg.law, "events", ()))

            def gvals(t, yy):
                q, v = rhs.project(yy)
                return np.array([e.fun(t, q, v) for e in evs])

            extra = {"jac": rhs.jac} if method in IMPLICIT_METHODS else {}
            solver = METHODS[method](rhs, t0, y, seg.t_end, rtol=rtol, atol=atol, max_step=max_step, **extra)
            g_old = gvals(t0, y)
            if np.any(g_old <= 0):
                k = int(np.argmax(g_old <= 0))
                raise _Stop(evs[k].name, evs[k].message.format(name=evs[k].name, t=t0, angle=fall_angle))
            # emit samples at t0 for this segment's law
            while next_out <= t0 + 1e-12:
                out_t.append(t0); out_y.append(y.copy()); out_law.append(seg.law)
                next_out += dt_out
            stop = None
            while solver.status == "running":
                try:
                    solver.step()
                except SingularConstraintError as exc:
                    raise _Stop("singular", str(exc)) from None
                if solver.status == "failed":
                    raise _Stop("failed", f"integrator failed at t = {solver.t:.6g} s: {solver.message}")
                sol = solver.dense_output()
                t_old, t_new = solver.t_old, solver.t
                g_new = gvals(t_new, solver.y)
                t_stop = None
                hit = np.where((g_old > 0) & (g_new <= 0))[0]
                if hit.size:
                    roots = [(brentq(lambda tt: gvals(tt, sol(tt))[k], t_old, t_new, xtol=1e-12), k)
                             for k in hit]
                    t_stop, k = min(roots)
                    e = evs[k]
                    stop = (e.name, e.message.format(name=e.name, t=t_stop, angle=fall_angle), t_stop)
                t_lim = t_new if t_stop is None else t_stop
                ts = []
                while next_out <= t_lim + 1e-12:
                    ts.append(next_out)
                    next_out += dt_out
                if ts:  # one dense-output call per step, not per sample
                    out_t.extend(ts)
                    out_y.extend(np.ascontiguousarray(sol(np.array(ts)).T))
                    out_law.extend([seg.law] * len(ts))
                g_old = g_new
                cur["t"] = t_lim
                if progress is not None:
                    progress(t_lim, t_final)
                if stop is not None:
                    out_t.append(t_stop); out_y.append(sol(t_stop)); out_law.append(seg.law)
                    break
            nfev += rhs.nfev
            max_corr = max(max_corr, rhs.max_correction)
            seg_log.append((seg.name, t0, float(solver.t if stop is None else stop[2])))
            cur["logged"] = True
            if stop is not None:
                raise _Stop(stop[0], stop[1])
            t0 = seg.t_end
            y = solver.y.copy()
            if not out_t or out_t[-1] < t0 - 1e-12:
                out_t.append(t0); out_y.append(y.copy()); out_law.append(seg.law)
    except _Stop as s:
        status, message = s.status, s.message
    except (KeyboardInterrupt, Exception) as exc:
        # the time reached: the last accepted step or stored sample (a signal may fall between them)
        cur["t"] = max(cur["t"], out_t[-1] if out_t else t0)
        if isinstance(exc, KeyboardInterrupt):
            how = f"by {exc.signame}" if isinstance(exc, Interrupted) else "by the user (SIGINT)"
            status, message = "interrupted", f"interrupted {how} at t = {cur['t']:.6g} s"
        else:  # any failure inside the integration ends the run, never escapes
            status = "failed"
            message = f"integration failed at t = {cur['t']:.6g} s: {type(exc).__name__}: {exc}"
    if status != "finished":
        t_event = out_t[-1] if out_t else t0
        if not cur["logged"] and cur["seg"] is not None:
            # the segment that was running: its part so far, and its true evaluation count
            nfev += cur["rhs"].nfev
            max_corr = max(max_corr, cur["rhs"].max_correction)
            seg_log.append((cur["seg"].name, t0, float(cur["t"])))
        if cur["seg"] is not None and status in ("interrupted", "failed"):
            message += f" in segment {cur['seg'].name!r}"
    if status == "finished":
        message = f"reached t = {t_final:.6g} s"
    # post-process the samples on the projected trajectory
    res = _collect(model, out_t, out_y, out_law)
    if res["failed_at"] is not None and status == "finished":
        status, message = "failed", res["failed_at"]
    return SimulationResult(
        t=res["t"], q=res["q"], v=res["v"], qdot=res["qdot"], tau=res["tau"], energy=res["energy"],
        work=res["work"],
        holonomic_residual=res["hol"], nonholonomic_residual=res["nh"],
        projection_correction=max_corr, status=status, message=message,
        success=(status == "finished"), t_event=t_event, rhs_evaluations=nfev,
        wall_time_s=time.perf_counter() - wall0, segments=seg_log,
        q_names=model.q_names, v_names=model.v_names, tau_names=model.tau_names,
        meta={"params": model.params.name, **(meta or {}), "params_set": to_jsonable(model.params.to_dict())},
    )


def _collect(model: BicycleModel, ts, ys, laws) -> dict:
    data = model.create_data()
    N = len(ts)
    out = dict(t=np.array(ts, dtype=float), q=np.zeros((N, model.nq)), v=np.zeros((N, model.n_speeds)),
               qdot=np.zeros((N, model.nq)), tau=np.zeros((N, model.n_tau)), energy=np.zeros(N),
               hol=np.zeros(N), nh=np.zeros(N), work=np.zeros(N))
    out["failed_at"] = None
    for i, (t, y, law) in enumerate(zip(ts, ys, laws)):
        try:
            _collect_one(model, data, out, i, t, y, law)
        except Exception as exc:
            # a sample the integrator reached but that cannot be evaluated (e.g. after a
            # failure): keep the samples before it
            for k in out:
                if k != "failed_at":
                    out[k] = out[k][:i]
            out["failed_at"] = f"post-processing failed at t = {t:.6g} s: {exc}"
            break
    out["nh"] = _rolling_residual(model, out["q"], out["qdot"])
    return out


def _collect_one(model, data, out, i, t, y, law) -> None:
    q, v, terms, _ = projected_state(model, data, y, HOLONOMIC_TOL)
    out["work"][i] = y[-1]
    tau = np.zeros(model.n_tau) if law is None else np.asarray(law(t, q, v, terms), dtype=float)
    if tau.shape != (model.n_tau,):
        raise ModelError(f"the law returned tau of shape {tau.shape}, expected ({model.n_tau},)")
    out["q"][i], out["v"][i], out["qdot"][i], out["tau"][i] = q, v, terms.qdot, tau
    out["hol"][i] = max_holonomic_residual(model, data, q)
    out["energy"][i] = energy(model, data, q, terms.qdot)


def _rolling_residual(model: BicycleModel, q: np.ndarray, qdot: np.ndarray) -> np.ndarray:
    """``max |A_nh(q) q_dot|`` per sample, shape (N,): rows 5-8 of A in their closed form.

    The contact-point velocities ``x_dot + R psi_dot cos(theta)``, ``y_dot + R psi_dot sin(theta)``
    of both wheels (the rows of :func:`bike_pin.nullspace.constraint_matrix`; a test checks them
    against the wheel-Jacobian construction), for all samples at once.
    """
    i = model.idx
    p = model.params
    res = []
    for s, R in (("r", p.rear_wheel.radius), ("f", p.front_wheel.radius)):
        th = q[:, i["theta_" + s]]
        psi_dot = qdot[:, i["psi_" + s]]
        res.append(np.abs(qdot[:, i["x_" + s]] + R * np.cos(th) * psi_dot))
        res.append(np.abs(qdot[:, i["y_" + s]] + R * np.sin(th) * psi_dot))
    return np.max(np.array(res), axis=0) if len(q) else np.zeros(0)


def forward_speed(result: SimulationResult, radius: float) -> np.ndarray:
    """Forward speed of the rear contact ``-R psi_r_dot`` [m/s], shape (N,)."""
    return -radius * result.speed("psi_r")
