"""Propulsion from rest by steering (seed Sec. 4) and path following by counter-steering (Sec. 5).

Schedules (each switch is a segment boundary of the integrator):

* ``propulsion``: steering gait (Eq. 16-17) until ``switch_time``, then the
  ``io-phi-rho`` controller (Sec. 4.3) to the end.
* ``circle``: as ``propulsion``, then from ``track_time`` the ``io-phi-rho``
  controller tracks the roll ``phi_d = atan(omega_d V / g)`` of Eq. 19 for a
  desired yaw rate ``omega_d``.
* ``lane-change``: as ``propulsion``, then from ``track_time`` ``omega_d``
  follows Eq. 20, ``omega_d = K_p^w (y_d - y_r) - K_d^w V sin(theta_r)``.

Sign conventions: positive yaw ``theta_r`` is counter-clockwise seen from
above, positive roll tilts left, so a left (counter-clockwise) turn,
``omega_d > 0``, needs ``phi_d > 0``.  Eq. 20 as printed has ``+K_d^w``:
with ``y_dot = V sin(theta_r)`` that is anti-damping for a positive gain,
so we write the damping term with a minus sign and a positive gain.
"""
from __future__ import annotations

import math
import weakref
from typing import Optional

import numpy as np

from .control import SteeringGaitLaw, design_pole_placement, make_io_law, saturate, saturation_summary
from .control.limits import limit_torques
from .kinematics import complete_configuration
from .linear import linearize
from .model import build_model
from .scenarios import DEFAULT_PARAMS, ScenarioError, _max_abs, _opt, finalize_summary, resolve_options, summarize
from .simulate import Segment, simulate

#: Eq. 20 gains.  Small-angle lateral error dynamics: e'' + V K_d e' + V K_p e = 0,
#: critically damped (double pole at -0.5 1/s) at V = 2.5 m/s, slower and
#: lightly underdamped at the ~0.9 m/s the seed's run reaches -- always slow
#: against the roll loop (double pole at -4 1/s), so the roll follows phi_d.
LANE_KP = 0.1  # [1/(m s)]
LANE_KD = 0.4  # [1/m]
#: Largest roll the path follower may ask for [rad].
PHI_D_MAX = 0.3


def _initial_state(model, opts):
    delta0 = float(_opt(opts, "initial_steer"))
    q0 = complete_configuration(model, model.create_data(), delta=delta0, psi_r=-1e-4)
    v0 = np.zeros(model.n_speeds)
    v0[model.v_names.index("phi_r")] = float(_opt(opts, "roll_rate", -0.1))
    return q0, v0


def _propulsion_segments(model, opts):
    """The gait segment, its gain designed on this bicycle's own linearization (Eq. 13 at v = 0)."""
    from .control.gains import GainError
    from .control.pole_placement import SEED_POLES

    if not model.has_rider:
        raise ScenarioError(f"propulsion balances with the rider's lean, but params {model.params.name!r} have no "
                            "lean hinge (no [rider] section; for a bicycleparameters rider use NAME+RIDER "
                            "--bp-data DIR --lean-rider)")
    K = _GAINS.get(model)
    if K is None:
        try:
            K = _GAINS[model] = design_pole_placement(linearize(model))
        except GainError as exc:
            raise ScenarioError(f"cannot design the balancing gain for {model.params.name!r} "
                                f"(poles {SEED_POLES} on its linearization at v = 0): {exc}") from None
    K = K.copy()
    gait = SteeringGaitLaw(model, K, amplitude=float(_opt(opts, "amplitude")),
                           frequency=float(_opt(opts, "frequency")), Kp=float(_opt(opts, "steer_kp")),
                           Kd=float(_opt(opts, "steer_kd")), feedforward=bool(_opt(opts, "feedforward")))
    switch = float(_opt(opts, "switch_time"))
    if switch <= 0:
        raise ScenarioError(f"--switch-time must be > 0, got {switch}")
    return [Segment(switch, gait, "gait")], K


#: The gain design of each model, computed once: a model is immutable and the design (its
#: linearization at v = 0, the critical-speed search) costs about as much as a 20 s run.
_DESIGNS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()
#: The balancing gain (Eq. 13) of each model, for the same reason.
_GAINS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def _gain_design(model, K) -> dict:
    """How the gains were designed for this bicycle, and the speed the stabilization needs (cached per model)."""
    design = _DESIGNS.get(model)
    if design is None:
        design = _DESIGNS[model] = _compute_gain_design(model)
    return dict(design, poles=list(design["poles"]), state=list(design["state"]))


def _compute_gain_design(model) -> dict:
    from .analysis import critical_speeds
    from .control.pole_placement import POLE_STATE, SEED_POLES

    lin = linearize(model)
    try:
        v_c = critical_speeds(lin)["io-phi-rho"]["v_c"]
    except (ValueError, KeyError):
        v_c = None
    return {"method": "pole placement (Eq. 13) on this bicycle's own linearization at v = 0",
            "poles": list(SEED_POLES), "state": list(POLE_STATE),
            "io_phi_rho_critical_speed": v_c}


def _speed(model, v):
    return -model.params.rear_wheel.radius * v[model.v_names.index("psi_r")]


def _limits(opts) -> dict:
    """``max_steer_torque``, ``max_lean_torque`` [N m] of ``opts`` (None: no limit)."""
    return {k: _opt(opts, k) for k in ("max_steer_torque", "max_lean_torque")}


def _limited(model, segs, opts):
    """Every law of the schedule with the torque limits of ``opts`` (none by default).

    The applied torque is the law's command clipped to the rider's limits
    (:func:`bike_pin.control.saturate`); a run whose applied torque reaches
    the absurd-torque bound of :func:`bike_pin.control.limits.torque_limits`
    stops with status ``torque_limit``.
    """
    lims = _limits(opts)
    return [Segment(s.t_end, limit_torques(model, saturate(model, s.law, **lims)), s.name) for s in segs]


def _finish(model, res, scenario, opts, K):
    s = summarize(res, scenario, model, settings=opts)
    V = -model.params.rear_wheel.radius * res.speed("psi_r")
    sw = float(_opt(opts, "switch_time"))
    k = int(np.searchsorted(res.t, sw - 1e-9))
    s["speed_at_switch"] = float(V[min(k, len(V) - 1)]) if res.t[-1] >= sw - 1e-9 else None
    s["final_speed"] = float(V[-1])
    s["max_abs"] = _max_abs(res)
    s["pole_placement_gain"] = K.tolist()
    design = _gain_design(model, K)
    s["gain_design"] = design
    v_c = design["io_phi_rho_critical_speed"]
    sp = s["speed_at_switch"]
    if v_c is None:
        s["stabilization_note"] = "io-phi-rho has no critical speed in 0-10 m/s for this bicycle"
    elif sp is not None and sp < v_c:
        s["stabilization_note"] = (f"the gait reached {sp:.4g} m/s, below this bicycle's io-phi-rho critical "
                                   f"speed {v_c:.4g} m/s: the stabilization after the switch cannot hold")
    elif sp is None:
        s["stabilization_note"] = (f"the run ended ({s['status']}) before the switch to io-phi-rho "
                                   f"(critical speed {v_c:.4g} m/s for this bicycle)")
    else:
        s["stabilization_note"] = f"speed at the switch {sp:.4g} m/s is above the io-phi-rho critical speed {v_c:.4g} m/s"
    s["torque_limits"] = _limits(opts)
    s["saturation"] = saturation_summary(res.t, res.tau, res.tau_names, **_limits(opts))
    return s


def run_propulsion(params=None, progress=None, **opts):
    """Sec. 4.4: gait for ``switch_time`` s, then ``io-phi-rho``; ``duration`` s in all (default 20)."""
    opts = resolve_options("propulsion", opts)
    model = build_model(params if params is not None else DEFAULT_PARAMS["propulsion"])
    q0, v0 = _initial_state(model, opts)
    segs, K = _propulsion_segments(model, opts)
    duration = float(_opt(opts, "duration", 20.0))
    if duration <= segs[0].t_end:
        raise ScenarioError(f"--duration ({duration}) must exceed --switch-time ({segs[0].t_end})")
    segs.append(Segment(duration, make_io_law(model, "io-phi-rho"), "io-phi-rho"))
    segs = _limited(model, segs, opts)
    res = simulate(model, q0, v0, segments=segs, rtol=_opt(opts, "rtol"), atol=_opt(opts, "atol"),
                   progress=progress, meta={"scenario": "propulsion", "params": model.params.name,
                                            "torque_limits": _limits(opts)})
    return res, finalize_summary(_finish(model, res, "propulsion", opts, K), res)


def _path_run(model, opts, scenario, reference, default_duration, progress=None):
    q0, v0 = _initial_state(model, opts)
    segs, K = _propulsion_segments(model, opts)
    track = float(_opt(opts, "track_time"))
    duration = float(_opt(opts, "duration", default_duration))
    if not segs[0].t_end < track < duration:
        raise ScenarioError(f"need switch_time < track_time < duration, got {segs[0].t_end}, {track}, {duration}")
    segs.append(Segment(track, make_io_law(model, "io-phi-rho"), "io-phi-rho"))
    segs.append(Segment(duration, make_io_law(model, "io-phi-rho", reference=reference), scenario))
    segs = _limited(model, segs, opts)
    res = simulate(model, q0, v0, segments=segs, rtol=_opt(opts, "rtol"), atol=_opt(opts, "atol"),
                   meta={"scenario": scenario, "params": model.params.name, "torque_limits": _limits(opts)},
                   progress=progress)
    return res, K


#: Speeds of the steady-turn roll table [m/s] (the io-phi-rho controller
#: is only stable above ~0.58 m/s; runs stay within this range).
STEADY_TABLE_SPEEDS = np.linspace(0.6, 3.0, 13)


def _roll_law(model, opts):
    law = str(_opt(opts, "roll_law"))
    if law not in ("steady", "eq19"):
        raise ScenarioError(f"--roll-law must be 'steady' or 'eq19', got {law!r}")
    return law


def _roll_for_yaw_rate(model, omega, V):
    """Eq. 19: ``phi_d = atan(omega_d^2 R_c / g) = atan(omega_d V / g)`` (with sign), rho_d = 0."""
    phi = math.atan(omega * V / model.params.gravity)
    return max(-PHI_D_MAX, min(PHI_D_MAX, phi))


def fit_circle(x: np.ndarray, y: np.ndarray):
    """Least-squares circle through points (Kasa fit): ``(xc, yc, radius)`` [m]."""
    A = np.column_stack([x, y, np.ones_like(x)])
    b = x ** 2 + y ** 2
    sol, *_ = np.linalg.lstsq(A, b, rcond=None)
    xc, yc = sol[0] / 2, sol[1] / 2
    return float(xc), float(yc), float(math.sqrt(sol[2] + xc ** 2 + yc ** 2))


def run_circle(params=None, progress=None, **opts):
    """Sec. 5, Fig. 8: after propulsion, hold the roll of Eq. 19 for yaw rate ``yaw_rate``."""
    opts = resolve_options("circle", opts)
    model = build_model(params if params is not None else DEFAULT_PARAMS["circle"])
    omega = float(_opt(opts, "yaw_rate"))
    if omega == 0:
        raise ScenarioError("--yaw-rate must be non-zero")
    ip = model.v_names.index("psi_r")
    R = model.params.rear_wheel.radius

    if _roll_law(model, opts) == "steady":
        table = SteadyTurnRoll(model, omega, STEADY_TABLE_SPEEDS)

        def reference(t, q, v):
            return np.array([table(-R * v[ip]), 0.0])
    else:
        def reference(t, q, v):
            return np.array([_roll_for_yaw_rate(model, omega, -R * v[ip]), 0.0])

    res, K = _path_run(model, opts, "circle", reference, 40.0, progress)
    s = _finish(model, res, "circle", opts, K)
    track = float(_opt(opts, "track_time"))
    V = -R * res.speed("psi_r")
    sel = res.t >= max(track + 0.5 * (res.t[-1] - track), track + 5.0)
    if res.success and np.count_nonzero(sel) > 10:
        _, _, rad = fit_circle(res.coord("x_r")[sel], res.coord("y_r")[sel])
        s["radius_measured"] = rad
        s["radius_expected"] = float(np.mean(V[sel]) / abs(omega))
        s["yaw_rate_measured"] = float(np.mean(np.gradient(res.coord("theta_r")[sel], res.t[sel])))
    else:
        s["radius_measured"] = None
        s["radius_expected"] = None
    s["yaw_rate_desired"] = omega
    s["roll_law"] = _roll_law(model, opts)
    s["mass_centre_height"] = float(model.params.total_com[2])
    return res, finalize_summary(s, res)


def run_lane_change(params=None, progress=None, **opts):
    """Sec. 5, Fig. 9: from ``track_time`` converge on ``y = y_d`` by Eq. 19-20."""
    opts = resolve_options("lane-change", opts)
    model = build_model(params if params is not None else DEFAULT_PARAMS["lane-change"])
    y_d = float(_opt(opts, "y_d"))
    ip = model.v_names.index("psi_r")
    iy, ith = model.idx["y_r"], model.idx["theta_r"]
    R = model.params.rear_wheel.radius

    def reference(t, q, v):
        V = -R * v[ip]
        omega = LANE_KP * (y_d - q[iy]) - LANE_KD * V * math.sin(q[ith])
        return np.array([_roll_for_yaw_rate(model, omega, V), 0.0])

    res, K = _path_run(model, opts, "lane-change", reference, 40.0, progress)
    s = _finish(model, res, "lane-change", opts, K)
    s["y_d"] = y_d
    s["final_y_error"] = float(res.coord("y_r")[-1] - y_d)
    track = float(opts["track_time"])
    after = res.t >= track
    th = res.coord("theta_r")[after]
    # counter-steering: the heading first turns away from the target side
    s["initial_heading_turn"] = float(th[np.argmax(np.abs(th - th[0]) > 1e-3)] - th[0]) if th.size else None
    return res, finalize_summary(s, res)


def steady_turn(model, speed: float, yaw_rate: float, rho: float = 0.0, tol: float = 1e-11):
    """Steady turn of the nonlinear model: roll and steer for a yaw rate at a speed.

    Solves, by Newton's method with a central-difference Jacobian, the two
    conditions of a steady turn with all angle rates zero and the rider held
    at ``rho``: the roll row of Eq. 9 (which no input enters) balances,
    ``C~_phi + N~_phi = 0``, and the yaw rate ``theta_r_dot = (Gamma v)_theta``
    equals ``yaw_rate``.  The steer and lean rows then give the holding
    torques.  Unlike Eq. 19 it accounts for the steer geometry, the trail,
    the wheels' spin momentum and the real mass distribution.

    Parameters
    ----------
    speed : float
        Forward speed of the rear contact [m/s], > 0.
    yaw_rate : float
        [rad/s]; positive turns left (counter-clockwise).

    Returns
    -------
    dict
        ``phi_r, delta`` [rad], ``tau`` [N m] (holding torques),
        ``phi_eq19`` [rad] (Eq. 19 for comparison), ``residual``.
    """
    from .dynamics import reduced_terms
    from .kinematics import project_configuration, reference_configuration

    from .contracts import check_speed

    if not check_speed(speed) > 0:
        raise ScenarioError(f"steady turn needs speed > 0, got {speed!r}")
    data = model.create_data()
    ip = model.v_names.index("psi_r")
    iphi_v = model.v_names.index("phi_r")
    R = model.params.rear_wheel.radius
    v = np.zeros(model.n_speeds)
    v[ip] = -speed / R
    ith = model.idx["theta_r"]

    def eqs(x):
        q = reference_configuration(model)
        q[model.idx["phi_r"]], q[model.idx["delta"]] = x
        if model.has_rider:
            q[model.idx["rho"]] = rho
        q = project_configuration(model, data, q, polish=True)
        t = reduced_terms(model, data, q, v)
        return np.array([t.C_tilde[iphi_v] + t.N_tilde[iphi_v], t.qdot[ith] - yaw_rate]), t

    g = model.params.gravity
    phi19 = math.atan(yaw_rate * speed / g)
    w = model.params.geometry.wheelbase
    x = np.array([phi19, -yaw_rate * w / (speed * math.sin(model.params.geometry.head_angle))])
    for _ in range(60):
        f, terms = eqs(x)
        if np.max(np.abs(f)) < tol:
            break
        J = np.zeros((2, 2))
        for j in range(2):
            e = np.zeros(2)
            e[j] = 1e-6
            J[:, j] = (eqs(x + e)[0] - eqs(x - e)[0]) / 2e-6
        dx = np.linalg.solve(J, f)
        lam = 1.0
        while lam > 1e-3 and np.max(np.abs(eqs(x - lam * dx)[0])) >= np.max(np.abs(f)):
            lam /= 2
        x = x - lam * dx
    f, terms = eqs(x)
    if np.max(np.abs(f)) > 1e-8:
        raise ScenarioError(f"no steady turn found for v = {speed} m/s, yaw rate {yaw_rate} rad/s")
    # holding torques from the actuated rows: B~ tau = C~ + N~
    rhs = terms.C_tilde + terms.N_tilde
    tau = np.linalg.lstsq(terms.B_tilde, rhs, rcond=None)[0]
    return {"phi_r": float(x[0]), "delta": float(x[1]), "tau": tau.tolist(), "phi_eq19": phi19,
            "residual": float(np.max(np.abs(f))),
            "unbalanced_rows": float(np.max(np.abs(rhs - terms.B_tilde @ tau)))}


class SteadyTurnRoll:
    """``phi_d(V)`` of the steady turn at yaw rate ``omega_d``, tabulated over speed.

    A cubic interpolant over ``speeds`` (the nonlinear steady-turn roll of
    :func:`steady_turn`), evaluated at the current forward speed.
    """

    def __init__(self, model, yaw_rate: float, speeds):
        from scipy.interpolate import CubicSpline

        self.speeds = np.asarray(speeds, dtype=float)
        self.phi = np.array([steady_turn(model, s, yaw_rate)["phi_r"] for s in self.speeds])
        self._spline = CubicSpline(self.speeds, self.phi)

    def __call__(self, speed: float) -> float:
        s = min(max(speed, self.speeds[0]), self.speeds[-1])
        return float(self._spline(s))
