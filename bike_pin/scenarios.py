"""Named scenarios: ``free``, ``propulsion``, ``circle``, ``lane-change``.

Each scenario builds its initial state and controller schedule from a few
options, runs :func:`bike_pin.simulate.simulate`, and returns the result
with a JSON-ready summary.  The registry :data:`SCENARIOS` maps names to
runners; an unknown name raises an error listing the valid ones.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Dict, Optional, Tuple

import numpy as np

from .kinematics import complete_configuration, reference_configuration
from .model import BicycleModel, ModelError, build_model
from .simulate import Segment, SimulationResult, simulate


class ScenarioError(ModelError):
    """Unknown scenario or bad scenario option."""


@dataclass(frozen=True)
class Option:
    name: str
    default: object
    help: str
    kind: str = "float"  # float | bool


#: Options of every scenario (CLI flags are the names with '-' for '_').
OPTIONS: Tuple[Option, ...] = (
    Option("speed", 4.6, "free: forward speed [m/s]"),
    Option("roll_rate", None, "initial roll rate [rad/s] (free: 0.5, propulsion: -0.1)"),
    Option("steer_rate", 0.0, "free: initial steer rate [rad/s]"),
    Option("duration", None, "final time [s] (free: 10, propulsion: 20, circle: 40, lane-change: 40)"),
    Option("amplitude", 0.4, "steering-gait amplitude delta_a [rad]"),
    Option("frequency", 1.0, "steering-gait frequency 1/T [Hz]"),
    Option("switch_time", 12.0, "end of the gait, start of io-phi-rho stabilization [s]"),
    Option("steer_kp", 100.0, "steer-loop K_p of Eq. 17 [1/s^2]"),
    Option("steer_kd", 20.0, "steer-loop K_d of Eq. 17 [1/s]"),
    Option("feedforward", False, "add the delta_ddot_d feed-forward to Eq. 17", "bool"),
    Option("initial_steer", 0.1, "propulsion: initial steer angle delta [rad]"),
    Option("yaw_rate", 0.3, "circle: desired yaw rate omega_d [rad/s]"),
    Option("track_time", 16.0, "circle / lane-change: start of path following [s]"),
    Option("y_d", -3.0, "lane-change: target lateral position y_d [m]"),
    Option("roll_law", "steady", "circle: roll for the yaw rate, 'steady' (nonlinear "
           "steady turn) or 'eq19' (the seed's Eq. 19)", "choice:steady,eq19"),
    Option("max_steer_torque", None, "limit of the steer torque |tau_delta| of every law [N m] (default: none)"),
    Option("max_lean_torque", None, "limit of the lean torque |tau_rho| of every law [N m] (default: none)"),
    Option("rtol", 1e-9, "integrator relative tolerance"),
    Option("atol", 1e-10, "integrator absolute tolerance"),
)


def option_names():
    return [o.name for o in OPTIONS]


def add_arguments(parser, float_type) -> None:
    """Add every scenario option to an argparse parser."""
    for o in OPTIONS:
        flag = "--" + o.name.replace("_", "-")
        if o.kind == "bool":
            parser.add_argument(flag, action="store_true", default=None, help=o.help)
        elif o.kind.startswith("choice:"):
            parser.add_argument(flag, choices=o.kind.split(":", 1)[1].split(","), default=None,
                                help=o.help + f" (default {o.default})")
        else:
            parser.add_argument(flag, type=float_type, default=None, help=o.help + (
                f" (default {o.default})" if o.default is not None else ""))


def _opt(opts: dict, name: str, fallback=None):
    v = opts.get(name)
    if v is None:
        for o in OPTIONS:
            if o.name == name:
                v = o.default
        if v is None:
            v = fallback
    return v


def _max_abs(result: SimulationResult) -> Dict[str, float]:
    """Largest ``|q_i|`` over the run, per coordinate [m or rad]."""
    return {n: float(np.max(np.abs(result.q[:, i]))) for i, n in enumerate(result.q_names)}


def summarize(result: SimulationResult, scenario: str, model: BicycleModel) -> dict:
    """JSON-ready summary of a run (keys of the ``free`` scenario)."""
    E = result.energy
    return {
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
    }


def run_free(params="meijaard2007", progress=None, **opts):
    """Unforced motion from upright at ``speed`` with a roll-rate kick."""
    model = build_model(params if params is not None else "meijaard2007")
    speed = float(_opt(opts, "speed"))
    v0 = np.zeros(model.n_speeds)
    v0[model.v_names.index("phi_r")] = float(_opt(opts, "roll_rate", 0.5))
    v0[model.v_names.index("psi_r")] = -speed / model.params.rear_wheel.radius
    v0[model.v_names.index("delta")] = float(_opt(opts, "steer_rate"))
    duration = float(_opt(opts, "duration", 10.0))
    if duration <= 0:
        raise ScenarioError(f"--duration must be > 0, got {duration}")
    q0 = reference_configuration(model)
    res = simulate(model, q0, v0, duration, rtol=_opt(opts, "rtol"), atol=_opt(opts, "atol"),
                   progress=progress, meta={"scenario": "free", "params": model.params.name,
                                            "speed": speed, "v0": v0.tolist()})
    return res, summarize(res, "free", model)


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
    """Run the scenario ``name``; see :data:`SCENARIOS`."""
    try:
        runner = SCENARIOS[name]
    except KeyError:
        raise ScenarioError(f"unknown scenario {name!r}; valid: {', '.join(SCENARIOS)}") from None
    return runner(params, progress=progress, **opts)
