"""Limits of the rider and of a run: what a person can give (:class:`HumanLimits`), when a bicycle has fallen.

Numbers only (standard library): the options that take these limits as defaults or bounds
(:class:`bike_pin.studies.optimal_gait.CruiseSettings`, the scenarios' ``human_limits``) and the
command line's parser read them without importing the model, the dynamics or the controllers.
:mod:`bike_pin.control.limits` applies them to a run (:func:`bike_pin.control.limit_human`) and
re-exports them; :mod:`bike_pin.simulation` ends a run at :data:`FALL_ANGLE`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

#: Default roll angle past which the bicycle counts as fallen [rad].
FALL_ANGLE = 1.0


@dataclass(frozen=True)
class HumanLimits:
    """What a seated adult rider can give: the person-scale limits of the studies (torques, rates, lean, power).

    Attributes
    ----------
    steer_torque : float
        ``|tau_delta|`` [N m]: a strong rider's steering torque through the handlebars.  Two hands
        pushing and pulling on a handlebar about 0.6 m wide (:attr:`handlebar_half_width` each
        side) give ``2 F w``: 50 N m is about 85 N per hand (:attr:`hand_force`), a firm grip at
        the upper end of an adult's steering strength; the steering torques measured on
        instrumented bicycles in ordinary riding are far smaller (J. K. Moore, *Human Control of
        a Bicycle*, PhD thesis, UC Davis, 2012; S. M. Cain, PhD thesis, University of Michigan,
        2013).  The seed's gait asks 22 N m.
    lean_torque : float
        ``|tau_rho|`` [N m]: the trunk's lateral flexors and the hip muscles of a seated rider.
        Maximal isometric trunk strength measured in sitting is about 500 N of flexion force and
        900 N of extension force at a pad on the chest (Kocjan and Sarabon, *J. Sports Sci. Med.*
        13:365-370, 2014, 60 healthy adults); with the pad some 0.3-0.4 m above the lumbosacral
        joint that is 150-350 N m, and lateral flexion is the weaker direction: 150 N m is the
        low end of a seated adult's trunk lateral-flexion strength (~150-200 N m).  The seed's
        gait, whose idealized rider is balanced by a linear loop, asks 599 N m.
    handlebar_half_width : float
        Half the width of the handlebar the steer torque is converted with [m].
    steer_rate : float
        ``|delta_dot|`` [rad/s]: how fast a person turns a handlebar back and forth.  No measured
        maximum was found; 3-6 rad/s is plausible for wrist and arm motion, and the human
        operator's neuromuscular bandwidth is about 10 rad/s (Moore 2012, the control model of the
        thesis above; project notes ``research/sources.md`` Sec. 6c).  6 rad/s, the upper end, flags a
        gait no person can steer: the seed's 0.4 rad at 1 Hz asks 2.9 rad/s.
    lean_rate : float
        ``|rho_dot|`` [rad/s]: trunk lateral flexion.  Isokinetic trunk dynamometry is run at 60 and
        180 deg/s (1.0 and 3.1 rad/s) in healthy adults (Uenver et al., *Turk. J. Sports Med.*;
        lateral flexion on a core isokinetic device at 60 and 90 deg/s, *J. Back Musculoskelet.
        Rehabil.* BMR210300): 180 deg/s = pi rad/s is voluntarily achievable, the true maximum is
        not measured; pi rad/s is the limit.
    lean_range : float
        ``|rho|`` [rad], the lean hinge's stop: lateral trunk flexion's normal range is 20-45 deg,
        at least 30 deg each side expected (Kendall et al., *Muscles: Testing and Function*, 5th ed.
        2005; Moll and Wright, *Ann. Rheum. Dis.* 30:381, 1971): 30 deg = 0.524 rad.
    power : float
        Mean positive mechanical power of the arms and trunk a person sustains [W]: the peak
        aerobic work rate of arm ergometry is about 110 W in healthy young men, 55 % of the legs'
        (Franklin et al., *Physician and Sportsmedicine*, arm vs leg ergometry); about 50 W is
        sustainable for an hour by an untrained adult, 100 W briefly.  100 W is the limit: a cycle's
        mean positive power above it is more than a rider keeps up (it is a mean, an aerobic
        limit, not an instantaneous one).
    """

    steer_torque: float
    lean_torque: float
    handlebar_half_width: float = 0.3
    steer_rate: float = 6.0
    lean_rate: float = math.pi
    lean_range: float = math.radians(30.0)
    power: float = 100.0

    @property
    def hand_force(self) -> float:
        """The force per hand that gives :attr:`steer_torque` on the handlebar [N]."""
        return self.steer_torque / (2.0 * self.handlebar_half_width)

    @property
    def torques(self) -> tuple[float, float]:
        """``(tau_delta_max, tau_rho_max)`` [N m], in ``model.tau_names`` order."""
        return (self.steer_torque, self.lean_torque)

    def options(self) -> dict[str, float]:
        """The limits as the scenario and optimizer options ``max_steer_torque``, ``max_lean_torque`` [N m]."""
        return {"max_steer_torque": self.steer_torque, "max_lean_torque": self.lean_torque}

    @property
    def rates(self) -> tuple[float, float]:
        """``(delta_dot_max, rho_dot_max)`` [rad/s], in ``model.tau_names`` order."""
        return (self.steer_rate, self.lean_rate)


#: The person-scale limits of the whole package (the optimizer's docs page, the gait maps, ``cruise``):
#: 50 N m of steer torque, 150 N m of lean torque, 6 rad/s of steer rate, pi rad/s of lean rate, a
#: lean stop at 30 deg and 100 W of mean positive power (:class:`HumanLimits` gives the reasons).
HUMAN_LIMITS = HumanLimits(steer_torque=50.0, lean_torque=150.0, steer_rate=6.0, lean_rate=math.pi,
                           lean_range=math.radians(30.0), power=100.0)


__all__ = ["FALL_ANGLE", "HUMAN_LIMITS", "HumanLimits"]
