import warnings

import numpy as np
import pytest

from bike_pin.params import InertiaWarning

warnings.simplefilter("ignore", InertiaWarning)

PRESET_NAMES = ("seed", "meijaard2007")


@pytest.fixture(scope="session")
def models():
    from bike_pin import build_model

    return {name: build_model(name) for name in PRESET_NAMES}


@pytest.fixture(scope="module")
def run_file(tmp_path_factory):
    """A 1 s free run saved by the CLI (the bad-input tests of the run files share it)."""
    from bike_pin.cli import main

    d = tmp_path_factory.mktemp("run")
    f = d / "run.npz"
    assert main(["simulate", "free", "--duration", "1", "--out", str(f), "--quiet", "--json"]) == 0
    return f


def random_state(model, data, rng, roll=0.5, steer=0.8, lean=0.5):
    """A seeded random admissible state: configuration, speeds, torques."""
    from bike_pin.kinematics import complete_configuration

    kw = dict(phi_r=rng.uniform(-roll, roll), delta=rng.uniform(-steer, steer),
              theta_r=rng.uniform(-np.pi, np.pi), x_r=rng.normal(), y_r=rng.normal(),
              psi_r=rng.uniform(-10, 10), psi_f=rng.uniform(-10, 10))
    if model.has_rider:
        kw["rho"] = rng.uniform(-lean, lean)
    q = complete_configuration(model, data, **kw)
    v = rng.normal(size=model.n_speeds) * np.array([1.0, 10.0, 1.0, 1.0][: model.n_speeds])
    tau = rng.normal(size=model.n_tau) * 5.0
    return q, v, tau


#: Test modules whose physics differs by backend: `make test` runs them a second time with
#: BIKE_PIN_BACKEND=numpy (marker ``backend``); the others test code paths above the dynamics,
#: which the compiled pass covers.
BACKEND_MODULES = {"test_dynamics", "test_kinematics", "test_nullspace", "test_linear", "test_simulate",
                   "test_propulsion", "test_control", "test_saturation", "test_analysis", "test_resistance",
                   "test_contact", "test_reference", "test_integrate"}
#: Modules whose every test starts a cluster, an optimization or a long run (marker ``slow``).
SLOW_MODULES = {"test_sweep", "test_optimize", "test_optimize_friction", "test_printed_numbers"}
#: Other tests that take more than about two seconds on the 2-core machine (``--durations`` of
#: `make test`; marker ``slow``): `make check` leaves them out.
SLOW_TESTS = {
    "test_section3_markdown", "test_lean_rider_rigid_limit_is_exact", "test_concurrent_builds_do_not_collide",
    "test_signal_saves_the_run_and_sets_the_exit_code", "test_ctrl_c_stops_and_saves", "test_subprocess_bad_input",
    "test_seed_propulsion_runs_agree", "test_comparison_agrees", "test_cli_browser_jason_leaning",
    "test_1000_s_run_keeps_the_closure_exact", "test_cli_simulate_propulsion_backends_agree",
    "test_a_design_sweep_on_the_compiled_backend_builds_nothing",
    "test_the_generator_on_a_tiny_grid_writes_the_page_from_its_sweeps_and_resumes",
    "test_importing_twice_in_one_process_is_bit_identical", "test_lane_change_counter_steers_and_arrives",
    "test_silent_scheduler_fails_within_the_timeout_and_leaves_nothing", "test_subprocess_round2",
    "test_sweep_summary_breaks_down_what_did_not_finish", "test_torque_limit_message_names_the_bound",
    "test_lean_stop_is_located", "test_cli_simulate_cruise_road_json", "test_propulsion_on_road_reports_the_takeover",
    "test_road_cruise_is_steady_and_its_energy_books_close", "test_sweep_cruise_on_road_runs_and_resumes",
    "test_power_limit_ends_the_first_cycle_above_it", "test_compiled_loop_carries_the_human_events",
    "test_steady_mean_input_power_equals_mean_dissipation", "test_positive_work_and_metabolic_power_of_the_run",
    # test_optimize_cruise: one small periodic problem solved per session, the proof, the CLI
    "test_small_problem_converges_periodic", "test_speed_constraint_binds",
    "test_sinusoid_is_feasible_for_the_general_problem_and_costs_more", "test_power_figures_agree",
    "test_proof_meets_its_tolerances",
    "test_the_optimal_gait_section_prints_its_solve_against_both_sinusoids_or_says_it_did_not_converge",
    "test_cli_json_and_exit_status", "test_friction_limit_binds_at_every_point",
    "test_full_dissipation_page_is_current",
}


def pytest_collection_modifyitems(config, items):
    for item in items:
        module = item.module.__name__.rsplit(".", 1)[-1]
        name = item.originalname or item.name
        if module in BACKEND_MODULES:
            item.add_marker(pytest.mark.backend)
        if module in SLOW_MODULES or name in SLOW_TESTS:
            item.add_marker(pytest.mark.slow)
