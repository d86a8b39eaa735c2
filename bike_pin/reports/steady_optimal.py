"""The section "The optimal periodic gait" of ``docs/steady_gaits.md`` (``bike-pin steady-docs``).

For each target speed the steady-speed maps show sustainable (:func:`bike_pin.studies.steady_gaits.optimal_targets`),
``bike-pin optimize cruise`` (:func:`~bike_pin.studies.optimal_gait.optimize_cruise`) on the seed bicycle on
``road`` with the road set's tyre friction, against (a) the best sinusoid of the same NLP and (b) the map's
steady gait nearest that speed.  Every number printed comes from those results or from the map's table; a
solve that did not converge is printed with its status and compared with nothing.
"""
from __future__ import annotations

import math
import sys

from ..studies.steady_gaits import OPTIMAL_MAX_ITER, OPTIMAL_NODES, nearest_steady

#: The flags of ``bike-pin optimize cruise`` set by the page (the settings' own names), beside ``--speed``.
_FLAGS = ("friction", "nodes", "max_iter")


def road_friction() -> float:
    """The tyre-road friction coefficient of the page: the road set's sliding friction of rubber on dry asphalt.

    ``bike_pin.params.resistance`` (``pivot_friction = 0.8``, sources there: Hjort & Niska, VTI rapport
    952, 2018; TRL report PPR496).
    """
    from ..params import resolve_resistance

    return float(resolve_resistance("road").pivot_friction)


def target_settings(speed: float, nodes: int = OPTIMAL_NODES, max_iter: int = OPTIMAL_MAX_ITER, **kw):
    """The :class:`~bike_pin.studies.optimal_gait.CruiseSettings` of one target (road, the road friction)."""
    from ..studies.optimal_gait import CruiseSettings

    return CruiseSettings(speed=speed, resistance="road", friction=road_friction(), nodes=nodes, max_iter=max_iter,
                          **kw)


def command(settings) -> str:
    """The ``bike-pin optimize cruise`` command that solves ``settings`` (the seed, road)."""
    return (f"bike-pin optimize cruise --resistance road --speed {settings.speed:.12g} "
            + " ".join(f"--{k.replace('_', '-')} {getattr(settings, k):.12g}" for k in _FLAGS) + " --json")


def run_targets(targets, nodes: int = OPTIMAL_NODES, max_iter: int = OPTIMAL_MAX_ITER, quiet: bool = False,
                **kw) -> list[dict]:
    """Solve every target (``optimal_targets``); each: the target, its settings, the result's summary and wall."""
    import time

    from ..studies.optimal_gait import cruise_model, optimize_cruise

    out = []
    for tg in targets:
        s = target_settings(tg["speed"], nodes, max_iter, **kw)
        log = None if quiet else (lambda m: print(f"optimal gait at {s.speed:g} m/s: {m}", file=sys.stderr))
        t0 = time.perf_counter()
        res = optimize_cruise("seed", s, log=log)
        model = cruise_model("seed", s)
        curves = {"optimum": _curves(model, res.optimum)}
        if res.sinusoid is not None:
            curves["best sinusoid"] = _curves(model, res.sinusoid)
        out.append({**tg, "settings": s, "summary": res.summary(), "wall": time.perf_counter() - t0,
                    "curves": curves})
    return out


def _curves(model, gait) -> dict:
    """Steer and lean angles and torques over one period of ``gait``, against t / T."""
    import numpy as np

    tr = gait.trajectory
    t = np.linspace(0.0, tr.duration, 401)
    Y = np.array([tr.y(x) for x in t])
    U = np.array([tr.u(x) for x in t])
    return {"phase": t / tr.duration, "delta": Y[:, model.idx["delta"]], "rho": Y[:, model.idx["rho"]],
            "tau_delta": U[:, model.tau_names.index("delta")], "tau_rho": U[:, model.tau_names.index("rho")]}


def plot_period(result: dict, path) -> None:
    """The optimum's and its best sinusoid's steer, lean and torques over one period (``path``, a PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(8.0, 5.6), sharex=True)
    for (key, label), ax in zip((("delta", "steer delta [rad]"), ("rho", "lean rho [rad]"),
                                 ("tau_delta", "steer torque [N m]"), ("tau_rho", "lean torque [N m]")),
                                axes.ravel()):
        for name, c in result["curves"].items():
            ax.plot(c["phase"], c[key], label=name)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("t / T (one period)")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(f"seed bicycle, road, {result['settings'].speed:g} m/s: the optimal periodic gait", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _g(x, fmt=".4g") -> str:
    return "—" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, fmt)


def _pct(new, old) -> str:
    return _g(100.0 * (old - new) / old, ".3g") + " %" if new is not None and old else "—"


def _gait_column(f: dict) -> dict:
    """One column of the comparison table from :func:`~bike_pin.studies.optimal_gait.gait_figures`."""
    h = f["steer_harmonics"]
    pos = f["positive_power_per_input"]
    return {"period": f["period"], "frequency": 1.0 / f["period"], "speed": f["mean_speed"],
            "P+": f["mean_positive_power"], "P": f["mean_input_power"], "cot": f["cost_of_transport"],
            "met": f["metabolic_power"], "steer": f["half_range"]["delta"], "lean": f["half_range"]["rho"],
            "roll": f["half_range"]["phi_r"], "h3": h[2] / h[0] if h and h[0] > 0 else None,
            "h2": h[1] / h[0] if h and h[0] > 0 else None, "tau_d": f["peak_tau"]["delta"],
            "tau_r": f["peak_tau"]["rho"], "P+_d": pos.get("delta"), "P+_r": pos.get("rho"),
            "mu_f": f["friction_needed"]["front"], "mu_r": f["friction_needed"]["rear"]}


def _map_column(r, mg: float) -> dict:
    f = float(r["frequency"])
    return {"period": 1.0 / f, "frequency": f, "speed": float(r["steady_speed"]), "P+": float(r["mean_positive_power"]),
            "P": float(r["mean_input_power"]), "cot": float(r["cost_of_transport"]), "met": float(r["metabolic_power"]),
            "steer": float(r["max_abs_delta_gait"]), "lean": float(r["max_abs_rho"]), "roll": float(r["max_abs_phi_r"]),
            "tau_d": float(r["peak_tau_delta"]), "tau_r": float(r["peak_tau_rho"])}


_ROWS = (("period", "period [s]", ".4g"), ("frequency", "frequency [Hz]", ".4g"), ("speed", "mean speed [m/s]", ".4g"),
         ("P+", "mean positive power [W]", ".4g"), ("P", "mean input power (the losses) [W]", ".4g"),
         ("cot", "cost of transport (input power / m g V)", ".3g"), ("met", "metabolic power [W]", ".4g"),
         ("metcot", "metabolic cost of transport", ".3g"), ("steer", "steer amplitude [rad] (1)", ".3g"),
         ("lean", "lean amplitude [rad] (1)", ".3g"), ("roll", "roll amplitude [rad] (1)", ".3g"),
         ("h2", "steer 2nd / 1st harmonic", ".2g"), ("h3", "steer 3rd / 1st harmonic", ".2g"),
         ("tau_d", "peak steer torque [N m]", ".3g"), ("tau_r", "peak lean torque [N m]", ".3g"),
         ("P+_d", "positive power of the steer [W]", ".3g"), ("P+_r", "positive power of the lean [W]", ".3g"),
         ("mu_f", "friction needed, front", ".3g"), ("mu_r", "friction needed, rear", ".3g"))


def _table(cols: list[tuple[str, dict]], mg: float) -> list[str]:
    for _, c in cols:
        if c.get("met") is not None and c.get("speed"):
            c["metcot"] = c["met"] / (mg * c["speed"])
    out = ["| | " + " | ".join(n for n, _ in cols) + " |", "|---|" + "---|" * len(cols)]
    for key, label, fmt in _ROWS:
        out.append(f"| {label} | " + " | ".join(_g(c.get(key), fmt) for _, c in cols) + " |")
    return out


def _status(what: str, f: dict) -> str:
    return (f"{what}: IPOPT `{f['solver_status']}` after {f['iterations']} iterations ({f['wall_s']:.0f} s)"
            + ("" if f["solver_success"] else " — **did not converge**; its numbers below are those of the last "
               "iterate, not an optimum, and are compared with nothing"))


#: Closer than this (relative) to a bound, a gait is at it.
AT_BOUND = 1e-3
#: The table's footnote.
NOTE = ("(1) Of the NLP's gaits half the peak-to-peak swing over the period; of the map's run the largest "
        "|angle| over the whole run. The map's run records no harmonics, per-input powers or friction (—).")


def _differences(o: dict, s: dict | None, m: dict | None, settings) -> str:
    """What the optimum does differently, in the numbers of the table."""
    parts = []
    if o["steer"] >= settings.max_steer * (1 - AT_BOUND):
        parts.append(f"the optimum swings the steer out to the NLP's bound |delta| <= {settings.max_steer:g} rad")
    worn = [w for w in ("mu_f", "mu_r") if o[w] is not None and o[w] >= settings.friction * (1 - AT_BOUND)]
    if worn:
        parts.append(f"its {' and '.join('front' if w == 'mu_f' else 'rear' for w in worn)} tyre uses all the "
                     f"friction allowed, MU = {settings.friction:g}, at some point of the period (the friction limit "
                     "binds)")
    if s is not None:
        parts.append(f"its period is {o['period']:.3g} s against the NLP sinusoid's {s['period']:.3g} s")
        if o["h3"] is not None:
            parts.append(f"its steer is not a sinusoid: the third harmonic is {o['h3']:.2g} of the fundamental and the "
                         f"second {o['h2']:.2g} (the sinusoid: {_g(s['h3'], '.2g')}, {_g(s['h2'], '.2g')})")
        parts.append(f"it swings the steer {o['steer']:.3g} rad (sinusoid {s['steer']:.3g}) and the rider's lean "
                     f"{o['lean']:.3g} rad (sinusoid {s['lean']:.3g})")
        parts.append(f"the lean gives {_g(o['P+_r'], '.3g')} W of positive power and the steer "
                     f"{_g(o['P+_d'], '.3g')} W "
                     f"(sinusoid: {_g(s['P+_r'], '.3g')} and {_g(s['P+_d'], '.3g')} W), at peak torques "
                     f"{o['tau_d']:.3g} N m steer and {o['tau_r']:.3g} N m lean (sinusoid {s['tau_d']:.3g} and "
                     f"{s['tau_r']:.3g})")
    if m is not None:
        parts.append(f"against the map's gait, whose lean is left to the balance law (lean swing {m['lean']:.3g} "
                     f"rad, peak lean torque {m['tau_r']:.3g} N m), the optimizer shapes both inputs over the period "
                     "and pays "
                     f"little negative work: its mean positive power is {o['P+'] / o['P']:.3g} times its net input "
                     f"power, the map gait's {m['P+'] / m['P']:.3g} times")
    return "; ".join(parts) + "." if parts else ""


#: Below this fraction of its peak a torque is "idle".
IDLE = 0.05


def _pulses(result: dict) -> str:
    """How much of the period each gait's torques idle (below :data:`IDLE` of their peak), from the curves."""
    import numpy as np

    c = result.get("curves") or {}
    if "optimum" not in c:
        return ""

    def idle(k, name):
        x = np.abs(c[name][k])
        return float(np.mean(x < IDLE * x.max())) if x.max() > 0 else 1.0

    txt = (f" Over the period the optimum's steer torque idles (below {IDLE:.0%} of its peak) "
           f"{idle('tau_delta', 'optimum'):.0%} of the time and its lean torque {idle('tau_rho', 'optimum'):.0%}")
    if "best sinusoid" in c:
        txt += (f" (the NLP sinusoid's: {idle('tau_delta', 'best sinusoid'):.0%} and "
                f"{idle('tau_rho', 'best sinusoid'):.0%})")
    pulsed = idle("tau_delta", "optimum") > 0.5
    return txt + (": it steers in short pulses and coasts in between (the figure)." if pulsed else " (the figure).")


def figure_name(result: dict) -> str:
    """The file name of a target's figure (:func:`plot_period`)."""
    return f"optimal_cruise_{result['settings'].speed:g}.png".replace(".", "_", 1)


def section(results: list[dict], tables: dict, out=None) -> list[str]:
    """The section's lines from :func:`run_targets`'s results and the study's tables.

    ``out``: a directory to draw each target's period into (:func:`plot_period`; None: no figures).
    """
    from pathlib import Path

    from ..params import resolve_params

    out_dir = Path(out) if out is not None else None
    seed = resolve_params("seed")
    mg = seed.total_mass * seed.gravity
    out = ["## The optimal periodic gait", "",
           "`bike-pin optimize cruise` (`bike_pin.studies.optimal_gait.optimize_cruise`): Radau collocation over one "
           "gait period with every state periodic except the distance along the straight mean path, on the model "
           "with the road's resistance; the least mean positive power that sustains a mean speed V, the period a "
           "decision variable, within the human torque, steer-rate, lean-rate and lean-range limits (those of the "
           "maps' 'human limits'), with each wheel's friction limited to the road set's sliding friction of rubber "
           f"on dry asphalt, MU = {road_friction():g} (`bike_pin.params.resistance`: Hjort & Niska, VTI rapport "
           "952, 2018; TRL report PPR496). Proved by simulation: a periodic TV-LQR holds the simulated bicycle on "
           "the optimum for 10 periods, every period's mean speed within 1 % and mean positive power within 2 % of "
           "the optimizer's. Compared with (a) the best sinusoid of the same NLP (the steer restricted to "
           "a sin(2 pi t / T + phase), the lean free: same model, limits and friction) and (b) the steady gait of "
           "the cruise map nearest that speed (a sinusoidal steer through the steer loop, the lean from the "
           "speed-scheduled balance law).", ""]
    if not results:
        return out + ["No target: no map has a steady gait.", ""]
    for r in results:
        sm, s = r["summary"], r["settings"]
        o = sm["optimum"]
        b = sm["best_sinusoid"]
        t = tables[r["map"]]
        near = nearest_steady(t, s.speed)
        out += [f"### At {s.speed:g} m/s ({r['why']})", "", "`" + command(s) + "`", "",
                f"Solved in {r['wall'] / 60:.1f} min. " + _status("The optimum", o) + "; "
                + (f"its best sinusoid: IPOPT `{b['solver_status']}`"
                   + ("" if b["solver_success"] else " — **did not converge**") if b else "no sinusoid solved") + "."]
        pr = sm["proof"]
        if pr:
            out[-1] += (f" **The proof {'holds' if pr['holds'] else 'fails'}**: simulation `{pr['status']}`, "
                        f"{pr['periods_completed']} of {pr['periods']} periods, simulated mean speed "
                        f"{_g(pr['simulated_mean_speed'])} m/s and mean positive power "
                        f"{_g(pr['simulated_mean_power'])} W (worst period off by "
                        f"{_g(100 * pr['speed_error_max'], '.2g')} % and {_g(100 * pr['power_error_max'], '.2g')} %).")
        else:
            out[-1] += " No proof (the optimum did not converge)."
        out.append("")
        cols = [("optimum", _gait_column(o))]
        sc = _gait_column(b) if b else None
        if sc is not None:
            cols.append((f"best sinusoid (NLP, a = {b['amplitude']:.3g} rad)" if b["solver_success"] else
                         "best sinusoid (NLP; did not converge: its last iterate)", sc))
        mc = None
        if near is not None:
            mc = _map_column(near, mg)
            cols.append((f"map gait (a = {float(near['amplitude']):.12g} rad, f = {float(near['frequency']):.12g} Hz, "
                         f"{r['limits']})", mc))
        out += _table(cols, mg) + ["", NOTE, ""]
        if out_dir is not None and r.get("curves"):
            plot_period(r, out_dir / figure_name(r))
            out += [f"![the optimal periodic gait at {s.speed:g} m/s against its best sinusoid]({figure_name(r)})", ""]
        ok = bool(o["solver_success"])
        saved = []
        if ok and b and b["solver_success"]:
            saved.append(f"{_pct(o['mean_positive_power'], b['mean_positive_power'])} of the NLP sinusoid's mean "
                         f"positive power ({b['mean_positive_power']:.4g} W)")
        if ok and mc is not None:
            saved.append(f"{_pct(o['mean_positive_power'], mc['P+'])} of the map gait's"
                         + ("" if saved else " mean positive power") + f" ({mc['P+']:.4g} W at "
                         f"{mc['speed']:.4g} m/s" + (", a faster gait" if mc['speed'] > s.speed * 1.01 else
                                             ", a slower gait" if mc['speed'] < s.speed * 0.99 else "") + ")")
        if saved:
            out += [f"**The optimum saves** {' and '.join(saved)}; metabolic power {o['metabolic_power']:.4g} W "
                    f"against {mc['met']:.4g} W for the map gait. " if mc is not None else
                    f"**The optimum saves** {' and '.join(saved)}. ", ""]
            sin_ok = sc if b and b["solver_success"] else None
            out[-2] += "What it does differently: " + _differences(cols[0][1], sin_ok, mc, s) + _pulses(r)
            if r["limits"] == "no limits" and mc is not None:
                out[-2] += (f" The map reaches {mc['speed']:.4g} m/s only with the human limits off (its peak lean "
                            f"torque {mc['tau_r']:.3g} N m); the optimum sustains {s.speed:g} m/s within them.")
        elif not ok:
            out += ["The optimum did not converge, so this page claims no saving at this speed.", ""]
    return out


#: The mean positive powers of the page's fastest-steady-gait problems [W], with why: about 50 W of arms and
#: trunk is kept up for an hour by an untrained adult, 100 W briefly (:data:`bike_pin.control.HUMAN_LIMITS`
#: ``power``, sources there).
POWER_TARGETS = ((50.0, "what an untrained adult keeps up for an hour"),
                 (100.0, "the package's human limit: the peak aerobic power of the arms, kept up briefly"))


def power_command(settings) -> str:
    """The ``bike-pin optimize cruise --max-power`` command that solves ``settings`` (the seed, road)."""
    return (f"bike-pin optimize cruise --resistance road --max-power {settings.max_power:.12g} "
            + " ".join(f"--{k.replace('_', '-')} {getattr(settings, k):.12g}" for k in _FLAGS) + " --json")


def run_power_targets(powers=POWER_TARGETS, nodes: int = OPTIMAL_NODES, max_iter: int = OPTIMAL_MAX_ITER,
                      quiet: bool = False, **kw) -> list[dict]:
    """The fastest steady gait at each mean positive power of ``powers`` (``(power, why)``), as :func:`run_targets`."""
    import time

    from ..studies.optimal_gait import CruiseSettings, optimize_cruise

    out = []
    for power, why in powers:
        s = CruiseSettings(max_power=power, resistance="road", friction=road_friction(), nodes=nodes,
                           max_iter=max_iter, **kw)
        log = None if quiet else (lambda m, p=power: print(f"fastest steady gait at {p:g} W: {m}", file=sys.stderr))
        t0 = time.perf_counter()
        res = optimize_cruise("seed", s, log=log)
        out.append({"power": power, "why": why, "settings": s, "summary": res.summary(),
                    "wall": time.perf_counter() - t0})
    return out


def power_section(results: list[dict]) -> list[str]:
    """The lines of "The fastest steady gait a person keeps up" from :func:`run_power_targets`."""
    from ..control.limits import HUMAN_LIMITS

    out = ["## The fastest steady gait a person keeps up", "",
           "The title question as a steady state: the highest mean speed of a periodic gait whose mean positive "
           "power is at most P (`bike-pin optimize cruise --max-power P`: the same NLP, model, limits and "
           f"friction MU = {road_friction():g} as above, the speed the objective), at P = "
           + " and ".join(f"{p:g} W ({why})" for p, why in POWER_TARGETS) + ". The torque limits are "
           f"{HUMAN_LIMITS.steer_torque:g} and {HUMAN_LIMITS.lean_torque:g} N m, of which the optimizer uses 90 %; "
           "the optimizer keeps 95 % of the friction, at the collocation points and between them; the proof "
           "simulates with MU itself (a run that needs more ends `skid`).", "",
           "| P [W] | command | IPOPT | period [s] | mean speed [m/s] | mean positive power [W] | mean input power "
           "(the losses) [W] | peak tau_delta / tau_rho [N m] | peak steer / lean rate [rad/s] | friction needed "
           "rear / front (optimizer) | proof |",
           "|---|---|---|---|---|---|---|---|---|---|---|"]
    held = []
    for r in results:
        sm, s = r["summary"], r["settings"]
        o, pr = sm["optimum"], sm["proof"] or {}
        proof = (f"{'holds' if pr.get('holds') else 'fails'}: `{pr.get('status')}`, simulated "
                 f"{_g(pr.get('simulated_mean_speed'))} m/s at {_g(pr.get('simulated_mean_power'))} W"
                 + (f", friction needed {_g(max(pr['max_friction_utilization'].values()), '.3g')}"
                    if pr.get("max_friction_utilization") else "")) if pr else "none (did not converge)"
        ok = bool(o["solver_success"])
        out.append(f"| {r['power']:g} | `{power_command(s)}` | {o['solver_status']}, {o['iterations']} it | "
                   + (f"{o['period']:.4g} | {o['mean_speed']:.4g} | {o['mean_positive_power']:.4g} | "
                      f"{o['mean_input_power']:.4g} | {o['peak_tau']['delta']:.3g} / {o['peak_tau']['rho']:.3g} | "
                      f"{o['peak_rate']['delta']:.3g} / {o['peak_rate']['rho']:.3g} | "
                      f"{o['friction_needed']['rear']:.3g} / {o['friction_needed']['front']:.3g}"
                      if ok else "— | — | — | — | — | — | —") + f" | {proof} |")
        if ok and pr.get("holds"):
            held.append((r, o, pr))
    out.append("")
    if held:
        r, o, pr = max(held, key=lambda x: x[1]["mean_speed"])
        out += [f"**The answer**: at {r['power']:g} W a person keeps the seed bicycle at {o['mean_speed']:.3g} m/s "
                f"({3.6 * o['mean_speed']:.3g} km/h) on the road by steering alone, a gait of period "
                f"{o['period']:.3g} s, proved by simulation ({_g(pr['simulated_mean_speed'])} m/s). "
                "What it asks of the tyres and the arms is in the table; each power figure is mechanical, at the "
                "handlebars and the hips.", ""]
    else:
        out += ["**No answer here**: no optimum of this section converged with a proof that holds (the table "
                "says which failed and how).", ""]
    return out


__all__ = ["AT_BOUND", "IDLE", "NOTE", "POWER_TARGETS", "command", "figure_name", "plot_period", "power_command",
           "power_section", "road_friction", "run_power_targets", "run_targets", "section", "target_settings"]
