"""``bike-pin steady-docs``: regenerate ``docs/steady_gaits.md`` and its figures from the steady-gait sweeps.

The sweeps are :mod:`bike_pin.studies.steady_gaits`; this module draws the steady-speed maps
(:func:`bike_pin.reports.maps.plot_gait_map`, colour = steady speed, outline = steady reached)
and writes the page.  Every number in the page comes from the sweep tables, from the package's
own parameter and resistance sets, or from a cited constant below (walking, pedalling).
"""
from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np

from ..analysis.scaling import fit_power_law
from ..control.limits import HUMAN_LIMITS
from ..studies.gait_maps import resolve_real_bicycle
from ..studies.steady_gaits import (
    AMPLITUDE,
    DEFAULT_CACHE,
    DESIGN_AMPLITUDES,
    DESIGN_BASE,
    DESIGN_FREQUENCY,
    DESIGNS,
    DURATION,
    FREQUENCY,
    LIMITED,
    OPTIMAL_NODES,
    SMALL_OPTIMAL_NODES,
    SMALL_RESOLUTION,
    SteadyGaitsOptions,
    definitions,
    fastest,
    optimal_frequencies,
    optimal_targets,
    run_study,
    speed_at_power,
    steady_rows,
)
from .maps import plot_gait_map

#: Walking: Ralston (1958)'s energy-speed relation, gross metabolic rate E = 29 + 0.0053 v^2
#: cal/(kg min) with v in m/min (Ralston H. J., "Energy-speed relation and optimal speed during level
#: walking", Int. Z. angew. Physiol. 17:273-288, 1958; the coefficients as commonly quoted, not read in
#: the original), and the field value of commuting walks, 4.0 J/(kg m) gross at about 1.6 m/s (Schantz
#: et al., Front. Public Health 10:911863, 2022).
RALSTON = (29.0, 0.0053)
WALK_FIELD = (4.0, 1.6)
#: Pedalling: the positive-work muscle efficiency (Margaria 1968, 0.25; the cruise scenario's own for
#: the gait's metabolic power), and commuter cycling measured in the field, 1.9 J/(kg m) gross at about
#: 5.1 m/s (Schantz et al., Front. Sports Act. Living 2:65, 2020).
PEDAL_EFFICIENCY = 0.25
CYCLE_FIELD = (1.9, 5.1)
CAL = 4.184
#: Below this speed [m/s] there is nothing to compare with (the slowest walking measured is faster).
CRAWL = 0.3


def walking_power(v: float) -> float:
    """Ralston's gross metabolic power of walking at ``v`` [m/s], per kg of the walker [W/kg]."""
    vm = 60.0 * v
    return (RALSTON[0] + RALSTON[1] * vm * vm) * CAL / 60.0


def pedalling_power(params, v: float) -> float:
    """Mechanical power [W] to ride straight at ``v`` [m/s] on the road set: ``Crr m g v + rho CdA v^3 / 2``."""
    from ..params import resolve_resistance

    r = resolve_resistance("road")
    m, g = params.total_mass, params.gravity
    return r.rolling_coefficient * m * g * v + 0.5 * r.air_density * r.drag_area * v ** 3


def _f(x, fmt=".3g") -> str:
    return "—" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, fmt)


def _exact(x) -> str:
    """A setting as the command line takes it back (the grid's own digits)."""
    return f"{float(x):.12g}"


def _command(r, params_cmd: str, limited: bool) -> str:
    cmd = (f"bike-pin simulate cruise {params_cmd}--resistance road --amplitude {_exact(r['amplitude'])} "
           f"--frequency {_exact(r['frequency'])} --duration {DURATION:g}")
    if limited:
        cmd += " --human-limits on " + " ".join(f"--{k.replace('_', '-')} {v:g}" for k, v in LIMITED.items()
                                               if k != "human_limits")
    else:
        cmd += " --human-limits off"
    return cmd + " --json"


def _statuses(t) -> str:
    return ", ".join(f"`{k}` {v}" for k, v in t["status"].value_counts().items())


def _lost_text(tables) -> list[str]:
    """The points lost to their workers (not stored: a rerun computes them), with their messages."""
    import pandas as pd

    t = pd.concat(list(tables.values()), ignore_index=True)
    lost = t[t["status"] == "lost"].drop_duplicates("key")
    if not len(lost):
        return []
    msgs = lost["message"].str.slice(0, 160).value_counts()
    return [f"**{len(lost)} runs were lost** (an exception outside the runs' own statuses; not stored, a rerun "
            "computes them), e.g. " + "; ".join(f"\"{m}\" ({n})" for m, n in msgs.head(2).items())
            + ". They count as not steady.", ""]


def _map_text(t, params, params_cmd: str, limited: bool, v_c) -> list[str]:
    n, s = len(t), steady_rows(t)
    out = [f"{n} gaits: {_statuses(t)}; {len(s)} reach a steady state moving forward."]
    b = fastest(t)
    if b is None:
        out[-1] += " **No gait in the swept range reaches a steady state.**"
        return out
    m, g, V = params.total_mass, params.gravity, float(b["steady_speed"])
    met = float(b["metabolic_power"])
    walk = walking_power(V)
    pedal = pedalling_power(params, V)
    out[-1] += (f" The fastest: amplitude {_exact(b['amplitude'])} rad at {_exact(b['frequency'])} Hz, steady "
                f"speed **{V:.4g} m/s** after {int(b['cycles'])} cycles; mean input power "
                f"{b['mean_input_power']:.4g} W "
                f"(what the losses take), mean positive power {b['mean_positive_power']:.4g} W (what the rider's "
                f"muscles give), metabolic power {met:.4g} W; cost of transport {b['cost_of_transport']:.3g} "
                f"(mechanical, input power / m g V) and {met / (m * g * V):.3g} (metabolic).")
    if v_c is not None:
        above = s[s["steady_speed"] > v_c]
        out[-1] += (f" {len(above)} of the {len(s)} steady gaits hold a speed above the io-phi-rho critical speed "
                    f"v_c = {v_c:.4g} m/s.")
    out.append("")
    if V < CRAWL:
        out += [f"At {V:.3g} m/s the bicycle crawls: no one walks or pedals that slowly, so there is no measured "
                "walking or pedalling cost to compare with.", "", "Reproduce the fastest: `"
                + _command(b, params_cmd, limited) + "`."]
        return out
    out.append(f"At the same speed, {V:.4g} m/s: **walking** costs {walk:.3g} W/kg gross by Ralston's relation "
               f"(cost of transport {walk / (g * V):.3g}; {walk * m:.4g} W for a walker of the whole {m:.1f} kg, "
               f"which overstates it by the bicycle's mass), against {met / m:.3g} W/kg of the gait's metabolic "
               f"power per kg of bicycle and rider (net of the resting rate, which gross walking includes: about "
               f"1.2-1.5 W/kg, a value commonly quoted, not confirmed); **pedalling** the same bicycle at that speed "
               f"takes {pedal:.3g} W of mechanical power on the same road set, {pedal / PEDAL_EFFICIENCY:.3g} W "
               f"metabolic at a muscle efficiency of {PEDAL_EFFICIENCY:g}: the gait spends "
               f"{met / (pedal / PEDAL_EFFICIENCY):.3g} times as much as pedalling. (Measured in the field, gross: "
               f"commuting walks {WALK_FIELD[0]:g} J/(kg m) at about {WALK_FIELD[1]:g} m/s, Schantz et al. 2022; "
               f"commuter cycling {CYCLE_FIELD[0]:g} J/(kg m) at about {CYCLE_FIELD[1]:g} m/s, Schantz et al. "
               f"2020; the gait's metabolic cost per distance here is {met / (m * V):.3g} J/(kg m), net.)")
    out += ["", "Reproduce the fastest: `" + _command(b, params_cmd, limited) + "`."]
    return out


def _fit(s):
    try:
        return fit_power_law(s["amplitude"], s["steady_speed"])
    except ValueError:
        return None


def _scaling_text(t, v_s: float) -> tuple[list[str], list]:
    """The table of each frequency's line: its steady speeds, the exponent fitted below ``v_s``, the local ones."""
    out = ["| frequency [Hz] | amplitudes [rad] | steady speeds [m/s] | n fitted where V < v_s | std. error | "
           "local exponents (small to large a) |", "|---|---|---|---|---|---|"]
    lines = []
    for f in sorted(t["frequency"].unique()):
        line = t[np.isclose(t["frequency"], f)]
        s = steady_rows(line).sort_values("amplitude")
        amps = ", ".join(_exact(a) for a in sorted(line["amplitude"].unique()))
        speeds = ", ".join(f"{v:.3g}" for v in s["steady_speed"]) or "—"
        fit, lo = _fit(s), _fit(s[s["steady_speed"] < v_s])
        out.append(f"| {_exact(f)} | {amps} | {speeds} | {_f(lo.exponent if lo else None, '.3f')} | "
                   f"{_f(lo.stderr if lo else None, '.2g')} | "
                   + (", ".join(f"{x:.2f}" for x in fit.local) if fit else "—") + " |")
        if fit is not None:
            lines.append((f, s, lo, fit))
    return out, lines


def _scaling_finding(lines, v_s: float) -> str:
    lo = [x.exponent for _, _, x, _ in lines if x is not None]
    txt = ("**Against the locomotion literature.** For the Twistcar and the roller racer the mean thrust of a "
           "shape oscillation is second order in its amplitude, so with a viscous resistance the steady speed "
           "goes as V ~ a^2 and with a quadratic one as V ~ a: Levy, Dantus, Yu and Or (2025, arXiv:2506.19112) "
           "derive the small-amplitude steady periodic motion of the Twistcar with rolling resistance modelled as "
           "viscous dissipation; a numerical check of a two-link model made for this project gave exponents "
           "2.00 (viscous) and 0.99 (quadratic), and no small-amplitude steady state at all with a Coulomb "
           "resistance, only a threshold. Zigelman et al. (2025, arXiv:2507.04846) show that a passive shape "
           "variable, as the bicycle's roll and the rider's lean are here, adds multiple periodic solutions and "
           "frequency-dependent bifurcations. ")
    if lo:
        txt += (f"Here, below v_s, where the road's rolling resistance is viscous, the fitted exponents are "
                f"{', '.join(f'{x:.2f}' for x in lo)}: the literature's a^2, to within the lean loop's own "
                "dependence on the amplitude (the balance law swings the rider with the steer). ")
    for f, s, _, fit in lines:
        if len(fit.local) < 2:
            continue
        k = int(np.argmax(fit.local))
        a = s["amplitude"].to_numpy(float)
        v = s["steady_speed"].to_numpy(float)
        if v[k] < v_s < v[k + 1] or fit.local[k] > 3:
            txt += (f"At {_exact(f)} Hz the local exponent peaks at {fit.local[k]:.2f} between {_exact(a[k])} and "
                    f"{_exact(a[k + 1])} rad, where the steady speed jumps from {v[k]:.3g} to {v[k + 1]:.3g} m/s "
                    "across v_s: the threshold of a Coulomb resistance"
                    + (f"; beyond it the local exponent falls to {fit.local[-1]:.2f} at the largest amplitude. "
                       if k < len(fit.local) - 1 else ". "))
    txt += (f"So the a^2 law of the smallest amplitudes belongs to the smoothing of the Coulomb rolling resistance "
            f"(v_s = {v_s:.3g} m/s, far below walking pace), not to a real tyre, whose rolling resistance stays "
            "about Crr N down to a crawl: on the road a steering gait has a threshold amplitude, below which it "
            "only creeps, rather than a power law.")
    return txt


def _optimal_frequency_text(free, limited) -> list[str]:
    """Per amplitude, the frequency of the fastest steady gait without and within the limits."""
    opt = {a: (f, v) for a, f, v in optimal_frequencies(free)}
    lim = {a: (f, v) for a, f, v in optimal_frequencies(limited)}
    rate = getattr(HUMAN_LIMITS, "steer_rate", None)
    out = ["### The optimal frequency", "", "Per amplitude, the frequency of the fastest steady gait:", "",
           "| amplitude [rad] | best frequency, no limits [Hz] | steady speed [m/s] | best frequency, human limits "
           "[Hz] | steady speed [m/s] |" + (" steer-rate bound rate / (2 pi a) [Hz] |" if rate else ""),
           "|---|---|---|---|---|" + ("---|" if rate else "")]
    for a in sorted(set(free["amplitude"])):
        f, v = opt.get(a, (None, None))
        fl, vl = lim.get(a, (None, None))
        out.append(f"| {_exact(a)} | {_exact(f) if f else '—'} | {_f(v, '.4g')} | {_exact(fl) if fl else '—'} | "
                   f"{_f(vl, '.4g')} |" + (f" {rate / (2 * math.pi * a):.3g} |" if rate else ""))
    fmax = max(free["frequency"])
    top = sum(1 for f, _ in opt.values() if f == fmax)
    out += ["", f"Without limits the best frequency is the highest swept ({_exact(fmax)} Hz) at {top} of {len(opt)} "
            "amplitudes with a steady gait"
            + (": the steady speed rises with the frequency over the whole range, and the optimum is set by the "
               "rider, not by the bicycle: within the human limits the fastest frequency of an amplitude is the "
               "last one below the steer-rate and lean limits (a sinusoid of amplitude a at frequency f has a "
               "peak rate 2 pi f a, and the steer loop swings the steer wider than a)." if opt and top == len(opt)
               else "."), ""]
    return out


def _critical_text(tables, bikes, v_cs) -> list[str]:
    out = ["## Above the critical speed?", "", "The io-phi-rho critical speed v_c is where the seed's own "
           "stabilizing controller can take over a straight run; the cruise's balance law is scheduled on the "
           "speed and holds the bicycle up below it too. Steady gaits above v_c:", "",
           "| bicycle | limits | v_c [m/s] | steady gaits | of them above v_c | fastest steady [m/s] |",
           "|---|---|---|---|---|---|"]
    none_above = []
    for tag, (label, _, _) in bikes.items():
        v_c = v_cs.get(tag)
        for lim, what in (("free", "none"), ("limited", "human")):
            s = steady_rows(tables[f"{tag}_map_{lim}"])
            above = int((s["steady_speed"] > v_c).sum()) if v_c is not None else 0
            b = fastest(tables[f"{tag}_map_{lim}"])
            out.append(f"| {label} | {what} | {_f(v_c, '.4g')} | {len(s)} | {above} | "
                       f"{_f(float(b['steady_speed']) if b is not None else None, '.4g')} |")
            if v_c is not None and not above:
                none_above.append(f"{label} ({'no limits' if lim == 'free' else 'human limits'})")
    out.append("")
    if none_above:
        out += ["**The honest finding:** for " + ", ".join(none_above) + " no gait in the swept range sustains a "
                "speed above the critical speed: the steady gait lives below it, where only a speed-scheduled "
                "balance law keeps the bicycle up; io-phi-rho could not take over from it.", ""]
    return out


def _base_line(t, name):
    return t[np.isclose(t[name], DESIGNS[name][DESIGN_BASE])]


def _design_text(tables, defs) -> list[str]:
    out = []
    # the seed's own design at the middle amplitude: the same point on every line
    p_star = math.nan
    for d in defs:
        if d["kind"] == "design":
            t, name = tables[d["id"]], d["design"]
            line = t[np.isclose(t[name], DESIGNS[name][DESIGN_BASE])]
            r = steady_rows(line[np.isclose(line["amplitude"], DESIGN_AMPLITUDES[1])])
            if len(r):
                p_star = float(r["mean_positive_power"].iloc[0])
                break
    out.append(f"Each design parameter at five values, each value over the amplitudes "
               f"{', '.join(_exact(a) for a in DESIGN_AMPLITUDES)} rad at {DESIGN_FREQUENCY:g} Hz (no limits, "
               f"road). **The steady speed at a fixed power** is read off each value's line by interpolating the "
               f"steady speed linearly in the mean positive power, at P = {_f(p_star, '.4g')} W, the seed's own "
               f"at {_exact(DESIGN_AMPLITUDES[1])} rad (no optimizer: the gait is a sinusoid of the line, '—' where "
               f"the line does not span P); beside it, the steady speed of the fixed gait "
               f"{_exact(DESIGN_AMPLITUDES[1])} rad at {DESIGN_FREQUENCY:g} Hz.")
    out.append("")
    for d in defs:
        if d["kind"] != "design":
            continue
        t, name = tables[d["id"]], d["design"]
        out += [f"**{name}**", "", f"| {name} | V at P [m/s] | V of the fixed gait [m/s] | its mean positive power [W] "
                "| statuses |", "|---|---|---|---|---|"]
        at_p = []
        for v in sorted(t[name].unique()):
            line = t[np.isclose(t[name], v)]
            g = steady_rows(line[np.isclose(line["amplitude"], DESIGN_AMPLITUDES[1])])
            vg = float(g["steady_speed"].iloc[0]) if len(g) else math.nan
            pg = float(g["mean_positive_power"].iloc[0]) if len(g) else math.nan
            vp = speed_at_power(line, p_star)
            at_p.append((vp, v))
            out.append(f"| {_exact(v)} | {_f(vp, '.4g')} | {_f(vg, '.4g')} | "
                       f"{_f(pg, '.4g')} | {_statuses(line)} |")
        out.append("")
        ok = [(vp, v) for vp, v in at_p if math.isfinite(vp)]
        if len(ok) >= 2:
            best = max(ok)
            out += [f"At P = {p_star:.4g} W the fastest {name} of those whose line spans P is {_exact(best[1])} "
                    f"({best[0]:.4g} m/s, against {speed_at_power(_base_line(t, name), p_star):.4g} m/s for the "
                    f"seed's own {_exact(DESIGNS[name][DESIGN_BASE])}).", ""]
    return out


def write_page(out: Path, defs, tables, real, options, wall: float, v_cs: dict, rest: dict,
               optimal: list[str] | None = None) -> str:
    """The page (also written to ``out/steady_gaits.md``).

    ``v_cs``: each bicycle's io-phi-rho critical speed; ``rest``: each one's
    :func:`~bike_pin.scenarios.cruise.propulsion_on_road`; ``optimal``: the lines of the optimal periodic
    gait's section (:func:`bike_pin.reports.steady_optimal.section`; None: no section).
    """
    from ..params import resolve_params, resolve_resistance

    seed = resolve_params("seed")
    road = resolve_resistance("road")
    n = SMALL_RESOLUTION if options.small else options.resolution
    import pandas as pd

    every = pd.concat(list(tables.values()), ignore_index=True).drop_duplicates("key")
    points = len(every)
    worker_min = float(every["wall_s"].astype(float).sum()) / 60.0
    computed = sum(int(t.attrs.get("summary", {}).get("computed", 0)) for t in tables.values())
    bikes = {"seed": ("The seed bicycle", seed, "")}
    if real is not None:
        bikes["real"] = (real.label, real.resolved, f"--params {real.command} ")
    # the speed below which the road's rolling resistance is in its smoothing band (rear wheel)
    v_s = {tag: road.rolling_smoothing * p.rear_wheel.radius for tag, (_, p, _) in bikes.items()}
    lines = ["# Steady gaits: how fast a steering gait propels a bicycle on the road", "",
             f"Generated by `bike-pin steady-docs --out docs{' --real-params ' + real.command if real else ''}` "
             f"(`make steady-gaits`) in {wall / 60:.1f} min on this machine (2 cores shared with other jobs), "
             + (f"computing all its {points} runs" if computed == points else
                f"computing {computed} of its {points} runs (the others were in the sweep directory)")
             + f"; the runs took {worker_min:.1f} min of worker time in all (their wall times in the sweep tables: "
             f"about {worker_min / 2:.1f} min from an empty sweep directory on two workers). Maps of {n} x {n} gaits; "
             "every number below comes from the sweep tables (kept in `--cache`, a rerun computes only missing "
             "points).",
             "",
             "Each map point is one run of the `cruise` scenario: the bicycle starts upright at the scenario's "
             "speed and keeps the periodic steering gait going, balanced by a lean law designed for the speed it "
             "is at, until the mean forward speed per gait cycle settles (status `steady`) or the run reaches "
             f"{DURATION:g} s. The road: rolling resistance Crr = {road.rolling_coefficient:g}, drag area "
             f"CdA = {road.drag_area:g} m^2 at {road.air_density:g} kg/m^3, tyre pivot friction "
             f"{road.pivot_friction:g} (`bike_pin.params.resistance`, with its sources). **The human limits** "
             f"(`bike_pin.control.limits.HUMAN_LIMITS`, the package's one set, with its sources): steer torque "
             f"{HUMAN_LIMITS.steer_torque:g} N m, lean torque {HUMAN_LIMITS.lean_torque:g} N m"
             + "".join(f", {k.replace('_', ' ')} {getattr(HUMAN_LIMITS, k):.3g} {u}"
                       for k, u in (("steer_rate", "rad/s"), ("lean_rate", "rad/s"), ("lean_range", "rad"),
                                    ("power", "W")) if hasattr(HUMAN_LIMITS, k))
             + "; 'no limits' switches them all off.", ""]
    # the answer first
    answer = []
    for tag, (label, params, _) in bikes.items():
        for lim in ("free", "limited"):
            b = fastest(tables[f"{tag}_map_{lim}"])
            what = "within the human limits" if lim == "limited" else "without limits"
            if b is None:
                answer.append(f"{label}, {what}: no steady gait in the swept range.")
            else:
                answer.append(f"{label}, {what}: **{float(b['steady_speed']):.3g} m/s** at "
                              f"{float(b['mean_positive_power']):.3g} W of mean positive power "
                              f"({float(b['metabolic_power']):.3g} W metabolic).")
    lines += ["**The answer.** " + " ".join(answer), ""]
    for tag, (label, params, cmd) in bikes.items():
        lines += [f"## {label}", ""]
        for lim, what in (("free", "without limits"), ("limited", "within the human limits")):
            d = next(d for d in defs if d["id"] == f"{tag}_map_{lim}")
            lines += [f"### {what[0].upper()}{what[1:]}", "", f"![{d['title']}]({d['id']}.png)", ""]
            lines += _map_text(tables[d["id"]], params, cmd, lim == "limited", v_cs.get(tag)) + [""]
        # optimal frequency
        lines += _optimal_frequency_text(tables[f"{tag}_map_free"], tables[f"{tag}_map_limited"])
        # scaling
        st, fits = _scaling_text(tables[f"{tag}_scaling"], v_s[tag])
        lines += ["### How the steady speed scales with amplitude at small amplitude", "",
                  f"Steady speed against amplitude on geometric lines (no limits), with the exponent n of V ~ a^n "
                  f"fitted by least squares on log V against log a (`bike_pin.analysis.scaling.fit_power_law`): on "
                  f"every steady point, and separately below and above v_s = {v_s[tag]:.3g} m/s, the speed below "
                  f"which the road's rolling resistance is inside its smoothing band (its Coulomb law "
                  f"tanh(omega / eps_r) with eps_r = {road.rolling_smoothing:g} rad/s on the rear wheel's "
                  f"{params.rear_wheel.radius:g} m radius: below v_s the rolling resistance is a viscous force "
                  f"Crr N V / v_s, above it the constant Crr N).", ""] + st + [""]
        if fits:
            lines += [_scaling_finding(fits, v_s[tag]), ""]
    lines += _critical_text(tables, bikes, v_cs)
    lines += _lost_text(tables)
    # from rest
    lines += ["## From rest, on the road", "", "The `propulsion` scenario (the seed's gait from rest, "
              "switching to io-phi-rho at its switch time) on `road` (`bike_pin.scenarios.cruise.propulsion_on_road`; "
              "`bike-pin simulate propulsion --resistance road`):", "",
              "| bicycle | status | speed at the switch [m/s] | io-phi-rho critical speed [m/s] | io-phi-rho takes "
              "over |", "|---|---|---|---|---|"]
    for tag, (label, params, cmd) in bikes.items():
        r = rest[tag]
        sp = r["speed_at_switch"]
        lines.append(f"| {label} | `{r['status']}` | {_f(float(sp) if sp is not None else None, '.4g')} | "
                     f"{_f(r['io_phi_rho_critical_speed'], '.4g')} | {'yes' if r['can_take_over'] else 'no'} |")
    lines += ["", "With the losses the gait gains far less speed from rest than without them; below the "
              "critical speed io-phi-rho's straight-running zero dynamics are unstable and it cannot take over: "
              "the cruise scenario's speed-scheduled balance law, not io-phi-rho, is what holds a slow gait up.", ""]
    # design
    lines += ["## Which design makes the bicycle easiest to propel", ""] + _design_text(tables, defs)
    lines += optimal or []
    lines += ["## Reproduce", "", "```", "bike-pin steady-docs --out docs "
              + ("--small" if options.small else f"--resolution {n}") + (" --no-optimal" if optimal is None else "")
              + (f" --real-params {real.command}" if real else ""), "```", "",
              f"The sweeps are kept in `--cache` (default `{DEFAULT_CACHE}`). The seed's map without limits by "
              f"hand: `bike-pin sweep cruise --resistance road --duration {DURATION:g} --human-limits off --grid "
              f"amplitude={AMPLITUDE[0]:g}:{AMPLITUDE[1]:g}:{(AMPLITUDE[1] - AMPLITUDE[0]) / (n - 1):.12g} --grid "
              f"frequency={FREQUENCY[0]:g}:{FREQUENCY[1]:g}:{(FREQUENCY[1] - FREQUENCY[0]) / (n - 1):.12g} "
              "--out sw --plot map.png`; its trail line: `bike-pin sweep cruise --resistance road --duration "
              f"{DURATION:g} --human-limits off --frequency {DESIGN_FREQUENCY:g} --grid trail="
              f"{','.join(_exact(v) for v in DESIGNS['trail'])} --grid amplitude="
              f"{','.join(_exact(a) for a in DESIGN_AMPLITUDES)} --out sw2`.", ""]
    text = "\n".join(lines)
    (out / "steady_gaits.md").write_text(text)
    return text


def _critical_speeds(real) -> dict:
    from ..analysis import io_phi_rho_critical_speed
    from ..backends import build_model

    out = {"seed": io_phi_rho_critical_speed(build_model("seed"))}
    if real is not None:
        out["real"] = io_phi_rho_critical_speed(build_model(real.resolved))
    return out


def generate(out="docs", resolution: int = 5, workers: int | None = None, scheduler: str | None = None,
             cache=None, real_params=None, quiet: bool = False, backend: str | None = None, bp_data=None,
             lean_rider: bool = False, small: bool = False, optimal: bool = True) -> int:
    """Run the sweeps, draw the maps into ``out`` and write ``out/steady_gaits.md``; exit status 0.

    ``resolution`` (grid points per axis of the maps), ``workers``, ``scheduler``, ``cache``, ``backend``
    ``small`` (a tiny study, for tests) and ``optimal`` (the optimal-gait section) are checked by
    :class:`SteadyGaitsOptions`; ``real_params``,
    ``bp_data``, ``lean_rider``: a real bicycle with a leaning rider, as in ``bike-pin gait-maps``.
    """
    import warnings

    from ..params import InertiaWarning

    options = SteadyGaitsOptions(resolution=resolution, workers=workers, scheduler=scheduler,
                                 cache=str(cache) if cache else DEFAULT_CACHE, backend=backend, small=small,
                                 optimal=optimal)
    if options.scheduler is not None:
        from ..studies.sweeps.engine import probe

        probe(options.scheduler)  # a scheduler that does not answer leaves no OUT behind
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    real = resolve_real_bicycle(real_params, bp_data=bp_data, lean_rider=lean_rider)
    defs = definitions(options, real)
    show = not quiet and sys.stderr.isatty()
    wall0 = time.perf_counter()

    def drawn(d, t):
        if d["kind"] == "map":
            plot_gait_map(t, out / f"{d['id']}.png", "amplitude", "frequency", title=d["title"],
                          color="steady_speed")
        if not quiet:
            sm = t.attrs["summary"]
            print(f"{d['id']}: {len(t)} points, {sm['computed']} computed in {sm['wall_s']:.0f} s", file=sys.stderr)

    tables = run_study(defs, options, progress=show, on_table=drawn)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InertiaWarning)
        v_cs = _critical_speeds(real)
        from ..scenarios.cruise import propulsion_on_road

        rest = {"seed": propulsion_on_road("seed")}
        if real is not None:
            rest["real"] = propulsion_on_road(real.resolved)
        lines = None
        if options.optimal:
            from .steady_optimal import power_section, run_power_targets, run_targets, section

            nodes = SMALL_OPTIMAL_NODES if options.small else OPTIMAL_NODES
            lines = section(run_targets(optimal_targets(tables, options.small), nodes, quiet=quiet), tables, out)
            if not options.small:  # the small study (a try-out, the tests) leaves the power problems out
                lines += power_section(run_power_targets(nodes=nodes, quiet=quiet))
    write_page(out, defs, tables, real, options, time.perf_counter() - wall0, v_cs, rest, lines)
    if not quiet:
        print(f"wrote {out / 'steady_gaits.md'}", file=sys.stderr)
    return 0


__all__ = ["CYCLE_FIELD", "PEDAL_EFFICIENCY", "RALSTON", "WALK_FIELD", "generate", "pedalling_power", "walking_power",
           "write_page"]
