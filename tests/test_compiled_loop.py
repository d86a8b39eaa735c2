"""The closed loop in compiled code against the Python loop, the reference: same run, same ends."""
import os
import signal

import numpy as np
import pytest
from helpers import both_loops, propulsion_schedule

from bike_pin import build_model
from bike_pin.control import StateFeedbackLaw, make_io_law
from bike_pin.control.limits import limit_torques
from bike_pin.kinematics import complete_configuration, reference_configuration
from bike_pin.scenarios.gait import balancing_gain
from bike_pin.simulation import Segment, SimulationError, simulate
from bike_pin.simulation.compiled_loop import simulate_compiled, supports

pytestmark = pytest.mark.skipif(os.environ.get("BIKE_PIN_BACKEND") == "numpy", reason="compiled backend only")


@pytest.fixture(scope="module")
def seed():
    m = build_model("seed")
    if m.compiled is None:
        pytest.skip("no compiled backend")
    return m


def _same_run(rc, rp, model, rel=1e-8, same_steps=True):
    assert rc.status == rp.status, (rc.message, rp.message)
    assert [s[0] for s in rc.segments] == [s[0] for s in rp.segments]
    assert rc.t.shape == rp.t.shape
    if same_steps:
        assert rc.rhs_evaluations == rp.rhs_evaluations
    if not rp.t.size:  # stopped at t = 0
        assert rc.t_event == rp.t_event == 0.0
        return
    np.testing.assert_allclose(rc.t, rp.t, rtol=0, atol=1e-8)  # the last: an event time
    Vc, Vp = model.forward_speed(rc.v[-1]), model.forward_speed(rp.v[-1])
    assert abs(Vc - Vp) <= rel * max(abs(Vp), 1e-3)
    assert rc.meta["loop"] == "compiled" and "loop" not in rp.meta


def test_propulsion_seed_agrees_with_the_python_loop(seed):
    q0, v0, segs, _ = propulsion_schedule(seed)
    rc, rp = both_loops(seed, q0, v0, segments=segs)
    assert rc.status == "finished"
    _same_run(rc, rp, seed)
    # the integration is DOP853 bit for bit; only the laws' round-off (CasADi vs numpy) separates the two
    assert rc.rhs_evaluations == rp.rhs_evaluations
    scale = np.max(np.abs(rp.tau))
    np.testing.assert_allclose(rc.tau, rp.tau, rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(rc.q, rp.q, rtol=0, atol=1e-9)
    np.testing.assert_allclose(rc.work, rp.work, rtol=0, atol=1e-9 * np.max(np.abs(rp.work)))
    np.testing.assert_allclose(rc.energy, rp.energy, rtol=0, atol=1e-9 * np.max(np.abs(rp.energy)))
    np.testing.assert_allclose(rc.holonomic_residual, rp.holonomic_residual, atol=1e-14)
    np.testing.assert_allclose(rc.nonholonomic_residual, rp.nonholonomic_residual, atol=1e-12)
    # the summed size of the projections onto the constraints, a round-off-level quantity: the compiled
    # loop's Cholesky (generated C) and the Python loop's (LAPACK dposv) round differently, by how much
    # depends on OpenBLAS's kernel: 8.5e-8 relative with the kernel it picks on an AMD EPYC, 1.4e-6 with
    # OPENBLAS_CORETYPE=Haswell (which some machines here set; the CI's may)
    assert rc.projection_correction == pytest.approx(rp.projection_correction, rel=1e-5)
    np.testing.assert_allclose([s[1:] for s in rc.segments], [s[1:] for s in rp.segments], atol=1e-12)


def test_scenario_run_uses_the_compiled_loop(seed):
    from bike_pin import scenarios

    res, summary = scenarios.run("propulsion", "seed", duration=3.0, switch_time=2.0)
    assert res.meta["loop"] == "compiled" and res.status == "finished"


@pytest.mark.parametrize("roll_rate", [1.5])  # torque limit at t = 0
def test_propulsion_fall_located_at_the_same_time(seed, roll_rate):
    q0, v0, segs, _ = propulsion_schedule(seed, roll_rate=roll_rate)
    # a fall angle the roll reaches before a wheel unloads
    rc, rp = both_loops(seed, q0, v0, segments=segs, fall_angle=0.3)
    assert rp.status != "finished", rp.message
    _same_run(rc, rp, seed)
    assert rc.t_event == pytest.approx(rp.t_event, abs=1e-8)
    assert rc.message == rp.message


@pytest.mark.parametrize("roll_rate", [0.3, 0.6])
def test_a_run_that_unloads_a_wheel_ends_lift_off_at_the_same_time(seed, roll_rate):
    """A propulsion run that throws the bicycle onto one wheel (kicked at 0.3 or 0.6 rad/s): the
    compiled loop locates the lift-off in C, at the Python loop's time."""
    q0, v0, segs, _ = propulsion_schedule(seed, roll_rate=roll_rate)
    rc, rp = both_loops(seed, q0, v0, segments=segs)
    assert rp.status == "lift_off", rp.message
    _same_run(rc, rp, seed)
    assert rc.t_event == pytest.approx(rp.t_event, abs=1e-8)
    assert rc.message == rp.message


def test_free_fall_located_at_the_same_time():
    m = build_model("meijaard2007")
    v0 = m.upright_speeds(1.0)
    v0[m.v_names.index("phi_r")] = 0.5  # below the weave speed: unstable, falls
    rc, rp = both_loops(m, reference_configuration(m), v0, t_end=20.0, fall_angle=0.5)
    assert rp.status == "fell"
    _same_run(rc, rp, m)
    assert rc.t_event == pytest.approx(rp.t_event, abs=1e-8)
    assert rc.message == rp.message
    # unforced: the same right-hand side in both loops, to the round-off of their Cholesky solves (the same
    # doubles with some OpenBLAS kernels; 3e-14 apart with OPENBLAS_CORETYPE=Haswell)
    np.testing.assert_allclose(rc.q, rp.q, rtol=0, atol=1e-12)


def test_steer_runaway_or_singular_located_at_the_same_time(seed):
    d = seed.create_data()
    q0 = complete_configuration(seed, d, delta=0.05)
    v0 = np.array([0.0, -0.3 / 0.3, 0.0, 0.0])
    rc, rp = both_loops(seed, q0, v0, t_end=30.0, law=make_io_law(seed, "io-phi-rho"))
    assert rp.status in ("steer_runaway", "input_singular")
    _same_run(rc, rp, seed)
    assert rc.t_event == pytest.approx(rp.t_event, abs=1e-8)


def test_torque_limit_located_at_the_same_time(seed):
    # io-phi-rho below its critical speed: the torques grow until the steer runs away (3.44 s); bounds
    # halfway between the initial and the largest torques stop the run at 1.45 s
    d = seed.create_data()
    q0 = complete_configuration(seed, d, delta=0.05)
    v0 = np.array([0.0, -0.3 / 0.3, 0.0, 0.0])
    rp = simulate(seed, q0, v0, 30.0, law=make_io_law(seed, "io-phi-rho"), loop="python")
    a = np.abs(rp.tau)
    lim = dict(zip(seed.tau_names, 0.5 * (a[0] + a.max(0))))
    rc, rp = both_loops(seed, q0, v0, t_end=30.0, law=limit_torques(seed, make_io_law(seed, "io-phi-rho"), lim))
    assert rp.status == "torque_limit" and rp.t_event > 1.0, rp.message
    _same_run(rc, rp, seed)
    assert rc.t_event == pytest.approx(rp.t_event, abs=1e-8)


def test_state_feedback(seed):
    K = balancing_gain(seed)
    q0 = complete_configuration(seed, seed.create_data(), delta=0.1)
    rc, rp = both_loops(seed, q0, seed.upright_speeds(2.0), t_end=3.0, law=StateFeedbackLaw(seed, K))
    assert rp.status == "finished"
    _same_run(rc, rp, seed)
    np.testing.assert_allclose(rc.tau, rp.tau, atol=1e-9)


def test_saturation(seed):
    # a clipped law is not smooth: where a torque meets its bound the step controller's accept/reject
    # decisions depend on round-off, so the two loops take different steps and agree to the
    # integration's tolerance (here ~5e-9 rad), not to round-off
    from bike_pin.control import saturate

    K = balancing_gain(seed)
    q0 = complete_configuration(seed, seed.create_data(), delta=0.1)
    law = saturate(seed, StateFeedbackLaw(seed, K), max_steer_torque=1.0, max_lean_torque=100.0)
    rc, rp = both_loops(seed, q0, seed.upright_speeds(6.0), t_end=3.0, law=law, fall_angle=0.5)
    assert rp.status == "fell"
    _same_run(rc, rp, seed, rel=1e-6, same_steps=False)
    assert rc.t_event == pytest.approx(rp.t_event, abs=1e-7)
    assert np.max(np.abs(rc.tau[:, 0])) == pytest.approx(1.0)


def test_interrupt_keeps_what_was_computed(seed):
    q0, v0, segs, _ = propulsion_schedule(seed)

    def progress(t, t_end):
        if t > 1.0:
            os.kill(os.getpid(), signal.SIGINT)

    r = simulate(seed, q0, v0, segments=segs, progress=progress, loop="compiled")
    assert r.status == "interrupted" and "SIGINT" in r.message and "'gait'" in r.message
    assert 1.0 <= r.t[-1] < 1.5 and r.q.shape[0] == r.t.shape[0]


def test_python_only_laws_fall_back_and_compiled_is_refused(seed):
    q0, v0, segs, _ = propulsion_schedule(seed, duration=1.0, switch_time=0.5)
    lam = Segment(1.0, lambda t, q, v, terms: np.zeros(2), "lambda")
    assert supports(seed, segs) and not supports(seed, [lam])
    assert not supports(seed, segs, method="RK45")
    r = simulate(seed, q0, v0, segments=[lam])
    assert "loop" not in r.meta and r.status == "finished"
    with pytest.raises(SimulationError, match="compiled loop"):
        simulate_compiled(seed, q0, v0, [lam])
    with pytest.raises(SimulationError, match="loop must be"):
        simulate(seed, q0, v0, segments=segs, loop="fast")


def test_sigterm_under_signals_as_interrupts(seed):
    # the run checks Python's signal handlers after every step: bike_pin's SIGTERM handler decides
    from bike_pin.simulation import signals_as_interrupts

    q0, v0, segs, _ = propulsion_schedule(seed)

    def progress(t, t_end):
        if t > 13.0:
            os.kill(os.getpid(), signal.SIGTERM)

    with signals_as_interrupts():
        r = simulate(seed, q0, v0, segments=segs, progress=progress, loop="compiled")
    assert r.status == "interrupted" and "SIGTERM" in r.message and "'io-phi-rho'" in r.message
    assert 13.0 <= r.t[-1] < 13.5 and [s[0] for s in r.segments] == ["gait", "io-phi-rho"]


def test_progress_after_every_step_and_its_exception_is_a_failure(seed):
    q0, v0, segs, _ = propulsion_schedule(seed, duration=2.0, switch_time=1.0)
    seen_c, seen_p = [], []
    simulate(seed, q0, v0, segments=segs, progress=lambda t, te: seen_c.append(t), loop="compiled")
    simulate(seed, q0, v0, segments=segs, progress=lambda t, te: seen_p.append(t), loop="python")
    # one call per step in both; the step sizes agree to ~1e-5 relative only: the error estimate is a
    # difference of nearly equal stages, where the laws' 1e-16 round-off becomes 1e-7 of the estimate
    assert len(seen_c) == len(seen_p) > 10
    np.testing.assert_allclose(seen_c, seen_p, rtol=1e-4)

    def bad(t, t_end):
        if t > 0.5:
            raise RuntimeError("boom")

    r = simulate(seed, q0, v0, segments=segs, progress=bad, loop="compiled")
    assert r.status == "failed" and "RuntimeError: boom" in r.message


def test_input_singular_located_at_the_same_time(seed):
    # the input-singular event with its reference raised: it fires where |det F_z| falls to 90 % of
    # its upright value (as the steer runs away), instead of 0.1 %; det_upright is a run-time parameter
    # of the generated law, so both loops see the same raised reference
    d = seed.create_data()
    q0 = complete_configuration(seed, d, delta=0.05)
    v0 = np.array([0.0, -0.3 / 0.3, 0.0, 0.0])
    law = make_io_law(seed, "io-phi-rho")
    law.det_upright *= 0.9 / 1e-3
    rc, rp = both_loops(seed, q0, v0, t_end=30.0, law=law)
    assert rp.status == "input_singular" and rp.t_event > 0.1, rp.message
    _same_run(rc, rp, seed)
    assert rc.t_event == pytest.approx(rp.t_event, abs=1e-8)
    assert rc.message == rp.message
