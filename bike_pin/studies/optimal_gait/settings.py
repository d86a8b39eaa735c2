"""The options of the optimal-gait problem: one frozen dataclass whose fields carry range, unit and help.

:class:`OptimizeSettings` is checked through its fields' specs (:mod:`bike_pin.util.options`) in
the API, and ``bike-pin optimize`` builds its numeric flags from the same fields, so every bound
is written once and is the same in both.  A light module (options and numbers; no model, dynamics,
control nor simulation import): the parser of ``bike-pin`` reads it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

from ...errors import ModelError
from ...params.limits import FALL_ANGLE
from ...scenarios.options import MAX_DURATION, RESISTANCE_OVERRIDES, PropulsionOptions, RunOptions, ScenarioError
from ...util.options import OptionError, Options, option
from ...util.ranges import MAX_ITER_RANGE, NODES_RANGE, Range

#: End speed required at T, as a multiple of io-phi-rho's critical speed: a margin so that the
#: controller's slowest closed-loop pole is clearly stable.
END_SPEED_FACTOR = 1.2
#: Time io-phi-rho runs after T in the replay and in the compared sinusoid runs [s].
SETTLE_TIME = 8.0
#: Fraction of the torque limits the optimizer may use: the rest is left to the tracking feedback
#: of the replay (the simulator saturates at the limit).
TRACKING_HEADROOM = 0.9
#: Smallest torque limit [N m]: a fingertip's push at a grip (0.3 N at 0.3 m), far below what any
#: gait asks (the seed's gait: 22 N m of steer torque), so a bound below it (1e-320, a denormal) is
#: a typo, not a problem.  "No limit" is None.
MIN_TORQUE_LIMIT = 0.1
#: Largest horizon [s]: the compared sinusoid runs for T + SETTLE_TIME, within a scenario's longest run.
MAX_HORIZON = MAX_DURATION - SETTLE_TIME
#: Shortest horizon [s]: one period of the seed's 1 Hz gait; a shorter one holds less than one steering
#: stroke (and ``--duration 1e-9`` asked IPOPT for 3e11 collocation points per second).
MIN_HORIZON = 1.0
#: Most collocation intervals per second of horizon: 8 times the docs' 300 over 12 s, 40 per period of the
#: fastest gait the scenarios allow (10 Hz); more only makes IPOPT's work grow.
MAX_NODES_PER_SECOND = 200.0
#: Largest angle bound [rad]: 86 deg, short of a quarter turn of the steer or of the rider's trunk.
MAX_ANGLE = 1.5
#: Largest rate bound [rad/s]: ten times a brisk motion of arms and trunk (5 rad/s).
MAX_RATE = 50.0

#: Least normal force at each contact at every collocation point with a friction limit [N]: 20 N,
#: about 3 % of the seed bicycle's weight (0.03 W would be 19 N): the wheel stays loaded with a margin
#: that the tracking feedback of the replay cannot use up (the simulator ends a run on ``lift_off``).
MIN_NORMAL_FORCE = 20.0
#: Fraction of the friction coefficient the optimizer may use (as :data:`TRACKING_HEADROOM` for
#: the torques): the replay tracks the optimum with feedback, whose errors move the contact forces.
FRICTION_HEADROOM = 0.95
#: Friction-constrained points inside each gap between consecutive points (start, tau_1, tau_2, tau_3) of an
#: interval, besides the collocation points (:attr:`OptimizeSettings.friction_points`): 1, the midpoints.
#: At the collocation points only, the docs' friction case (12 s, 300 intervals, mu = 0.8) held the limit
#: at all 901 points, but its collocation polynomials, sampled 6001 times, reach a front-tyre utilization
#: of 1.25 between them (and its replay skids at 4.99 s): the contact forces vary within an interval
#: faster than three points see.  The midpoints double the friction constraints (3 more per interval).
FRICTION_POINTS = 1
#: Most friction points per gap: 4 (15 per interval, 6 times the constraints of the collocation points alone).
MAX_FRICTION_POINTS = 4
#: IPOPT iterations per progress line (the ``--every`` of ``bike-pin optimize``).
EVERY_RANGE = Range(MAX_ITER_RANGE[0], MAX_ITER_RANGE[1], integer=True)

_GAIT = PropulsionOptions.specs()
_RUN = {f.name: f for f in fields(RunOptions)}


def _run_option(name: str):
    """The field ``name`` of :class:`bike_pin.scenarios.RunOptions` (the same default, range, unit, help)."""
    f = _RUN[name]
    return field(default=f.default, metadata=f.metadata)


class OptimizeError(OptionError, ModelError):
    """Bad optimization input or an optimization that cannot be set up."""


@dataclass(frozen=True)
class OptimizeSettings(Options):
    """Settings of the optimal-gait problem (SI units); every field is an option (range, unit, help).

    Attributes
    ----------
    duration : float
        Horizon ``T`` [s] (default 12, the seed's gait duration); :data:`MIN_HORIZON` to :data:`MAX_HORIZON`,
        with at most :data:`MAX_NODES_PER_SECOND` collocation intervals per second.
    nodes : int
        Number of collocation intervals ``N`` (Radau degree 3: 3 N points); 2 to 2000
        (:data:`bike_pin.util.ranges.NODES_RANGE`).
    max_steer_torque, max_lean_torque : float or None
        ``tau_delta_max``, ``tau_rho_max`` [N m]; ``None`` (the default, or ``inf``) for no bound.  At least
        :data:`MIN_TORQUE_LIMIT`, at most the propulsion scenario's own bound (the compared
        sinusoids run with the same limits as scenario options).
    max_roll : float
        ``phi_max`` [rad].  0.5 rad (29 deg): well past the 0.31 rad the seed's
        gait reaches, well inside the 1 rad fall event of the simulator (the bound must be below it).
    max_lean : float
        ``rho_max`` [rad].  0.8 rad (46 deg): a seated rider leaning the
        trunk sideways while holding the handlebars; the seed's gait uses
        0.73 rad.
    max_steer : float
        ``delta_max`` [rad].  0.8 rad (46 deg): about the stop of a city
        bicycle's steering, twice the seed's gait amplitude.
    max_steer_rate, max_lean_rate : float
        ``|delta_dot|``, ``|rho_dot|`` bounds [rad/s].  5 rad/s (290 deg/s), 1.7
        and 1.3 times the seed gait's peaks (2.9, 3.9 rad/s): a brisk motion of
        arms and trunk.  Without a rate bound the unlimited-torque problem has
        no optimum (ever faster steering pumps ever more energy), so they are finite.
    end_roll_rate, end_lean_rate : float
        ``|phi_r_dot(T)|``, ``|rho_dot(T)|`` bounds [rad/s].  1 rad/s: the
        seed's run hands over at 0.35 and 0.76 rad/s and io-phi-rho
        stabilizes it.
    end_roll, end_lean : float
        ``|phi_r(T)|``, ``|rho(T)|`` bounds [rad]: 0.2 and 0.5 rad.  Past them
        io-phi-rho's input matrix nears singularity (a 3 s optimum handing over
        at the roll bound ends with status ``input_singular``).
    end_steer, end_steer_rate : float
        ``|delta(T)|`` [rad], ``|delta_dot(T)|`` [rad/s] bounds: 0.3 rad and
        3 rad/s, near the seed's hand-over (0.08 rad, 2.4 rad/s); a wide steer
        at T makes io-phi-rho's input matrix singular.
    end_speed_factor : float
        ``V(T) >= end_speed_factor * v_c`` (io-phi-rho critical speed); at least 1: below the
        critical speed io-phi-rho does not stabilize, and the proof by simulation fails.
    headroom : float
        Fraction of the torque limits the optimizer may use.
    resistance, rolling_coefficient, drag_area, air_density, steer_damping, lean_damping
        The resistance to motion, as every scenario takes it (the fields of
        :class:`bike_pin.scenarios.RunOptions`): ``none``, ``road`` or a TOML file, and per-value
        overrides; the NLP, the compared sinusoids and the replay all run on it.
    friction : float or None
        Tyre-road friction coefficient ``mu`` (None: no limit).  Given, the NLP constrains at
        the start, at every collocation point and at ``friction_points`` points between, at the rear
        and the front contact,
        ``|tangential| <= friction_headroom * mu * normal`` and ``normal >= min_normal_force``,
        with the exact contact forces of the model (those of :func:`bike_pin.contact_forces`);
        the replay runs with ``friction = mu`` (status ``skid`` if it needs more).
    friction_headroom : float
        Fraction of ``mu`` the optimizer may use (:data:`FRICTION_HEADROOM`).
    min_normal_force : float
        Least normal force at each contact with a friction limit [N] (:data:`MIN_NORMAL_FORCE`).
    friction_points : int
        With a friction limit, the constraints also hold at this many points evenly inside each gap
        between consecutive points (the start, tau_1, tau_2, tau_3) of every interval, on the
        interval's collocation polynomial and the linear torques
        (:func:`~bike_pin.studies.optimal_gait.nlp.friction_constraints`); 0 to
        :data:`MAX_FRICTION_POINTS`, default :data:`FRICTION_POINTS` (1: the midpoints).
    coarse_nodes : int
        Collocation intervals of a first, coarse solve from the sinusoid's warm start (0, the
        default: none).  Given, the coarse optimum, resampled on ``nodes`` intervals
        (:meth:`~bike_pin.studies.optimal_gait.transcription.Trajectory.resample`), starts the solve
        on ``nodes``, with IPOPT's barrier parameter started small and decreased monotonically
        (:data:`~bike_pin.studies.optimal_gait.nlp.WARM_START_OPTIONS`).  The problem solved and
        reported is the one on ``nodes``; the coarse one only starts it.  Fewer than ``nodes``.
    max_iter : int
        IPOPT iteration limit of each solve (:data:`bike_pin.util.ranges.MAX_ITER_RANGE`).
    tol : float
        IPOPT tolerance.
    """

    error = OptimizeError
    label = "optimize"

    duration: float = option(12.0, "horizon T", "s", low=MIN_HORIZON, high=MAX_HORIZON)
    nodes: int = option(300, "collocation intervals N (Radau degree 3: 3 N points)", kind="int",
                        low=NODES_RANGE[0], high=NODES_RANGE[1])
    max_steer_torque: float | None = option(
        None, "limit of the steer torque |tau_delta| (none: no limit)", "N m", low=MIN_TORQUE_LIMIT,
        high=_GAIT["max_steer_torque"].range.high)
    max_lean_torque: float | None = option(
        None, "limit of the lean torque |tau_rho| (none: no limit)", "N m", low=MIN_TORQUE_LIMIT,
        high=_GAIT["max_lean_torque"].range.high)
    max_roll: float = option(0.5, "bound of the roll |phi_r|", "rad", low=0.0, low_open=True, high=FALL_ANGLE,
                             high_open=True)
    max_lean: float = option(0.8, "bound of the lean |rho|", "rad", low=0.0, low_open=True, high=MAX_ANGLE)
    max_steer: float = option(0.8, "bound of the steer |delta|", "rad", low=0.0, low_open=True, high=MAX_ANGLE)
    max_steer_rate: float = option(5.0, "bound of the steer rate |delta_dot|", "rad/s", low=0.0, low_open=True,
                                   high=MAX_RATE)
    max_lean_rate: float = option(5.0, "bound of the lean rate |rho_dot|", "rad/s", low=0.0, low_open=True,
                                  high=MAX_RATE)
    end_roll_rate: float = option(1.0, "bound of the roll rate |phi_r_dot| at T", "rad/s", low=0.0, low_open=True,
                                  high=MAX_RATE)
    end_lean_rate: float = option(1.0, "bound of the lean rate |rho_dot| at T", "rad/s", low=0.0, low_open=True,
                                  high=MAX_RATE)
    end_roll: float = option(0.2, "bound of the roll |phi_r| at T", "rad", low=0.0, low_open=True, high=MAX_ANGLE)
    end_lean: float = option(0.5, "bound of the lean |rho| at T", "rad", low=0.0, low_open=True, high=MAX_ANGLE)
    end_steer: float = option(0.3, "bound of the steer |delta| at T", "rad", low=0.0, low_open=True, high=MAX_ANGLE)
    end_steer_rate: float = option(3.0, "bound of the steer rate |delta_dot| at T", "rad/s", low=0.0,
                                   low_open=True, high=MAX_RATE)
    end_speed_factor: float = option(END_SPEED_FACTOR, "least speed at T, in io-phi-rho critical speeds", "-",
                                     low=1.0, high=10.0)
    headroom: float = option(TRACKING_HEADROOM, "fraction of the torque limits the optimizer may use", "-",
                             low=0.0, low_open=True, high=1.0)
    resistance: str | None = _run_option("resistance")
    rolling_coefficient: float | None = _run_option("rolling_coefficient")
    drag_area: float | None = _run_option("drag_area")
    air_density: float | None = _run_option("air_density")
    steer_damping: float | None = _run_option("steer_damping")
    lean_damping: float | None = _run_option("lean_damping")
    friction: float | None = _run_option("friction")
    friction_headroom: float = option(FRICTION_HEADROOM, "fraction of the friction coefficient the optimizer may "
                                      "use", "-", low=0.0, low_open=True, high=1.0)
    min_normal_force: float = option(MIN_NORMAL_FORCE, "least normal force at each contact with --friction", "N",
                                     low=0.0, low_open=True, high=1e4)
    friction_points: int = option(FRICTION_POINTS, "friction-constrained points inside each gap between an "
                                  "interval's start and its Radau points, and between those (0: at the "
                                  "collocation points only)", kind="int", low=0, high=MAX_FRICTION_POINTS)
    coarse_nodes: int = option(0, "collocation intervals of a first, coarse solve whose optimum, resampled, starts "
                               "the solve on --nodes (0: none)", kind="int", low=0, high=NODES_RANGE[1])
    max_iter: int = option(1000, "IPOPT iteration limit (of each solve)", kind="int", low=MAX_ITER_RANGE[0],
                           high=MAX_ITER_RANGE[1])
    tol: float = option(1e-8, "IPOPT tolerance", "-", low=1e-14, high=1e-2)

    def __post_init__(self):
        # +inf, the old spelling of "no limit", is None
        for name in ("max_steer_torque", "max_lean_torque"):
            val = getattr(self, name)
            if isinstance(val, (int, float)) and not isinstance(val, bool) and val == math.inf:
                object.__setattr__(self, name, None)
        super().__post_init__()
        try:
            self.run_options()
        except ScenarioError as exc:
            raise OptimizeError(str(exc)) from None

    def run_options(self) -> RunOptions:
        """The resistance and friction as a scenario's options.

        As :func:`bike_pin.scenarios.resistance.scenario_model` takes them.
        """
        names = ("resistance",) + RESISTANCE_OVERRIDES + ("friction",)
        return RunOptions.from_mapping({k: getattr(self, k) for k in names})

    def validate(self) -> None:
        if self.coarse_nodes and not NODES_RANGE[0] <= self.coarse_nodes < self.nodes:
            raise self.error(f"--coarse-nodes {self.coarse_nodes} must be 0 (no coarse solve) or at least "
                             f"{NODES_RANGE[0]} and fewer than --nodes {self.nodes}")
        rate = self.nodes / self.duration
        if rate > MAX_NODES_PER_SECOND:
            raise self.error(f"--nodes {self.nodes} over --duration {self.duration:g} s is {rate:.4g} intervals per "
                             f"second; at most {MAX_NODES_PER_SECOND:g} (fewer --nodes or a longer --duration)")

    @property
    def torque_limits(self):
        """``(tau_delta_max, tau_rho_max)`` [N m], ``inf`` for no limit (a NumPy array)."""
        import numpy as np

        return np.array([math.inf if x is None else x for x in (self.max_steer_torque, self.max_lean_torque)],
                        dtype=float)

    def limit_options(self) -> dict:
        """``max_steer_torque``, ``max_lean_torque`` [N m] (None: no limit).

        As the scenario options and :func:`bike_pin.control.saturate` take them.
        """
        return {"max_steer_torque": self.max_steer_torque, "max_lean_torque": self.max_lean_torque}


__all__ = ["END_SPEED_FACTOR", "EVERY_RANGE", "FRICTION_HEADROOM", "FRICTION_POINTS", "MAX_FRICTION_POINTS",
           "MAX_ANGLE", "MAX_HORIZON", "MAX_NODES_PER_SECOND",
           "MAX_RATE", "MIN_HORIZON", "MIN_NORMAL_FORCE", "MIN_TORQUE_LIMIT", "SETTLE_TIME", "TRACKING_HEADROOM",
           "OptimizeError", "OptimizeSettings"]
