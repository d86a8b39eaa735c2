"""Steady gaits: the steady speed a sustained steering gait reaches on the road, at what power.

The study behind ``docs/steady_gaits.md`` (:mod:`bike_pin.reports.steady_gaits`, ``bike-pin
steady-docs``).  Every run is a point of a sweep of the ``cruise`` scenario (the gait kept up from
a forward speed until the cycle-mean speed settles) or, for the start from rest, of
``propulsion``, all in one resumable sweep directory:

* the steady-speed maps over amplitude x frequency, for each bicycle, with and without the
  human limits (:data:`LIMITED`, :data:`UNLIMITED`);
* the small-amplitude lines (geometric amplitudes at a few frequencies) whose exponent is fitted
  (:func:`bike_pin.analysis.scaling.fit_power_law`);
* the design lines: each design parameter (:mod:`bike_pin.params.design`) at a few values, each
  value over a line of amplitudes at one frequency, so that the steady speed at a fixed mean
  positive power is read off by interpolation along the amplitude (no optimizer);
* the propulsion from rest on ``road`` (:func:`bike_pin.scenarios.cruise.propulsion_on_road`, run by the
  page): the speed at the switch against the io-phi-rho critical speed.
"""
from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..control.limits import HUMAN_LIMITS
from .gait_maps import axis
from .steady_gait_options import DEFAULT_CACHE, SteadyGaitsOptions
from .sweeps.spec import clean_grid_value

#: Amplitude [rad] and frequency [Hz] ranges of the steady-speed maps.
AMPLITUDE = (0.1, 0.5)
FREQUENCY = (0.5, 2.5)
#: Every run's resistance to motion (the package's road set) and its longest duration [s]: a gait that has
#: not settled by then is `steady: false`.
ROAD = "road"
DURATION = 150.0
#: The two limit settings: the package's human limits (torques, rates, lean range, power: one set,
#: :data:`bike_pin.params.limits.HUMAN_LIMITS`) on, or every limit off.
LIMITED = {"human_limits": "on", **HUMAN_LIMITS.options()}
UNLIMITED = {"human_limits": "off"}
#: Amplitudes of the scaling lines [rad] (geometric, ratio sqrt 2, from small to the maps' middle) and their
#: frequencies [Hz].
SMALL_AMPLITUDES = tuple(clean_grid_value(0.025 * 2 ** (k / 2)) for k in range(9))
SCALING_FREQUENCIES = (1.0, 2.0)
#: The design parameters of the design lines, with their values (the seed's own third); the amplitudes
#: and the frequency of each line.  The wheels' inertia factor stops at 1.25: the seed's front wheel
#: has I_yy = 0.76 m r^2 and no wheel exceeds a ring's m r^2.
DESIGNS = {
    "trail": (0.02, 0.05, 0.08, 0.11, 0.14),
    "head_angle": (1.15, 1.2, 1.2490457723982544, 1.3, 1.35),
    "wheels.inertia_scale": (0.25, 0.5, 1.0, 1.125, 1.25),
    "rider.lean_inertia": (15.0, 22.5, 30.0, 37.5, 45.0),
}
#: Index of the seed's own value in each of :data:`DESIGNS`.
DESIGN_BASE = 2
DESIGN_AMPLITUDES = (0.15, 0.2, 0.25)
DESIGN_FREQUENCY = 1.5
#: The tiny study's map resolution and design parameters (``small``).
SMALL_RESOLUTION = 2
SMALL_DESIGNS = ("trail", "rider.lean_inertia")
#: The optimal periodic gait's collocation intervals and IPOPT iteration limit (``bike-pin optimize cruise``;
#: on 40 intervals a target takes 2-6 min on this machine: the 1000 iterations of the command's default
#: bound the section's time), and the tiny study's.
OPTIMAL_NODES = 40
OPTIMAL_MAX_ITER = 1000
SMALL_OPTIMAL_NODES = 12
#: The maps whose fastest steady gait sets a target speed of the optimal gait, with what the page says of it.
OPTIMAL_MAPS = (("seed_map_limited", "the fastest steady gait of the map within the human limits", "human limits"),
                ("seed_map_free", "the fastest steady gait of the map without limits, here within them", "no limits"))


def definitions(options: SteadyGaitsOptions, real=None) -> list[dict]:
    """Every sweep of the study: ``id``, ``scenario``, ``params``, ``grid``, ``fixed``, ``title``, ``kw``, ``kind``.

    ``real`` is a :class:`~bike_pin.studies.gait_maps.RealBicycle` (None: the seed only).  ``kind`` is
    ``map``, ``scaling`` or ``design``.
    """
    n = SMALL_RESOLUTION if options.small else options.resolution
    amp, freq = axis(*AMPLITUDE, n), axis(*FREQUENCY, n)
    small = SMALL_AMPLITUDES[:3] if options.small else SMALL_AMPLITUDES
    sfreq = SCALING_FREQUENCIES[:1] if options.small else SCALING_FREQUENCIES
    base = {"resistance": ROAD, "duration": DURATION}
    bikes = [("seed", "seed", "seed bicycle", {})]
    if real is not None:
        bikes.append(("real", real.params, real.label, dict(real.sweep_kw)))
    out = []
    for tag, params, label, kw in bikes:
        for lim, fixed, what in (("limited", LIMITED, "human limits"), ("free", UNLIMITED, "no limits")):
            out.append(dict(id=f"{tag}_map_{lim}", kind="map", scenario="cruise", params=params, kw=kw,
                            grid={"amplitude": amp, "frequency": freq}, fixed={**base, **fixed}, bike=tag,
                            limits=lim, title=f"{label}, road, {what}: steady speed over amplitude x frequency"))
        out.append(dict(id=f"{tag}_scaling", kind="scaling", scenario="cruise", params=params, kw=kw,
                        grid={"amplitude": list(small), "frequency": list(sfreq)}, fixed={**base, **UNLIMITED},
                        bike=tag, limits="free", title=None))
    designs = {k: DESIGNS[k][DESIGN_BASE - 1:DESIGN_BASE + 1] for k in SMALL_DESIGNS} if options.small else DESIGNS
    damp = DESIGN_AMPLITUDES[:2] if options.small else DESIGN_AMPLITUDES
    for name, values in designs.items():
        out.append(dict(id=f"design_{name}", kind="design", scenario="cruise", params="seed", kw={},
                        grid={name: list(values), "amplitude": list(damp)},
                        fixed={**base, **UNLIMITED, "frequency": DESIGN_FREQUENCY}, bike="seed", limits="free",
                        design=name, title=None))
    return out


def run_study(defs: list[dict], options: SteadyGaitsOptions, progress: bool = False,
              on_table: Callable[[dict, object], None] | None = None) -> dict[str, object]:
    """Run every sweep of ``defs`` on one cluster into the sweep directory ``options.cache``; id -> table.

    A point lost to its worker (a dead worker, or an exception outside the run's own statuses) is a
    row with status ``lost`` (not stored: a rerun computes it); the page counts them.
    """
    from .sweeps.engine import start_client, sweep

    client, cluster = start_client(options.workers, options.scheduler)
    tables = {}
    try:
        for d in defs:
            t = sweep(d["scenario"], [d["params"]], grid=d["grid"], fixed=d["fixed"],
                      out=options.cache, client=client, progress=progress, backend=options.backend, **d["kw"])
            tables[d["id"]] = t
            if on_table is not None:
                on_table(d, t)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return tables


# ---------------------------------------------------------------------------------------------
# what the tables show
# ---------------------------------------------------------------------------------------------
def steady_rows(t):
    """The rows of ``t`` that reached a steady state (column ``steady`` of a cruise row) moving forward."""
    steady = t["steady"].astype(bool) if "steady" in t.columns else t["status"] == "steady"
    ok = steady & np.isfinite(t["steady_speed"].astype(float)) & (t["steady_speed"] > 0)
    return t[ok]


def fastest(t):
    """The steady row of ``t`` with the highest steady speed (None if none is steady)."""
    s = steady_rows(t)
    return None if not len(s) else s.loc[s["steady_speed"].astype(float).idxmax()]


def optimal_frequencies(t) -> list[tuple[float, float, float]]:
    """Per amplitude: ``(amplitude, frequency of the fastest steady gait, its steady speed)`` (steady ones only)."""
    s = steady_rows(t)
    out = []
    for a in sorted(s["amplitude"].unique()):
        r = s[np.isclose(s["amplitude"], a)]
        best = r.loc[r["steady_speed"].astype(float).idxmax()]
        out.append((float(a), float(best["frequency"]), float(best["steady_speed"])))
    return out


def nearest_steady(t, speed: float):
    """The steady row of ``t`` whose steady speed is nearest ``speed`` (None if none is steady)."""
    s = steady_rows(t)
    return None if not len(s) else s.loc[(s["steady_speed"].astype(float) - speed).abs().idxmin()]


def optimal_targets(tables: dict, small: bool = False) -> list[dict]:
    """The target speeds of the optimal periodic gait: each of :data:`OPTIMAL_MAPS`' fastest steady speed.

    Rounded to 3 significant digits (a speed the command line takes back); ``small``: the first only.
    Each: ``speed``, ``map`` (its table's id), ``why``, ``limits`` (of the map).  A map with no steady
    gait sets no target.
    """
    out = []
    for mid, why, lim in OPTIMAL_MAPS[:1] if small else OPTIMAL_MAPS:
        b = fastest(tables[mid]) if mid in tables else None
        if b is not None:
            out.append({"speed": float(f"{float(b['steady_speed']):.3g}"), "map": mid, "why": why, "limits": lim})
    return out


def speed_at_power(line, power: float, column: str = "mean_positive_power") -> float:
    """The steady speed at mean power ``power`` [W] along a line of amplitudes (linear in the power).

    ``line``: rows of one design value over amplitudes.  NaN if fewer than two are steady or
    ``power`` is outside their range, or the power is not increasing along the line (no unique answer).
    """
    s = steady_rows(line).sort_values("amplitude")
    p = s[column].to_numpy(float)
    v = s["steady_speed"].to_numpy(float)
    if len(p) < 2 or not np.all(np.diff(p) > 0) or not p[0] <= power <= p[-1]:
        return float("nan")
    return float(np.interp(power, p, v))


__all__ = ["AMPLITUDE", "DEFAULT_CACHE", "DESIGNS", "DESIGN_AMPLITUDES", "DESIGN_BASE", "DESIGN_FREQUENCY",
           "DURATION", "FREQUENCY", "LIMITED", "OPTIMAL_MAPS", "OPTIMAL_MAX_ITER", "OPTIMAL_NODES", "ROAD",
           "SCALING_FREQUENCIES", "SMALL_AMPLITUDES", "SMALL_DESIGNS", "SMALL_OPTIMAL_NODES", "SMALL_RESOLUTION",
           "SteadyGaitsOptions", "UNLIMITED", "definitions", "fastest", "nearest_steady", "optimal_frequencies",
           "optimal_targets", "run_study", "speed_at_power", "steady_rows"]
