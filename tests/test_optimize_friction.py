"""The optimizer with resistance and a friction path constraint (bike_pin.studies.optimal_gait).

* the NLP's contact forces are :func:`bike_pin.contact_forces` (the numpy backend's KKT-checked
  route, tests/test_contact.py) at random states, with and without resistance;
* a small NLP whose friction constraint binds: it is active (the unconstrained optimum needs more
  and goes faster), satisfied at every collocation point, and the simulation that tracks it needs
  the friction the NLP says, stays within the limit and does not skid;
* the options of the resistance and the friction reach the model, the CLI and the JSON.
"""
import json

import numpy as np
import pytest
from conftest import random_state

import bike_pin
from bike_pin.control import HUMAN_LIMITS
from bike_pin.params import Resistance, get_preset
from bike_pin.studies import optimal_gait as op
from bike_pin.studies.optimal_gait import friction_needs, trajectory_contact, utilization

#: Every cause on (the values of tests/test_contact.py), so each shows in the forces.
EVERY_CAUSE = dict(rolling_coefficient=0.02, drag_area=0.6, air_density=1.2, head_wind=3.0, pivot_friction=1.0,
                   patch_radius=0.02, steer_damping=2.0, lean_damping=5.0, bearing_damping=0.05,
                   rolling_smoothing=0.3, pivot_smoothing=0.4, drag_smoothing=0.01)
#: The small problem: 3 s on 30 intervals, person-scale torques, mu = 0.8 of which the NLP may use
#: 85 % (on intervals of 0.1 s the utilization between two collocation points rises by a few
#: hundredths above its values at the points; the default 95 % is for the documented runs' 0.04 s).
T_SMALL, N_SMALL, MU, HEADROOM = 3.0, 30, 0.8, 0.85


def _settings(**kw):
    return op.OptimizeSettings(duration=T_SMALL, nodes=N_SMALL, max_steer_torque=HUMAN_LIMITS.steer_torque,
                               max_lean_torque=HUMAN_LIMITS.lean_torque, **kw)


@pytest.mark.parametrize("resistance", ["none", "road", "every"])
def test_nlp_contact_forces_are_bike_pins_contact_forces(resistance):
    res = {"none": Resistance(), "road": bike_pin.params.resolve_resistance("road"),
           "every": Resistance(**EVERY_CAUSE)}[resistance]
    p = get_preset("seed").replace(resistance=res)
    ref = bike_pin.build_model(p, backend="numpy")  # the Python route, checked against the KKT system
    model = bike_pin.build_model(p)
    fns = op.dynamics_functions(model)
    sym = op.contact_function(model, fns)
    # the C function the NLP maps (compiled once per bicycle: the resistance vector is its input)
    point = op.contact_point_function(model, fns)
    data = ref.create_data()
    rng = np.random.default_rng(18)
    for _ in range(8):
        q, v, tau = random_state(ref, data, rng)
        cf = bike_pin.contact_forces(ref, data, q, v, tau)
        want = np.concatenate([cf.normal, cf.longitudinal, cf.lateral])
        scale = np.max(np.abs(want))
        np.testing.assert_allclose(np.asarray(sym(q, v, tau)).ravel(), want, rtol=0, atol=1e-10 * scale)
        np.testing.assert_allclose(np.asarray(point(np.concatenate([q, v]), tau)).ravel(), want, rtol=0,
                                   atol=1e-10 * scale)
    # and the NLP's dynamics are the model's, resistance included
    q, v, tau = random_state(ref, data, rng)
    qd, vd = op.model_rhs(model, fns)(q, v, tau)
    np.testing.assert_allclose(np.asarray(vd).ravel(), bike_pin.forward_dynamics(ref, data, q, v, tau),
                               rtol=0, atol=1e-9)


def test_friction_needs_counts_time_above_the_limits():
    t = np.array([0.0, 1.0, 2.0, 4.0])
    c = np.zeros((4, 3, 2))
    c[:, 0, :] = 100.0
    c[:, 1, 0] = [10.0, 90.0, 120.0, 10.0]  # rear: 0.1, 0.9, 1.2, 0.1
    c[:, 2, 1] = [0.0, 30.0, -40.0, 0.0]    # front: lateral only: 0, 0.3, 0.4, 0
    f = friction_needs(t, c, friction=0.8)
    assert f["peak_utilization"] == pytest.approx({"rear": 1.2, "front": 0.4})
    assert f["min_normal_force"] == {"rear": 100.0, "front": 100.0}
    # each sample holds until the next: above 1 from 2 s to 4 s, above 0.8 from 1 s to 4 s, of 4 s
    assert f["fraction_above_1"] == pytest.approx({"rear": 0.5, "front": 0.0})
    assert f["fraction_above_friction"] == pytest.approx({"rear": 0.75, "front": 0.0})
    assert friction_needs(t, c, until=1.5, fractions=False)["peak_utilization"]["rear"] == pytest.approx(0.9)
    c[2, 0, 1] = 0.0  # an unloaded wheel counts as the simulator's unloaded utilization
    assert utilization(c)[2, 1] > 1e5


@pytest.fixture(scope="module")
def pair():
    """The small problem without and with the friction limit (the seed's gait as warm start)."""
    free = op.optimize_propulsion("seed", _settings())
    # held at the collocation points only (friction_points=0), the problem this test's HEADROOM and its
    # tracking bound were set on; the default, with the midpoints too, is the coarse test's below
    held = op.optimize_propulsion("seed", _settings(friction=MU, friction_headroom=HEADROOM, friction_points=0))
    return free, held


def test_friction_constraint_binds_holds_at_every_point_and_the_simulation_agrees(pair):
    free, held = pair
    assert free.stats.success and held.stats.success, (free.stats.status, held.stats.status)
    model = held.replay.build_model()
    limit = MU * HEADROOM
    # active: without it the optimum needs more friction than the limit, and goes faster
    assert max(free.nlp_friction["peak_utilization"].values()) > limit + 0.02
    assert held.optimal_speed < free.optimal_speed - 1e-3
    # satisfied at the start and every collocation point, and reached (the constraint binds)
    t, c = trajectory_contact(model, held.trajectory)
    u = utilization(c)
    assert len(t) == 1 + 3 * N_SMALL
    # (IPOPT's tol = 1e-8 bounds its scaled violation of the constraints, which are divided by the
    # weight W = 628 N: 1e-6 in utilization and 1e-3 N leave room for its scaling, no more)
    assert np.max(u) <= limit + 1e-6
    assert np.max(u) >= limit - 1e-6
    assert np.min(c[:, 0, :]) >= held.settings.min_normal_force - 1e-3
    assert held.nlp_friction["points_over_friction"] == 0
    assert held.nlp_friction["peak_utilization"] == pytest.approx(
        {w: float(np.max(u[:, i])) for i, w in enumerate(("rear", "front"))}, rel=1e-12)
    # the simulation tracks the optimum with the friction limit on: it does not skid (nor at the
    # handover to io-phi-rho at T, where the torque jumps: constrained too) and no wheel lifts off,
    # it needs no more than mu, and at the collocation points what the NLP says (to the tracking
    # error).  (On this 3 s horizon io-phi-rho may end input_singular after T: the hand-over of a
    # short horizon at low speed, not the friction.)
    rs = held.replay_summary
    assert rs["status"] not in ("skid", "lift_off"), rs["status"]
    assert rs["simulated_speed"] is not None
    assert max(held.nlp_friction["handover_utilization"].values()) <= limit + 1e-6
    assert max(rs["friction_run"]["peak_utilization"].values()) <= MU
    assert min(rs["friction_run"]["min_normal_force"].values()) > 0.0
    r = held.replay
    u_sim = utilization(r.contact_forces)
    for i in range(2):
        at_points = np.interp(t, r.t, u_sim[:, i])
        assert np.max(np.abs(at_points - u[:, i])) < 0.03
    assert abs(rs["simulated_speed"] - held.optimal_speed) <= 0.01 * held.optimal_speed
    s = held.summary()
    assert s["friction"] == MU and s["simulated_friction"] == rs["friction"]
    assert s["best_sinusoid_friction"] is None or "peak_utilization" in s["best_sinusoid_friction"]


def test_a_coarse_solve_starts_the_fine_one_and_the_fine_one_converges_within_the_limit():
    # the small problem held to the friction limit, first solved on half the intervals
    # (OptimizeSettings.coarse_nodes): the coarse optimum, resampled, starts the solve on N_SMALL
    og = op.optimize_propulsion("seed", _settings(friction=MU, friction_headroom=HEADROOM, coarse_nodes=N_SMALL // 2))
    assert og.coarse_stats is not None and og.coarse_stats.success, og.coarse_stats
    assert og.stats.success, og.stats.status
    # the reported problem is the fine one: its mesh, its constraint at every point
    assert og.trajectory.N == N_SMALL and og.nlp_friction["points"] == 1 + 3 * N_SMALL
    assert og.nlp_friction["points_over_friction"] == 0
    assert max(og.nlp_friction["peak_utilization"].values()) <= MU * HEADROOM + 1e-6
    # and between them: the default friction_points (1, the midpoints) holds at 6 points per interval
    fp = og.nlp_friction["friction_points"]
    assert og.settings.friction_points == op.FRICTION_POINTS == fp["per_gap"] == 1
    assert fp["points"] == 1 + 6 * N_SMALL and fp["points_over_friction"] == 0
    assert max(fp["peak_utilization"].values()) <= MU * HEADROOM + 1e-6
    assert min(fp["min_normal_force"].values()) >= og.settings.min_normal_force - 1e-3
    cs = og.summary()["coarse_solve"]
    assert cs["nodes"] == N_SMALL // 2 and cs["solver_success"] is True
    assert cs["iterations"] == og.coarse_stats.iterations
    assert cs["optimal_speed"] == pytest.approx(og.coarse_speed) and og.coarse_speed > og.v_min - 1e-6
    assert og.replay_summary["status"] not in ("skid", "lift_off"), og.replay_summary["status"]


def test_resistance_settings_reach_the_model_and_are_checked():
    s = op.OptimizeSettings(resistance="road", rolling_coefficient=0.006)
    ro = s.run_options()
    assert ro.resistance == "road" and ro.rolling_coefficient == 0.006
    with pytest.raises(op.OptimizeError, match="unknown resistance set|no resistance|road"):
        op.OptimizeSettings(resistance="no-such-set")
    with pytest.raises(op.OptimizeError, match=r"--rolling-coefficient must be >= 0 and <= 0.1"):
        op.OptimizeSettings(rolling_coefficient=0.5)
    with pytest.raises(op.OptimizeError, match=r"--friction must be > 0 and <= 5"):
        op.OptimizeSettings(friction=0.0)


def test_cli_optimize_on_road_reports_resistance_and_friction(tmp_path, capsys):
    from bike_pin.cli import main
    from bike_pin.cli.commands.optimize import optimize_exit_status

    rc = main(["optimize", "propulsion", "--duration", "2", "--nodes", "20", "--max-steer-torque", "50",
               "--max-lean-torque", "150", "--seed-gait", "--resistance", "road", "--friction", "0.8",
               "--max-iter", "3", "--coarse-nodes", "10", "--json", "--quiet"])
    summary = json.loads(capsys.readouterr().out)
    # three iterations do not converge: exit 3, and the proof's status is reported all the same
    assert summary["solver_success"] is False and rc == 3 == optimize_exit_status(summary)
    assert "proof_status" in summary
    road = bike_pin.params.resolve_resistance("road")
    assert summary["resistance"]["set"] == "road"
    assert summary["resistance"]["rolling_coefficient"] == road.rolling_coefficient > 0
    assert summary["resistance"]["drag_area"] == road.drag_area > 0
    assert summary["friction"] == 0.8
    for key in ("nlp_friction", "simulated_friction"):
        assert set(summary[key]["peak_utilization"]) == {"rear", "front"}
        assert set(summary[key]["min_normal_force"]) == {"rear", "front"}
    assert summary["nlp_friction"]["points"] == 1 + 3 * 20
    # the coarse solve ran first, on its own mesh and iteration limit; it did not converge, so the fine
    # solve started from the sinusoid (and is the one reported)
    assert summary["coarse_solve"]["nodes"] == 10 and summary["coarse_solve"]["iterations"] == 3
    assert summary["coarse_solve"]["solver_success"] is False and summary["iterations"] == 3


def test_a_replay_that_cannot_run_is_a_proof_that_did_not_finish():
    from bike_pin.cli.commands.optimize import optimize_exit_status

    rs = op.failed_replay("the replay of the optimum left the model's domain: singular")
    assert rs["status"] == op.REPLAY_FAILED and rs["success"] is False and rs["simulated_speed"] is None
    assert optimize_exit_status({"solver_success": True, "proof_status": rs["status"]}) == 1
    assert optimize_exit_status({"solver_success": False, "proof_status": rs["status"]}) == 3


@pytest.mark.parametrize("argv, match", [
    (["--resistance", "no-such-set"], "resistance"),
    (["--rolling-coefficient", "0.5"], "--rolling-coefficient"),
    (["--friction", "0"], "--friction"),
    (["--friction-headroom", "1.5"], "--friction-headroom"),
    (["--min-normal-force", "-1"], "--min-normal-force"),
])
def test_cli_optimize_bad_resistance_or_friction_is_one_line(capsys, argv, match):
    from helpers import assert_one_line_error, cli

    code, _, err = cli(capsys, ["optimize", "propulsion", "--nodes", "20", *argv])
    assert_one_line_error(code, err, match)
