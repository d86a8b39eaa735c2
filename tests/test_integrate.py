"""The simulator's arguments and faults: statuses, never exceptions; saved runs checked; long runs exact."""
import json
import signal

import numpy as np
import pytest
from helpers import free_run


@pytest.fixture(scope="module")
def seed():
    from bike_pin import build_model

    return build_model("seed")


def test_api_simulate_arguments(seed):
    from bike_pin.kinematics import reference_configuration
    from bike_pin.simulation import Segment, SimulationError, simulate

    q0, v0 = reference_configuration(seed), np.zeros(seed.n_speeds)
    bad = [
        (dict(t_end=-1.0), "t_end must be in"),
        (dict(t_end=float("nan")), "t_end must be in"),
        (dict(t_end=1.0, rtol=0.0), "rtol must be in"),
        (dict(t_end=1.0, rtol=1e-20), "SciPy's floor"),
        (dict(t_end=1.0, atol=0.0), "atol must be in"),
        (dict(t_end=1.0, max_step=0.0), "max_step must be in"),
        (dict(t_end=1.0, dt_out=0.0), "dt_out must be in"),
        (dict(t_end=1.0, fall_angle=0.0), "fall_angle must be in"),
        (dict(t_end=1e6, dt_out=1e-3), "samples"),
        (dict(t_end=1.0, method="Euler"), "unknown integrator 'Euler'; valid: DOP853"),
        (dict(t_end=1.0, segments=[Segment(1.0)]), "not both"),
        (dict(segments=[]), "segments is empty"),
        (dict(segments=[Segment(1.0, law="x")]), "is not callable"),
        (dict(t_end=1.0, progress="x"), "progress must be callable"),
    ]
    for kw, match in bad:
        with pytest.raises(SimulationError, match=match):
            simulate(seed, q0, v0, **kw)
    with pytest.raises(SimulationError, match=r"q0 must have shape \(13,\)"):
        simulate(seed, q0[:5], v0, 1.0)
    with pytest.raises(SimulationError, match="initial state must be finite"):
        simulate(seed, q0, v0 * np.nan, 1.0)


def test_load_rejects_inconsistent_files(tmp_path, run_file):
    from bike_pin.simulation import ResultFileError, SimulationResult

    with np.load(run_file) as z:
        arrays = {k: z[k] for k in z.files}
    changes = [
        ("q", lambda a: a[:, :3], r"q must have shape"),
        ("energy", lambda a: a[:-1], r"energy must have shape"),
        ("tau", lambda a: a[:, None], r"tau must have shape"),
        ("info", lambda a: np.array(json.dumps({"status": "finished"})), "lacks"),
    ]
    for key, change, match in changes:
        bad = dict(arrays)
        bad[key] = change(arrays[key])
        f = tmp_path / f"bad_{key}.npz"
        np.savez(f, **bad)
        with pytest.raises(ResultFileError, match=match):
            SimulationResult.load(f)


# ---------------------------------------------------------------------------
# faults inside a run: statuses, never exceptions
def test_integrator_exception_becomes_failed_status(seed):
    from bike_pin.simulation import Segment

    calls = []

    def law(t, q, v, terms):
        calls.append(t)
        if t > 0.05:
            raise RuntimeError("actuator on fire")
        return np.zeros(2)

    r = free_run(seed, segments=[Segment(0.5, law, "hot")])
    assert r.status == "failed" and not r.success
    assert "RuntimeError: actuator on fire" in r.message and "segment 'hot'" in r.message
    assert r.rhs_evaluations > 0 and r.segments[-1][0] == "hot"
    assert 0.0 < r.t[-1] <= 0.05 + 1e-9 and max(calls) > 0.05  # samples stop before the failure

    for bad_tau, what in ((lambda t: np.zeros(3), "shape"), (lambda t: np.full(2, np.nan), "")):
        r = free_run(seed, t_end=0.3, law=lambda t, q, v, terms, f=bad_tau: f(t))
        assert r.status == "failed", (what, r.status, r.message)


def test_interrupts_keep_the_run_with_segment_and_count(seed):
    from bike_pin.simulation import Interrupted, Segment

    def stop_at(t_stop, exc):
        def progress(t, t_end):
            if t > t_stop:
                raise exc
        return progress

    segs = [Segment(0.2, None, "first"), Segment(1.0, None, "second")]
    r = free_run(seed, segments=segs, progress=stop_at(0.5, KeyboardInterrupt()))
    assert r.status == "interrupted" and "SIGINT" in r.message and "segment 'second'" in r.message
    assert [s[0] for s in r.segments] == ["first", "second"]
    assert r.segments[-1][2] == pytest.approx(r.t_event, abs=0.011) and 0.5 < r.t[-1] < 1.0
    first = free_run(seed, t_end=0.2)
    assert r.rhs_evaluations > first.rhs_evaluations  # the running segment's evaluations are counted
    r = free_run(seed, t_end=1.0, progress=stop_at(0.1, Interrupted(signal.SIGTERM)))
    assert r.status == "interrupted" and "SIGTERM" in r.message and r.rhs_evaluations > 0


# ---------------------------------------------------------------------------
# long runs far from the origin (issue 13, item 7)
def test_closure_is_translation_invariant(models):
    from bike_pin.kinematics import complete_configuration, holonomic_residual

    m = models["meijaard2007"]
    d = m.create_data()
    q = complete_configuration(m, d, theta_r=0.3, phi_r=0.1, delta=0.2)
    r0 = holonomic_residual(m, d, q)
    for far in (4.7e3, 1e5):
        qf = q.copy()
        for k in ("x_r", "x_f"):
            qf[m.idx[k]] += far
        for k in ("y_r", "y_f"):
            qf[m.idx[k]] -= far
        # the only difference left is the rounding of the shifted coordinates themselves
        assert np.max(np.abs(holonomic_residual(m, d, qf) - r0)) <= np.spacing(far)


@pytest.mark.slow
def test_1000_s_run_keeps_the_closure_exact():
    """Unforced 1000 s at 4.6 m/s: 4.5 km from the origin, the holonomic residual stays <= 1e-12."""
    from bike_pin import build_model
    from bike_pin.kinematics import reference_configuration
    from bike_pin.simulation import simulate

    m = build_model("meijaard2007")
    v0 = np.array([0.5, -4.6 / m.params.rear_wheel.radius, 0.0])
    r = simulate(m, reference_configuration(m), v0, 1000.0, dt_out=0.5)
    assert r.status == "finished"
    assert np.hypot(r.coord("x_r")[-1], r.coord("y_r")[-1]) > 4000.0
    assert np.max(r.holonomic_residual) <= 1e-12
