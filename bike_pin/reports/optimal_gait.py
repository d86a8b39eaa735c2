"""The docs page of the optimal-gait study, ``docs/optimal_gait.md``, and its figures.

:func:`write_optimal_gait_page` runs the study (:func:`bike_pin.studies.optimal_gait.optimize_propulsion`)
for the seed bicycle at :data:`CASES`: without torque limits and with the person-scale limits
(:data:`bike_pin.control.HUMAN_LIMITS`), without resistance, then with the person-scale limits on the
``road`` resistance, without and with a dry-asphalt friction limit (:data:`DRY_ASPHALT_FRICTION`);
it plots each optimum beside its sinusoid (:func:`plot_gait`), tabulates the friction each needs
and writes the page from those runs (every number in it).  ``bike-pin optimize-docs`` calls it.
"""
from __future__ import annotations

import math
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ..analysis.metrics import forward_speed, sample_at
from ..control.limits import HUMAN_LIMITS
from ..studies.optimal_gait import (
    SEARCH_GRID,
    SETTLE_TIME,
    WARM_START_OPTIONS,
    OptimizeSettings,
    fastest,
    optimize_propulsion,
    utilization,
)
from ..util.files import atomic_write
from .optimal_gait_demands import OPTIMIZER_DT, demands_section, described_run, optimizer_samples, replay_ended_early
from .optimal_gait_friction import (
    DRY_ASPHALT_FRICTION,
    friction_section,
    reference_friction,
    reference_run,
)
from .plots import pyplot, save_png

#: The optimizer's bounds of a person (:data:`bike_pin.control.HUMAN_LIMITS`) where they are tighter
#: than :class:`~bike_pin.studies.optimal_gait.OptimizeSettings`' defaults: the lean hinge's stop and
#: the lean rate (the steer-rate bound, 5 rad/s, is already below a person's 6 rad/s).
HUMAN_BOUNDS = {"max_lean": HUMAN_LIMITS.lean_range, "max_lean_rate": HUMAN_LIMITS.lean_rate}

#: The cases of the page: name, ``(tau_delta_max, tau_rho_max)`` [N m], resistance set (None: the
#: parameter set's own, none), friction coefficient (None: no limit) and the other settings.
CASES = (("unlimited", (math.inf, math.inf), None, None, {}),
         ("person-scale", HUMAN_LIMITS.torques, None, None, HUMAN_BOUNDS),
         ("road", HUMAN_LIMITS.torques, "road", None, HUMAN_BOUNDS),
         ("road-dry-asphalt", HUMAN_LIMITS.torques, "road", DRY_ASPHALT_FRICTION, HUMAN_BOUNDS))


#: The friction-limited case is first solved on ``nodes // COARSE_DIVISOR`` intervals (75 of the page's
#: 300: 0.16 s), whose optimum starts the solve on ``nodes`` (:attr:`OptimizeSettings.coarse_nodes`).  From
#: the sinusoid's start, IPOPT on 300 intervals stopped at 1000 iterations at V(T) = 2.49 m/s (an
#: infeasible start: the clipped sinusoid, V(T) = 0.11 m/s, the dynamics off by 87 rad/s^2); the
#: 75-interval problem converges from it in 168 iterations (4.61 m/s), and from its optimum the
#: 300-interval solve passes 5 m/s in about 100 iterations.
COARSE_DIVISOR = 4
#: IPOPT's iteration limit of that case's solves: with the friction constraints at the collocation points
#: only, its 300-interval solve converged (Solve_Succeeded) in 1214 iterations from the 75-interval
#: optimum, past the default 1000; with them also between the points (``friction_points`` = 1, the
#: default) the page's run needs 330 (coarse) and 288 (fine): the limit is left as a margin.
FRICTION_MAX_ITER = 1500


def coarse_nodes(nodes: int, friction) -> int:
    """The coarse solve's intervals of a case of the page: ``nodes // COARSE_DIVISOR`` with a friction limit, else 0."""
    return nodes // COARSE_DIVISOR if friction is not None and nodes // COARSE_DIVISOR >= 2 else 0


def spectrum(t: np.ndarray, x: np.ndarray):
    """One-sided amplitude spectrum of ``x(t)`` (uniform samples): ``(f [Hz], |X|)``."""
    dt = t[1] - t[0]
    X = np.fft.rfft((x - np.mean(x)) * np.hanning(len(x)))
    return np.fft.rfftfreq(len(x), dt), 2 * np.abs(X) / np.sum(np.hanning(len(x)))


def _dominant(t, x) -> float:
    f, A = spectrum(t, x)
    return float(f[1 + int(np.argmax(A[1:]))])


def dominant_frequency(res, T) -> float:
    """The dominant frequency of the steer ``delta`` of a run until ``T`` [Hz]."""
    sel = res.t <= T + 1e-9
    return _dominant(res.t[sel], res.coord("delta")[sel])


def _mean_power(res, T) -> float:
    # input work until T over T (until the run's end over its length if it ended before T)
    k = sample_at(res, T)
    return float(res.work[k] / T) if k is not None else float(res.work[-1] / res.t[-1])


def plot_gait(og, path, title: str = None) -> None:
    """Steer, lean, roll, speed, torques, friction utilization, normal forces, steer spectrum: optimum vs sinusoid.

    The optimizer's own steer, lean, roll and speed are drawn dotted beside the simulated optimum (they
    part where the simulation ends early, a wheel lifting off).
    """
    plt = pyplot()
    model = og.replay.build_model()
    T = og.settings.duration
    runs = [("optimum (simulated)", og.replay, "C0")]
    ref = reference_run(og)
    if ref is not None:
        runs.append((ref[1], ref[0], "C1"))
    fig, ax = plt.subplots(4, 2, figsize=(11, 11))
    for label, res, c in runs:
        sel = res.t <= T + 1e-9
        t = res.t[sel]
        ax[0, 0].plot(t, res.coord("delta")[sel], c, label=label)
        ax[0, 1].plot(t, res.coord("rho")[sel], c)
        ax[1, 0].plot(t, res.coord("phi_r")[sel], c)
        ax[1, 1].plot(t, forward_speed(model, res)[sel], c)
        ax[2, 0].plot(t, res.tau[sel, 0], c, lw=0.8)
        ax[2, 0].plot(t, res.tau[sel, 1], c, lw=0.8, ls="--")
        f, A = spectrum(t, res.coord("delta")[sel])
        ax[2, 1].plot(f, A, c)
        util = utilization(res.contact_forces[sel])
        ax[3, 0].plot(t, util[:, 0], c, lw=0.8)
        ax[3, 0].plot(t, util[:, 1], c, lw=0.8, ls="--")
        ax[3, 1].plot(t, res.contact_forces[sel, 0, 0], c, lw=0.8)
        ax[3, 1].plot(t, res.contact_forces[sel, 0, 1], c, lw=0.8, ls="--")
    opt = optimizer_samples(og, model)  # the optimizer's own trajectory, beside its simulation
    ax[0, 0].plot(opt.t, opt.coord("delta"), "k", lw=0.6, ls=":", label="optimizer")
    ax[0, 1].plot(opt.t, opt.coord("rho"), "k", lw=0.6, ls=":")
    ax[1, 0].plot(opt.t, opt.coord("phi_r"), "k", lw=0.6, ls=":")
    ax[1, 1].plot(opt.t, model.forward_speed(opt.v), "k", lw=0.6, ls=":")
    ax[1, 1].plot([T], [og.optimal_speed], "kx", label="optimizer V(T)")
    ax[1, 1].axhline(og.v_min, color="0.6", lw=0.8, ls=":", label="end speed bound")
    ax[3, 0].set_ylim(0.0, 2.0)  # a wheel that unloads sends the utilization to infinity
    mu = og.settings.friction
    if mu is not None:
        ax[3, 0].axhline(mu, color="k", lw=0.8, ls=":", label=f"friction limit {mu:g}")
        ax[3, 0].legend(fontsize=8)
    for a, yl in zip(ax.flat, ("steer delta [rad]", "lean rho [rad]", "roll phi_r [rad]", "speed V [m/s]",
                               "tau_delta (-), tau_rho (--) [N m]", "|steer spectrum| [rad]",
                               "friction utilization rear (-), front (--)",
                               "normal force rear (-), front (--) [N]")):
        a.set_ylabel(yl)
        a.grid(alpha=0.3)
    for a in list(ax.flat[:5]) + list(ax.flat[6:]):
        a.set_xlabel("t [s]")
    ax[2, 1].set_xlabel("f [Hz]")
    ax[2, 1].set_xlim(0, 5)
    ax[0, 0].legend(fontsize=8)
    ax[1, 1].legend(fontsize=8)
    lim = og.settings.torque_limits
    limtxt = ("unlimited torques" if not np.all(np.isfinite(lim))
              else f"|tau_delta| <= {lim[0]:g}, |tau_rho| <= {lim[1]:g} N m")
    if og.settings.resistance is not None:
        limtxt += f", resistance {og.settings.resistance}"
    if mu is not None:
        limtxt += f", friction {mu:g}"
    fig.suptitle(title or f"optimal gait, T = {T:g} s, {limtxt}")
    fig.tight_layout()
    save_png(fig, path)
    plt.close(fig)


def gait_features(og) -> dict:
    """Shape of the simulated optimum until T: frequency, harmonics, time at the bounds.

    Where the simulation ended before T (a wheel lifted off, a tyre skidded), of the optimizer's
    trajectory instead (:func:`optimizer_samples`): a fraction of a second of simulation has no
    frequency to speak of.  ``source`` says which (``simulation`` or ``optimizer``).
    """
    T = og.settings.duration
    res, early, _ = described_run(og)
    sel = res.t <= T + 1e-9
    t, d = res.t[sel], res.coord("delta")[sel]
    f, A = spectrum(t, d)
    k1 = 1 + int(np.argmax(A[1:]))
    k3 = int(np.argmin(np.abs(f - 3 * f[k1])))
    lim = og.settings.torque_limits
    tr = np.abs(res.tau[sel, 1])
    return {"f_dominant": float(f[k1]), "third_harmonic": float(A[k3] / A[k1]),
            "steer_max": float(np.max(np.abs(d))),
            "steer_at_bound": float(np.mean(np.abs(d) > 0.95 * og.settings.max_steer)),
            "lean_torque_at_limit": float(np.mean(tr > 0.85 * lim[1])) if np.isfinite(lim[1]) else None,
            "roll_max": float(np.max(np.abs(res.coord("phi_r")[sel]))),
            "lean_max": float(np.max(np.abs(res.coord("rho")[sel]))),
            "lean_f_dominant": _dominant(t, res.coord("rho")[sel]),
            "mean_power": _mean_power(res, T), "source": "simulation" if early is None else "optimizer",
            "replay_end": early}


def sinusoid_features(og) -> dict:
    """Shape of the sinusoid beside the optimum (:func:`reference_run`) until T."""
    T = og.settings.duration
    res = reference_run(og)[0]
    sel = res.t <= T + 1e-9
    return {"f_dominant": _dominant(res.t[sel], res.coord("delta")[sel]),
            "roll_max": float(np.max(np.abs(res.coord("phi_r")[sel]))),
            "steer_max": float(np.max(np.abs(res.coord("delta")[sel]))),
            "lean_max": float(np.max(np.abs(res.coord("rho")[sel]))),
            "lean_f_dominant": _dominant(res.t[sel], res.coord("rho")[sel]),
            "mean_power": _mean_power(res, T)}


def _speed(x):
    return "—" if x is None else f"{x:.4f}"


def write_optimal_gait_page(out, nodes: int = 300, *, sweep_dir=None, workers: int | None = None,
                            log: Callable[[str], None] | None = None) -> Path:
    """Write ``optimal_gait.md`` and its figures into ``out`` (created) for the seed bicycle at :data:`CASES`.

    Returns the page's path.
    """
    import tempfile

    emit = log if log is not None else (lambda line: print(line, file=sys.stderr, flush=True))
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    # one sweep directory for the page: the two road cases compare with the same sinusoids (the
    # sweep runs them without a friction limit; the page shows the friction each needs)
    tmp = tempfile.TemporaryDirectory(prefix="bike_pin-optimal-gait-") if sweep_dir is None else None
    try:
        for name, lim, resistance, friction, bounds in CASES:
            s = OptimizeSettings(duration=12.0, nodes=nodes, max_steer_torque=lim[0], max_lean_torque=lim[1],
                                 resistance=resistance, friction=friction,
                                 coarse_nodes=coarse_nodes(nodes, friction),
                                 **({"max_iter": FRICTION_MAX_ITER} if friction is not None else {}), **bounds)
            emit(f"case {name}: torque limits {lim}, resistance {resistance or 'none'}, friction {friction}")
            og = optimize_propulsion("seed", s, search=True, log=emit,
                                     sweep_dir=sweep_dir if tmp is None else tmp.name, workers=workers)
            fig = out / f"fig_optimal_gait_{name}.png"
            plot_gait(og, fig)
            rows.append((name, lim, og, fig))
    finally:
        if tmp is not None:
            tmp.cleanup()
    page = out / "optimal_gait.md"
    text = optimal_gait_markdown(rows)
    atomic_write(page, lambda f: f.write(text.encode()))
    return page


def optimal_gait_markdown(rows) -> str:
    """The page's text from the studies ``rows``: ``(name, limits, OptimalGait, figure path)``."""
    # the page's fixed text, line for line as in docs/optimal_gait.md
    L = ["# The optimal steering gait", "",
         "Generated by `bike-pin optimize-docs` (every number below). The seed bicycle, from the propulsion",
         "scenario's initial state (delta = 0.1 rad, roll rate -0.1 rad/s, at rest), horizon T = 12 s: steer and",
         "lean torques that maximize the forward speed at T, on the exact nonlinear model (Radau collocation,",
         "IPOPT, exact derivatives), proved by simulation: the nonlinear simulator tracks the optimum with a",
         "time-varying LQR, then io-phi-rho takes over at T and stabilizes. Bounds: |phi_r| <= 0.5, |rho| <= 0.8,",
         "|delta| <= 0.8 rad, |delta_dot|, |rho_dot| <= 5 rad/s; at T |phi_r| <= 0.2, |rho| <= 0.5, "
         "|delta| <= 0.3 rad,",
         "roll and lean rates <= 1 rad/s, steer rate <= 3 rad/s, V(T) >= 1.2 times io-phi-rho's critical speed",
         "(`bike_pin.studies.optimal_gait.OptimizeSettings` justifies each). The optimizer may use 90 % of a torque",
         "limit, the simulator saturates at the limit (the rest is the tracking feedback's). The person-scale "
         f"cases hold the lean to a person's: |rho| <= {HUMAN_BOUNDS['max_lean']:.3f} rad (the lean hinge's stop), "
         f"|rho_dot| <= {HUMAN_BOUNDS['max_lean_rate']:.2f} rad/s (`bike_pin.control.HUMAN_LIMITS` cites both).", "",
         _cases_text(rows), "",
         _sweep_text(rows), "",
         "| case | torque limits [N m] | resistance | friction limit | gait | V(T) optimizer [m/s] | "
         "V(T) simulated [m/s] | final V after io-phi-rho [m/s] | work until T [J] | peak tau_delta [N m] | "
         "peak tau_rho [N m] | tracking error max [rad] | IPOPT |",
         "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for name, lim, og, fig in rows:
        rs, until = og.replay_summary, _until(og)
        limtxt = "none" if not np.isfinite(lim[0]) else f"{lim[0]:g} / {lim[1]:g}"
        head = f"| {name} | {limtxt} | {_resistance_name(og)} | {_mu(og.settings.friction)}"
        L.append(f"{head} | optimal | {og.optimal_speed:.4f} | {_speed(rs['simulated_speed'])} | "
                 f"{rs['final_speed']:.4f} ({rs['status']}) | {rs['work']:.1f}{until} | "
                 f"{rs['peak_tau_delta']:.1f}{until} | {rs['peak_tau_rho']:.1f}{until} | "
                 f"{rs['tracking_error_max']:.2e}{until} | {og.stats.status}, "
                 f"{og.stats.iterations} it, {og.stats.wall_s:.0f} s{_coarse_text(og)} |")
        s = og.sinusoid
        if s is None:
            fr = fastest(og.sinusoid_rows, stabilized=False)
            none = "no sinusoid of the sweep ends stabilized"
            if fr is None:
                L.append(f"{head} | sinusoid | — | {none}, none reaches T | | | | | | |")
            else:
                ws = (og.warm_start_source or {}).get("summary")
                if ws is not None and ws.get("sweep_key") == fr["key"]:
                    # the warm start is this gait's run: its work and peak torques until T
                    cells = f"{ws['work']:.1f} | {ws['peak_tau_delta']:.1f} | {ws['peak_tau_rho']:.1f}"
                else:
                    cells = (f"{fr['work_run']:.1f} (whole run) | {fr['peak_tau_delta_run']:.1f} (whole run) | "
                             f"{fr['peak_tau_rho_run']:.1f} (whole run)")
                L.append(f"{head} | {none}; fastest that reaches T: {fr['gait']}, not stabilized | — | "
                         f"{_speed(fr['speed_at_T'])} | {_speed(fr['final_speed'])} ({fr['status']}) | {cells} | | |")
        else:
            L.append(f"{head} | sinusoid {s['gait']} | — | {_speed(s['speed_at_T'])} | {s['final_speed']:.4f} "
                     f"({s['status']}) | {s['work']:.1f} | {s['peak_tau_delta']:.1f} | {s['peak_tau_rho']:.1f} | | |")
    L.append("")
    for name, lim, og, fig in rows:
        T = og.settings.duration
        rs = og.replay_summary
        feat = gait_features(og)
        if feat["source"] == "simulation":
            line = (f"**{name}**: simulated V(T) = {_speed(rs['simulated_speed'])} m/s against the optimizer's "
                    f"{og.optimal_speed:.4f} m/s; dominant steer frequency {feat['f_dominant']:.2f} Hz")
        else:
            line = (f"**{name}**: the simulation ended `{rs['status']}` at t = {feat['replay_end']:.2f} s, before T, "
                    f"so no simulated V(T) (the optimizer's {og.optimal_speed:.4f} m/s is not a motion on the "
                    f"ground); the optimizer's trajectory has a dominant steer frequency of "
                    f"{feat['f_dominant']:.2f} Hz")
        if og.sinusoid is not None and og.sinusoid["speed_at_T"]:
            sp = og.sinusoid["speed_at_T"]
            f_sin = dominant_frequency(og.sinusoid_run, T)
            line += (f"; the best sinusoid reaches {sp:.4f} m/s (margin {og.optimal_speed - sp:+.4f} m/s, "
                     f"x{og.optimal_speed / sp:.2f}), dominant frequency {f_sin:.2f} Hz.")
        else:
            fr = fastest(og.sinusoid_rows, stabilized=False)
            line += "; no sinusoid of the sweep ends stabilized with these limits"
            if fr is not None:
                sp = fr["speed_at_T"]
                vc = og.v_min / og.settings.end_speed_factor
                why = (f"below io-phi-rho's critical speed {vc:.4f} m/s" if sp <= vc
                       else "not upright and at constant speed at the end")
                line += (f" (the fastest that reaches T, {fr['gait']}, {sp:.4f} m/s, {fr['status']} but {why}; "
                         f"the optimum is x{og.optimal_speed / sp:.2f} of it; it is the warm start)")
            line += "."
        L += [line, "", f"![optimal gait, {name}]({fig.name})", ""]
    L += friction_section(rows)
    L += demands_section(rows)
    L += ["## What the optimum does differently", "", _paragraph(rows), ""]
    return "\n".join(L)


def _until(og) -> str:
    """The table's mark on a simulated figure of an optimum whose simulation ended before T."""
    early = replay_ended_early(og)
    return "" if early is None else f" (until {og.replay_summary['status']} at {early:.2f} s)"


def _coarse_text(og) -> str:
    """The IPOPT cell's note on the coarse solve that started this one (empty without)."""
    cs = getattr(og, "coarse_stats", None)
    if cs is None:
        return ""
    return (f" (started from the optimum on {og.settings.coarse_nodes} intervals: {cs.status}, {cs.iterations} it, "
            f"{cs.wall_s:.0f} s)")


def _resistance_name(og) -> str:
    return og.settings.resistance or "none"


def _mu(x) -> str:
    return "none" if x is None else f"{x:g}"


def _cases_text(rows) -> str:
    road = next((og for _, _, og, _ in rows if og.resistance and og.settings.resistance), None)
    txt = ("The cases: without torque limits and with the person-scale limits (`bike_pin.control.HUMAN_LIMITS`: "
           f"{HUMAN_LIMITS.steer_torque:g} N m at the handlebars, {HUMAN_LIMITS.lean_torque:g} N m at the rider's "
           "hips, and the lean's stop and rate), on the seed's model without resistance (as "
           "the seed: no dissipation, infinite friction); then the person-scale limits on the `road` resistance "
           "(`bike_pin.params.resistance.road`, sources in [dissipation.md](dissipation.md)")
    if road is not None:
        r = road.resistance
        txt += (f": rolling coefficient {r['rolling_coefficient']:g}, drag area {r['drag_area']:g} m^2 at "
                f"{r['air_density']:g} kg/m^3, tyre pivot friction {r['pivot_friction']:g}, steer and lean damping "
                f"{r['steer_damping']:g} and {r['lean_damping']:g} N m s/rad")
    txt += (f"), without a friction limit and with a dry-asphalt friction coefficient mu = {DRY_ASPHALT_FRICTION:g}. "
            "That value is conservative: the peak friction of a bicycle tyre on dry asphalt is about 1.0 (M. Hjort, "
            "A. Niska, *Measurements of bicycle tyres' friction characteristics*, VTI rapport 952, 2018), sliding "
            "friction 0.7-0.9 for motorcycle tyres of peak 1.2 (TRL report PPR496), and the project's notes give "
            "0.8-1.1 for dry asphalt. With a friction limit the NLP holds, at the start and at every collocation "
            "point, at the rear and the front contact, |tangential| <= 0.95 mu N (the rest is left to the "
            "tracking feedback, as for the torques) and N >= 20 N, with the exact contact forces of the model "
            "(those of `bike_pin.contact_forces`, the constrained dynamics with the resistance); the replay runs "
            "with `friction` = mu, so a simulation that needs more ends `skid`.")
    fr = next((og for _, _, og, _ in rows if og.settings.friction is not None and og.settings.coarse_nodes), None)
    if fr is not None:
        txt += (f" That case is first solved on {fr.settings.coarse_nodes} intervals from the warm start, and the "
                f"optimum found there, resampled on the {fr.settings.nodes} intervals, starts the solve of the "
                "table (with IPOPT's barrier parameter started at "
                f"{WARM_START_OPTIONS['ipopt.mu_init']:g} and decreased monotonically, so the start is kept); "
                f"the problem solved and reported is the one on {fr.settings.nodes} intervals "
                f"(`bike-pin optimize propulsion ... --coarse-nodes {fr.settings.coarse_nodes}`).")
    return txt


def _sweep_text(rows) -> str:
    grid = rows[0][2].sinusoid_sweep["grid"] if rows and rows[0][2].sinusoid_sweep else SEARCH_GRID
    axes = " x ".join(f"{k} {', '.join(f'{v:g}' for v in vals)}" for k, vals in grid.items())
    n = int(np.prod([len(v) for v in grid.values()]))
    stored = sum((og.sinusoid_sweep or {}).get("stored", 0) for _, _, og, _ in rows)
    T = rows[0][2].settings.duration if rows else 12.0
    more = f", and {stored} stored rows of the same problems from the sweep directory" if stored else ""
    return (f"The sinusoid is the best row of a gait-map sweep (`bike_pin.sweep`, {n} points: {axes}{more}) of the "
            f"propulsion scenario with the same torque limits (its options `max_steer_torque`, `max_lean_torque`: "
            f"the commands of every law saturated) and the same horizon (`switch_time` = T = {T:g} s, then "
            f"io-phi-rho until {T + SETTLE_TIME:g} s), so the sweep's speed at the switch is the speed at T. The "
            "best row is the fastest that ends stabilized (the sweep's criterion: finished, upright and at constant "
            "speed at the end, switched above io-phi-rho's critical speed); it is also the optimizer's warm start. "
            "The sinusoids are runs of the scenario as it is, not held to the optimizer's state bounds. Work and "
            "peak torques are until T, except where marked.")


def _paragraph(rows) -> str:
    out = []
    for name, lim, og, fig in rows:
        g = gait_features(og)
        sn = sinusoid_features(og) if reference_run(og) is not None else None
        txt = f"*{name}*"
        if g["source"] == "optimizer":
            txt += (f" (the optimizer's trajectory: its simulation ended {og.replay_summary['status']} at "
                    f"{g['replay_end']:.2f} s)")
        txt += f": the steer's dominant frequency is {g['f_dominant']:.2f} Hz"
        if sn is not None:
            same = abs(g["f_dominant"] - sn["f_dominant"]) < 0.15
            txt += (f" ({'about the same as' if same else 'against'} the sinusoid's {sn['f_dominant']:.2f} Hz)")
        txt += (f"; the steer reaches {g['steer_max']:.2f} rad"
                + (f" (sinusoid: {sn['steer_max']:.2f} rad)" if sn is not None else "")
                + f" and spends {100 * g['steer_at_bound']:.0f} % of the "
                f"time within 5 % of its {og.settings.max_steer:g} rad stop"
                + (" (a flat-topped wave)" if g["steer_at_bound"] > 0.15 else "")
                + f"; its third harmonic is {g['third_harmonic']:.2f} of the fundamental")
        if g["lean_torque_at_limit"] is not None:
            txt += (f"; the lean torque is within 15 % of its limit {100 * g['lean_torque_at_limit']:.0f} % of the "
                    "time" + (" (bang-bang, the mark of an optimum with a bounded input)"
                              if g["lean_torque_at_limit"] > 0.3 else ""))
        txt += (f"; the lean's dominant frequency is {g['lean_f_dominant']:.2f} Hz"
                + (f" (sinusoid: {sn['lean_f_dominant']:.2f} Hz)" if sn is not None else ""))
        txt += f"; roll up to {g['roll_max']:.2f} rad, lean up to {g['lean_max']:.2f} rad"
        if sn is not None:
            txt += f" (sinusoid: roll {sn['roll_max']:.2f}, lean {sn['lean_max']:.2f} rad)"
        txt += f"; mean input power {g['mean_power']:.0f} W"
        if sn is not None:
            txt += f" against the sinusoid's {sn['mean_power']:.1f} W"
        out.append(txt + ".")
    return ("The sinusoid swings the handlebars smoothly at one frequency and leaves the lean to a linear "
            "balance loop; the optimum swings the steer wider, out to its 0.8 rad stop, shapes steer and lean "
            "torques itself instead of through a fixed loop, and puts in far more work per cycle. In numbers "
            "(the simulated optimum until T; where its simulation ended before T, the optimizer's own trajectory, "
            f"sampled every {OPTIMIZER_DT:g} s, marked):\n\n- " + "\n- ".join(out) +
            "\n\nThe speed of the optimum oscillates within each cycle once the roll swings are large; the "
            "optimizer maximizes the speed at the instant T, and io-phi-rho then settles the bicycle at the final "
            "speed of the table. IPOPT finds a local optimum: the result depends on the warm start (the best "
            "stabilized sinusoid of the sweep, or the fastest that reaches T where none is stabilized), and a "
            "different start can end in a different local optimum.")


__all__ = ["CASES", "COARSE_DIVISOR", "DRY_ASPHALT_FRICTION", "FRICTION_MAX_ITER", "HUMAN_BOUNDS", "coarse_nodes",
           "OPTIMIZER_DT", "dominant_frequency", "friction_section", "gait_features", "optimal_gait_markdown",
           "optimizer_samples", "plot_gait", "replay_ended_early",
           "reference_friction", "reference_run", "sinusoid_features", "spectrum", "write_optimal_gait_page"]
