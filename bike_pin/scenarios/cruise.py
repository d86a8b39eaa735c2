"""``cruise``: a sustained steering gait from a forward speed until the cycle-mean speed settles (issue 19).

The run starts upright at ``speed`` with the steer on the gait's own trajectory
(``delta = 0``, ``delta_dot = delta_a 2 pi f``, as ``delta_d(0)``), and keeps the gait of
Eq. 16-17 (amplitude, frequency, steer loop as in ``propulsion``) for the whole run.

**Balance designed for the speed it is at.**  Each gait cycle is one segment whose lean gain is
designed (:func:`bike_pin.control.gait_balance.design_gait_balance`) for the linearization at the
mean forward speed of the cycle before (the start speed for the first): the loop that runs, the
steer loop in place and the lean torque balancing, has the poles
:data:`~bike_pin.control.gait_balance.GAIT_BALANCE_POLES` at that speed.  Per cycle, not per
instant: within a cycle the speed changes by the ripple only (a few per cent at steady state), the
gain stays a constant of a generated law (the compiled closed loop takes it), and at a steady state
every cycle's gain is the same.  The linearization is computed once per parameter set and cached by
its content; the pole placement (a 4 x 4 single-input problem) costs ~1 ms a cycle.

**Steady.**  After each cycle, the cycle-mean forward speed ``V_k = -R (psi_r(t_k + T) - psi_r(t_k)) / T``
(exact: the rear wheel's turn over the cycle).  The run is ``steady`` when, over the last
``steady_cycles`` cycles, the ``V_k`` vary by less than ``steady_tol`` relative **and** the losses
took the input: ``|Delta E| <= STEADY_ENERGY_SHARE * D`` over those cycles (``Delta E`` the change of
the bicycle's energy, ``D`` the energy dissipated).  Without resistance ``D = 0``: a gait that puts
work in speeds the bicycle up, the second test fails however slowly the speed creeps, and the run
ends at ``duration`` with ``steady: false`` and a ``steady_reason``.

**The rider's limits.**  The torque limits, ``friction`` (``skid``) and ``lift_off`` apply as in
``propulsion``; with ``human_limits`` on (the default here) the lean stop, the rate limits
(:func:`bike_pin.control.limit_human`) and the power limit (a cycle's mean positive power above
:attr:`bike_pin.params.limits.HumanLimits.power`, or ``max_mean_power``, ends the run with status
``power_limit``) apply.
"""
from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np

from ..analysis import io_phi_rho_critical_speed, params_key
from ..analysis.energetics import ETA_NEGATIVE, ETA_POSITIVE, input_energetics
from ..control import HUMAN_LIMITS, SteeringGaitLaw
from ..control.gains import GainError
from ..control.gait_balance import GAIT_BALANCE_POLES, design_gait_balance
from ..kinematics import reference_configuration
from ..linear import linearize
from ..params import DISSIPATION_CAUSES
from ..simulation import Segment, SimulationResult, simulate
from ..util.phases import phased
from .gait import limited
from .options import CruiseOptions, ScenarioError
from .resistance import scenario_model
from .summary import contact_summary, finalize_summary, summarize

#: The parameter set a cruise run uses unless told.
DEFAULT_PARAMS = "seed"
#: Output samples per gait cycle (the positive and negative work are integrated on them).
SAMPLES_PER_CYCLE = 200
#: Steady needs ``|Delta E| <= STEADY_ENERGY_SHARE * D`` over the steady window: the losses, not the
#: bicycle's energy, took the input work.  At a steady state ``|Delta E| / D`` is of order
#: ``2 E_kin steady_tol / D`` (1e-2 for the seed on road); without losses it is infinite.
STEADY_ENERGY_SHARE = 0.5
#: Units of the keys cruise adds to the summary.
CRUISE_UNITS = {"steady_speed": "m/s", "speed_ripple": "m/s", "mean_input_power": "W", "mean_positive_power": "W",
                "mean_dissipated_power": "W", "cost_of_transport": "-", "metabolic_power": "W", "cycles": "-",
                "cycle_mean_speeds": "m/s", "steady_window": "s", "peak_rates": "rad/s", "input_power": "J, W",
                "start_speed": "m/s", "io_phi_rho_critical_speed": "m/s", "steady_peak_torques": "N m",
                "steady_peak_rates": "rad/s", "steady_friction_utilization": "-", "mean_dissipated_power_by_cause": "W"}

#: The linearization of each parameter set and backend (cached by content).
_LINEAR: dict[str, object] = {}


def _linear(model):
    key = params_key(model.params) + ":" + model.backend
    if key not in _LINEAR:
        _LINEAR[key] = linearize(model)
    return _LINEAR[key]


@phased("design")
def cruise_gain(model, speed: float, opts: CruiseOptions) -> np.ndarray:
    """The gait's lean-balance gain at ``speed`` (module docstring); :class:`ScenarioError` if it cannot be placed."""
    try:
        return design_gait_balance(_linear(model), speed, opts.steer_kp, opts.steer_kd)
    except GainError as exc:
        raise ScenarioError(f"cannot design the cruise balance for {model.params.name!r} at {speed:.4g} m/s: "
                            f"{exc}") from None


def initial_cruise_state(model, opts: CruiseOptions):
    """Upright at ``speed``, roll rate ``roll_rate``, the steer rate on the gait's trajectory."""
    q0 = reference_configuration(model)
    v0 = model.upright_speeds(opts.speed)
    v0[model.v_names.index("phi_r")] = opts.roll_rate
    v0[model.v_names.index("delta")] = opts.amplitude * 2.0 * math.pi * opts.frequency
    return q0, v0


def _join(model, parts: list[tuple[float, SimulationResult]]) -> tuple[SimulationResult, list[int]]:
    """One result of the cycles' runs (times, work and dissipation carried on); the cycle boundaries' indices."""
    keys = ("t", "q", "v", "qdot", "tau", "energy", "work", "holonomic_residual", "nonholonomic_residual",
            "contact_forces", "dissipation")
    cols = {k: [] for k in keys}
    W = 0.0
    D = np.zeros(4)
    starts = []
    n = 0
    segments, nfev, wall, corr = [], 0, 0.0, 0.0
    for j, (t0, r) in enumerate(parts):
        s = slice(0 if j == 0 else 1, None)  # a cycle's first sample is the last one of the cycle before
        starts.append(max(n - 1, 0))
        for k in keys:
            a = np.asarray(getattr(r, k))[s]
            if k == "t":
                a = a + t0
            elif k == "work":
                a = a + W
            elif k == "dissipation":
                a = a + D
            cols[k].append(a)
        n += r.t[s].size
        if r.t.size:
            W += float(r.work[-1])
            D = D + r.dissipation[-1]
        segments += [(nm, a + t0, b + t0) for nm, a, b in r.segments]
        nfev += r.rhs_evaluations
        wall += r.wall_time_s
        corr = max(corr, r.projection_correction)
    last_t0, last = parts[-1]
    msg = last.message
    if last.status != "finished":
        msg += f" (time within gait cycle {len(parts)}; run time t = {last_t0 + (last.t_event or 0.0):.6g} s)"
    res = SimulationResult(
        **{k: np.concatenate(cols[k]) for k in keys}, projection_correction=corr, status=last.status, message=msg,
        success=last.success, t_event=None if last.t_event is None else last_t0 + last.t_event,
        rhs_evaluations=nfev, wall_time_s=wall, segments=segments, q_names=last.q_names, v_names=last.v_names,
        tau_names=last.tau_names, meta=dict(last.meta))
    return res, starts


def steady_test(means: list[float], dE: float, D: float, tol: float, n: int, dissipative: bool) -> tuple[bool, str]:
    """``(steady, reason)`` from the last ``n`` cycle-mean speeds and the window's energy change and losses."""
    if len(means) < n:
        return False, f"fewer than {n} gait cycles ran"
    w = np.asarray(means[-n:])
    spread = float((w.max() - w.min()) / abs(w.mean()))
    if not dissipative:
        return False, (f"no resistance: nothing dissipates, so no speed balances the rider's power; the cycle-mean "
                       f"speed changed by {spread:.3g} (relative) over the last {n} cycles and the bicycle's energy by "
                       f"{dE:.4g} J: not steady")
    if spread >= tol:
        return False, (f"not converged: the cycle-mean speed varied by {spread:.3g} (relative) over the last {n} "
                       f"cycles, not below --steady-tol {tol:g}")
    if abs(dE) > STEADY_ENERGY_SHARE * D:
        return False, (f"the bicycle's energy changed by {dE:.4g} J over the last {n} cycles, more than "
                       f"{STEADY_ENERGY_SHARE:g} x the {D:.4g} J the losses took: still speeding up or slowing down")
    return True, (f"steady: the cycle-mean speed varied by {spread:.3g} (relative, below {tol:g}) over the last {n} "
                  f"cycles, and the losses took the input ({D:.4g} J dissipated, energy change {dE:.3g} J)")


def run_cruise(params=None, progress=None, options: CruiseOptions = None, **opts):
    """The sustained gait from ``speed`` until steady (status ``steady``) or ``duration`` (module docstring).

    Parameters
    ----------
    params : BicycleParams, str or BicycleModel, optional
        Default ``"seed"``; must have a leaning rider.
    progress : callable ``(t, t_end)``, optional
    options : CruiseOptions, optional
        The options as one object; or give them as keywords (checked the same way).

    Returns
    -------
    (SimulationResult, dict)
    """
    opts = options if options is not None else CruiseOptions.from_mapping(opts)
    model = scenario_model(params if params is not None else DEFAULT_PARAMS, opts)
    if not model.has_rider:
        raise ScenarioError(f"cruise balances with the rider's lean, but params {model.params.name!r} have no lean "
                            "hinge (no [rider] section)")
    T = 1.0 / opts.frequency
    n_cycles = int(math.ceil(opts.duration * opts.frequency - 1e-9))
    q, v = initial_cruise_state(model, opts)
    i_psi = model.idx["psi_r"]
    R = model.params.rear_wheel.radius
    p_max = opts.max_mean_power if opts.max_mean_power is not None else (
        HUMAN_LIMITS.power if opts.human_limits == "on" else None)
    means: list[float] = []
    parts: list[tuple[float, SimulationResult]] = []
    designed: list[float] = []
    V_design = opts.speed
    status, reason = None, ""
    meta = {"scenario": "cruise", "params": model.params.name, "torque_limits": opts.limits(),
            "human_limits": opts.human_limits}
    dt_out = T / SAMPLES_PER_CYCLE
    for k in range(n_cycles):
        t0 = k * T
        t_len = min(T, opts.duration - t0)
        K = cruise_gain(model, V_design, opts)
        designed.append(V_design)
        law = SteeringGaitLaw(model, K, amplitude=opts.amplitude, frequency=opts.frequency, Kp=opts.steer_kp,
                              Kd=opts.steer_kd, feedforward=opts.feedforward)
        segs = limited(model, [Segment(t_len, law, f"cycle {k + 1}")], opts)
        r = simulate(model, q, v, segments=segs, rtol=opts.rtol, atol=opts.atol, friction=opts.friction,
                     dt_out=min(dt_out, t_len), meta=meta)
        parts.append((t0, r))
        if progress is not None:
            progress(t0 + (r.t[-1] if r.t.size else 0.0), opts.duration)
        if r.status != "finished" or t_len < T - 1e-12:
            break
        q, v = r.q[-1], r.v[-1]
        means.append(float(-R * (r.q[-1, i_psi] - r.q[0, i_psi]) / T))
        V_design = means[-1]
        if p_max is not None:
            ep = input_energetics(r.t, r.tau, _rates(model, r), model.tau_names)
            p_pos = ep["total"]["positive_work"] / T
            if p_pos > p_max:
                status = "power_limit"
                reason = f"cycle {k + 1} asked {p_pos:.4g} W of mean positive power, more than the {p_max:g} W limit"
                break
        if len(means) >= opts.steady_cycles:
            a, b = parts[-opts.steady_cycles][1], r
            dE = float(b.energy[-1] - a.energy[0])
            D = float(sum(p.dissipated_energy[-1] for _, p in parts[-opts.steady_cycles:]))
            ok, reason = steady_test(means, dE, D, opts.steady_tol, opts.steady_cycles, model.dissipative)
            if ok:
                status = "steady"
                break
    res, starts = _join(model, parts)
    if status is not None:
        res.status, res.success = status, True
        res.message = reason if status == "steady" else reason + f" at t = {res.t[-1]:.6g} s"
        if status != "steady":
            res.t_event, res.success = float(res.t[-1]), False
    elif res.status == "finished":
        res.message = f"reached t = {opts.duration:g} s without a steady state: {reason}"
    else:
        reason = f"the run ended {res.status}: {res.message}"
    summary = cruise_summary(model, res, opts, means, starts, designed, reason)
    return res, finalize_units(finalize_summary(summary, res, opts))


def _rates(model, r) -> np.ndarray:
    """The joints' rates of the inputs (``delta_dot``, ``rho_dot``), shape (N, n_tau) [rad/s]."""
    return np.stack([r.v[:, model.v_names.index(n)] for n in model.tau_names], axis=1)


@phased("summary")
def cruise_summary(model, res: SimulationResult, opts: CruiseOptions, means: list[float], starts: list[int],
                   designed: list[float], reason: str) -> dict:
    """The summary of a cruise run: the common keys and the steady state's (module docstring)."""
    s = summarize(res, "cruise", model, settings=opts)
    n = opts.steady_cycles
    s["steady"] = res.status == "steady"
    s["steady_reason"] = reason
    s["cycles"] = len(means)
    s["cycle_mean_speeds"] = list(means)
    s["start_speed"] = opts.speed
    s["io_phi_rho_critical_speed"] = io_phi_rho_critical_speed(model)
    s["gain_design"] = {"method": "lean balance with the steer loop in place, poles placed on the linearization at "
                                  "the previous cycle's mean speed (bike_pin.control.gait_balance)",
                        "poles": list(GAIT_BALANCE_POLES), "first_speed": designed[0] if designed else None,
                        "last_speed": designed[-1] if designed else None}
    s["human_limits"] = ({"steer_rate": HUMAN_LIMITS.steer_rate, "lean_rate": HUMAN_LIMITS.lean_rate,
                          "lean_range": HUMAN_LIMITS.lean_range, "power": HUMAN_LIMITS.power}
                         if opts.human_limits == "on" else None)
    s["torque_limits"] = opts.limits()
    rates = _rates(model, res) if res.t.size else np.zeros((0, model.n_tau))
    s["peak_rates"] = {nm: float(np.max(np.abs(rates[:, i]))) if rates.size else None
                       for i, nm in enumerate(model.tau_names)}
    keys = ("steady_speed", "speed_ripple", "mean_input_power", "mean_positive_power", "mean_dissipated_power",
            "cost_of_transport", "metabolic_power", "input_power", "steady_window", "steady_peak_torques",
            "steady_peak_rates", "steady_friction_utilization", "mean_dissipated_power_by_cause")
    if len(means) < n:
        s.update({k: None for k in keys})
        return s
    # the window: the last n complete cycles (their boundaries are samples)
    i0, i1 = starts[len(means) - n], starts[len(means) - 1] + _cycle_len(res, starts, len(means) - 1)
    t0, t1 = float(res.t[i0]), float(res.t[i1])
    dt = t1 - t0
    V = model.forward_speed(res.v)
    ripple = max(float(np.ptp(V[starts[c]:starts[c] + _cycle_len(res, starts, c) + 1]))
                 for c in range(len(means) - n, len(means)))
    w = slice(i0, i1 + 1)
    ep = input_energetics(res.t[w], res.tau[w], rates[w], model.tau_names)
    V_s = float(np.mean(means[-n:]))
    p_in = float(res.work[i1] - res.work[i0]) / dt
    p = model.params
    s.update({
        "steady_speed": V_s, "speed_ripple": ripple, "steady_window": [t0, t1],
        "mean_input_power": p_in,
        "mean_positive_power": ep["total"]["positive_work"] / dt,
        "mean_dissipated_power": float(res.dissipated_energy[i1] - res.dissipated_energy[i0]) / dt,
        "cost_of_transport": p_in / (p.total_mass * p.gravity * V_s) if V_s > 0 else None,
        "metabolic_power": ep["total"]["metabolic_power"],
        # the steady state's own peaks (the run's, above, include the approach from the start speed)
        "steady_peak_torques": {nm: float(np.max(np.abs(res.tau[w, i]))) for i, nm in enumerate(model.tau_names)},
        "steady_peak_rates": {nm: float(np.max(np.abs(rates[w, i]))) for i, nm in enumerate(model.tau_names)},
        "steady_friction_utilization": contact_summary(SimpleNamespace(contact_forces=res.contact_forces[w]))[
            "max_friction_utilization"],
        "mean_dissipated_power_by_cause": {c: float(res.dissipation[i1, k] - res.dissipation[i0, k]) / dt
                                           for k, c in enumerate(DISSIPATION_CAUSES)},
        "input_power": {**{nm: ep[nm] for nm in model.tau_names},
                        "efficiencies": {"positive": ETA_POSITIVE, "negative": ETA_NEGATIVE,
                                         "source": "Margaria 1968 (bike_pin.analysis.energetics)"}},
    })
    return s


def _cycle_len(res: SimulationResult, starts: list[int], c: int) -> int:
    """Samples from cycle ``c``'s first to its last (the next cycle's first)."""
    end = starts[c + 1] if c + 1 < len(starts) else res.t.size - 1
    return end - starts[c]


def finalize_units(summary: dict) -> dict:
    """The units of the keys cruise adds."""
    summary.setdefault("units", {}).update({k: u for k, u in CRUISE_UNITS.items() if k in summary})
    return summary


def propulsion_on_road(params=None, **opts) -> dict:
    """The ``propulsion`` scenario from rest on ``road`` (issue 19 item 2): whether io-phi-rho can take over.

    Runs :func:`bike_pin.scenarios.run_propulsion` with ``resistance="road"`` (other options as
    keywords) and returns ``status``, ``speed_at_switch``, ``final_speed`` [m/s], the
    ``io_phi_rho_critical_speed`` [m/s], ``can_take_over`` (the speed at the switch is above it),
    ``dissipation`` [J] by cause and the run's ``stabilization_note``.
    """
    from .options import PropulsionOptions
    from .propulsion import run_propulsion

    o = PropulsionOptions.from_mapping({"resistance": "road", **opts})
    _, s = run_propulsion(params, options=o)
    v_c, sp = s["gain_design"]["io_phi_rho_critical_speed"], s["speed_at_switch"]
    return {"params": s["params"], "status": s["status"], "speed_at_switch": sp, "final_speed": s.get("final_speed"),
            "io_phi_rho_critical_speed": v_c,
            "can_take_over": bool(v_c is not None and sp is not None and sp > v_c),
            "dissipation": s.get("dissipation"), "stabilization_note": s["stabilization_note"]}


__all__ = ["CRUISE_UNITS", "DEFAULT_PARAMS", "SAMPLES_PER_CYCLE", "STEADY_ENERGY_SHARE", "cruise_gain",
           "cruise_summary", "initial_cruise_state", "propulsion_on_road", "run_cruise", "steady_test"]
