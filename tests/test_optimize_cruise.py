"""The optimal periodic gait (``bike-pin optimize cruise``, issue 19 item 4).

Fast: the settings and CLI checks, the quadrature, the periodic reference.  Slow (one small
problem solved once per session, module fixture): periodicity at the optimum, the speed
constraint binds (its multiplier is the marginal power, checked against a second solve), the
sinusoid restriction is a feasible point of the general problem with at least its power, the
proof by simulation meets its tolerances.
"""
from __future__ import annotations

import argparse
import dataclasses
import re
import types

import numpy as np
import pytest
from helpers import assert_one_line_error, cli

import bike_pin.studies.optimal_gait as og
from bike_pin.cli import main

#: The rows of the normal forces in a point's six contact forces (rear, front).
CONTACT_N = tuple(rows[0] for rows in og.CONTACT_ROWS.values())
#: The small problem of the slow tests: the seed bicycle on road at 3 m/s, few nodes.
SMALL = {"speed": 3.0, "nodes": 12, "max_iter": 3000}


# ---------------------------------------------------------------------------
# fast
def test_settings_need_exactly_one_problem():
    with pytest.raises(og.OptimizeError, match="exactly one of --speed"):
        og.CruiseSettings()
    with pytest.raises(og.OptimizeError, match="exactly one of --speed"):
        og.CruiseSettings(speed=3.0, max_power=20.0)
    with pytest.raises(og.OptimizeError, match="must be below max_period"):
        og.CruiseSettings(speed=3.0, min_period=2.0, max_period=1.0)
    with pytest.raises(og.OptimizeError, match="--periods must be >= 10"):
        og.CruiseSettings(speed=3.0, periods=5)
    assert og.CruiseSettings(max_power=20.0).problem == "max_power"
    assert og.CruiseSettings(speed=2.0).resistance == "road"


def test_cli_flags_are_the_cruise_settings_fields():
    from bike_pin.cli import build_parser

    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    problems = next(a for a in sub.choices["optimize"]._actions if isinstance(a, argparse._SubParsersAction))
    flags = {a.dest: a for a in problems.choices["cruise"]._actions}
    for name, spec in og.CruiseSettings.specs().items():
        a = flags[name]
        assert a.default is None, name
        if spec.range is None:
            continue
        assert a.type.range_text == spec.range_text(), name
        bad = str(int(spec.range.high) * 10) if spec.kind == "int" else f"{spec.range.high * 10:g}"
        with pytest.raises(argparse.ArgumentTypeError, match=f"must be {re.escape(spec.range_text())}"):
            a.type(bad)


@pytest.mark.parametrize("argv, match", [
    (["optimize", "cruise"], "exactly one of --speed"),
    (["optimize", "cruise", "--speed", "3", "--max-power", "10"], "exactly one of --speed"),
    (["optimize", "cruise", "--speed", "-1"], "--speed: must be > 0"),
    (["optimize", "cruise", "--speed", "3", "--nodes", "2"], "--nodes: must be >= 4"),
    (["optimize", "cruise", "--speed", "3", "--friction", "0"], "--friction: must be > 0"),
    (["optimize", "cruise", "--speed", "3", "--periods", "3"], "--periods: must be >= 10"),
    (["optimize", "cruise", "--speed", "3", "--resistance", "mud"], "unknown resistance set 'mud'"),
])
def test_cli_bad_input_is_one_line_exit_2(capsys, argv, match):
    code, _, err = cli(capsys, argv)
    assert_one_line_error(code, err, match)


@dataclasses.dataclass
class _FakeGait:
    stats: object
    trajectory: object
    period: float = 1.0
    speed: float = 1.0
    power: float = 1.0
    nlp_power: float = 1.0


@pytest.mark.parametrize("coarse_ok", [True, False])
def test_a_fine_solve_that_fails_from_the_coarse_optimum_is_solved_once_more_with_the_small_barrier(monkeypatch,
                                                                                                   coarse_ok):
    """The second fine solve starts from the same coarse optimum with WARM_START_IPOPT; its cost is both solves'.

    Without a converged coarse solve there is no optimum to start again from: one fine solve.
    """
    from bike_pin.studies.optimal_gait import cruise
    from bike_pin.studies.optimal_gait.nlp import SolverStats

    calls = []

    def fake_solve(model, settings, warm, fns, sinusoid=False, ipopt_options=None):
        calls.append((settings.nodes, warm, ipopt_options))
        ok = coarse_ok if settings.nodes == 12 else ipopt_options is not None
        st = SolverStats(status="Solve_Succeeded" if ok else "Maximum_Iterations_Exceeded", success=ok,
                         iterations=10 * len(calls), wall_s=1.0, objective=0.0, max_violation=0.0)
        return _FakeGait(stats=st, trajectory=types.SimpleNamespace(N=settings.nodes))

    monkeypatch.setattr(cruise, "solve_periodic", fake_solve)
    monkeypatch.setattr(cruise, "resample_period", lambda w, n: types.SimpleNamespace(N=n, source=w))
    s = og.CruiseSettings(speed=1.0, nodes=40, coarse_nodes=12)
    lines = []
    g = cruise._solve(None, s, types.SimpleNamespace(N=12), None, True, "best sinusoid", lines.append)
    assert cruise.WARM_START_IPOPT == {"mu_strategy": "monotone", "mu_init": 1e-5}
    if coarse_ok:
        assert [(n, o) for n, _, o in calls] == [(12, None), (40, None), (40, cruise.WARM_START_IPOPT)]
        assert calls[1][1] is calls[2][1]  # the same resampled coarse optimum
        assert g.stats.success and g.stats.iterations == 20 + 30 and g.stats.wall_s == 2.0
        assert "again from the coarse optimum, barrier started at 1e-05" in lines[-1]
    else:
        assert [(n, o) for n, _, o in calls] == [(12, None), (40, None)]
        assert not g.stats.success and g.stats.iterations == 20 and len(lines) == 2


def test_radau_weights_integrate_polynomials_exactly():
    b = og.radau_weights()
    tau, _ = og.radau_coefficients()
    c = tau[1:]
    assert b.sum() == pytest.approx(1.0, abs=1e-14)
    for k in range(2 * og.DEGREE - 1):  # Radau with d points: exact to degree 2d - 2
        assert b @ c ** k == pytest.approx(1.0 / (k + 1), abs=1e-14), k


def test_periodic_reference_repeats_and_advances():
    N, d = 5, og.DEGREE
    T = 0.8
    tau, _ = og.radau_coefficients()
    tp = (np.arange(N)[:, None] * T / N + tau[1:][None, :] * T / N).ravel()
    y0 = np.array([0.0, np.sin(0.0), 1.0])
    Y = np.column_stack([3.0 * tp, np.sin(2 * np.pi * tp / T), np.ones_like(tp)])
    U = np.column_stack([np.cos(2 * np.pi * np.linspace(0, T, N + 1) / T)])
    tr = og.Trajectory(T, y0, Y, U, d)
    ref = og.PeriodicReference(tr, 4)
    for t in (0.1, 0.37, 0.79):
        for j in range(4):
            y = ref.y(t + j * T)
            assert y[0] == pytest.approx(tr.y(t)[0] + j * 3.0 * T, abs=1e-12)
            assert y[1:] == pytest.approx(tr.y(t)[1:], abs=1e-12)
            assert ref.u(t + j * T) == pytest.approx(tr.u(t), abs=1e-12)
    k, s = ref.locate(2 * T + 0.5 * tr.h)
    assert k == 2 * N and s == pytest.approx(0.5)
    assert ref.locate(4 * T) == (4 * N - 1, pytest.approx(1.0))


# ---------------------------------------------------------------------------
# slow: one small problem
@pytest.fixture(scope="module")
def small():
    settings = og.CruiseSettings(**SMALL)
    model = og.cruise_model("seed", settings)
    fns = og.dynamics_functions(model)
    oc = og.optimize_cruise(model.params, settings, functions=fns)
    return model, fns, settings, oc


def test_small_problem_converges_periodic(small):
    model, fns, settings, oc = small
    opt = oc.optimum
    assert opt.stats.success, opt.stats
    # every periodic state returns to its start; the others advance
    tr = opt.trajectory
    nq = model.nq
    per = [model.idx[n] for n in og.PERIODIC_COORDS] + list(range(nq, nq + model.n_speeds))
    assert np.max(np.abs(tr.Y[-1, per] - tr.y0[per])) < 1e-8
    assert tr.Y[-1, model.idx["x_r"]] == pytest.approx(settings.speed * tr.duration, rel=1e-8)
    # the collocation equations and the holonomic constraints hold (evaluated again, numerically)
    dyn, _ = og.cruise_functions(fns)
    res = og.constraint_residuals(model, tr, dyn)
    assert res["dynamics"] < 1e-6 and res["holonomic"] < 1e-8, res
    # limits
    assert np.all(np.abs(tr.U) <= settings.torque_limits * settings.headroom + 1e-6)
    assert np.min(opt.contact[:, :2]) >= settings.min_normal_force - 1e-6


def test_speed_constraint_binds(small):
    """The least power grows with the speed asked for: the speed constraint is active, not slack."""
    model, fns, settings, oc = small
    faster = og.solve_periodic(model, settings.replace(speed=settings.speed * 1.05), oc.optimum.trajectory, fns)
    assert faster.stats.success, faster.stats
    assert faster.nlp_power > oc.optimum.nlp_power * 1.01
    # and the power problem at the optimum's power gives back its speed (the two problems agree)
    back = og.solve_periodic(model, settings.replace(speed=None, max_power=oc.optimum.nlp_power),
                             oc.optimum.trajectory, fns)
    assert back.stats.success, back.stats
    assert back.speed == pytest.approx(settings.speed, rel=2e-3)
    assert back.nlp_power == pytest.approx(oc.optimum.nlp_power, rel=1e-6)  # the power constraint binds


def test_sinusoid_is_feasible_for_the_general_problem_and_costs_more(small):
    model, fns, settings, oc = small
    sin = oc.sinusoid
    assert sin.stats.success, sin.stats
    tr = sin.trajectory
    # the steer is the sinusoid at every node, and close to it in between
    dl = tr.y_nodes[:, model.idx["delta"]]
    assert np.max(np.abs(dl - sin.amplitude * np.sin(2 * np.pi * tr.t_nodes / tr.duration + sin.phase))) < 1e-8
    assert sin.sinusoid_deviation < 0.02 * abs(sin.amplitude)
    dyn, _ = og.cruise_functions(fns)
    res = og.constraint_residuals(model, tr, dyn)
    assert res["dynamics"] < 1e-6 and res["holonomic"] < 1e-8, res
    per = [model.idx[n] for n in og.PERIODIC_COORDS] + list(range(model.nq, model.nq + model.n_speeds))
    assert np.max(np.abs(tr.Y[-1, per] - tr.y0[per])) < 1e-8
    assert sin.speed == pytest.approx(settings.speed, rel=1e-9)
    # the NLP's objective (its quadrature): the general optimum is at most the sinusoid's
    assert sin.nlp_power >= oc.optimum.nlp_power - 1e-6
    best = oc.summary()["best_sinusoid"]
    assert best["power_saved"] == pytest.approx(sin.power - oc.optimum.power)


@pytest.mark.parametrize("points", [1, 0])
def test_friction_limit_binds_at_every_point(small, points):
    """A friction coefficient below what the optimum needs: the limit is active and holds at every point.

    With ``friction_points`` = 1 (the default) at the collocation points and the points between them
    (the contact forces of the collocation polynomial and the linear torques, recomputed here);
    with 0 at the collocation points.  The optimizer keeps ``friction_headroom`` of MU.
    """
    model, fns, settings, oc = small
    need = max(oc.figures["friction_needed"].values())
    mu = 0.9 * need
    s = settings.replace(friction=mu, friction_points=points)
    g = og.solve_periodic(model, s, oc.optimum.trajectory, fns)
    assert g.stats.success, g.stats
    mu_eff = s.friction_headroom * mu
    assert s.friction_headroom == og.FRICTION_HEADROOM == 0.95

    def util(c):
        return max(float(np.max(np.hypot(c[:, lo], c[:, la]) / c[:, n])) for n, lo, la in og.CONTACT_ROWS.values())

    at_points = util(g.contact)
    tr, contact, nq = g.trajectory, og.contact_function(model, fns), model.nq
    between = og.between_point_fractions(points) if points else np.array([])
    assert len(between) == 3 * points
    t = ((np.arange(tr.N)[:, None] + between[None, :]) * tr.h).ravel()
    cb = np.array([np.asarray(contact(tr.y(x)[:nq], tr.y(x)[nq:], tr.u(x))).ravel() for x in t]).reshape(-1, 6)
    worst = max(at_points, util(cb)) if points else at_points
    assert mu_eff - 1e-3 <= worst <= mu_eff + 1e-6
    # the normal forces between the points are bounded as at them
    if points:
        assert np.min(cb[:, [CONTACT_N[0], CONTACT_N[1]]]) >= s.min_normal_force - 1e-6
    # (not asserted: that the tighter problem costs at least as much; it holds for global optima only,
    # and with 0 points IPOPT ends in another local optimum, period 0.633 s against 0.698 s, 0.3 % cheaper)


def test_power_figures_agree(small):
    """The dense power of the period, its NLP quadrature, and the energy balance: net input = dissipated."""
    model, fns, settings, oc = small
    opt = oc.optimum
    f = oc.figures
    assert opt.power >= f["mean_input_power"] - 1e-9          # positive part >= net
    assert abs(opt.nlp_power / opt.power - 1) < 0.05           # the quadrature sees most of it
    # net input power = mean dissipated power over a period (periodic orbit: no net change of energy)
    dyn, _ = og.cruise_functions(fns)
    tr = opt.trajectory
    t = np.linspace(0.0, tr.duration, 801)
    dis = np.array([float(np.sum(np.asarray(dyn.drhs(tr.y(s)[:model.nq], tr.y(s)[model.nq:], tr.u(s))[3])))
                    for s in t])
    assert np.trapezoid(dis, t) / tr.duration == pytest.approx(f["mean_input_power"], rel=1e-3)


def test_proof_meets_its_tolerances(small):
    model, fns, settings, oc = small
    rs = oc.replay_summary
    assert rs["status"] == "finished", rs["message"]
    assert rs["periods_completed"] == settings.periods >= 10
    assert max(abs(s / oc.optimum.speed - 1) for s in rs["speed_per_period"]) <= og.PROOF_SPEED_TOL
    assert max(abs(p / oc.optimum.power - 1) for p in rs["power_per_period"]) <= og.PROOF_POWER_TOL
    assert rs["holds"] and oc.proof_holds
    s = oc.summary()
    assert list(s)[:len(og.CRUISE_JSON_KEYS)] == list(og.CRUISE_JSON_KEYS)


def test_cli_json_and_exit_status(capsys, tmp_path):
    code, out, _ = cli(capsys, ["optimize", "cruise", "--speed", "3", "--nodes", "12", "--max-iter", "3000",
                                "--no-sinusoid", "--json", "--quiet", "--out", str(tmp_path / "o")])
    import json

    s = json.loads(out)
    assert all(k in s for k in og.CRUISE_JSON_KEYS)
    assert code == (0 if s["proof_holds"] else 1 if s["solver_success"] else 3)
    assert (tmp_path / "o" / "summary.json").exists()


def test_exit_statuses():
    from bike_pin.cli.commands.optimize_cruise import cruise_exit_status

    assert cruise_exit_status({"solver_success": True, "proof_holds": True}) == 0
    assert cruise_exit_status({"solver_success": True, "proof_holds": False}) == 1
    assert cruise_exit_status({"solver_success": False, "proof_holds": False}) == 3
    assert main is not None
