"""The options of the optimal periodic gait (``bike-pin optimize cruise``): one frozen dataclass.

:class:`CruiseSettings` carries range, unit and help on every field (:mod:`bike_pin.util.options`);
the API (:func:`~bike_pin.studies.optimal_gait.cruise.optimize_cruise`) checks through them and the
command line builds its flags from the same fields.  A light module (options and numbers; no model,
dynamics, control nor simulation import): the parser of ``bike-pin`` reads it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ...params.limits import FALL_ANGLE, HUMAN_LIMITS
from ...util.options import Options, option
from ...util.ranges import MAX_ITER_RANGE
from .settings import (
    FRICTION_HEADROOM,
    FRICTION_POINTS,
    MAX_ANGLE,
    MAX_FRICTION_POINTS,
    MAX_RATE,
    MIN_TORQUE_LIMIT,
    TRACKING_HEADROOM,
    OptimizeError,
)

#: Fewest periods of the proof by simulation (issue 19: "at least 10 periods").
MIN_PROOF_PERIODS = 10
#: Tolerances of the proof: every simulated period's mean speed within 1 %, mean positive power within 2 %
#: of the optimizer's (issue 19).
PROOF_SPEED_TOL = 0.01
PROOF_POWER_TOL = 0.02
#: Largest mean speed asked for [m/s]: twice a brisk city cyclist's 6 m/s; no steering gait is
#: anywhere near it.
MAX_CRUISE_SPEED = 12.0
#: Largest mean power [W]: a trained cyclist's sustained power on the pedals is ~250-400 W; 2 kW is
#: a sprint's peak, far past what arms and trunk give through a handlebar.
MAX_CRUISE_POWER = 2000.0


@dataclass(frozen=True)
class CruiseSettings(Options):
    """Settings of the optimal periodic gait (SI units); every field is an option (range, unit, help).

    Exactly one of ``speed`` (least mean positive power at that mean speed) and ``max_power``
    (highest mean speed at that mean positive power) is given.

    Attributes
    ----------
    speed : float or None
        Mean speed to sustain [m/s], the distance travelled along the straight mean path per period.
    max_power : float or None
        Mean positive input power allowed [W]; a person's arms and trunk sustain about
        :data:`HUMAN_LIMITS` ``power`` (100 W).
    speed_guess : float
        The warm start's speed [m/s] in the ``max_power`` problem (the ``speed`` problem starts at
        ``speed``).
    resistance : str
        ``road`` by default: with no resistance nothing is dissipated, so a periodic orbit needs
        no net work and the least-power problem is degenerate (the mean positive power only pays
        the negative work a gait chooses to do); the cost of a steady gait is the losses, so cruise
        is on the road set (:mod:`bike_pin.params.resistance`, sources there).
    friction : float or None
        Tyre-road friction coefficient ``MU``: ``|tangential| <= friction_headroom MU normal`` at both
        contacts at every collocation point and at ``friction_points`` points between (none: no
        friction limit; the normal forces are bounded at the collocation points in any case).  The
        proof simulates with ``MU`` itself: a run that needs more ends ``skid``.
    friction_headroom : float
        Fraction of ``MU`` the optimizer may use, the rest left to the tracking feedback, as for the
        torques (:data:`~bike_pin.studies.optimal_gait.settings.FRICTION_HEADROOM`, 0.95, as the
        propulsion optimum's).
    friction_points : int
        With ``friction``: the friction and least-normal-force constraints also at this many points
        inside each gap between an interval's start and its Radau points and between those, on the
        collocation polynomial, the torques linear
        (:data:`~bike_pin.studies.optimal_gait.settings.FRICTION_POINTS`, 1: the midpoints; as the
        propulsion optimum's ``friction_points``).  Without them the 50 W optimum of the seed on
        ``road`` at ``MU`` = 0.8 asks more friction between its points than at them, and its proof
        skids.
    min_normal_force : float
        Least normal force of either wheel at every collocation point [N]: the wheels stay on the
        ground with a margin (5 N, ~1 % of the seed's static loads of 2-4e2 N).
    nodes : int
        Collocation intervals per period (Radau IIA, degree 3).
    coarse_nodes : int
        Intervals of a first solve of each problem from the naive warm start; its optimum, resampled
        on ``nodes`` intervals, starts the fine solve (IPOPT converges from it where it may not from
        the naive start at 40 nodes: the sinusoid problem did not, 768 iterations).  0, or not below
        ``nodes``: no coarse solve.
    period_guess, amplitude_guess : float
        The warm start's gait: period [s] and steer amplitude [rad] of a sinusoidal steer.
    min_period, max_period : float
        Bounds of the period (a decision variable) [s].
    max_steer_torque, max_lean_torque : float
        ``|tau_delta|``, ``|tau_rho|`` limits [N m]; default the package's human limits
        (:data:`bike_pin.params.limits.HUMAN_LIMITS`: 50 and 150 N m, reasons there).
    headroom : float
        Fraction of the torque limits the optimizer may use (the rest is the tracking feedback's).
    max_roll, max_steer : float
        Bounds of ``|phi_r|``, ``|delta|`` [rad] (as :class:`OptimizeSettings`: 0.5 and 0.8 rad).
    max_lean : float
        Bound of ``|rho|`` [rad]: the human lean stop (:data:`HUMAN_LIMITS` ``lean_range``, 30 deg).
    max_steer_rate, max_lean_rate : float
        Bounds of ``|delta_dot|``, ``|rho_dot|`` [rad/s]: the human rates (:data:`HUMAN_LIMITS`
        ``steer_rate``, ``lean_rate``: 6 and pi rad/s, sources there).
    periods : int
        Periods of the proof by simulation (at least :data:`MIN_PROOF_PERIODS`).
    max_iter, tol
        IPOPT iteration limit and tolerance.
    """

    error = OptimizeError
    label = "optimize cruise"

    speed: float | None = option(None, "mean speed V to sustain at least mean positive power", "m/s", low=0.0,
                                 low_open=True, high=MAX_CRUISE_SPEED)
    max_power: float | None = option(None, "mean positive power P at which the mean speed is highest", "W",
                                     low=0.0, low_open=True, high=MAX_CRUISE_POWER)
    speed_guess: float = option(3.0, "warm-start speed of the --max-power problem", "m/s", low=0.0, low_open=True,
                                high=MAX_CRUISE_SPEED)
    resistance: str = option("road", "resistance to motion: none, road or a TOML file with a [resistance] table",
                             kind="text")
    friction: float | None = option(None, "tyre-road friction coefficient MU: |tangential| <= MU normal at every "
                                    "collocation point (default: no limit)", "-", low=0.0, low_open=True, high=5.0)
    friction_headroom: float = option(FRICTION_HEADROOM, "fraction of the friction coefficient the optimizer may "
                                      "use", "-", low=0.0, low_open=True, high=1.0)
    friction_points: int = option(FRICTION_POINTS, "with --friction: friction-constrained points inside each gap "
                                  "between an interval's start and its Radau points, and between those (0: at "
                                  "the collocation points only)", kind="int", low=0, high=MAX_FRICTION_POINTS)
    min_normal_force: float = option(5.0, "least normal force of each wheel at every collocation point", "N",
                                     low=0.0, low_open=True, high=1e4)
    nodes: int = option(40, "collocation intervals per period (Radau degree 3)", kind="int", low=4, high=400)
    coarse_nodes: int = option(12, "collocation intervals of the first, coarse solves (their optimum, resampled, "
                               "starts the fine ones; 0: no coarse solve)", kind="int", low=0, high=400)
    period_guess: float = option(1.0, "warm-start period", "s", low=0.1, high=20.0)
    amplitude_guess: float = option(0.2, "warm-start steer amplitude", "rad", low=0.0, low_open=True, high=MAX_ANGLE)
    min_period: float = option(0.3, "least period", "s", low=0.05, high=20.0)
    max_period: float = option(5.0, "largest period", "s", low=0.05, high=20.0)
    max_steer_torque: float = option(HUMAN_LIMITS.steer_torque, "limit of the steer torque |tau_delta|", "N m",
                                     low=MIN_TORQUE_LIMIT, high=10.0 * HUMAN_LIMITS.steer_torque)
    max_lean_torque: float = option(HUMAN_LIMITS.lean_torque, "limit of the lean torque |tau_rho|", "N m",
                                    low=MIN_TORQUE_LIMIT, high=10.0 * HUMAN_LIMITS.lean_torque)
    headroom: float = option(TRACKING_HEADROOM, "fraction of the torque limits the optimizer may use", "-",
                             low=0.0, low_open=True, high=1.0)
    max_roll: float = option(0.5, "bound of the roll |phi_r|", "rad", low=0.0, low_open=True, high=FALL_ANGLE,
                             high_open=True)
    max_lean: float = option(HUMAN_LIMITS.lean_range, "bound of the lean |rho|", "rad", low=0.0, low_open=True,
                             high=MAX_ANGLE)
    max_steer: float = option(0.8, "bound of the steer |delta|", "rad", low=0.0, low_open=True, high=MAX_ANGLE)
    max_steer_rate: float = option(HUMAN_LIMITS.steer_rate, "bound of the steer rate |delta_dot|", "rad/s", low=0.0,
                                   low_open=True, high=MAX_RATE)
    max_lean_rate: float = option(HUMAN_LIMITS.lean_rate, "bound of the lean rate |rho_dot|", "rad/s", low=0.0,
                                  low_open=True, high=MAX_RATE)
    periods: int = option(MIN_PROOF_PERIODS, "periods of the proof by simulation", kind="int",
                          low=MIN_PROOF_PERIODS, high=200)
    max_iter: int = option(1000, "IPOPT iteration limit", kind="int", low=MAX_ITER_RANGE[0], high=MAX_ITER_RANGE[1])
    tol: float = option(1e-6, "IPOPT tolerance", "-", low=1e-14, high=1e-2)

    def validate(self) -> None:
        from ...params import ParameterError, resolve_resistance

        try:
            resolve_resistance(self.resistance)
        except ParameterError as exc:
            raise self.error(f"--resistance: {exc}") from None
        if (self.speed is None) == (self.max_power is None):
            raise self.error("optimize cruise needs exactly one of --speed V (least power) and --max-power P "
                             "(highest speed)")
        if self.min_period >= self.max_period:
            raise self.error(f"min_period {self.min_period:g} s must be below max_period {self.max_period:g} s")
        if not self.min_period <= self.period_guess <= self.max_period:
            raise self.error(f"period_guess {self.period_guess:g} s must be within [{self.min_period:g}, "
                             f"{self.max_period:g}] s")

    @property
    def problem(self) -> str:
        """``"speed"`` (least power at a mean speed) or ``"max_power"`` (highest speed at a power)."""
        return "speed" if self.speed is not None else "max_power"

    @property
    def torque_limits(self):
        """``(tau_delta_max, tau_rho_max)`` [N m] (a NumPy array)."""
        import numpy as np

        return np.array([self.max_steer_torque, self.max_lean_torque], dtype=float)

    @property
    def start_speed(self) -> float:
        """The warm start's speed [m/s]."""
        return float(self.speed if self.speed is not None else self.speed_guess)


def finite_or_none(x):
    """``x`` as a float, or None where it is not finite (JSON)."""
    return float(x) if x is not None and math.isfinite(x) else None


__all__ = ["MAX_CRUISE_POWER", "MAX_CRUISE_SPEED", "MIN_PROOF_PERIODS", "PROOF_POWER_TOL", "PROOF_SPEED_TOL",
           "CruiseSettings", "finite_or_none"]
