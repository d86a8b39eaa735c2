"""The gait-maps page's section on a real bicycle with a leaning rider (:func:`real_section`).

Its maps (``real_*`` of :func:`bike_pin.studies.gait_maps.map_definitions`) and what they show;
every number comes from their sweep tables and the parameter set.
"""
from __future__ import annotations

import math

import numpy as np

from ..studies.gait_maps import AMPLITUDE, DEFAULT_GAIT, FREQUENCY, REAL_HIGH_FREQUENCY, REAL_ROLL_RATE
from .gait_maps_text import (
    best_stabilized,
    concat_tables,
    exact,
    gait_text,
    reproduce,
    simulate_command,
    simulated_peak_rate,
    status_counts,
    summary_line,
    upper_body,
)


def real_section(maps: list[dict], tables: dict[str, object], real_cmd: str, real) -> list[str]:
    """The page's section on the real bicycle: its maps, and what they show (every number from the tables)."""
    from ..control.limits import HUMAN_LIMITS, LEAN_TORQUE_FACTOR
    from ..params import resolve_params

    t_r, t_rl = tables["real_amplitude_frequency"], tables["real_amplitude_frequency_limited"]
    t_rr = tables["real_roll_rate_amplitude"]
    t_z, t_zl = tables["real_amplitude_frequency_rest"], tables["real_amplitude_frequency_rest_limited"]
    seed_vc = tables["seed_amplitude_frequency"]["critical_speed"].dropna()
    vc = t_r["critical_speed"].dropna()
    vc = float(vc.iloc[0]) if len(vc) else None
    name = real.name if real is not None else real_cmd
    lines = [f"`{real_cmd}` ({name})"
             + (": a bicycle and rider measured for bicycleparameters, the rider split at the hips onto the lean "
                "hinge by the rule of `bike_pin.params.bicycleparameters` (the lower body rides with the rear frame, "
                "the upper body leans)." if real_cmd.startswith("bicycleparameters:") else ".")
             + (" `--bp-data` is the project's test data: regenerate the page from a checkout."
                if "tests/data" in real_cmd else "")]
    if real is not None and real.rider is not None:
        u, s = upper_body(real), upper_body(resolve_params("seed"))
        lines[-1] += (f" Its upper body: {u['mass']:.1f} kg, mass centre {u['arm']:.3f} m from the hinge, lean "
                      f"inertia about the hinge {u['inertia']:.2f} kg m^2; the seed's idealized rider: "
                      f"{s['mass']:.1f} kg, {s['arm']:.3f} m, {s['inertia']:.2f} kg m^2 (its I_xx alone is "
                      f"{np.asarray(resolve_params('seed').rider.inertia)[0][0]:.0f} kg m^2, an idealization): "
                      f"the real "
                      f"upper body has {u['inertia'] / s['inertia']:.2f} of the seed rider's lean inertia. The "
                      f"run stops with status `torque_limit` where |tau_rho| reaches {LEAN_TORQUE_FACTOR:g} x "
                      f"m g |c - h| = {LEAN_TORQUE_FACTOR * u['gravity_torque']:.0f} N m "
                      "(`bike_pin/control/limits.py`).")
    if vc is not None:
        lines[-1] += (f" Its io-phi-rho critical speed is v_c = {vc:.4f} m/s"
                      + (f" (the seed's: {float(seed_vc.iloc[0]):.4f} m/s)" if len(seed_vc) else "") + ".")
    lines.append("")
    for m in maps:
        if m["id"].startswith("real_"):
            t = tables[m["id"]]
            lines += [f"### {m['title'][0].upper()}{m['title'][1:]}", "", f"![{m['title']}]({m['id']}.png)", "",
                      summary_line(t, real_cmd), ""]
    # what they show
    lines += ["### What the real bicycle's maps show", ""]
    tl = t_r[t_r["status"] == "torque_limit"]
    txt = (f"**With the scenario's initial roll rate** ({DEFAULT_GAIT['roll_rate']:g} rad/s) {len(tl)} of {len(t_r)} "
           f"gaits end with `torque_limit`")
    if len(tl):
        txt += (f", at t = {tl['t_event'].min():.2f}-{tl['t_event'].max():.2f} s (median {tl['t_event'].median():.2f} "
                f"s), the upper body leaned to |rho| = {tl['max_abs_rho'].median():.2f} rad (median) by then")
        if len(tl) == len(t_r) and tl["t_event"].max() < 0.5 / FREQUENCY[1]:
            txt += (f": every run stops within the first half swing ({0.5 / FREQUENCY[1]:g} s) of the fastest gait, "
                    "whatever the gait")
    txt += "."
    if len(tl) > len(t_r) / 2:
        txt += (" At rest the bicycle cannot steer itself upright (no speed, no steering balance): the "
                "pole-placement law (the scenario's poles, placed on this bicycle's own linearization at v = 0) "
                "balances the roll kick with the reaction of the lean torque alone, and the angular momentum the "
                "upper body must take from the frame is its lean inertia times its lean rate, so a body with a "
                "fraction of the seed rider's lean inertia must lean that much faster and farther; the law then asks "
                "for more lean torque than the bound.")
    fl = t_rl[t_rl["status"] == "fell"]
    if len(fl):
        txt += (f" Within the human-scale limits the law cannot have that torque: {len(fl)} of {len(t_rl)} gaits fall, "
                f"at t = {fl['t_event'].median():.2f} s (median), the lean torque on its limit "
                f"{100 * fl['lean_saturation_fraction'].median():.0f} % of the run (median) and the upper body "
                f"swung to |rho| = {fl['max_abs_rho'].median():.1f} rad (median; the model has no stop on the lean "
                "hinge)" + (f"; the others: {status_counts(t_rl[t_rl['status'] != 'fell'])}" if len(fl) < len(t_rl)
                            else "") + ".")
    rr = t_rr.sort_values("roll_rate")
    fin = rr[rr["status"] == "finished"]
    if len(fin):
        txt += (f" The roll-rate map ({FREQUENCY[1]:g} Hz) brackets it: runs finish only for initial roll rates "
                f"{float(fin['roll_rate'].min()):+.12g} to {float(fin['roll_rate'].max()):+.12g} rad/s "
                f"({len(fin)} of {len(rr)} runs; "
                f"the others: " + status_counts(rr[rr["status"] != "finished"]) + ").")
    else:
        txt += f" On the roll-rate map ({FREQUENCY[1]:g} Hz) no run finishes ({status_counts(rr)})."
    lines += [txt, ""]
    # from rest
    fz = t_z[t_z["status"] == "finished"]
    txt = (f"**From rest (initial roll rate 0)** {len(fz)} of {len(t_z)} gaits finish (" + status_counts(t_z) + ")")
    if len(fz):
        b = fz.loc[fz["speed_at_switch"].idxmax()]
        txt += (f"; the fastest, {gait_text(b)}, reaches {b['speed_at_switch']:.3f} m/s at the switch"
                + reproduce(b, real_cmd) + (f", {100 * b['speed_at_switch'] / vc:.0f} % of v_c" if vc else "")
                + f", with peak |tau_rho| {b['peak_tau_rho']:.0f} N m ({b['rms_tau_rho_gait']:.0f} N m rms during the "
                  f"gait) and peak |tau_delta| {b['peak_tau_delta']:.0f} N m; the finished gaits are at "
                  f"{exact(fz['frequency'].min())}-{exact(fz['frequency'].max())} Hz")
        if b["frequency"] >= FREQUENCY[1] - 0.1 * (FREQUENCY[1] - FREQUENCY[0]):
            txt += (f" (the fastest gaits sit at the top of the swept frequencies, up to {FREQUENCY[1]:g} Hz: the "
                    "high-frequency maps go on from there)")
        above = fz[fz["speed_at_switch"] > vc] if vc else fz.iloc[:0]
        txt += (f". {len(above)} of them switch above v_c" if vc else "") + "."
    else:
        txt += "."
    fzl = t_zl[t_zl["status"] == "finished"]
    txt += (f" Within the human-scale torque limits {len(fzl)} of {len(t_zl)} finish (" + status_counts(t_zl) + ")")
    if len(fzl):
        b = fzl.loc[fzl["speed_at_switch"].idxmax()]
        txt += (f"; the fastest finished gait reaches {b['speed_at_switch']:.3f} m/s at the switch"
                + reproduce(b, real_cmd))
    txt += "."
    lines += [txt, ""]
    # higher gait frequencies, from rest
    t_h, t_hl = tables["real_amplitude_high_frequency_rest"], tables["real_amplitude_high_frequency_rest_limited"]
    for label, t in ((f"**From rest at {REAL_HIGH_FREQUENCY[0]:g}-{REAL_HIGH_FREQUENCY[1]:g} Hz**", t_h),
                     ("**The same within the human-scale limits:**", t_hl)):
        f_ = t[t["status"] == "finished"]
        st = t[t["stabilized"]]
        txt = f"{label} {len(f_)} of {len(t)} gaits finish and {len(st)} end stabilized (" + status_counts(t) + ")"
        if len(st):
            b = st.loc[st["speed_at_switch"].idxmax()]
            lo = st.loc[st["frequency"].idxmin()]
            txt += (f"; the lowest gait frequency with a stabilized gait is {exact(lo['frequency'])} Hz (delta_a = "
                    f"{exact(lo['amplitude'])} rad, {lo['speed_at_switch']:.3f} m/s at the switch"
                    f"{reproduce(lo, real_cmd)}); the fastest stabilized gait, {gait_text(b)}, reaches "
                    f"{b['speed_at_switch']:.3f} m/s at the switch{reproduce(b, real_cmd)} and "
                    f"{b['final_speed']:.3f} m/s at the end, with peak |tau_rho| {b['peak_tau_rho']:.0f} N m "
                    f"({b['rms_tau_rho_gait']:.0f} N m rms during the gait) and peak |tau_delta| "
                    f"{b['peak_tau_delta']:.0f} N m ({b['rms_tau_delta_gait']:.0f} N m rms)")
        elif len(f_):
            b = f_.loc[f_["speed_at_switch"].idxmax()]
            txt += (f"; the fastest finished gait reaches {b['speed_at_switch']:.3f} m/s at the switch"
                    + reproduce(b, real_cmd))
        lines += [txt + ".", ""]
    # the finding
    best = [(label, best_stabilized(t), t) for label, t in (("without torque limits", t_r),
                                                  ("within the human-scale limits", t_rl),
                                                  ("from rest", t_z), ("from rest, within the limits", t_zl),
                                                  ("on the roll-rate map", t_rr),
                                                  (f"from rest, {REAL_HIGH_FREQUENCY[0]:g}-"
                                                   f"{REAL_HIGH_FREQUENCY[1]:g} Hz",
                                                   t_h),
                                                  (f"from rest, {REAL_HIGH_FREQUENCY[0]:g}-{REAL_HIGH_FREQUENCY[1]:g} "
                                                   "Hz, within the limits", t_hl))]
    found = [(label, b, t) for label, b, t in best if b is not None]
    n_all = sum(len(t) for _, _, t in best)
    if found:
        label, b, t = max(found, key=lambda x: x[1]["speed_at_switch"])
        n_st = sum(int(t["stabilized"].sum()) for _, _, t in best)
        stab = concat_tables([t[t["stabilized"]] for _, _, t in best])
        txt = (f"**Finding.** The best gait found for {name} ({label}): {gait_text(b)}: {b['speed_at_switch']:.3f} m/s "
               f"at the switch{reproduce(b, real_cmd)}, {b['final_speed']:.3f} m/s at the end, peak |tau_rho| "
               f"{b['peak_tau_rho']:.0f} N m, "
               f"peak |tau_delta| {b['peak_tau_delta']:.0f} N m. {n_st} of {n_all} runs of the real bicycle's maps end "
               f"stabilized, all with "
               + (f"initial roll rate {stab['roll_rate'].min():g} rad/s"
                  if stab["roll_rate"].min() == stab["roll_rate"].max()
                  else f"initial roll rates {stab['roll_rate'].min():+.3g} to {stab['roll_rate'].max():+.3g} rad/s")
               + f" and gait frequencies {exact(stab['frequency'].min())}-"
               f"{exact(stab['frequency'].max())} Hz ({stab['frequency'].min() / DEFAULT_GAIT['frequency']:.1f}x the "
               f"seed's {DEFAULT_GAIT['frequency']:g} Hz or more)")
        lim = [(lb, bb) for lb, bb, _ in found if "limits" in lb]
        if b["frequency"] >= REAL_HIGH_FREQUENCY[1] or b["amplitude"] >= AMPLITUDE[1]:
            txt += "; the best gait is on the edge of the swept range, so faster ones may lie beyond it"
        if lim:
            lb, bb = max(lim, key=lambda x: x[1]["speed_at_switch"])
            txt += (f"; within the human-scale limits the best is {gait_text(bb)} ({lb}): "
                    f"{bb['speed_at_switch']:.3f} m/s at the switch")
            if real is not None:
                # the rate the steer reaches in the simulated run (the command's 2 pi delta_a / T is not it:
                # the steer follows it through the steer loop and its torque limit)
                sim = simulated_peak_rate(real, bb)
                txt += (f", its steer swinging at up to |delta_dot| = {sim['peak_rate']:.1f} rad/s during the gait "
                        f"(simulated: `{simulate_command(bb, real_cmd)}`, the peak of its samples; the command "
                        f"alone would swing at 2 pi delta_a / T = "
                        f"{2 * math.pi * bb['amplitude'] * bb['frequency']:.1f} rad/s; the human steer-rate limit "
                        f"of `HUMAN_LIMITS` is {HUMAN_LIMITS.steer_rate:g} rad/s)")
        else:
            txt += "; within the human-scale limits none ends stabilized"
        if not t_r["stabilized"].any() and not t_z["stabilized"].any():
            txt += (f". The seed's gait family at the seed's frequencies ({FREQUENCY[0]:g}-{FREQUENCY[1]:g} Hz) "
                    "does not "
                    "carry over: with the scenario's roll kick the lean loop runs away, and from rest the gait "
                    "does not "
                    "pass v_c")
        txt += "."
        lines += [txt, ""]
    else:
        lines += [f"**Finding: no gait in the swept range propels this bicycle to a speed where it can be "
                  f"stabilized** (0 of {n_all} runs; delta_a {AMPLITUDE[0]:g}-{AMPLITUDE[1]:g} rad, "
                  f"{FREQUENCY[0]:g}-{REAL_HIGH_FREQUENCY[1]:g} Hz, initial roll rates "
                  f"{DEFAULT_GAIT['roll_rate']:g}, 0 and "
                  f"{REAL_ROLL_RATE[0]:g} to {REAL_ROLL_RATE[1]:g} rad/s, with and without the human-scale limits). "
                  f"The seed's sinusoidal gait and the scenario's lean loop do not carry over to a measured upper "
                  f"body: with the scenario's initial roll rate the lean loop runs away "
                  f"({int((t_r['status'] == 'torque_limit').sum())} of {len(t_r)} runs `torque_limit`)"
                  + (f", and from rest the fastest finished gait reaches {fz['speed_at_switch'].max():.3f} m/s at the "
                     f"switch, below v_c" if len(fz) and vc and fz["speed_at_switch"].max() <= vc else "")
                  + ". Propelling this bicycle needs more than another point of the seed's gait family: a gait "
                    "designed for it (e.g. `bike-pin optimize --params ...`) or a lean loop tuned to a real body.", ""]
    return lines


__all__ = ["real_section"]
