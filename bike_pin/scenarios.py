"""Named scenarios: ``free``, ``propulsion``, ``circle``, ``lane-change``.

Each scenario builds its initial state and controller schedule from a few
options, runs :func:`bike_pin.simulate.simulate`, and returns the result
with a JSON-ready summary.  The registry :data:`SCENARIOS` maps names to
runners; an unknown name raises an error listing the valid ones.

Options live in one table, :data:`OPTIONS`: each :class:`Option` names the
scenarios it applies to, its default (per scenario where they differ) and
its valid range.  :func:`resolve_options` is the single validation layer used
by the Python API and the CLI alike: an unknown option (a typo), an option
that does not apply to the chosen scenario, a value of the wrong type or out
of range is a :class:`ScenarioError` that lists what is valid.
"""
from __future__ import annotations

import numbers
from dataclasses import dataclass
from typing import Callable, Dict, Optional, Tuple

import numpy as np

from .kinematics import complete_configuration, reference_configuration
from .model import BicycleModel, ModelError, build_model
from .ranges import Range
from .simulate import Segment, SimulationResult, simulate


class ScenarioError(ModelError):
    """Unknown scenario or bad scenario option."""


#: Scenario names, and the groups options apply to.
ALL = ("free", "propulsion", "circle", "lane-change")
GAIT = ("propulsion", "circle", "lane-change")
PATH = ("circle", "lane-change")
#: Default parameter set of each scenario.
DEFAULT_PARAMS = {"free": "meijaard2007", "propulsion": "seed", "circle": "seed", "lane-change": "seed"}


@dataclass(frozen=True)
class Option:
    """One scenario option.

    Attributes
    ----------
    name : str
        Python keyword; the CLI flag is ``--`` + name with ``-`` for ``_``.
    default : object or dict
        The default value, or ``{scenario: value}`` where scenarios differ.
    help : str
        One line, with the unit in brackets.
    kind : str
        ``"float"``, ``"bool"`` or ``"choice:a,b"``.
    scenarios : tuple of str
        Scenarios the option applies to; elsewhere it is an error.
    low, high : float or None
        Valid range (inclusive unless ``low_open`` / ``high_open``); ``None``
        for no bound.  Physical or practical limits: each bounds the work
        and output of a run.
    nonzero : bool
        Zero is excluded.
    """

    name: str
    default: object
    help: str
    kind: str = "float"
    scenarios: Tuple[str, ...] = ALL
    low: Optional[float] = None
    high: Optional[float] = None
    low_open: bool = False
    high_open: bool = False
    nonzero: bool = False

    @property
    def flag(self) -> str:
        return "--" + self.name.replace("_", "-")

    def default_for(self, scenario: str):
        if isinstance(self.default, dict):
            return self.default.get(scenario)
        return self.default

    @property
    def range(self) -> Range:
        """The valid values of a ``"float"`` option: its ``low``, ``high``, ``low_open``, ``high_open``, ``nonzero``."""
        return Range(self.low, self.high, low_open=self.low_open, high_open=self.high_open, nonzero=self.nonzero)

    def range_text(self) -> str:
        if self.kind == "bool":
            return "true or false"
        if self.kind.startswith("choice:"):
            return "one of " + ", ".join(self.choices)
        return self.range.text()

    @property
    def choices(self) -> Tuple[str, ...]:
        return tuple(self.kind.split(":", 1)[1].split(",")) if self.kind.startswith("choice:") else ()

    def check(self, value):
        """Return ``value`` converted to the option's type; raise :class:`ScenarioError` if invalid."""
        what = f"{self.flag} (option {self.name})"
        if self.kind == "bool":
            if not isinstance(value, (bool, np.bool_)):
                raise ScenarioError(f"{what} must be true or false, got {value!r}")
            return bool(value)
        if self.kind.startswith("choice:"):
            if value not in self.choices:
                raise ScenarioError(f"{what} must be one of {', '.join(self.choices)}; got {value!r}")
            return str(value)
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
            raise ScenarioError(f"{what} must be a number, got {value!r}")
        v = float(value)
        if not self.range.contains(v):
            raise ScenarioError(f"{self.flag} must be {self.range_text()} (option {self.name}), got {value!r}")
        return v


#: Options of every scenario (CLI flags are the names with '-' for '_').  To add one, append an
#: Option with the scenarios it applies to and its valid range; the CLI and the API pick it up.
OPTIONS: Tuple[Option, ...] = (
    Option("speed", 4.6, "forward speed [m/s]", scenarios=("free",), low=-20.0, high=20.0),
    Option("roll_rate", {"free": 0.5, "propulsion": -0.1, "circle": -0.1, "lane-change": -0.1},
           "initial roll rate [rad/s]", low=-10.0, high=10.0),
    Option("steer_rate", 0.0, "initial steer rate [rad/s]", scenarios=("free",), low=-10.0, high=10.0),
    Option("duration", {"free": 10.0, "propulsion": 20.0, "circle": 40.0, "lane-change": 40.0},
           "final time [s]", low=0.0, high=1000.0, low_open=True),
    Option("amplitude", 0.4, "steering-gait amplitude delta_a [rad]", scenarios=GAIT, low=0.0, high=1.0),
    Option("frequency", 1.0, "steering-gait frequency 1/T [Hz]", scenarios=GAIT, low=0.0, high=10.0,
           low_open=True),
    Option("switch_time", 12.0, "end of the gait, start of io-phi-rho stabilization [s]", scenarios=GAIT,
           low=0.0, high=1000.0, low_open=True),
    Option("steer_kp", 100.0, "steer-loop K_p of Eq. 17 [1/s^2]", scenarios=GAIT, low=0.0, high=1e4,
           low_open=True),
    Option("steer_kd", 20.0, "steer-loop K_d of Eq. 17 [1/s]", scenarios=GAIT, low=0.0, high=1e3),
    Option("feedforward", False, "add the delta_ddot_d feed-forward to Eq. 17", "bool", scenarios=GAIT),
    Option("initial_steer", 0.1, "initial steer angle delta [rad]", scenarios=GAIT, low=-1.0, high=1.0),
    Option("yaw_rate", 0.3, "desired yaw rate omega_d [rad/s]", scenarios=("circle",), low=-2.0, high=2.0,
           nonzero=True),
    Option("track_time", {"circle": 16.0, "lane-change": 15.0}, "start of path following [s]",
           scenarios=PATH, low=0.0, high=1000.0, low_open=True),
    Option("y_d", -3.0, "target lateral position y_d [m]", scenarios=("lane-change",), low=-1000.0,
           high=1000.0),
    Option("roll_law", "steady", "roll for the yaw rate, 'steady' (nonlinear steady turn) or 'eq19' "
           "(the seed's Eq. 19)", "choice:steady,eq19", scenarios=("circle",)),
    Option("max_steer_torque", None, "limit of the steer torque |tau_delta| of every law [N m] "
           "(default: none)", scenarios=GAIT, low=0.0, high=1e4, low_open=True),
    Option("max_lean_torque", None, "limit of the lean torque |tau_rho| of every law [N m] (default: none)",
           scenarios=GAIT, low=0.0, high=1e5, low_open=True),
    Option("rtol", 1e-9, "integrator relative tolerance [-]", low=1e-13, high=1e-2),
    Option("atol", 1e-10, "integrator absolute tolerance [m, rad, rad/s]", low=1e-15, high=1e-2),
)

_BY_NAME = {o.name: o for o in OPTIONS}


def option_names():
    return [o.name for o in OPTIONS]


def scenario_options(scenario: str) -> Tuple[Option, ...]:
    """The options that apply to ``scenario``."""
    _check_scenario(scenario)
    return tuple(o for o in OPTIONS if scenario in o.scenarios)


def _check_scenario(name: str) -> None:
    if name not in SCENARIOS:
        raise ScenarioError(f"unknown scenario {name!r}; valid: {', '.join(SCENARIOS)}")


def resolve_options(scenario: str, opts: dict) -> Dict[str, object]:
    """Validate the options given for ``scenario`` and fill in its defaults.

    Parameters
    ----------
    scenario : str
        A key of :data:`SCENARIOS`.
    opts : dict
        Options given (``None`` values count as not given).

    Returns
    -------
    dict
        Every option of the scenario, with the value that will be used.

    Raises
    ------
    ScenarioError
        Unknown option (listing the scenario's valid ones), an option of
        another scenario, a wrong type or a value out of its range.
    """
    _check_scenario(scenario)
    valid = [o.name for o in scenario_options(scenario)]
    out = {}
    for k, v in opts.items():
        if v is None:
            continue
        o = _BY_NAME.get(k)
        if o is None:
            raise ScenarioError(f"unknown option {k!r} for scenario {scenario!r}; valid: {', '.join(valid)}")
        if scenario not in o.scenarios:
            raise ScenarioError(f"option {k} ({o.flag}) does not apply to scenario {scenario!r} "
                                f"(only to {', '.join(o.scenarios)}); valid: {', '.join(valid)}")
        out[k] = o.check(v)
    # in table order, the given value or the scenario's default
    return {o.name: out[o.name] if o.name in out else o.default_for(scenario) for o in scenario_options(scenario)}


def add_arguments(parser, float_type) -> None:
    """Add every scenario option to an argparse parser (help lists scenarios, defaults and range)."""
    for o in OPTIONS:
        def show(v):
            if v is None:
                return "none"
            return str(v).lower() if o.kind == "bool" else f"{v:g}" if o.kind == "float" else str(v)

        if isinstance(o.default, dict):
            d = ", ".join(f"{s}: {show(v)}" for s, v in o.default.items())
        else:
            d = show(o.default)
        scen = "all scenarios" if o.scenarios == ALL else ", ".join(o.scenarios)
        text = f"{o.help}; {scen}; default {d}"
        if o.kind == "bool":
            parser.add_argument(o.flag, action="store_true", default=None, help=text)
        elif o.kind.startswith("choice:"):
            parser.add_argument(o.flag, choices=o.choices, default=None, help=text)
        else:
            parser.add_argument(o.flag, type=float_type, default=None, help=text + f"; valid: {o.range_text()}")


def _opt(opts: dict, name: str, fallback=None):
    """Value of option ``name`` in (resolved) ``opts``, else its table default, else ``fallback``."""
    v = opts.get(name)
    if v is None:
        o = _BY_NAME.get(name)
        v = None if o is None or isinstance(o.default, dict) else o.default
        if v is None:
            v = fallback
    return v


#: Units of the summary's keys (per coordinate for the dicts of coordinates).
SUMMARY_UNITS = {
    "t_end": "s", "max_holonomic_residual": "m (centre gap) or 1 (axle misalignment)",
    "max_nonholonomic_residual": "m/s", "energy_initial": "J", "energy_final": "J", "work_inputs": "J",
    "max_energy_balance_error": "J", "wall_time_s": "s", "rhs_evaluations": "-",
    "peak_input_torques": "N m", "speed_at_switch": "m/s", "final_speed": "m/s",
    "pole_placement_gain": "N m per (rad, rad/s)", "radius_measured": "m", "radius_expected": "m",
    "yaw_rate_measured": "rad/s", "yaw_rate_desired": "rad/s", "mass_centre_height": "m", "y_d": "m",
    "final_y_error": "m", "initial_heading_turn": "rad", "speed": "m/s",
}
_SETTING_UNITS = {"speed": "m/s", "roll_rate": "rad/s", "steer_rate": "rad/s", "duration": "s",
                  "amplitude": "rad", "frequency": "Hz", "switch_time": "s", "steer_kp": "1/s^2",
                  "steer_kd": "1/s", "feedforward": "-", "initial_steer": "rad", "yaw_rate": "rad/s",
                  "track_time": "s", "y_d": "m", "roll_law": "-", "max_steer_torque": "N m",
                  "max_lean_torque": "N m", "rtol": "-", "atol": "m, rad, rad/s"}


def _coord_unit(name: str) -> str:
    return "m" if name in ("x_r", "y_r", "x_f", "y_f") else "rad"


def _units(summary: dict, result: SimulationResult) -> dict:
    u = {k: v for k, v in SUMMARY_UNITS.items() if k in summary}
    for k in ("final", "max_abs"):
        if k in summary:
            u[k] = {n: _coord_unit(n) for n in summary[k]}
    u["final_speeds"] = {n: "rad/s" for n in result.v_names}
    if "settings" in summary:
        u["settings"] = {k: _SETTING_UNITS.get(k, "-") for k in summary["settings"]}
    return u


def _max_abs(result: SimulationResult) -> Dict[str, float]:
    """Largest ``|q_i|`` over the run, per coordinate [m or rad]."""
    return {n: float(np.max(np.abs(result.q[:, i]))) for i, n in enumerate(result.q_names)}


def summarize(result: SimulationResult, scenario: str, model: BicycleModel, settings: Optional[dict] = None) -> dict:
    """JSON-ready summary of a run (keys of the ``free`` scenario).

    ``settings`` (the resolved options, the values actually used) is added
    when given; ``peak_input_torques`` is ``max |tau|`` per input [N m] and
    ``units`` gives the unit of every number.
    """
    E = result.energy
    if result.t.size == 0:  # a run that failed before its first sample
        return {"scenario": scenario, "params": model.params.name, "status": result.status,
                "message": result.message, "t_end": 0.0, "wall_time_s": float(result.wall_time_s),
                "rhs_evaluations": int(result.rhs_evaluations),
                "segments": [[str(n), float(a), float(b)] for n, a, b in result.segments],
                **({"settings": dict(settings)} if settings is not None else {})}
    s = {
        "scenario": scenario,
        "params": model.params.name,
        "status": result.status,
        "message": result.message,
        "t_end": float(result.t[-1]) if result.t.size else 0.0,
        "final": {n: float(result.q[-1, i]) for i, n in enumerate(result.q_names)},
        "final_speeds": {n: float(result.v[-1, i]) for i, n in enumerate(result.v_names)},
        "max_holonomic_residual": float(np.max(result.holonomic_residual)),
        "max_nonholonomic_residual": float(np.max(result.nonholonomic_residual)),
        "energy_initial": float(E[0]),
        "energy_final": float(E[-1]),
        "work_inputs": float(result.work[-1]),
        "max_energy_balance_error": float(np.max(np.abs(E - E[0] - result.work))),
        "wall_time_s": float(result.wall_time_s),
        "rhs_evaluations": int(result.rhs_evaluations),
        "peak_input_torques": {n: float(np.max(np.abs(result.tau[:, i]))) if result.tau.size else 0.0
                               for i, n in enumerate(result.tau_names)},
        "segments": [[str(n), float(a), float(b)] for n, a, b in result.segments],
    }
    if settings is not None:
        s["settings"] = dict(settings)
    return s


def finalize_summary(summary: dict, result: SimulationResult) -> dict:
    """Add the ``units`` table (last, so it covers every key a runner added)."""
    summary["units"] = _units(summary, result)
    return summary


def run_free(params=None, progress=None, **opts):
    """Unforced motion from upright at ``speed`` with a roll-rate kick."""
    opts = resolve_options("free", opts)
    model = build_model(params if params is not None else DEFAULT_PARAMS["free"])
    speed = opts["speed"]
    v0 = np.zeros(model.n_speeds)
    v0[model.v_names.index("phi_r")] = opts["roll_rate"]
    v0[model.v_names.index("psi_r")] = -speed / model.params.rear_wheel.radius
    v0[model.v_names.index("delta")] = opts["steer_rate"]
    q0 = reference_configuration(model)
    res = simulate(model, q0, v0, opts["duration"], rtol=opts["rtol"], atol=opts["atol"],
                   progress=progress, meta={"scenario": "free", "params": model.params.name,
                                            "speed": speed, "v0": v0.tolist()})
    return res, finalize_summary(summarize(res, "free", model, settings=opts), res)


def _lazy(name):
    def runner(params=None, progress=None, **opts):
        from . import propulsion

        return getattr(propulsion, name)(params, progress=progress, **opts)

    return runner


#: name -> runner(params, progress=None, **options) -> (result, summary)
SCENARIOS: Dict[str, Callable] = {
    "free": run_free,
    "propulsion": _lazy("run_propulsion"),
    "circle": _lazy("run_circle"),
    "lane-change": _lazy("run_lane_change"),
}


def run(name: str, params=None, progress=None, **opts):
    """Run the scenario ``name`` (see :data:`SCENARIOS`) with options of :data:`OPTIONS`.

    Options are checked by :func:`resolve_options` before any work: a typo
    (``run("free", sped=5)``) or an option of another scenario raises
    :class:`ScenarioError`.
    """
    _check_scenario(name)
    if progress is not None and not callable(progress):
        raise ScenarioError(f"progress must be callable or None, got {type(progress).__name__}")
    resolve_options(name, opts)  # fail before building anything
    return SCENARIOS[name](params, progress=progress, **opts)
