"""The sentences of the gait-maps page: what a sweep table says, in words.

Helpers of :mod:`bike_pin.reports.gait_maps` and :mod:`bike_pin.reports.gait_maps_real`:
rows picked from a map's table, a gait and a map summarized in one line, the rider's upper
body.  Every number comes from the tables (or the parameter set) given.
"""
from __future__ import annotations

import math

import numpy as np

from ..studies.gait_maps import DEFAULT_GAIT


def concat_tables(frames):
    """One table of the rows of ``frames`` (pandas)."""
    import pandas as pd

    return pd.concat(frames, ignore_index=True)


def best_stabilized(t):
    """The stabilized row of ``t`` with the highest speed at the switch (None: none is stabilized)."""
    ok = t[t["stabilized"]]
    if not len(ok):
        return None
    return ok.loc[ok["speed_at_switch"].idxmax()]


def row_at(t, **kv):
    """The first row of ``t`` whose settings are close to ``kv`` (None: none)."""
    sel = np.ones(len(t), bool)
    for k, v in kv.items():
        sel &= np.isclose(t[k].astype(float), float(v))
    rows = t[sel]
    return rows.iloc[0] if len(rows) else None


def fmt_number(x, fmt=".3f"):
    """``x`` formatted, a dash for None or a non-finite value."""
    return "—" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, fmt)


def exact(x) -> str:
    """A setting as printed and as the command line takes it back: the grid's own digits.

    The grids are cleaned to 12 significant digits when they are made (``clean_grid_value``), so
    ``:.12g`` gives back the very value that was run (0.536842105263, not 0.537: a torque-saturated
    run moves in the third digit when its amplitude moves in the fourth).
    """
    return f"{float(x):.12g}"


def gait_text(r) -> str:
    """The gait of row ``r`` in words: amplitude, frequency, roll rate and any torque limit, to the last digit."""
    out = (f"delta_a = {exact(r['amplitude'])} rad, 1/T = {exact(r['frequency'])} Hz, roll rate "
           f"{exact(r['roll_rate'] if math.isfinite(r['roll_rate']) else DEFAULT_GAIT['roll_rate'])} rad/s")
    for k, label in (("max_lean_torque", "lean"), ("max_steer_torque", "steer")):
        if k in r and math.isfinite(r[k]):
            out += f", {label}-torque limit {exact(r[k])} N m"
    return out


def gait_settings(r) -> dict:
    """The settings of row ``r`` that differ from the ``propulsion`` scenario's defaults (its options)."""
    from ..studies.sweeps.spec import option_default, scenario_options

    out = {}
    for name in scenario_options("propulsion"):
        if name not in r.index:
            continue
        v, d = r[name], option_default("propulsion", name)
        if v is None or (isinstance(v, (float, np.floating)) and math.isnan(v)):
            continue  # an option whose default is None, left at it
        if d is not None and v == d:
            continue
        out[name] = v.item() if isinstance(v, np.generic) else v
    return out


def simulate_command(r, params_cmd: str | None = None) -> str:
    """The ``bike-pin simulate propulsion`` command that reruns row ``r`` (``params_cmd``: its ``--params``)."""
    parts = ["bike-pin simulate propulsion"] + ([f"--params {params_cmd}"] if params_cmd else [])
    for k, v in gait_settings(r).items():
        flag = "--" + k.replace("_", "-")
        if isinstance(v, bool):
            parts += [flag] if v else []
        else:
            parts.append(f"{flag} {exact(v) if isinstance(v, (int, float)) else v}")
    return " ".join(parts)


def reproduce(r, params_cmd: str | None = None) -> str:
    """`` (reproduce: `bike-pin simulate ...`)``: the command that reruns row ``r``, for a sentence quoting it."""
    return f" (reproduce: `{simulate_command(r, params_cmd)}`)"


def simulated_peak_rate(params, r, name: str = "delta") -> dict:
    """Rerun row ``r`` on ``params``: the peak ``|d name / dt|`` [rad/s] over the gait, and the run's speeds.

    A rate simulated, not commanded: the steer follows its command through the steer loop and its
    torque limit.  Returns ``peak_rate``, ``speed_at_switch``, ``final_speed`` (m/s) of the rerun.
    """
    from .. import scenarios
    from ..backends import build_model

    settings = gait_settings(r)
    res, s = scenarios.run("propulsion", build_model(params), **settings)
    switch = float(r["switch_time"]) if "switch_time" in r.index else math.inf
    gait = res.t <= switch
    return {"peak_rate": float(np.max(np.abs(res.speed(name)[gait]))),
            "speed_at_switch": float(s.get("speed_at_switch", math.nan)), "final_speed": float(s["final_speed"])}


def summary_line(t, params_cmd: str | None = None) -> str:
    """One line on a map's table: how many runs end stabilized, finish or end early, and the fastest.

    The fastest with the ``bike-pin simulate`` command that reproduces it (``params_cmd``: its ``--params``).
    """
    n = len(t)
    st = int(t["stabilized"].sum())
    fin = int((t["status"] == "finished").sum())
    b = best_stabilized(t)
    out = f"{n} runs: {st} end upright and stabilized, {fin} finish, {n - fin} end early"
    ends = t.loc[t["status"] != "finished", "status"].value_counts()
    if len(ends):
        out += " (" + ", ".join(f"{k} {v}" for k, v in ends.items()) + ")"
    out += ". "
    if b is None:
        out += "No gait in the swept range ends upright and stabilized."
    else:
        out += (f"Fastest stabilized gait: {gait_text(b)}: {b['speed_at_switch']:.3f} m/s at the switch, "
                f"{b['final_speed']:.3f} m/s at the end; peak |tau_delta| {b['peak_tau_delta']:.0f} N m, "
                f"peak |tau_rho| {b['peak_tau_rho']:.0f} N m (rms {b['rms_tau_rho_gait']:.0f} N m during the gait). "
                f"Reproduce: `{simulate_command(b, params_cmd)}`.")
    return out


def upper_body(params) -> dict:
    """The rider's upper body of ``params``.

    Its mass [kg], arm ``|com - hinge|`` [m], lean inertia about the hinge [kg m^2] and gravity
    torque at that arm [N m].
    """
    r = params.rider
    d = np.subtract(r.com, r.hinge)
    return {"mass": r.mass, "arm": float(np.linalg.norm(d)),
            "inertia": float(np.asarray(r.inertia)[0][0] + r.mass * (d[1] ** 2 + d[2] ** 2)),
            "gravity_torque": float(r.mass * params.gravity * np.linalg.norm(d))}


def status_counts(t) -> str:
    """``status count, ...`` of ``t``."""
    return ", ".join(f"{k} {v}" for k, v in t["status"].value_counts().items())


__all__ = ["best_stabilized", "concat_tables", "exact", "fmt_number", "gait_settings", "gait_text", "row_at",
           "simulate_command", "simulated_peak_rate", "status_counts", "summary_line", "upper_body"]
