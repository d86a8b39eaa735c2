"""Optimal steering gait (bike_pin.studies.optimize): transcription, optimum, proof by simulation, CLI.

Small horizons and few nodes, so the whole file runs in about a minute
(plus the one-time compile of the NLP point functions into the cache).
"""
import json
import math

import numpy as np
import pytest

from bike_pin import build_model
from bike_pin.simulate import SimulationResult
from bike_pin.studies import optimize as op

#: A 3 s horizon on 30 intervals with person-scale limits [N m].
T_SMALL, N_SMALL, LIMITS = 3.0, 30, (50.0, 150.0)


@pytest.fixture(scope="module")
def small():
    s = op.OptimizeSettings(duration=T_SMALL, nodes=N_SMALL, max_steer_torque=LIMITS[0], max_lean_torque=LIMITS[1])
    return op.optimize_propulsion("seed", s)


def test_radau_derivative_matrix_is_exact_for_cubics():
    tau, C = op.radau_coefficients(3)
    assert tau[-1] == pytest.approx(1.0)  # Radau IIA: the last point is the interval's end
    for p in (np.poly1d([1.0, -2.0, 0.5, 3.0]), np.poly1d([0.0, 1.0, 0.0])):
        vals = p(tau)
        assert np.allclose(C[:, 1:].T @ vals, np.polyder(p)(tau[1:]), atol=1e-12)


def test_settings_reject_bad_values():
    with pytest.raises(op.OptimizeError, match="nodes"):
        op.OptimizeSettings(nodes=1)
    with pytest.raises(op.OptimizeError, match="max_lean_torque"):
        op.OptimizeSettings(max_lean_torque=-1.0)
    with pytest.raises(op.OptimizeError, match="headroom"):
        op.OptimizeSettings(headroom=1.5)


def test_optimum_satisfies_dynamics_constraints_and_bounds(small):
    model = build_model("seed")
    assert small.stats.success, small.stats.status
    res = op.constraint_residuals(model, small.trajectory)
    # collocation defects (rate units) and holonomic residual at every node and collocation point
    assert res["dynamics"] < 1e-6
    assert res["holonomic"] < 1e-9
    s, Y, U = small.settings, small.trajectory.Y, small.trajectory.U
    tol = 1e-7
    # IPOPT relaxes bounds by its bound_relax_factor (1e-8, relative): allow twice that
    for name, bound in (("phi_r", s.max_roll), ("delta", s.max_steer), ("rho", s.max_lean)):
        assert np.max(np.abs(Y[:, model.idx[name]])) <= bound * (1 + 2e-8) + tol
    assert np.all(np.abs(U) <= s.torque_limits * s.headroom * (1 + 2e-8) + tol)
    yT = Y[-1]
    nq = model.nq
    assert abs(yT[nq + model.v_names.index("phi_r")]) <= s.end_roll_rate + tol
    assert abs(yT[nq + model.v_names.index("rho")]) <= s.end_lean_rate + tol
    assert abs(yT[model.idx["delta"]]) <= s.end_steer + tol
    assert op.speed_of(model, yT[nq:]) >= small.v_min - tol
    # starts at the propulsion scenario's initial state
    assert small.trajectory.y0[model.idx["delta"]] == pytest.approx(0.1)
    assert small.trajectory.y0[nq + model.v_names.index("phi_r")] == pytest.approx(-0.1)


def test_optimum_beats_its_warm_start(small):
    model = build_model("seed")
    warm_speed = op.speed_of(model, small.warm_start.Y[-1, model.nq:])
    assert small.optimal_speed >= warm_speed
    assert small.optimal_speed > small.v_min


def test_simulated_replay_matches_the_optimizer(small):
    rs = small.replay_summary
    assert rs["simulated_speed"] is not None
    assert abs(rs["simulated_speed"] - small.optimal_speed) <= 0.01 * small.optimal_speed
    assert rs["tracking_error_max"] < 0.02
    assert rs["peak_tau_delta"] <= LIMITS[0] + 1e-9
    assert rs["peak_tau_rho"] <= LIMITS[1] + 1e-9
    # the replay is a real simulation: its constraints hold along it
    assert np.max(small.replay.holonomic_residual) < 1e-9


def test_tracking_law_follows_the_protocol(small):
    model = build_model("seed")
    K = op.tvlqr(model, small.trajectory, op.dynamics_functions(model))
    assert K.shape == (N_SMALL + 1, model.n_tau, 3 + model.n_speeds)
    law = op.TrackingLaw(model, small.trajectory, K, LIMITS)
    y = small.trajectory.y(1.0)
    # on the reference the law returns the feed-forward torque
    tau = law(1.0, y[:model.nq], y[model.nq:], None)
    assert np.allclose(tau, np.clip(small.trajectory.u(1.0), -np.array(LIMITS), LIMITS), atol=1e-9)


def test_cli_optimize_json_keys_and_saved_results(tmp_path, capsys):
    from bike_pin.cli import main
    from bike_pin.studies.optimize_cli import JSON_KEYS

    out = tmp_path / "opt"
    rc = main(["optimize", "propulsion", "--duration", "2", "--nodes", "20", "--max-steer-torque", "50",
               "--max-lean-torque", "150", "--seed-gait", "--json", "--quiet", "--out", str(out)])
    assert rc == 0
    summary = json.loads(capsys.readouterr().out)
    for k in JSON_KEYS:
        assert k in summary
    assert summary["solver_status"] == "Solve_Succeeded"
    assert summary["iterations"] > 0
    res = SimulationResult.load(out / "optimal_run.npz")
    assert res.t[0] == 0.0 and res.q.shape[1] == 13
    saved = json.loads((out / "summary.json").read_text())
    assert saved["optimal_speed"] == pytest.approx(summary["optimal_speed"])
    tr = np.load(out / "trajectory.npz")
    assert tr["U"].shape == (21, 2)


def test_cli_optimize_bad_input_is_one_line(capsys):
    from bike_pin.cli import main

    rc = main(["optimize", "propulsion", "--nodes", "1", "--json"])
    assert rc == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "nodes" in err[0]


def test_optimal_gait_doc_is_generated_and_its_figures_exist():
    import re
    from pathlib import Path

    doc = (Path(__file__).resolve().parents[1] / "docs" / "optimal_gait.md").read_text()
    assert "bike-pin optimize-docs" in doc
    figs = re.findall(r"\]\(([^)]+\.png)\)", doc)
    assert len(figs) == 2
    for fig in figs:
        assert (Path(__file__).resolve().parents[1] / "docs" / fig).exists(), fig
