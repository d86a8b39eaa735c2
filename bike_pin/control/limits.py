"""Input limits: a run that asks for an absurd torque ends, with its own status.

A controller designed on a linear model can demand any torque; on a real
bicycle with a real rider the linear design may be far outside what a human
can produce (e.g. the Browser with Jason's measured upper body leaning,
whose balance by lean alone needs lean angles beyond a radian for a 0.1 rad/s
roll-rate kick).  :func:`limit_torques` wraps a law so that the run stops --
status ``torque_limit``, never an exception -- where a torque reaches its
bound, instead of "finishing" with 1e5 N m of lean torque.

The bounds are generous: they flag the absurd, not the merely strenuous.  What a rider can
really give is :data:`HUMAN_LIMITS` (:class:`HumanLimits`), the person-scale limits every study
uses (defined in :mod:`bike_pin.params.limits`, which imports nothing heavy: the command line's
parser reads them; re-exported here).
"""
from __future__ import annotations

import math

import numpy as np

from ..dynamics import reduced_terms_unchecked
from ..model import BicycleModel
from ..params.limits import HUMAN_LIMITS, HumanLimits
from .events import TerminalEvent
from .wrappers import WrappedLaw, bound_vector, check_torque_bound
from .xp import NUMPY, evaluate

#: Largest steer torque a run may ask for [N m]: 10x an adult's steering strength at the
#: handlebars (:data:`HUMAN_LIMITS`, 50 N m); the seed's propulsion runs peak at 22-125 N m.
STEER_TORQUE_LIMIT = 10.0 * HUMAN_LIMITS.steer_torque
#: Largest lean torque, in units of the torque that holds the rider's upper body horizontal
#: against gravity (``m_ri g |com - hinge|``: 196 N m for the seed's rider, 157 N m for Jason's
#: measured upper body).  Twenty of those (3.9e3 / 3.2e3 N m) is far beyond any human (a seated
#: adult's trunk lateral-flexion strength is ~150-200 N m) and flags the absurd (the 1.6e5 N m of a
#: mis-designed run), not the strenuous: the seed's idealized rider (I_xx = 20 kg m^2) asks for up to
#: 1.8e3 N m in runs that finish and 3.2e3 N m in its last moments before a fall.
LEAN_TORQUE_FACTOR = 20.0


#: What the default bound of each input is (the torque-limit event's message says it).
WHY = {"delta": f"default {STEER_TORQUE_LIMIT:g} N m, 10 x a strong rider's steering torque",
       "rho": f"default {LEAN_TORQUE_FACTOR:g} x the torque that holds the upper body horizontal"}


def torque_limits(model: BicycleModel) -> dict[str, float]:
    """Input name -> largest admissible ``|tau|`` [N m] for this bicycle and rider (see the constants)."""
    out = {"delta": STEER_TORQUE_LIMIT}
    r = model.params.rider
    if r is not None:
        arm = float(np.linalg.norm(np.subtract(r.com, r.hinge)))
        out["rho"] = LEAN_TORQUE_FACTOR * r.mass * model.params.gravity * max(arm, 1e-3)
    return out


class TorqueLimitedLaw(WrappedLaw):
    """``law`` unchanged, plus a terminal event where ``|tau_i|`` reaches ``limits[i]``.

    The event evaluates the law once per integrator step (not per
    right-hand side), so it costs a fraction of a step; it is called with
    the simulator's projected (admissible) state, unchecked.

    Parameters
    ----------
    model : BicycleModel
    law : callable ``(t, q, v, terms) -> tau``
    limits : dict, optional
        Input name -> bound [N m]; default :func:`torque_limits` of ``model``.

    The wrapped law's terminal events and attributes stay visible (:class:`WrappedLaw`).
    """

    #: array-namespace definition (bike_pin.control.xp): the bounds, and the wrapped law's own
    numeric_fields = ("limits",)
    wraps_law = True

    def __init__(self, model: BicycleModel, law, limits: dict[str, float] | None = None):
        super().__init__(law)
        lim = {k: check_torque_bound(f"torque limit for {k!r}", val)
               for k, val in (torque_limits(model) if limits is None else limits).items()}
        self.model = model
        self.limits = bound_vector(model, lim)
        self._data = model.create_data()
        # one event per bounded input, so that the message names the bound that tripped (and, for a
        # default bound, what it is: far beyond a rider, it flags the absurd)
        why = {n: f" ({WHY[n]})" for n in WHY} if limits is None else {}
        self.events = self.events + tuple(
            TerminalEvent("torque_limit", self._margin_of(k),
                          f"|tau_{n}| reached its bound of {b:g} N m{why.get(n, '')}" + " at t = {t:.6g} s",
                          expr=self._margin_expr_of(k), owner=self)
            for k, (n, b) in enumerate(zip(model.tau_names, self.limits)) if np.isfinite(b))

    @staticmethod
    def _margin_expr_of(k: int):
        def expr(xp, p, t, q, v, E, F, tau=None):
            """``1 - |tau_k| / limit_k`` of the wrapped law (event ``torque_limit`` of input ``k``)."""
            if tau is None:
                tau = evaluate(xp, p.law, t, q, v, E, F)
            return 1.0 - xp.vabs(tau)[k] / p.limits[k]

        return expr

    def _margin_of(self, k: int):
        expr = self._margin_expr_of(k)

        def margin(t, q, v) -> float:
            terms = reduced_terms_unchecked(self.model, self._data, q, v)
            tau = np.asarray(self.law(t, q, v, terms), dtype=float)
            return float(expr(NUMPY, self, t, q, v, None, None, tau=tau))

        return margin

    @staticmethod
    def margin_expr(xp, p, t, q, v, E, F, tau=None):
        """``1 - max_i |tau_i| / limit_i`` of the wrapped law (event ``torque_limit``)."""
        if tau is None:
            tau = evaluate(xp, p.law, t, q, v, E, F)
        return 1.0 - xp.maximum_entry(xp.vabs(tau) / p.limits)

    @staticmethod
    def tau_expr(xp, p, t, q, v, E, F):
        """The wrapped law's torques, unchanged."""
        return evaluate(xp, p.law, t, q, v, E, F)

    def _margin(self, t, q, v) -> float:
        # q, v: the simulator's projected state (an event's arguments): no entry-point checks here
        terms = reduced_terms_unchecked(self.model, self._data, q, v)
        tau = np.asarray(self.law(t, q, v, terms), dtype=float)
        return float(self.margin_expr(NUMPY, self, t, q, v, None, None, tau=tau))

    def __call__(self, t, q, v, terms):
        return self.law(t, q, v, terms)


def limit_torques(model: BicycleModel, law, limits: dict[str, float] | None = None) -> TorqueLimitedLaw:
    """``law`` with a ``torque_limit`` terminal event (see :class:`TorqueLimitedLaw`)."""
    return TorqueLimitedLaw(model, law, limits)


class HumanLimitedLaw(WrappedLaw):
    """``law`` unchanged, plus the terminal events of a person's range and speed of movement.

    * ``lean_stop``: ``|rho|`` reaches the lean hinge's stop ``lean_range`` (the rider's trunk
      can lean no further; the model has no stop force, so the run ends there);
    * ``rate_limit``: ``|delta_dot|`` or ``|rho_dot|`` reaches its limit.  The rates are states,
      not inputs: a law cannot clip them without becoming another law, so a gait that needs a
      faster movement than a person makes ends, as one that needs too much torque does.

    Both are functions of the state only, located by the simulator on its dense output, and have
    a generated form (the compiled closed loop carries them).

    Parameters
    ----------
    model : BicycleModel
        With a leaning rider (else only the steer rate is watched).
    law : callable ``(t, q, v, terms) -> tau``
    limits : HumanLimits, optional
        Default :data:`HUMAN_LIMITS`.
    """

    #: array-namespace definition (bike_pin.control.xp): the bounds, and the wrapped law's own
    numeric_fields = ("lean_range", "rate_limits")
    structural_fields = ("_iq_rho", "_iv_rates")
    wraps_law = True

    def __init__(self, model: BicycleModel, law, limits: HumanLimits | None = None):
        super().__init__(law)
        lim = HUMAN_LIMITS if limits is None else limits
        for nm in ("steer_rate", "lean_rate", "lean_range"):
            check_torque_bound(f"human limit {nm}", getattr(lim, nm))  # finite and > 0
        self.model = model
        self.human = lim
        rated = [n for n in ("delta", "rho") if n in model.v_names]
        self._iv_rates = np.array([model.v_names.index(n) for n in rated])
        self.rate_limits = np.array([lim.steer_rate if n == "delta" else lim.lean_rate for n in rated])
        self._iq_rho = int(model.idx["rho"]) if model.has_rider else -1
        self.lean_range = float(lim.lean_range) if model.has_rider else math.inf
        # one event per rated joint, so that the message names the bound that tripped
        evs = [TerminalEvent("rate_limit", self._rate_margin_of(k),
                             f"|{n}_dot| reached a person's rate of {b:g} rad/s" + " at t = {t:.6g} s",
                             expr=self._rate_margin_expr_of(k), owner=self)
               for k, (n, b) in enumerate(zip(rated, self.rate_limits))]
        if model.has_rider:
            evs.append(TerminalEvent("lean_stop", self._lean_margin,
                                     f"the rider's lean reached the hinge's stop |rho| = {lim.lean_range:.4g} rad"
                                     " at t = {t:.6g} s", expr=self.lean_margin_expr, owner=self))
        self.events = self.events + tuple(evs)

    @staticmethod
    def rate_margin_expr(xp, p, t, q, v, E, F):
        """``1 - max(|delta_dot| / limit, |rho_dot| / limit)`` (event ``rate_limit``)."""
        return 1.0 - xp.maximum_entry(xp.vabs(xp.take(v, p._iv_rates)) / p.rate_limits)

    @staticmethod
    def _rate_margin_expr_of(k: int):
        def expr(xp, p, t, q, v, E, F):
            """``1 - |v_k| / limit_k`` of the ``k``-th rated joint (event ``rate_limit``)."""
            return 1.0 - xp.fabs(v[int(p._iv_rates[k])]) / p.rate_limits[k]

        return expr

    def _rate_margin_of(self, k: int):
        expr = self._rate_margin_expr_of(k)

        def margin(t, q, v) -> float:
            return float(expr(NUMPY, self, t, q, v, None, None))

        return margin

    @staticmethod
    def lean_margin_expr(xp, p, t, q, v, E, F):
        """``1 - |rho| / lean_range`` (event ``lean_stop``)."""
        return 1.0 - xp.fabs(q[p._iq_rho]) / p.lean_range

    @staticmethod
    def tau_expr(xp, p, t, q, v, E, F):
        """The wrapped law's torques, unchanged."""
        return evaluate(xp, p.law, t, q, v, E, F)

    def _lean_margin(self, t, q, v) -> float:
        return float(self.lean_margin_expr(NUMPY, self, t, q, v, None, None))

    def __call__(self, t, q, v, terms):
        return self.law(t, q, v, terms)


def limit_human(model: BicycleModel, law, limits: HumanLimits | None = None) -> HumanLimitedLaw:
    """``law`` with the ``lean_stop`` and ``rate_limit`` terminal events (see :class:`HumanLimitedLaw`)."""
    return HumanLimitedLaw(model, law, limits)
