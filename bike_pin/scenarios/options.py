"""The options of each scenario: one frozen dataclass per scenario, fields with range, unit and help.

The classes share their common fields by inheritance (:class:`RunOptions` for every scenario,
:class:`GaitOptions` for those that start with the steering gait), so each option is declared
once; a scenario with another default redeclares only the default.  ``bike-pin simulate``, the
sweep's grid parser and :func:`bike_pin.scenarios.run` all check through these classes
(:mod:`bike_pin.util.options`).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from ..errors import ModelError
from ..util.options import OptionError, Options, OptionSpec, option

if TYPE_CHECKING:
    from ..params import Resistance

# the resistance's checks (bike_pin.params, which imports NumPy) are imported where an option set is
# checked: the command line's parser builds its flags from these classes without NumPy


class ScenarioError(OptionError, ModelError):
    """Unknown scenario, bad scenario option, or a parameter set the scenario cannot run."""


#: Largest duration of a run [s]; bounds its work and output (with the output period of the simulator).
MAX_DURATION = 1000.0
#: Smallest torque limit of a run [N m]: a fingertip's push at a grip (0.3 N at 0.3 m), far below what any
#: gait asks (the seed's gait: 22 N m of steer torque); a limit below it (1e-320) is a typo.  The same floor
#: as the optimizer's (:data:`bike_pin.studies.optimal_gait.MIN_TORQUE_LIMIT`).
MIN_TORQUE_LIMIT = 0.1


#: The resistance values a run may override, with their option names (the same names as the
#: fields of :class:`bike_pin.params.Resistance`).
RESISTANCE_OVERRIDES = ("rolling_coefficient", "drag_area", "air_density", "steer_damping", "lean_damping")


@dataclass(frozen=True)
class RunOptions(Options):
    """Options of every scenario: initial roll rate, duration, tolerances, resistance and friction.

    The resistance to motion is that of :mod:`bike_pin.params.resistance`; ``friction`` bounds what the
    tyres can carry.
    """

    error = ScenarioError
    label = "a scenario"

    roll_rate: float = option(-0.1, "initial roll rate", "rad/s", low=-10.0, high=10.0)
    duration: float = option(20.0, "final time", "s", low=0.0, high=MAX_DURATION, low_open=True)
    rtol: float = option(1e-9, "integrator relative tolerance", "-", low=1e-13, high=1e-2)
    atol: float = option(1e-10, "integrator absolute tolerance", "m, rad, rad/s", low=1e-15, high=1e-2)
    resistance: str | None = option(None, "resistance to motion: none, road or a TOML file with a [resistance] "
                                       "table (default: the parameter set's own, none for every preset)",
                                       kind="text")
    rolling_coefficient: float | None = option(None, "rolling-resistance coefficient Crr (overrides the "
                                                  "resistance set)", "-", low=0.0, high=0.1)
    drag_area: float | None = option(None, "drag area CdA (overrides the resistance set)", "m^2", low=0.0,
                                        high=5.0)
    air_density: float | None = option(None, "air density (overrides the resistance set)", "kg/m^3", low=1e-3,
                                          high=2.0)
    steer_damping: float | None = option(None, "viscous steer damping (overrides the resistance set)",
                                            "N m s/rad", low=0.0, high=1e3)
    lean_damping: float | None = option(None, "viscous damping of the rider's lean (overrides the resistance "
                                           "set)", "N m s/rad", low=0.0, high=1e4)
    friction: float | None = option(None, "tyre-road friction coefficient: a run that needs more ends with "
                                       "status skid (default: off)", "-", low=0.0, high=5.0, low_open=True)

    def __post_init__(self):
        super().__post_init__()
        # every resistance value through the parameter layer's checks (0 or a physical range, no
        # denormals), before any work: the named set or file, and the overrides on it
        from ..params import ParameterError, Resistance

        try:
            self.resistance_for(Resistance())
        except ParameterError as exc:
            raise self.error(f"--resistance / resistance overrides: {exc}") from None

    def resistance_for(self, own: Resistance) -> Resistance:
        """The resistance of the run on a parameter set whose own resistance is ``own``.

        ``resistance`` (a name or a file) replaces ``own``; each override given replaces its value.
        """
        from ..params import resolve_resistance

        base = own if self.resistance is None else resolve_resistance(self.resistance)
        changes = {k: getattr(self, k) for k in RESISTANCE_OVERRIDES if getattr(self, k) is not None}
        return base.replace(**changes) if changes else base


@dataclass(frozen=True)
class FreeOptions(RunOptions):
    """``free``: unforced motion from upright at a forward speed, with a roll-rate kick."""

    label = "scenario 'free'"

    roll_rate: float = option(0.5, "initial roll rate", "rad/s", low=-10.0, high=10.0)
    duration: float = option(10.0, "final time", "s", low=0.0, high=MAX_DURATION, low_open=True)
    speed: float = option(4.6, "forward speed", "m/s", low=-20.0, high=20.0)
    steer_rate: float = option(0.0, "initial steer rate", "rad/s", low=-10.0, high=10.0)


#: Help of the ``human_limits`` option (one declaration, two defaults: off in the scenarios from rest, on in cruise).
HUMAN_LIMITS_HELP = ("a person's strength, range and speed of movement (bike_pin.control.HUMAN_LIMITS): on clips "
                     "the torques to a person's 50 and 150 N m (unless --max-steer-torque / --max-lean-torque "
                     "say otherwise) and ends a run whose lean reaches the hinge's stop (lean_stop), whose steer "
                     "or lean rate exceeds a person's (rate_limit) or, in cruise, whose cycle-mean positive "
                     "power exceeds a person's (power_limit)")


@dataclass(frozen=True)
class SteeringOptions(RunOptions):
    """Options of the scenarios that steer with the gait of Eq. 16-17 (seed Sec. 4): gait, steer loop, limits."""

    amplitude: float = option(0.4, "steering-gait amplitude delta_a", "rad", low=0.0, high=1.0)
    frequency: float = option(1.0, "steering-gait frequency 1/T", "Hz", low=0.0, high=10.0, low_open=True)
    steer_kp: float = option(100.0, "steer-loop K_p of Eq. 17", "1/s^2", low=0.0, high=1e4, low_open=True)
    steer_kd: float = option(20.0, "steer-loop K_d of Eq. 17", "1/s", low=0.0, high=1e3)
    feedforward: bool = option(False, "add the delta_ddot_d feed-forward to Eq. 17", kind="bool")
    max_steer_torque: float | None = option(None, "limit of the steer torque |tau_delta| of every law "
                                               "(default: none)", "N m", low=MIN_TORQUE_LIMIT, high=1e4)
    max_lean_torque: float | None = option(None, "limit of the lean torque |tau_rho| of every law "
                                              "(default: none)", "N m", low=MIN_TORQUE_LIMIT, high=1e5)
    human_limits: str = option("off", HUMAN_LIMITS_HELP, kind="choice", choices=("on", "off"))

    def limits(self) -> dict[str, float | None]:
        """``max_steer_torque``, ``max_lean_torque`` [N m] (None: no limit).

        With ``human_limits`` on, a limit not given is the person's
        (:data:`bike_pin.params.limits.HUMAN_LIMITS`, 50 and 150 N m): the one set of human limits
        (torques, rates, lean range, power) applies whole.
        """
        steer, lean = self.max_steer_torque, self.max_lean_torque
        if self.human_limits == "on" and (steer is None or lean is None):
            from ..control.limits import HUMAN_LIMITS

            steer = HUMAN_LIMITS.steer_torque if steer is None else steer
            lean = HUMAN_LIMITS.lean_torque if lean is None else lean
        return {"max_steer_torque": steer, "max_lean_torque": lean}


@dataclass(frozen=True)
class GaitOptions(SteeringOptions):
    """Options of the scenarios that start with the steering gait of Eq. 16-17 from rest (seed Sec. 4)."""

    switch_time: float = option(12.0, "end of the gait, start of io-phi-rho stabilization", "s", low=0.0,
                                high=MAX_DURATION, low_open=True)
    initial_steer: float = option(0.1, "initial steer angle delta", "rad", low=-1.0, high=1.0)

    def validate(self) -> None:
        if not self.switch_time < self.duration:
            raise self.error(f"--duration ({self.duration:g} s) must exceed --switch-time ({self.switch_time:g} s): "
                             "the run would end before the gait does")


@dataclass(frozen=True)
class PropulsionOptions(GaitOptions):
    """``propulsion`` (Sec. 4.4): the gait until ``switch_time``, then io-phi-rho until ``duration``."""

    label = "scenario 'propulsion'"


@dataclass(frozen=True)
class PathOptions(GaitOptions):
    """Options of the path-following scenarios (Sec. 5): the gait, io-phi-rho, then tracking."""

    duration: float = option(40.0, "final time", "s", low=0.0, high=MAX_DURATION, low_open=True)
    track_time: float = option(16.0, "start of path following", "s", low=0.0, high=MAX_DURATION, low_open=True)

    def validate(self) -> None:
        if not self.switch_time < self.track_time < self.duration:
            raise self.error(f"need --switch-time < --track-time < --duration, got {self.switch_time:g}, "
                             f"{self.track_time:g}, {self.duration:g} s")


@dataclass(frozen=True)
class CircleOptions(PathOptions):
    """``circle`` (Fig. 8): hold the roll of a steady turn at the yaw rate ``yaw_rate``."""

    label = "scenario 'circle'"

    yaw_rate: float = option(0.3, "desired yaw rate omega_d", "rad/s", low=-2.0, high=2.0, nonzero=True)
    roll_law: str = option("steady", "roll for the yaw rate, 'steady' (nonlinear steady turn) or 'eq19' "
                           "(the seed's Eq. 19)", kind="choice", choices=("steady", "eq19"))


@dataclass(frozen=True)
class LaneChangeOptions(PathOptions):
    """``lane-change`` (Fig. 9): converge on the line ``y = y_d`` by Eq. 19-20."""

    label = "scenario 'lane-change'"

    track_time: float = option(15.0, "start of path following", "s", low=0.0, high=MAX_DURATION, low_open=True)
    y_d: float = option(-3.0, "target lateral position y_d", "m", low=-1000.0, high=1000.0)


@dataclass(frozen=True)
class CruiseOptions(SteeringOptions):
    """``cruise``: the steering gait kept up from ``speed`` until the cycle-mean speed settles.

    The default ``speed``, 1 m/s, is above the seed bicycle's io-phi-rho critical speed (0.58 m/s)
    and near where the default gait (0.3 rad at 1.5 Hz, within the human limits) settles on ``road``
    (0.82 m/s): the run starts close to its steady state, so it converges in a few tens of cycles.
    A steering gait cannot sustain much more on this bicycle: at 2 m/s a 0.4 rad steer is a 2.5 m
    turn radius each half cycle, and the wheels unload (lift_off).
    """

    label = "scenario 'cruise'"

    # the default gait: the fastest steady gait of the seed bicycle within the human limits on ``road``
    # (docs/steady_gaits.md, `bike-pin steady-docs`); the seed's 0.4 rad at 1 Hz needs a lean faster
    # than a person's (rate_limit) once the torques are a person's
    amplitude: float = option(0.3, "steering-gait amplitude delta_a", "rad", low=0.0, high=1.0)
    frequency: float = option(1.5, "steering-gait frequency 1/T", "Hz", low=0.0, high=10.0, low_open=True)

    roll_rate: float = option(0.0, "initial roll rate", "rad/s", low=-10.0, high=10.0)
    duration: float = option(300.0, "final time", "s", low=0.0, high=MAX_DURATION, low_open=True)
    speed: float = option(1.0, "forward speed", "m/s", low=-20.0, high=20.0)
    steady_tol: float = option(1e-3, "steady when the cycle-mean forward speed varies by less than this, "
                               "relative, over the last --steady-cycles cycles", "-", low=0.0, high=0.5,
                               low_open=True)
    steady_cycles: int = option(5, "gait cycles the steady test and the steady means span", "-", kind="int",
                                low=2, high=1000)
    human_limits: str = option("on", HUMAN_LIMITS_HELP, kind="choice", choices=("on", "off"))
    max_mean_power: float | None = option(None, "limit of a gait cycle's mean positive power: a cycle above it "
                                             "ends the run with status power_limit (default: a person's, 100 W, "
                                             "with --human-limits on; none with it off)", "W", low=0.0, high=1e5,
                                          low_open=True)

    def validate(self) -> None:
        if not self.speed > 0.0:
            raise self.error(f"--speed must be > 0 m/s for cruise (it starts rolling forward), got {self.speed:g}")
        if self.amplitude <= 0.0:
            raise self.error("--amplitude must be > 0 rad for cruise: without a gait nothing propels the bicycle")
        if self.duration * self.frequency < self.steady_cycles + 1:
            raise self.error(f"--duration ({self.duration:g} s) holds {self.duration * self.frequency:g} gait cycles; "
                             f"the steady test needs more than --steady-cycles ({self.steady_cycles})")


#: Scenario name -> its options class.
OPTIONS_CLASSES: dict[str, type] = {
    "free": FreeOptions,
    "propulsion": PropulsionOptions,
    "circle": CircleOptions,
    "lane-change": LaneChangeOptions,
    "cruise": CruiseOptions,
}
#: Scenario names.
SCENARIO_NAMES: tuple[str, ...] = tuple(OPTIONS_CLASSES)


def options_class(scenario: str) -> type:
    """The options class of ``scenario``; :class:`ScenarioError` listing the valid names."""
    try:
        return OPTIONS_CLASSES[scenario]
    except (KeyError, TypeError):
        raise ScenarioError(f"unknown scenario {scenario!r}; valid: {', '.join(OPTIONS_CLASSES)}") from None


def resolve_options(scenario: str, opts: dict) -> Options:
    """The options of ``scenario`` from keyword values (None: not given), every value checked.

    Raises
    ------
    ScenarioError
        An unknown scenario, an unknown option (listing the scenario's valid ones), an option of
        another scenario, a wrong type, a value out of its range, or a contradictory combination.
    """
    cls = options_class(scenario)
    valid = list(cls.specs())
    for k, v in opts.items():
        if v is None or k in valid:
            continue
        others = [s for s, c in OPTIONS_CLASSES.items() if k in c.specs()]
        if others:
            flag = "--" + k.replace("_", "-")
            raise ScenarioError(f"option {k} ({flag}) does not apply to scenario {scenario!r} "
                                f"(only to {', '.join(others)}); valid: {', '.join(valid)}")
        raise ScenarioError(f"unknown option {k!r} for scenario {scenario!r}; valid: {', '.join(valid)}")
    return cls.from_mapping(opts)


def all_options() -> dict[str, OptionSpec]:
    """Every option of any scenario, by name, in a stable order (the CLI's flags).

    The spec of an option is the same in every scenario that has it (only defaults differ);
    :class:`ScenarioError` if a declaration contradicts another.
    """
    out: dict[str, OptionSpec] = {}
    for cls in OPTIONS_CLASSES.values():
        for name, spec in cls.specs().items():
            if name in out and out[name] != spec:
                raise ScenarioError(f"option {name!r} is declared differently in two scenarios")
            out.setdefault(name, spec)
    return out


def scenarios_of(name: str) -> tuple[str, ...]:
    """The scenarios option ``name`` applies to."""
    return tuple(s for s, c in OPTIONS_CLASSES.items() if name in c.specs())


def default_of(name: str, scenario: str):
    """The default of option ``name`` in ``scenario``."""
    return options_class(scenario).defaults()[name]
