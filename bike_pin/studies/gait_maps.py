"""The gait maps: which steering gaits propel which bicycle from rest, how fast and within which torques.

The maps are sweeps of the propulsion scenario over two settings each (:func:`map_definitions`),
run by :func:`run_maps` in one resumable sweep directory for all maps, so a rerun, or a run at a
higher resolution, reuses every point already computed.  The page that shows them,
``docs/gait_maps.md`` with its figures, is :mod:`bike_pin.reports.gait_maps` (``bike-pin
gait-maps``).
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..control.limits import HUMAN_LIMITS
from .gait_map_options import DEFAULT_CACHE, GaitMapsOptions
from .sweeps.options import SweepError
from .sweeps.spec import clean_grid_value, option_default

#: Human-scale torque limits [N m]: the package's one set (:data:`bike_pin.params.limits.HUMAN_LIMITS`,
#: whose docstring gives the justification), as the scenarios' ``max_steer_torque``, ``max_lean_torque``.
HUMAN_TORQUES = HUMAN_LIMITS.options()
HUMAN_LIMITS_TEXT = (
    "**Human-scale limits: |tau_delta| <= {max_steer_torque:g} N m, |tau_rho| <= {max_lean_torque:g} N m** "
    "(`bike_pin.control.limits.HUMAN_LIMITS`, the one set of the package, also the optimizer's). "
    "The lean torque is made by the trunk's lateral flexors and the hip muscles of a seated rider. Maximal "
    "isometric trunk strength measured in sitting is about 500 N of flexion force and 900 N of extension force "
    "at a pad on the chest (Kocjan and Sarabon, *J. Sports Sci. Med.* 13:365-370, 2014, 60 healthy adults); "
    "with the pad some 0.3-0.4 m above the lumbosacral joint that is 150-350 N m, and lateral flexion is the "
    "weaker direction in that study's frontal-plane tests: {max_lean_torque:g} N m is the low end of a seated "
    "adult's maximal lateral-flexion strength, which the gait would ask at 1 Hz for 12 s, so these maps bound "
    "what a strong rider could do, not what one sustains. The steer torque is two hands pushing and pulling on "
    "a handlebar about 0.6 m wide: {max_steer_torque:g} N m is a force of {hand_force:.0f} N per hand, a firm "
    "grip; the steering torques measured on instrumented bicycles in ordinary riding are far smaller "
    "(J. K. Moore, *Human Control of a Bicycle*, PhD thesis, UC Davis, 2012; S. M. Cain, PhD thesis, "
    "University of Michigan, 2013).")

#: Swept ranges: steer amplitude [rad], gait frequency [Hz], initial roll rate [rad/s], lean-torque limit [N m].
LEAN_LIMIT = (100.0, 700.0)
AMPLITUDE = (0.2, 0.6)
FREQUENCY = (0.5, 2.0)
ROLL_RATE = (-0.3, 0.3)
#: Initial roll rates of the real bicycle's roll-rate map [rad/s] (its lean loop tolerates only small ones).
REAL_ROLL_RATE = (-0.05, 0.05)
#: Gait frequencies of the real bicycle's high-frequency maps [Hz] (its fastest gaits from rest are at the top
#: of FREQUENCY).
REAL_HIGH_FREQUENCY = (2.0, 5.0)
#: Sweep directory kept between runs (under out/, which git ignores).
#: The seed's gait (Sec. 4.4) and the scenario's initial roll rate.
DEFAULT_GAIT = {"amplitude": 0.4, "frequency": 1.0, "roll_rate": -0.1}


def axis(lo: float, hi: float, n: int) -> list:
    """``n`` equally spaced values from ``lo`` to ``hi``, without round-off (:func:`clean_grid_value`)."""
    return [clean_grid_value(lo + i * (hi - lo) / (n - 1)) for i in range(n)]


def _steer_gain() -> float:
    """``|H|`` of the default steer loop at the default gait frequency."""
    return steer_loop_response(float(option_default("propulsion", "steer_kp")),
                               float(option_default("propulsion", "steer_kd")), DEFAULT_GAIT["frequency"])[0]


def map_definitions(resolution: int, real_params, real_label: str | None = None,
                    sweep_kw: dict | None = None) -> list[dict]:
    """The maps: ``id``, ``params``, ``grid`` (two swept settings), ``fixed`` settings and ``title`` each.

    The seed bicycle's maps, and with ``real_params`` (a parameter set or its spec) those of a real
    bicycle, titled with ``real_label``; ``sweep_kw`` (``bp_data``, ``lean_rider``) goes to the
    real bicycle's sweeps as ``kw``.  A map without a title is a table the page reads, not a figure.
    """
    n = resolution
    amp, freq, roll = axis(*AMPLITUDE, n), axis(*FREQUENCY, n), axis(*ROLL_RATE, n)
    # the seed's gait (and the sensitivity table's roll rates +-0.1 rad/s) are on every map
    for vals, extra in ((amp, (0.4,)), (freq, (1.0,)), (roll, (-0.1, 0.1))):
        vals.extend(v for v in extra if v not in vals)
        vals.sort()
    maps = [
        dict(id="seed_amplitude_frequency", params="seed", grid={"amplitude": amp, "frequency": freq}, fixed={},
             title="seed bicycle: amplitude x frequency"),
        dict(id="seed_roll_rate_amplitude", params="seed", grid={"roll_rate": roll, "amplitude": amp}, fixed={},
             title="seed bicycle: initial roll rate x amplitude (1 Hz)"),
        dict(id="seed_amplitude_frequency_limited", params="seed", grid={"amplitude": amp, "frequency": freq},
             fixed=dict(HUMAN_TORQUES), title="seed bicycle, human torque limits: amplitude x frequency"),
        dict(id="seed_roll_rate_amplitude_limited", params="seed", grid={"roll_rate": roll, "amplitude": amp},
             fixed=dict(HUMAN_TORQUES), title="seed bicycle, human torque limits: roll rate x amplitude"),
        dict(id="seed_lean_limit_amplitude", params="seed",
             grid={"max_lean_torque": axis(*LEAN_LIMIT, n), "amplitude": amp}, fixed={},
             title="seed bicycle: lean-torque limit x amplitude (1 Hz, steer torque unlimited)"),
        dict(id="seed_feedforward", params="seed", grid={"amplitude": amp, "feedforward": [False, True]}, fixed={},
             title=None),
        # feed-forward with the amplitude the steer reaches without it, |H| delta_a
        dict(id="seed_feedforward_matched", params="seed",
             grid={"amplitude": [clean_grid_value(DEFAULT_GAIT["amplitude"] * _steer_gain())], "feedforward": [True]},
             fixed={}, title=None),
    ]
    real_label = real_label or (str(real_params) if real_params is not None else None)
    if real_params is not None:
        rest = {"roll_rate": 0.0}
        rroll = axis(*REAL_ROLL_RATE, n)
        rroll.extend(v for v in (0.0,) if v not in rroll)
        rroll.sort()
        maps += [
            dict(id="real_amplitude_frequency", params=real_params, grid={"amplitude": amp, "frequency": freq},
                 fixed={}, title=f"{real_label}: amplitude x frequency"),
            dict(id="real_amplitude_frequency_limited", params=real_params,
                 grid={"amplitude": amp, "frequency": freq}, fixed=dict(HUMAN_TORQUES),
                 title=f"{real_label}, human torque limits: amplitude x frequency"),
            dict(id="real_roll_rate_amplitude", params=real_params, grid={"roll_rate": rroll, "amplitude": amp},
                 fixed={"frequency": FREQUENCY[1]},
                 title=f"{real_label}: initial roll rate x amplitude ({FREQUENCY[1]:g} Hz)"),
            dict(id="real_amplitude_frequency_rest", params=real_params, grid={"amplitude": amp, "frequency": freq},
                 fixed=dict(rest), title=f"{real_label}: amplitude x frequency, initial roll rate 0"),
            dict(id="real_amplitude_frequency_rest_limited", params=real_params,
                 grid={"amplitude": amp, "frequency": freq}, fixed={**rest, **HUMAN_TORQUES},
                 title=f"{real_label}, human torque limits: amplitude x frequency, initial roll rate 0"),
            dict(id="real_amplitude_high_frequency_rest", params=real_params,
                 grid={"amplitude": amp, "frequency": axis(*REAL_HIGH_FREQUENCY, n)}, fixed=dict(rest),
                 title=f"{real_label}: amplitude x frequency {REAL_HIGH_FREQUENCY[0]:g}-{REAL_HIGH_FREQUENCY[1]:g} Hz, "
                       "initial roll rate 0"),
            dict(id="real_amplitude_high_frequency_rest_limited", params=real_params,
                 grid={"amplitude": amp, "frequency": axis(*REAL_HIGH_FREQUENCY, n)}, fixed={**rest, **HUMAN_TORQUES},
                 title=f"{real_label}, human limits: amplitude x frequency {REAL_HIGH_FREQUENCY[0]:g}-"
                       f"{REAL_HIGH_FREQUENCY[1]:g} Hz, roll rate 0"),
        ]
    if sweep_kw is not None:
        for m in maps:
            if m["id"].startswith("real_"):
                m["kw"] = dict(sweep_kw)
    return maps


def steer_loop_response(kp: float, kd: float, frequency: float):
    """``|H|`` and ``arg H`` [deg] of the steer loop without feed-forward, ``(K_d s + K_p) / (s^2 + K_d s + K_p)``."""
    s = 2j * math.pi * frequency
    h = (kd * s + kp) / (s * s + kd * s + kp)
    return abs(h), math.degrees(np.angle(h))



@dataclass(frozen=True)
class RealBicycle:
    """The real bicycle of the maps, resolved once (checked before any work).

    Attributes
    ----------
    command : str
        How the page names it: the spec with its flags (``bicycleparameters:NAME+RIDER --bp-data DIR
        --lean-rider``), or the parameter set's name.
    params : str or BicycleParams
        What its sweeps take: the ``bicycleparameters:`` spec (the sweep resolves and keys it itself),
        else the parameter set.
    label : str
        The parameter set's name (the maps' titles).
    resolved : BicycleParams
        The parameter set.
    sweep_kw : dict
        ``bp_data``, ``lean_rider`` of a ``bicycleparameters:`` spec, for its sweeps.
    """

    command: str
    params: object
    label: str
    resolved: object
    sweep_kw: dict = field(default_factory=dict)


def resolve_real_bicycle(real_params, bp_data=None, lean_rider: bool = False) -> RealBicycle | None:
    """The real bicycle of ``real_params`` (a spec or a parameter set; None: none).

    A :class:`SweepError` for ``bp_data`` / ``lean_rider`` without a ``bicycleparameters:NAME+RIDER`` spec.
    """
    if real_params is None:
        if bp_data is not None or lean_rider:
            raise SweepError("--bp-data / --lean-rider need --real-params bicycleparameters:NAME+RIDER")
        return None
    from ..params import BicycleParams, resolve_params

    if isinstance(real_params, BicycleParams):
        if bp_data is not None or lean_rider:
            raise SweepError("--bp-data / --lean-rider apply to --real-params bicycleparameters:NAME+RIDER only")
        return RealBicycle(real_params.name, real_params, real_params.name, real_params)
    command = str(real_params) + (f" --bp-data {bp_data}" if bp_data is not None else "") \
        + (" --lean-rider" if lean_rider else "")
    spec = str(real_params)
    resolved = resolve_params(spec, bp_data=bp_data, lean_rider=lean_rider)  # checked before any work
    if spec.startswith("bicycleparameters:"):  # the sweep resolves (and keys) the spec itself
        return RealBicycle(command, spec, resolved.name, resolved, {"bp_data": bp_data, "lean_rider": lean_rider})
    return RealBicycle(command, resolved, resolved.name, resolved)


def run_maps(maps: list[dict], options: GaitMapsOptions, progress: bool = False,
             on_table: Callable[[dict, object], None] | None = None) -> dict[str, object]:
    """Run the sweep of every map, on one cluster, into the sweep directory ``options.cache``.

    Parameters
    ----------
    maps : list of dict
        :func:`map_definitions`.
    options : GaitMapsOptions
    progress : bool
        A progress bar per sweep (tqdm, on stderr).
    on_table : callable ``(map, table) -> None``, optional
        Called with each map's table as soon as its sweep is done (a figure, a line of progress).

    Returns
    -------
    dict
        Map id -> its sweep table (pandas DataFrame).

    Raises
    ------
    SweepError
        Points of a map were lost (a dead worker): rerun to compute them.
    """
    from .sweeps.engine import start_client, sweep

    client, cluster = start_client(options.workers, options.scheduler)
    tables = {}
    try:
        for m in maps:
            t = sweep("propulsion", [m["params"]], grid=m["grid"], fixed=m["fixed"], out=options.cache,
                      client=client, progress=progress, backend=options.backend, **m.get("kw", {}))
            if t.attrs["summary"]["lost"]:
                raise SweepError(f"{t.attrs['summary']['lost']} points of {m['id']} were lost; rerun to compute them")
            tables[m["id"]] = t
            if on_table is not None:
                on_table(m, t)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return tables


__all__ = ["AMPLITUDE", "DEFAULT_CACHE", "DEFAULT_GAIT", "FREQUENCY", "GaitMapsOptions",
           "HUMAN_TORQUES", "HUMAN_LIMITS_TEXT", "LEAN_LIMIT", "REAL_HIGH_FREQUENCY", "REAL_ROLL_RATE", "ROLL_RATE",
           "RealBicycle", "axis", "map_definitions", "resolve_real_bicycle", "run_maps", "steer_loop_response"]
