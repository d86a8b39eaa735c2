"""Optimal steering gait (bike_pin.studies.optimal_gait): options, transcription, optimum, proof by simulation, CLI.

Small horizons and few nodes, so the whole file runs in about a minute
(plus the one-time compile of the NLP point functions into the cache).
"""
import json
import math
import re

import numpy as np
import pytest

from bike_pin import build_model
from bike_pin.analysis import io_phi_rho_critical_speed
from bike_pin.control import HUMAN_LIMITS, GainError, TrackingLaw, design_tvlqr
from bike_pin.simulation import SimulationResult
from bike_pin.studies import optimal_gait as op

#: A 3 s horizon on 30 intervals with person-scale limits [N m].
T_SMALL, N_SMALL, LIMITS = 3.0, 30, HUMAN_LIMITS.torques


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
    with pytest.raises(op.OptimizeError, match=r"--nodes must be >= 2 and <= 2000 \(option nodes\), got 1"):
        op.OptimizeSettings(nodes=1)
    with pytest.raises(op.OptimizeError, match=r"--max-lean-torque must be >= 0.1 .*\(option max_lean_torque\)"):
        op.OptimizeSettings(max_lean_torque=-1.0)
    with pytest.raises(op.OptimizeError, match=r"--headroom must be > 0 and <= 1 \(option headroom\)"):
        op.OptimizeSettings(headroom=1.5)
    # no denormal torque limits: a limit has a physical lower bound (MIN_TORQUE_LIMIT)
    with pytest.raises(op.OptimizeError, match=r"--max-steer-torque must be >= 0.1"):
        op.OptimizeSettings(max_steer_torque=1e-320)
    with pytest.raises(op.OptimizeError, match=r"--max-iter \(option max_iter\) must be an integer, got 2.5"):
        op.OptimizeSettings(max_iter=2.5)
    with pytest.raises(op.OptimizeError, match=r"--duration must be >= 1 and <= 992"):
        op.OptimizeSettings(duration=math.inf)
    with pytest.raises(op.OptimizeError, match=r"unknown option 'max_torque' for optimize"):
        op.OptimizeSettings.from_mapping({"max_torque": 1.0})
    with pytest.raises(op.OptimizeError, match=r"every must be an integer >= 1"):
        op.check_every(0)


def test_settings_torque_limits_none_is_no_limit():
    s = op.OptimizeSettings(max_steer_torque=50, max_lean_torque=None)
    assert s.max_steer_torque == 50.0 and isinstance(s.max_steer_torque, float)
    assert list(s.torque_limits) == [50.0, math.inf]
    # inf, the old spelling of "no limit", is None: the JSON settings keep None for no limit
    assert op.OptimizeSettings(max_steer_torque=math.inf).max_steer_torque is None
    d = op.OptimizeSettings().to_dict()
    assert d["max_steer_torque"] is None and d["max_lean_torque"] is None and d["nodes"] == 300
    assert list(d) == list(op.OptimizeSettings.specs())
    assert op.OptimizeSettings.spec("max_steer_torque").range.low == op.MIN_TORQUE_LIMIT


def test_documented_import_path_re_exports_the_study():
    from bike_pin.studies.optimize import OptimizeSettings, optimize_propulsion

    assert OptimizeSettings is op.OptimizeSettings and optimize_propulsion is op.optimize_propulsion


def test_cli_flags_are_the_settings_fields_with_their_ranges():
    import argparse

    from bike_pin.cli import build_parser

    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    problems = next(a for a in sub.choices["optimize"]._actions if isinstance(a, argparse._SubParsersAction))
    flags = {a.dest: a for a in problems.choices["propulsion"]._actions}
    for name, spec in op.OptimizeSettings.specs().items():
        a = flags[name]
        if spec.kind == "text":  # --resistance: a name or a file, checked by the settings
            assert a.default is None and a.type is None
            with pytest.raises(op.OptimizeError, match="resistance"):
                op.OptimizeSettings(**{name: "no-such-set"})
            continue
        assert a.default is None and a.type.range_text == spec.range_text(), name
        # the flag rejects what the API rejects, with the same bound
        bad = str(int(spec.range.high) * 10) if spec.kind == "int" else f"{spec.range.high * 10:g}"
        with pytest.raises(argparse.ArgumentTypeError, match=f"must be {re.escape(spec.range_text())}"):
            a.type(bad)
        with pytest.raises(op.OptimizeError, match=re.escape(spec.range_text())):
            op.OptimizeSettings(**{name: float(bad)})


def test_cli_rejects_a_denormal_torque_limit(capsys):
    from bike_pin.cli import main

    rc = main(["optimize", "propulsion", "--max-steer-torque", "1e-320", "--json"])
    assert rc == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and ("--max-steer-torque: must be >= 0.1 and <= 10000 N m, and not a denormal "
                              "(0 < |v| < 2.23e-308), got '1e-320'") in err[0]


def test_tvlqr_design_is_the_lqr_of_a_constant_system():
    # a constant double integrator over a long horizon: K(0) tends to the infinite-horizon LQR gain
    from scipy.linalg import solve_continuous_are

    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    B = np.array([[0.0], [1.0]])
    Q, R = np.eye(2), np.array([[0.5]])
    t = np.linspace(0.0, 30.0, 31)
    K = design_tvlqr(t, np.repeat(A[None], 31, 0), np.repeat(B[None], 31, 0), Q, R, rtol=1e-10, atol=1e-12)
    P = solve_continuous_are(A, B, Q, R)
    assert K.shape == (31, 1, 2)
    assert np.allclose(K[0], np.linalg.solve(R, B.T @ P), rtol=1e-6)
    # at the end P(T) = Q_final (default Q)
    assert np.allclose(K[-1], np.linalg.solve(R, B.T @ Q))
    with pytest.raises(GainError, match="equally spaced"):
        design_tvlqr([0.0, 1.0, 3.0], np.zeros((3, 2, 2)), np.zeros((3, 2, 1)), Q, R)
    with pytest.raises(GainError, match="shapes do not match"):
        design_tvlqr(t, np.zeros((30, 2, 2)), np.zeros((31, 2, 1)), Q, R)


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
    assert model.forward_speed(yT[nq:]) >= small.v_min - tol
    assert small.v_min == pytest.approx(s.end_speed_factor * io_phi_rho_critical_speed(model), rel=1e-15)
    # starts at the propulsion scenario's initial state
    assert small.trajectory.y0[model.idx["delta"]] == pytest.approx(0.1)
    assert small.trajectory.y0[nq + model.v_names.index("phi_r")] == pytest.approx(-0.1)


def test_optimum_beats_its_warm_start(small):
    model = build_model("seed")
    warm_speed = model.forward_speed(small.warm_start.Y[-1, model.nq:])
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
    K = op.tracking_gains(model, small.trajectory, op.dynamics_functions(model))
    assert K.shape == (N_SMALL + 1, model.n_tau, 3 + model.n_speeds)
    law = TrackingLaw(model, small.trajectory, K, LIMITS)
    y = small.trajectory.y(1.0)
    # on the reference the law returns the feed-forward torque
    tau = law(1.0, y[:model.nq], y[model.nq:], None)
    assert np.allclose(tau, np.clip(small.trajectory.u(1.0), -np.array(LIMITS), LIMITS), atol=1e-9)
    with pytest.raises(GainError, match=r"K must have shape \(n_nodes, 2, 7\)"):
        TrackingLaw(model, small.trajectory, K[:, :, :3], LIMITS)


def test_cli_optimize_json_keys_and_saved_results(tmp_path, capsys):
    from bike_pin.cli import main
    from bike_pin.cli.commands.optimize import JSON_KEYS

    out = tmp_path / "opt"
    rc = main(["optimize", "propulsion", "--duration", "2", "--nodes", "20", "--max-steer-torque", "50",
               "--max-lean-torque", "150", "--seed-gait", "--json", "--quiet", "--out", str(out)])
    summary = json.loads(capsys.readouterr().out)
    # exit 0 only when IPOPT converged and the proof by simulation finished (1: proof not finished)
    assert rc == (0 if summary["proof_status"] == "finished" else 1)
    for k in JSON_KEYS:
        assert k in summary
    assert summary["solver_status"] == "Solve_Succeeded" and summary["solver_success"] is True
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
    assert len(err) == 1 and "--nodes: must be >= 2 and <= 2000, got '1'" in err[0]


def test_optimize_docs_writes_the_page_from_its_cases(small, tmp_path, monkeypatch, capsys):
    # the page of `bike-pin optimize-docs` (bike_pin.reports.optimal_gait), its studies replaced by the small one
    from bike_pin.cli import main
    from bike_pin.reports import optimal_gait as page

    seen = []

    def study(params, settings, **kw):
        seen.append(settings)
        return small

    monkeypatch.setattr(page, "optimize_propulsion", study)
    assert main(["optimize-docs", "--out", str(tmp_path), "--nodes", "30", "--workers", "0"]) == 0
    human = list(HUMAN_LIMITS.torques)
    assert [s.torque_limits.tolist() for s in seen] == [[math.inf, math.inf], human, human, human]
    # the road cases: without and with the dry-asphalt friction limit
    assert [(s.resistance, s.friction) for s in seen] == [(None, None), (None, None), ("road", None),
                                                          ("road", page.DRY_ASPHALT_FRICTION)]
    assert page.DRY_ASPHALT_FRICTION == 0.8
    # the person-scale cases hold the lean to a person's stop and rate
    assert [s.max_lean for s in seen[1:]] == [HUMAN_LIMITS.lean_range] * 3
    assert [s.max_lean_rate for s in seen[1:]] == [HUMAN_LIMITS.lean_rate] * 3
    assert all(s.nodes == 30 and s.duration == 12.0 for s in seen)
    # the friction-limited case alone starts from a coarse solve, on a quarter of the intervals
    assert [s.coarse_nodes for s in seen] == [0, 0, 0, 30 // page.COARSE_DIVISOR]
    assert [s.max_iter for s in seen] == [1000, 1000, 1000, page.FRICTION_MAX_ITER]
    text = (tmp_path / "optimal_gait.md").read_text()
    assert "| unlimited | none | none | none | optimal |" in text and "| person-scale | 50 / 150 |" in text
    assert "## The friction each optimum needs" in text
    peak = small.replay_summary["friction"]["peak_utilization"]
    # the friction table's simulated peak until T is the replay's (rear / front)
    assert f"| {peak['rear']:.3f} / {peak['front']:.3f} |" in text
    for fig in re.findall(r"\]\(([^)]+\.png)\)", text):
        assert (tmp_path / fig).stat().st_size > 0
    assert "optimal_gait.md" in capsys.readouterr().out


def test_optimizer_samples_are_the_trajectory_the_simulation_tracks(small):
    """The optimizer's trajectory sampled as a run: the simulated optimum (which tracks it) agrees with it."""
    from bike_pin.analysis.metrics import sample_at
    from bike_pin.reports import optimal_gait as page

    res = small.replay
    assert page.replay_ended_early(small) is None, res.status
    opt = page.optimizer_samples(small, res.build_model())
    assert opt.t[0] == 0.0 and opt.t[-1] == pytest.approx(T_SMALL) and np.allclose(np.diff(opt.t), page.OPTIMIZER_DT)
    # the states at the start are the trajectory's first state, and the torques its node torques
    assert np.allclose(np.concatenate([opt.q[0], opt.v[0]]), small.trajectory.y0, atol=1e-12)
    assert np.allclose(opt.tau[0], small.trajectory.U[0]) and np.allclose(opt.tau[-1], small.trajectory.U[-1])
    # the simulation tracks the optimum: same steer to the tracking error, same input work to 2 %
    sel = res.t <= T_SMALL + 1e-9
    d_sim = np.interp(opt.t, res.t[sel], res.coord("delta")[sel])
    assert np.max(np.abs(d_sim - opt.coord("delta"))) <= 2 * small.replay_summary["tracking_error_max"] + 1e-6
    w_sim = res.work[sample_at(res, T_SMALL)]
    assert opt.work[-1] == pytest.approx(w_sim, rel=0.02)


def test_a_simulation_that_ended_before_T_is_described_by_the_optimizers_trajectory(small):
    """Cut the simulated optimum at 0.3 s as a lift-off would: the page's shape figures come from the optimizer."""
    import dataclasses

    from bike_pin.reports import optimal_gait as page

    res = small.replay
    k = int(np.searchsorted(res.t, 0.3))
    cut = dataclasses.replace(res, **{f: getattr(res, f)[:k] for f in ("t", "q", "v", "qdot", "tau", "energy", "work",
                                                                        "holonomic_residual", "nonholonomic_residual",
                                                                        "contact_forces", "dissipation")
                                      if getattr(res, f) is not None}, status="lift_off")
    og = dataclasses.replace(small, replay=cut, replay_summary={**small.replay_summary, "status": "lift_off"})
    assert page.replay_ended_early(og) == pytest.approx(res.t[k - 1])
    g, whole = page.gait_features(og), page.gait_features(small)
    assert g["source"] == "optimizer" and whole["source"] == "simulation" and whole["replay_end"] is None
    # the optimizer's trajectory is the one the whole simulation tracked: the same shape, not 0.3 s of it
    assert g["f_dominant"] == pytest.approx(whole["f_dominant"], abs=1 / T_SMALL + 1e-9)
    assert g["steer_max"] == pytest.approx(whole["steer_max"], abs=0.02)
    assert page._until(og) == f" (until lift_off at {res.t[k - 1]:.2f} s)" and page._until(small) == ""


def test_demands_of_an_optimum_are_its_simulated_power_torques_and_rates(small):
    from bike_pin.analysis.metrics import sample_at
    from bike_pin.reports import optimal_gait_demands as dm

    d = dm.demands(small)
    res, rs = small.replay, small.replay_summary
    assert d["source"] == "simulation" and d["replay_end"] is None
    pp = d["positive_power"]
    assert pp["total"] == pytest.approx(pp["delta"] + pp["rho"], rel=1e-12)
    # the positive work is at least the net input work until T, which the run itself integrated
    net = res.work[sample_at(res, T_SMALL)]
    assert pp["total"] * T_SMALL >= net - 1e-9 and net > 0
    # the simulator saturates at the limits; the rates are the run's own
    assert d["peak_tau"]["delta"] <= LIMITS[0] + 1e-9 and d["peak_tau"]["rho"] <= LIMITS[1] + 1e-9
    assert d["peak_tau"]["delta"] == pytest.approx(rs["peak_tau_delta"], rel=1e-9)
    sel = res.t <= T_SMALL + 1e-9
    assert d["peak_rate"]["rho"] == pytest.approx(np.max(np.abs(res.speed("rho")[sel])), rel=1e-12)
    assert d["metabolic_power"] >= pp["total"] / 0.25 - 1e-9  # 4 J of metabolism per J of positive work, at least


def test_over_limits_names_each_limit_a_result_leaves():
    from bike_pin.reports import optimal_gait_demands as dm

    h = HUMAN_LIMITS
    ok = {"positive_power": {"total": h.power * 0.99}, "peak_tau": {"delta": h.steer_torque, "rho": h.lean_torque},
          "peak_rate": {"delta": h.steer_rate, "rho": h.lean_rate}, "lift_off": False, "replay_end": None,
          "peak_utilization": 0.79}
    assert dm.over_limits(ok) == []
    bad = {**ok, "positive_power": {"total": 150.0}, "peak_tau": {"delta": 60.0, "rho": 100.0},
           "peak_rate": {"delta": 1.0, "rho": 4.0}, "peak_utilization": 0.9}
    assert dm.over_limits(bad) == ["mean positive power 150 W > 100 W", "tau_delta 60 > 50 N m",
                                   "rho rate 4.00 > 3.14 rad/s", "friction 0.90 > 0.8"]
    # a wheel that lifts off before T ends the gait; after T (under io-phi-rho) it is not the gait's
    assert dm.over_limits({**ok, "lift_off": True, "replay_end": 0.16}) == ["a wheel lifts off at 0.16 s"]
    assert dm.over_limits({**ok, "lift_off": True}) == []


def test_the_answer_comes_from_the_fastest_case_within_the_limits_a_brief_effort_may_pass_the_power(small):
    from bike_pin.reports import optimal_gait_demands as dm

    d = dm.demands(small)
    v = small.replay_summary["simulated_speed"]
    assert v is not None
    within = dm._answer([("a", small, d, [])])
    assert within.startswith("Within every limit (*a*): from rest") and f"reaches {v:.2f} m/s" in within
    brief = dm._answer([("a", small, d, [f"{dm.POWER_TEXT} 125 W > 100 W"])])
    assert "*a* leaves only the power a person keeps up" in brief and "546 W peak" in brief
    assert "Within the torque, rate and friction limits (*a*)" in brief
    none = dm._answer([("a", small, d, ["friction 0.90 > 0.8"]), ("b", small, d, ["a wheel lifts off at 1.00 s"])])
    assert none.startswith("*a*, *b*: these optima are not") and "no physical answer" in none


def test_optimal_gait_doc_is_generated_and_its_figures_exist():
    import re
    from pathlib import Path

    doc = (Path(__file__).resolve().parents[1] / "docs" / "optimal_gait.md").read_text()
    assert "bike-pin optimize-docs" in doc
    from bike_pin.reports.optimal_gait import CASES

    figs = re.findall(r"\]\(([^)]+\.png)\)", doc)
    assert len(figs) == len(CASES)
    for fig in figs:
        assert (Path(__file__).resolve().parents[1] / "docs" / fig).exists(), fig


# ---------------------------------------------------------------------------
# the sinusoid comparison is a gait-map sweep (bike_pin.sweep), in this process (workers=0)
#: Unlimited torques; two gaits of the seed's gait map at 1.25 Hz (0.5 rad ends stabilized, see docs/gait_maps.md).
SWEEP_T, SWEEP_GRID = 12.0, {"amplitude": [0.3, 0.4], "frequency": [1.0]}  # 0.4 at 1 Hz: the seed gait, stabilized


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    d = tmp_path_factory.mktemp("sinusoids")
    res, best, rows = op.best_sinusoid("seed", SWEEP_T, (math.inf, math.inf), grid=SWEEP_GRID, sweep_dir=d,
                                       workers=0)
    return d, res, best, rows


@pytest.mark.slow
def test_best_sinusoid_is_the_fastest_stabilized_row_of_the_sweep(swept):
    from bike_pin.studies.sweep import load_table

    d, res, best, rows = swept
    assert len(rows) == 2 and rows.sweep["computed"] == 2 and rows.sweep["resumed"] == 0
    table = load_table(d)
    assert set(table["key"]) == {r["key"] for r in rows}
    assert np.all(table["switch_time"] == SWEEP_T) and np.all(table["duration"] == SWEEP_T + op.SETTLE_TIME)
    ok = [r for r in rows if r["stabilized"]]
    assert ok, [(r["gait"], r["status"]) for r in rows]
    top = max(ok, key=lambda r: r["speed_at_T"])
    assert best is not None and best["sweep_key"] == top["key"] and best["stabilized"]
    # the rerun of the best row is the same run: the sweep's speed at the switch is the speed at T
    assert best["speed_at_T"] == pytest.approx(top["speed_at_T"], rel=1e-12)
    assert best["speed_at_switch"] == pytest.approx(top["speed_at_T"], rel=1e-12)
    model = build_model("seed")
    k = int(np.searchsorted(res.t, SWEEP_T - 1e-9))
    assert res.t[k] == pytest.approx(SWEEP_T, abs=1e-12)  # T is a sample of the run (a segment boundary)
    assert model.forward_speed(res.v[k]) == pytest.approx(top["speed_at_T"], rel=1e-12)
    # stabilized means above io-phi-rho's critical speed at T
    assert top["speed_at_T"] > io_phi_rho_critical_speed(model)
    # the warm start is that run, sampled on the collocation grid
    warm = op.trajectory_from_run(model, res, SWEEP_T, 24, (math.inf, math.inf))
    assert model.forward_speed(warm.Y[-1, model.nq:]) == pytest.approx(top["speed_at_T"], rel=1e-9)


@pytest.mark.slow
def test_sinusoid_sweep_resumes_and_reuses_rows_of_the_same_problem(swept):
    d, res, best, rows = swept
    again = op.search_sinusoids("seed", SWEEP_T, (math.inf, math.inf), SWEEP_GRID, sweep_dir=d, workers=0)
    assert again.sweep["computed"] == 0 and again.sweep["resumed"] == 2
    assert [r["key"] for r in again] == [r["key"] for r in rows]
    assert [r["speed_at_T"] for r in again] == [r["speed_at_T"] for r in rows]
    # a one-point sweep of another amplitude in the same directory: the stored rows of the same problem join
    one = op.search_sinusoids("seed", SWEEP_T, (math.inf, math.inf), {"amplitude": [0.3], "frequency": [1.0]},
                              sweep_dir=d, workers=0)
    assert one.sweep["resumed"] == 1 and one.sweep["stored"] == 1
    assert {r["key"] for r in one} == {r["key"] for r in rows}
    assert op.fastest(one)["key"] == best["sweep_key"]


@pytest.mark.slow
def test_sinusoid_sweep_applies_the_torque_limits_through_the_scenario(tmp_path):
    from bike_pin import scenarios

    lim = (50.0, 150.0)
    T, settle = 3.0, 1.0
    rows = op.search_sinusoids("seed", T, lim, {"amplitude": [0.3]}, sweep_dir=tmp_path, workers=0, settle=settle)
    (r,) = rows
    _, s = scenarios.run("propulsion", "seed", switch_time=T, duration=T + settle, amplitude=0.3,
                         max_steer_torque=lim[0], max_lean_torque=lim[1])
    assert r["speed_at_T"] == pytest.approx(s["speed_at_switch"], rel=1e-12)
    # the seed's balancing gain asks ~600 N m of lean torque at t = 0: saturated at the limit
    assert r["peak_tau_rho_run"] == pytest.approx(lim[1], rel=1e-9)
    assert r["peak_tau_delta_run"] <= lim[0] * (1 + 1e-12)
    # another problem (other limits, other horizon) in the same directory is not compared
    other = op.search_sinusoids("seed", T, (math.inf, math.inf), {"amplitude": [0.4]}, sweep_dir=tmp_path,
                                workers=0, settle=settle)
    assert other.sweep["stored"] == 0 and len(other) == 1
    shorter = op.search_sinusoids("seed", 2.0, lim, {"amplitude": [0.4]}, sweep_dir=tmp_path, workers=0,
                                  settle=settle)
    assert shorter.sweep["stored"] == 0


def test_sinusoid_sweep_varies_the_gait_shape_only():
    with pytest.raises(op.OptimizeError, match="gait shape"):
        op.search_sinusoids("seed", 2.0, (math.inf, math.inf), {"roll_rate": [0.1]}, workers=0)


def test_cli_optimize_bad_workers_is_one_line(capsys):
    from bike_pin.cli import main

    rc = main(["optimize", "propulsion", "--workers", "-1", "--json"])
    assert rc == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--workers: must be >= 0 and <= 256, got '-1'" in err[0]


@pytest.mark.slow
def test_rows_of_a_plain_gait_map_sweep_join_the_comparison(swept):
    # `bike-pin gait-maps` / `bike-pin sweep propulsion` rows use the scenario's defaults: switch at 12 s,
    # 20 s in all -- the optimizer's 12 s horizon with SETTLE_TIME after it, so they are the same problem
    from bike_pin.studies.sweep import sweep

    d, res, best, rows = swept
    assert SWEEP_T + op.SETTLE_TIME == 20.0
    t = sweep("propulsion", ["seed"], grid={"amplitude": [0.45]}, out=d, workers=0)
    (key,) = list(t["key"])
    one = op.search_sinusoids("seed", SWEEP_T, (math.inf, math.inf), {"amplitude": [0.3], "frequency": [1.0]},
                              sweep_dir=d, workers=0)
    got = {r["key"]: r for r in one}
    assert key in got
    r = got[key]
    assert r["gait"]["amplitude"] == 0.45 and r["settings"]["frequency"] == 1.0
    assert r["speed_at_T"] == (None if not np.isfinite(t["speed_at_switch"][0]) else t["speed_at_switch"][0])
    # rows of the same sweep directory with another initial state are another problem
    other = sweep("propulsion", ["seed"], grid={"amplitude": [0.45]}, fixed={"roll_rate": 0.1}, out=d, workers=0)
    assert other["key"][0] not in {r["key"] for r in op.search_sinusoids(
        "seed", SWEEP_T, (math.inf, math.inf), {"amplitude": [0.5], "frequency": [1.25]}, sweep_dir=d, workers=0)}


def test_optimize_exit_status_tells_how_the_proof_ended():
    from bike_pin.cli.commands.optimize import optimize_exit_status

    assert optimize_exit_status({"solver_success": True, "proof_status": "finished"}) == 0
    assert optimize_exit_status({"solver_success": True, "proof_status": "input_singular"}) == 1
    assert optimize_exit_status({"solver_success": False, "proof_status": "finished"}) == 3
