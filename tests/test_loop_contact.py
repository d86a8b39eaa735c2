"""The compiled closed loop with resistance, lift_off and skid, against the Python loop (the reference).

The compiled loop integrates the dynamics with resistance (the generated ``bp_dstep`` with the
resistance vector as an input) with the dissipated energies, and locates the contact events of
:class:`bike_pin.simulation.contact.ContactWatch` in C: a wheel's normal force reaching 0
(``lift_off``) and, with a friction coefficient, a tyre needing more (``skid``).  Same run, same
end: final speed within 1e-8 relative, event time to the integrator's tolerance.
"""
import os

import numpy as np
import pytest
from helpers import both_loops, propulsion_schedule

from bike_pin import build_model, scenarios
from bike_pin.kinematics import reference_configuration
from bike_pin.scenarios.options import PropulsionOptions
from bike_pin.scenarios.resistance import scenario_model
from bike_pin.simulation import simulate

pytestmark = pytest.mark.skipif(os.environ.get("BIKE_PIN_BACKEND") == "numpy", reason="compiled backend only")


def _model(name, **kw):
    m = scenario_model(name, PropulsionOptions.from_mapping(kw))
    if m.compiled is None:
        pytest.skip("no compiled backend")
    return m


def _agree(rc, rp, model):
    assert rc.meta["loop"] == "compiled" and "loop" not in rp.meta
    assert rc.status == rp.status, (rc.message, rp.message)
    assert rc.message == rp.message
    assert rc.t.shape == rp.t.shape
    np.testing.assert_allclose(rc.t, rp.t, rtol=0, atol=1e-8)  # the last sample: the event time
    if rp.t_event is not None:
        assert rc.t_event == pytest.approx(rp.t_event, abs=1e-8)
    Vc, Vp = model.forward_speed(rc.v[-1]), model.forward_speed(rp.v[-1])
    assert abs(Vc - Vp) <= 1e-8 * max(abs(Vp), 1e-3)
    f = np.max(np.abs(rp.contact_forces))
    np.testing.assert_allclose(rc.contact_forces, rp.contact_forces, rtol=0, atol=1e-9 * f)
    d = max(np.max(np.abs(rp.dissipation)), 1e-12)
    np.testing.assert_allclose(rc.dissipation, rp.dissipation, rtol=0, atol=1e-9 * d)
    np.testing.assert_allclose(rc.work, rp.work, rtol=0, atol=1e-9 * max(np.max(np.abs(rp.work)), 1.0))


def test_propulsion_with_road_resistance_is_the_python_loop_s():
    m = _model("seed", resistance="road")
    assert m.dissipative
    q0, v0, segs, _ = propulsion_schedule(m)
    rc, rp = both_loops(m, q0, v0, segments=segs)
    _agree(rc, rp, m)
    assert rc.rhs_evaluations == rp.rhs_evaluations  # DOP853 bit for bit: the same steps
    # the resistance took energy in both, by cause, and the energy balance closes in the compiled run
    assert np.all(rc.dissipation[-1] >= 0.0) and rc.dissipation[-1].sum() > 0.0
    balance = rc.energy - rc.energy[0] + rc.dissipation.sum(1) - rc.work
    assert np.max(np.abs(balance)) < 1e-6


def test_scenario_with_resistance_runs_on_the_compiled_loop():
    res, s = scenarios.run("propulsion", "seed", resistance="road", duration=3.0, switch_time=2.0)
    assert res.meta["loop"] == "compiled"
    assert s["dissipated_energy"] > 0.0


def test_free_run_lift_off_located_at_the_same_time():
    # the benchmark bicycle at 2 m/s, unforced: it capsizes and its rear wheel unloads at 0.89 s
    m = build_model("meijaard2007")
    if m.compiled is None:
        pytest.skip("no compiled backend")
    v0 = m.upright_speeds(2.0)
    v0[m.v_names.index("phi_r")] = 0.5
    rc, rp = both_loops(m, reference_configuration(m), v0, t_end=5.0)
    assert rp.status == "lift_off" and 0.1 < rp.t_event < 5.0, rp.message
    _agree(rc, rp, m)
    # unforced: the same right-hand side in both loops, to the round-off of their Cholesky solves (the same
    # doubles with some OpenBLAS kernels; 2.5e-13 apart with OPENBLAS_CORETYPE=Haswell)
    np.testing.assert_allclose(rc.q, rp.q, rtol=0, atol=1e-12)


@pytest.mark.parametrize("resistance", [None, "road"])
def test_skid_located_at_the_same_time(resistance):
    # the seed falling from 2 m/s: the tyres' friction utilization grows past 0.8 before it falls
    m = _model("seed", resistance=resistance)
    v0 = m.upright_speeds(2.0)
    v0[m.v_names.index("phi_r")] = 0.5
    rc, rp = both_loops(m, reference_configuration(m), v0, t_end=5.0, friction=0.8)
    assert rp.status == "skid" and 0.1 < rp.t_event < 5.0, rp.message
    _agree(rc, rp, m)
    # without a friction limit the same run goes on past that time
    r = simulate(m, reference_configuration(m), v0, t_end=5.0, loop="compiled")
    assert r.status != "skid" and r.t[-1] > rp.t_event


def test_stopped_at_the_start_by_skid():
    # the propulsion's initial kick needs a front utilization of 1.3: friction 0.3 ends it at t = 0
    m = _model("seed")
    q0, v0, segs, _ = propulsion_schedule(m)
    rc, rp = both_loops(m, q0, v0, segments=segs, friction=0.3)
    assert rc.status == rp.status == "skid" and rc.t_event == rp.t_event == 0.0
    assert rc.message == rp.message
