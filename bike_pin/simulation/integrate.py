"""Simulation of the reduced dynamics, in the manner of ``scipy.integrate.solve_ivp``.

The state is ``y = (q, v, W[, D])``: all ``nq`` coordinates, the independent
speeds, the inputs' work and, with resistance, the energy each cause
dissipated (rolling, air, pivot, damping).  Each right-hand side evaluation first projects ``q`` on the
holonomic constraint manifold (Newton's method on the five dependent
coordinates, one iteration from the integrated guess), then evaluates
Eq. 9 there; ``q_dot = Gamma(q) v`` keeps the nonholonomic constraints.
The stored trajectory is the projected one.

Integration runs step by step with SciPy's ``OdeSolver`` classes (chosen
by name), so a run can report progress, stop on events (a fall, a
controller's own terminal condition), switch controllers at given times
(the solver restarts at each switch: a segment boundary) and keep what it
has computed when interrupted with Ctrl-C (or SIGTERM under
:class:`bike_pin.simulation.signals_as_interrupts`).

The contact forces are evaluated at every output sample and on every step:
a wheel whose normal force reaches 0 ends the run with status ``lift_off``,
and with ``friction`` set a contact that needs more friction with ``skid``
(:mod:`bike_pin.simulation.contact`).

Every end of a run is a status, never an exception: ``finished``, ``fell``,
``lift_off``, ``skid`` or another terminal event, ``singular``, ``failed`` (any exception inside
the integration, with its message) and ``interrupted``; an unfinished run
records the segment that was running and its evaluations.  Arguments are
checked before any work (:class:`SimulationError`).
"""
from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ..control.events import TerminalEvent
from ..dynamics import energy, projected_state
from ..kinematics import HOLONOMIC_TOL, max_holonomic_residual, project_configuration
from ..model import BicycleModel, ModelError
from ..nullspace import SingularConstraintError
from ..params.limits import FALL_ANGLE
from ..util.phases import phased
from ..util.signals import Interrupted
from .contact import FRICTION_MAX, ContactWatch
from .result import SimulationResult, params_set_json
from .rhs import RightHandSide

#: Integrators available by name (SciPy's explicit and implicit solvers, classes of ``scipy.integrate``;
#: imported on the first run of the Python loop: the compiled loop and the start-up do without).
METHODS = ("DOP853", "RK45", "RK23", "Radau", "BDF", "LSODA")


def solver_class(method: str):
    """The ``scipy.integrate`` solver class of ``method`` (a name of :data:`METHODS`)."""
    from scipy import integrate

    return getattr(integrate, method)


#: Most output samples a run may store (t_end / dt_out): bounds its memory (~1 kB a sample).
MAX_SAMPLES = 2_000_000


class SimulationError(ModelError):
    """Bad simulation input."""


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
class Segment:
    """Run ``law`` until ``t_end`` [s] (``law(t, q, v, terms) -> tau`` or None for no input)."""

    t_end: float
    law: Callable | None = None
    name: str = ""


#: Integrators that use a Jacobian of the right-hand side.
IMPLICIT_METHODS = ("Radau", "BDF", "LSODA")


@phased("integrate")
def simulate(model: BicycleModel, q0: np.ndarray, v0: np.ndarray, t_end: float = None, *,
             segments: Sequence[Segment] | None = None, law=None, method: str = "DOP853",
             rtol: float = 1e-9, atol: float = 1e-10, max_step: float = 0.05, dt_out: float = 0.01,
             fall_angle: float = FALL_ANGLE, events: Sequence[TerminalEvent] = (),
             friction: float | None = None,
             progress: Callable[[float, float], None] | None = None,
             meta: dict | None = None, loop: str = "auto") -> SimulationResult:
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
        ``law.events``).  A wheel whose normal force reaches 0 always ends
        the run (status ``lift_off``).
    friction : float, optional
        Tyre-road friction coefficient [-]: a run whose contacts need more,
        ``|tangential| / normal > friction``, ends with status ``skid``.
        Default None: the tyres never slip.
    progress : callable ``(t, t_end) -> None``, optional
        Called after every accepted step.
    loop : {"auto", "python", "compiled"}
        ``"auto"``: the closed loop in compiled code, resistance, ``lift_off`` and ``skid`` included
        (:func:`bike_pin.simulation.compiled_loop.simulate_compiled`) when the model has the
        compiled backend, the method is DOP853, there are no extra ``events`` and every segment's
        law has a generated form; else this Python loop, the reference.  ``"python"`` forces the reference,
        ``"compiled"`` the compiled loop (an error if it cannot take the run).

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
        a friction coefficient outside (0, 5], an initial state of the wrong
        shape or not finite.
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
    if friction is not None:
        friction = _check_positive("friction", friction, 0.0, FRICTION_MAX)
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
    if loop not in ("auto", "python", "compiled"):
        raise SimulationError(f"loop must be 'auto', 'python' or 'compiled', got {loop!r}")
    compiled = False
    if loop != "python":
        from .compiled_run import supports

        compiled = supports(model, segments, events, method)
        if loop == "compiled" and not compiled:
            raise SimulationError("the compiled loop needs the compiled backend, DOP853, no extra events and laws "
                                  "with a generated form (bike_pin.control.xp)")
    wall0 = time.perf_counter()
    data = model.create_data()
    q0 = project_configuration(model, data, q0)
    i_phi = model.idx["phi_r"]
    fall = TerminalEvent("fell", lambda t, q, v: fall_angle - abs(q[i_phi]),
                         "the bicycle fell: |phi_r| reached {angle:.3g} rad at t = {t:.6g} s")
    if compiled:
        from .compiled_run import run_compiled

        res = run_compiled(model, q0, v0, segments, fall, rtol=rtol, atol=atol, max_step=max_step, dt_out=dt_out,
                           fall_angle=fall_angle, progress=progress, meta=meta, wall0=wall0,
                           rolling_residual=rolling_residual, friction=friction, required=(loop == "compiled"))
        if res is not None:
            return res

    from scipy.optimize import brentq

    out_t: list[float] = []
    out_y: list[np.ndarray] = []
    out_law: list = []
    seg_log: list[tuple[str, float, float]] = []
    status, message, t_event = "finished", "", None
    nfev = 0
    max_corr = 0.0
    t0 = 0.0
    # (q, v, W): the inputs' work; with resistance also the energy each cause dissipated
    y = np.concatenate([q0, v0, np.zeros(5 if model.dissipative else 1)])
    next_out = 0.0
    t_final = segments[-1].t_end
    # the segment being integrated, its right-hand side and the last time reached in it
    cur = {"seg": None, "rhs": None, "t": 0.0, "logged": True}
    try:
        for seg in segments:
            if seg.t_end <= t0:
                continue
            rhs = RightHandSide(model, seg.law)
            cur.update(seg=seg, rhs=rhs, t=t0, logged=False)
            watch = ContactWatch(model, seg.law, friction)
            evs = [fall] + list(events) + list(getattr(seg.law, "events", ())) + list(watch.events)

            def gvals(t, yy):
                q, v = rhs.project(yy)
                return np.array([e.fun(t, q, v) for e in evs])

            extra = {"jac": rhs.jac} if method in IMPLICIT_METHODS else {}
            solver = solver_class(method)(rhs, t0, y, seg.t_end, rtol=rtol, atol=atol, max_step=max_step, **extra)
            g_old = gvals(t0, y)
            if np.any(g_old <= 0):
                k = int(np.argmax(g_old <= 0))
                raise _Stop(evs[k].name, evs[k].message.format(name=evs[k].name, t=t0, angle=fall_angle))
            # emit samples at t0 for this segment's law
            while next_out <= t0 + 1e-12:
                out_t.append(t0)
                out_y.append(y.copy())
                out_law.append(seg.law)
                next_out += dt_out
            stop = None
            while solver.status == "running":
                try:
                    step_message = solver.step()
                except SingularConstraintError as exc:
                    raise _Stop("singular", str(exc)) from None
                if solver.status == "failed":
                    raise _Stop("failed", f"integrator failed at t = {solver.t:.6g} s: {step_message}")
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
                    out_t.append(t_stop)
                    out_y.append(sol(t_stop))
                    out_law.append(seg.law)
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
                out_t.append(t0)
                out_y.append(y.copy())
                out_law.append(seg.law)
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
        work=res["work"], contact_forces=res["contact"], dissipation=res["dissipation"],
        holonomic_residual=res["hol"], nonholonomic_residual=res["nh"],
        projection_correction=max_corr, status=status, message=message,
        success=(status == "finished"), t_event=t_event, rhs_evaluations=nfev,
        wall_time_s=time.perf_counter() - wall0, segments=seg_log,
        q_names=model.q_names, v_names=model.v_names, tau_names=model.tau_names,
        meta={"params": model.params.name, **(meta or {}), "params_set": params_set_json(model.params)},
    )


def _collect(model: BicycleModel, ts, ys, laws) -> dict:
    data = model.create_data()
    N = len(ts)
    out = dict(t=np.array(ts, dtype=float), q=np.zeros((N, model.nq)), v=np.zeros((N, model.n_speeds)),
               qdot=np.zeros((N, model.nq)), tau=np.zeros((N, model.n_tau)), energy=np.zeros(N),
               hol=np.zeros(N), nh=np.zeros(N), work=np.zeros(N), contact=np.zeros((N, 3, 2)),
               dissipation=np.zeros((N, 4)))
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
    out["nh"] = rolling_residual(model, out["q"], out["qdot"])
    return out


def _collect_one(model, data, out, i, t, y, law) -> None:
    q, v, terms, _ = projected_state(model, data, y, HOLONOMIC_TOL)
    ny = model.nq + model.n_speeds
    out["work"][i] = y[ny]
    if model.dissipative:
        out["dissipation"][i] = y[ny + 1:ny + 5]
    tau = np.zeros(model.n_tau) if law is None else np.asarray(law(t, q, v, terms), dtype=float)
    if tau.shape != (model.n_tau,):
        raise ModelError(f"the law returned tau of shape {tau.shape}, expected ({model.n_tau},)")
    out["q"][i], out["v"][i], out["qdot"][i], out["tau"][i] = q, v, terms.qdot, tau
    out["contact"][i] = terms.contact(tau).as_array()
    out["hol"][i] = max_holonomic_residual(model, data, q)
    out["energy"][i] = energy(model, data, q, terms.qdot)


def rolling_residual(model: BicycleModel, q: np.ndarray, qdot: np.ndarray) -> np.ndarray:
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


