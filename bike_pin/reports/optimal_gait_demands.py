"""What each optimum of ``docs/optimal_gait.md`` asks of the rider and the tyres, against a person's limits.

:func:`demands` measures, until T, an optimum's mean positive power (per input and in all), its
metabolic power, peak power, peak torques and rates, and the friction it needs; from the simulation
where it reached T, else from the optimizer's own trajectory (:func:`optimizer_samples`).
:func:`demands_section` tabulates them against :data:`bike_pin.control.HUMAN_LIMITS` and the
dry-asphalt friction, and says which limits each result leaves.
"""
from __future__ import annotations

import types

import numpy as np

from ..analysis.energetics import ETA_NEGATIVE, ETA_POSITIVE, input_energetics
from ..control.limits import HUMAN_LIMITS
from ..studies.optimal_gait import friction_needs
from .optimal_gait_friction import DRY_ASPHALT_FRICTION, UNLOADED_SHOWN

#: Peak power of a 30 s all-out arm-crank (upper-body Wingate) test [W]: 546-589 W (+-267 W) in 20 adults
#: (C. Talbot, A. D. Kay, N. Walker, M. J. Price, *A comparison of two anaerobic test measurement systems
#: using an upper body Wingate test*, Research in Sports Medicine 22(3):265-275, 2014); the low end.  What
#: the arms give briefly, all out, against the 100 W they keep up (:data:`HUMAN_LIMITS` ``power``).
ARM_SPRINT_PEAK_POWER = 546.0

#: Sampling step of the optimizer's trajectory where its simulation ended before T [s] (the replay's own).
OPTIMIZER_DT = 0.01


def replay_ended_early(og) -> float | None:
    """The time [s] at which the simulated optimum ended before T (``lift_off``, ``skid``, ...), else None."""
    t_end = float(og.replay.t[-1])
    return t_end if t_end < og.settings.duration - 1e-9 else None


def optimizer_samples(og, model, dt: float = OPTIMIZER_DT):
    """The optimizer's own trajectory sampled every ``dt`` until T, as a run: ``t``, ``q``, ``v``, ``tau``, ``work``.

    States from the collocation polynomials, torques linear between the nodes, the input work the
    trapezoidal integral of ``tau . (delta_dot, rho_dot)``; ``coord``/``speed`` by name as on a
    :class:`~bike_pin.simulation.SimulationResult`.  What the page describes when the simulation of
    the optimum ended before T.
    """
    tr = og.trajectory
    t = np.linspace(0.0, tr.duration, int(round(tr.duration / dt)) + 1)
    Y = np.array([tr.y(x) for x in t])
    tau = np.array([tr.u(x) for x in t])
    q, v = Y[:, :model.nq], Y[:, model.nq:]
    p = np.sum(tau * _rates(v, model.v_names, model.tau_names), axis=1)
    work = np.concatenate([[0.0], np.cumsum(0.5 * (p[1:] + p[:-1]) * np.diff(t))])
    q_names, v_names = og.replay.q_names, og.replay.v_names
    return types.SimpleNamespace(t=t, q=q, v=v, tau=tau, work=work, q_names=q_names, v_names=v_names,
                                 tau_names=model.tau_names, coord=lambda n: q[:, q_names.index(n)],
                                 speed=lambda n: v[:, v_names.index(n)])


def described_run(og, model=None):
    """``(run, early, model)``: the run the page describes until T and the time its simulation ended early.

    The simulated optimum where it reached T (``early`` None); else the optimizer's own trajectory
    (:func:`optimizer_samples`) and the time [s] the simulation ended.
    """
    model = og.replay.build_model() if model is None else model
    early = replay_ended_early(og)
    return (og.replay if early is None else optimizer_samples(og, model)), early, model


def _rates(v, v_names, tau_names) -> np.ndarray:
    """The rates of the actuated joints (the columns of ``tau``), shape (N, n_tau) [rad/s]."""
    return np.column_stack([v[:, list(v_names).index(n)] for n in tau_names])


def demands(og) -> dict:
    """What the optimum ``og`` asks until T: power, torques, rates and friction (module docstring).

    Keys: ``source`` (``simulation`` or ``optimizer``), ``replay_end`` (None or the time the simulation
    ended), ``positive_power`` (per input and ``total``, the positive work until T over T) [W],
    ``metabolic_power`` [W] (efficiencies 0.25 positive, 1.2 negative:
    :func:`bike_pin.analysis.energetics.metabolic_power`), ``peak_power`` [W], ``peak_tau`` and
    ``peak_rate`` per input [N m, rad/s], ``peak_utilization`` (the worse tyre, from the simulation
    until T or its end: infinite once a wheel unloads) and ``lift_off`` (the simulation's status, which
    may come after T, under io-phi-rho).
    """
    T = og.settings.duration
    res, early, model = described_run(og)
    sel = res.t <= T + 1e-9
    t, tau = res.t[sel], res.tau[sel]
    rates = _rates(res.v[sel], res.v_names, model.tau_names)
    en = input_energetics(t, tau, rates, model.tau_names)
    names = model.tau_names
    fs = friction_needs(og.replay.t, og.replay.contact_forces, DRY_ASPHALT_FRICTION, until=T)
    power = np.sum(tau * rates, axis=1)
    return {"source": "simulation" if early is None else "optimizer", "replay_end": early,
            "positive_power": {**{n: en[n]["positive_work"] / T for n in names},
                               "total": en["total"]["positive_work"] / T},
            "metabolic_power": en["total"]["metabolic_power"],
            "peak_power": float(np.max(np.abs(power))),
            "peak_tau": dict(zip(names, np.max(np.abs(tau), axis=0).tolist())),
            "peak_rate": dict(zip(names, np.max(np.abs(rates), axis=0).tolist())),
            "peak_utilization": max(fs["peak_utilization"].values()),
            "lift_off": og.replay_summary["status"] == "lift_off"}


#: The start of :func:`over_limits`' entry for the sustained power limit (the one limit a brief effort may pass).
POWER_TEXT = "mean positive power"


def over_limits(d: dict) -> list[str]:
    """The person's and the tyres' limits the demands ``d`` leave (:data:`HUMAN_LIMITS`, dry asphalt)."""
    h, out = HUMAN_LIMITS, []
    if d["positive_power"]["total"] > h.power:
        out.append(f"{POWER_TEXT} {d['positive_power']['total']:.0f} W > {h.power:g} W")
    for n, lim in zip(("delta", "rho"), h.torques):
        if d["peak_tau"][n] > lim * (1 + 1e-9):
            out.append(f"tau_{n} {d['peak_tau'][n]:.0f} > {lim:g} N m")
    for n, lim in (("delta", h.steer_rate), ("rho", h.lean_rate)):
        if d["peak_rate"][n] > lim * (1 + 1e-9):
            out.append(f"{n} rate {d['peak_rate'][n]:.2f} > {lim:.2f} rad/s")
    if d["lift_off"] and d["replay_end"] is not None:
        out.append(f"a wheel lifts off at {d['replay_end']:.2f} s")
    elif d["peak_utilization"] > DRY_ASPHALT_FRICTION:
        out.append(f"friction {d['peak_utilization']:.2f} > {DRY_ASPHALT_FRICTION:g}")
    return out


def _util(x: float) -> str:
    return f"> {UNLOADED_SHOWN:g} (unloaded)" if x > UNLOADED_SHOWN else f"{x:.3f}"


def demands_section(rows) -> list[str]:
    """The section's lines for the page's ``rows`` ``(name, limits, OptimalGait, figure)``."""
    h = HUMAN_LIMITS
    L = ["## What each optimum asks of the rider and the tyres", "",
         f"Until T, from the simulated optimum (from the optimizer's own trajectory where the simulation ended "
         f"before T, marked), against a person's limits (`bike_pin.control.HUMAN_LIMITS`, each cited there: "
         f"{h.steer_torque:g} N m at the handlebars, {h.lean_torque:g} N m at the hips, steer rate "
         f"{h.steer_rate:g} rad/s, lean rate {h.lean_rate:.2f} rad/s, a mean positive power of the arms and trunk "
         f"of {h.power:g} W: the peak aerobic power of arm ergometry is about 110 W, about 50 W is kept up for "
         f"an hour) and the dry-asphalt friction {DRY_ASPHALT_FRICTION:g}. Mean positive power: the positive "
         f"input work until T over T, per input; metabolic power with muscle efficiencies {ETA_POSITIVE:g} "
         f"(positive work) and {abs(ETA_NEGATIVE):g} (negative work).", "",
         "| case | from | mean positive power, steer / lean / total [W] | metabolic power [W] | peak power [W] | "
         "peak tau_delta / tau_rho [N m] | peak steer / lean rate [rad/s] | peak friction utilization until T | "
         "limits it leaves until T |",
         "|---|---|---|---|---|---|---|---|---|"]
    verdicts = []
    for name, _, og, _ in rows:
        d = demands(og)
        src = ("simulation" if d["source"] == "simulation"
               else f"optimizer (simulation: {og.replay_summary['status']} at {d['replay_end']:.2f} s)")
        pp, pt, pr = d["positive_power"], d["peak_tau"], d["peak_rate"]
        left = over_limits(d)
        cell = "; ".join(left) if left else "none"
        if d["lift_off"] and d["replay_end"] is None:  # not the gait's limit but the handover's: said, not counted
            cell += " (after T, under io-phi-rho, a wheel lifts off)"
        L.append(f"| {name} | {src} | {pp['delta']:.1f} / {pp['rho']:.1f} / {pp['total']:.1f} | "
                 f"{d['metabolic_power']:.0f} | {d['peak_power']:.0f} | {pt['delta']:.1f} / {pt['rho']:.1f} | "
                 f"{pr['delta']:.2f} / {pr['rho']:.2f} | {_util(d['peak_utilization'])} | "
                 f"{cell} |")
        verdicts.append((name, og, d, left))
    L += ["", _answer(verdicts), ""]
    return L


def _answer(verdicts) -> str:
    """The page's answer to the title question, from the cases that leave no limit."""
    def power_only(left):
        return bool(left) and all(x.startswith(POWER_TEXT) for x in left)

    ok = [(n, og, d) for n, og, d, left in verdicts if not left]
    brief = [(n, og, d) for n, og, d, left in verdicts if power_only(left)]
    bad = [n for n, _, _, left in verdicts if left and not power_only(left)]
    txt = ""
    if bad:
        txt += (f"{', '.join(f'*{n}*' for n in bad)}: {'these optima are' if len(bad) > 1 else 'this optimum is'} "
                "not something a person on real tyres can do (the last column). ")
    if not ok and not brief:
        return txt + "No case stays within a person's limits and the tyres': this page has no physical answer."
    n, og, d = max(ok or brief, key=lambda x: x[1].replay_summary["simulated_speed"] or 0.0)
    if not ok:
        txt += (f"*{n}* leaves only the power a person keeps up: {d['positive_power']['total']:.0f} W of mean "
                f"positive power for {og.settings.duration:g} s against the {HUMAN_LIMITS.power:g} W of a sustained "
                f"effort, well below the {ARM_SPRINT_PEAK_POWER:g} W peak of a 30 s all-out arm-crank test "
                "(Talbot et al., Res. Sports Med. 22:265, 2014): a brief hard effort, not one kept up. ")
    rs = og.replay_summary
    res, T = og.replay, og.settings.duration
    k1, k0 = (int(np.searchsorted(res.t, x - 1e-9)) for x in (T, T - 1.0))
    model = res.build_model()
    gain = float(model.forward_speed(res.v[k1]) - model.forward_speed(res.v[k0]))
    within = "every limit" if ok else "the torque, rate and friction limits"
    return txt + (f"Within {within} (*{n}*): from rest, a person who only swings the handlebars and leans reaches "
                  f"{rs['simulated_speed']:.2f} m/s (simulated; the optimizer's {og.optimal_speed:.2f}) in "
                  f"{T:g} s on the road, with a mean positive power of {d['positive_power']['total']:.0f} W "
                  f"(metabolic {d['metabolic_power']:.0f} W), torques up to {d['peak_tau']['delta']:.0f} and "
                  f"{d['peak_tau']['rho']:.0f} N m and a friction utilization up to {d['peak_utilization']:.2f}; "
                  f"it still gains {gain:.2f} m/s in its last second, so {T:g} s is the horizon of the question "
                  "asked here, not a top speed (the steady speeds a person sustains are in "
                  "[steady_gaits.md](steady_gaits.md)).")


__all__ = ["ARM_SPRINT_PEAK_POWER", "OPTIMIZER_DT", "POWER_TEXT", "demands", "demands_section", "described_run",
           "optimizer_samples", "over_limits", "replay_ended_early"]
