"""The optimal steering gait: trajectory optimization of propulsion from rest.

From the propulsion scenario's initial state, over a horizon ``T``, choose the
steer and lean torques ``tau = (tau_delta, tau_rho)`` that maximize the
forward speed ``V(T)`` (:meth:`bike_pin.model.BicycleModel.forward_speed`), subject to

* the reduced dynamics ``q_dot = Gamma(q) v``, ``v_dot = E(q, v) + F(q) tau``
  (Eq. 9) and the five holonomic constraints ``f(q) = 0`` at every node and
  collocation point;
* ``|tau_delta| <= tau_delta_max``, ``|tau_rho| <= tau_rho_max``;
* ``|phi_r| <= phi_max``, ``|rho| <= rho_max``, ``|delta| <= delta_max``
  (:class:`OptimizeSettings` states the defaults and why);
* with ``friction`` set, ``|tangential| <= mu N`` and ``N >= min_normal_force`` at both contacts at
  the start and every collocation point, with the exact contact forces;
* an end state from which ``io-phi-rho`` stabilizes: roll and lean rates
  bounded, speed at least ``END_SPEED_FACTOR`` times its critical speed
  (:func:`bike_pin.analysis.io_phi_rho_critical_speed`).

The dynamics carry the settings' resistance (``resistance`` and its overrides, as every scenario takes
them), in the NLP, the compared sinusoids and the replay.

The package follows the study's seams, each module one job:

* :mod:`~bike_pin.studies.optimal_gait.settings`: :class:`OptimizeSettings`, the options (range,
  unit, help of every field: the API and ``bike-pin optimize`` check through them);
* :mod:`~bike_pin.studies.optimal_gait.transcription`: Radau IIA collocation of degree 3 on ``N``
  equal intervals, the compiled per-point functions, :class:`Trajectory`;
* :mod:`~bike_pin.studies.optimal_gait.warm_start`: the sinusoids of a gait-map sweep
  (:func:`bike_pin.sweep`), the warm start and the comparison;
* :mod:`~bike_pin.studies.optimal_gait.nlp`: the NLP and IPOPT (:func:`solve_ocp`), with the friction
  path constraints of ``friction`` (:func:`friction_constraints`);
* :mod:`~bike_pin.studies.optimal_gait.friction`: the friction an optimum and its replay need
  (:func:`friction_needs`, :func:`trajectory_contact`);
* :mod:`~bike_pin.studies.optimal_gait.proof`: the replay by simulation, tracked by the
  time-varying LQR of :mod:`bike_pin.control.tvlqr`, then io-phi-rho (:func:`replay`);
* :mod:`~bike_pin.studies.optimal_gait.study`: :func:`optimize_propulsion`, :class:`OptimalGait`.

The optimal periodic gait (``bike-pin optimize cruise``, issue 19), in its own modules:

* :mod:`~bike_pin.studies.optimal_gait.cruise_settings`: :class:`CruiseSettings`;
* :mod:`~bike_pin.studies.optimal_gait.periodic`: collocation over one period of the model with
  resistance, periodic boundary conditions, friction, the least-power and highest-speed problems,
  the sinusoid restriction (:func:`solve_periodic`);
* :mod:`~bike_pin.studies.optimal_gait.periodic_proof`: the periodic TV-LQR and the proof over many
  periods (:func:`replay_periodic`);
* :mod:`~bike_pin.studies.optimal_gait.cruise`: :func:`optimize_cruise`, :class:`OptimalCruise`.

The docs page ``docs/optimal_gait.md`` and its figures are :mod:`bike_pin.reports.optimal_gait`.
Re-exports only, each made on first use (PEP 562): :mod:`~bike_pin.studies.optimal_gait.settings`
and :mod:`~bike_pin.studies.optimal_gait.cruise_settings` (the options, which the command line's
parser reads) import no model, dynamics, control, simulation nor CasADi; the rest do.
"""
from ...util.lazy import lazy_exports

#: Public name -> the submodule that defines it (imported on first access).
_LAZY = {
    **dict.fromkeys(("CRUISE_JSON_KEYS", "OptimalCruise", "cruise_model", "gait_figures", "optimize_cruise"),
                    "cruise"),
    **dict.fromkeys(("MAX_CRUISE_POWER", "MAX_CRUISE_SPEED", "MIN_PROOF_PERIODS", "PROOF_POWER_TOL",
                    "PROOF_SPEED_TOL", "CruiseSettings"), "cruise_settings"),
    **dict.fromkeys(("friction_needs", "trajectory_contact", "utilization"), "friction"),
    **dict.fromkeys(("TORQUE_SCALE", "TORQUE_WEIGHT", "SolverStats", "check_every", "end_speed_min",
                    "friction_constraints", "friction_times", "solve_ocp",
                    "WARM_START_OPTIONS"), "nlp"),
    **dict.fromkeys(("CONTACT_ROWS", "DENSE_SAMPLES", "GAUGE_COORDS", "PERIODIC_COORDS", "PERIODIC_REG_W",
                    "PeriodicGait", "cruise_functions", "guess_period", "positive_work", "radau_weights",
                    "between_point_fractions", "resample_period", "solve_periodic", "steer_harmonics",
                    "trajectory_positive_power"),
                    "periodic"),
    **dict.fromkeys(("SAMPLES_PER_PERIOD", "PeriodicReference", "periodic_gains", "replay_periodic"),
                    "periodic_proof"),
    **dict.fromkeys(("TRACK_ANGLE_ERR", "TRACK_COORDS", "TRACK_RATE_ERR", "TRACK_TORQUE",
                    "linearization_function", "replay", "tracking_gains"), "proof"),
    **dict.fromkeys(("END_SPEED_FACTOR", "FRICTION_HEADROOM", "FRICTION_POINTS", "MAX_FRICTION_POINTS", "MAX_ANGLE",
                    "MAX_HORIZON", "MAX_RATE",
                    "MIN_NORMAL_FORCE", "MIN_TORQUE_LIMIT", "SETTLE_TIME", "TRACKING_HEADROOM", "OptimizeError",
                    "OptimizeSettings", "EVERY_RANGE"), "settings"),
    **dict.fromkeys(("REPLAY_FAILED", "OptimalGait", "failed_replay", "optimize_propulsion"), "study"),
    **dict.fromkeys(("DEGREE", "Trajectory", "casadi_module", "constraint_residuals", "contact_function",
                    "contact_point_function", "dynamics_functions", "forward_speed_row", "friction_fractions",
                    "lagrange_basis", "model_rhs",
                    "point_functions", "radau_coefficients", "state_indices", "trajectory_from_run"),
                    "transcription"),
    **dict.fromkeys(("GAIT_KEYS", "SEARCH_GRID", "SHAPE_KEYS", "SinusoidRows", "best_sinusoid", "fastest",
                    "run_sinusoid", "search_sinusoids", "sinusoid_settings", "sinusoid_summary"),
                    "warm_start"),
}

__all__ = sorted(_LAZY)


__getattr__, __dir__ = lazy_exports(__name__, _LAZY, globals())
