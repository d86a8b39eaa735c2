"""The optimizer's friction constraints between the collocation points (OptimizeSettings.friction_points).

* the fractions of an interval are the Radau points and, with m points per gap, m more evenly inside
  each gap between consecutive points of (0, tau_1, tau_2, tau_3) (with 1: the midpoints);
* the NLP's friction constraint function, evaluated on a known trajectory (a simulated run sampled
  on the collocation grid), equals the contact forces at ``Trajectory.y(t)``, ``Trajectory.u(t)`` of
  those times, in time order: those of the symbolic contact function (``op.contact_function``,
  checked against :func:`bike_pin.contact_forces` in tests/test_optimize_friction.py; the numpy
  route refuses a state off the constraint manifold, and a collocation polynomial between its
  points is one, by its interpolation error).
"""
import numpy as np
import pytest

import bike_pin
from bike_pin import scenarios
from bike_pin.params import get_preset, resolve_resistance
from bike_pin.studies import optimal_gait as op

T, N, MU = 2.0, 4, 0.8


def test_friction_fractions_are_the_radau_points_and_evenly_between():
    tau, _ = op.radau_coefficients(3)
    np.testing.assert_array_equal(op.friction_fractions(0), tau[1:])
    mid = (tau[:-1] + tau[1:]) / 2
    np.testing.assert_allclose(op.friction_fractions(1), np.sort(np.concatenate([tau[1:], mid])), rtol=0, atol=1e-15)
    f2 = op.friction_fractions(2)
    thirds = np.concatenate([tau[:-1] + (tau[1:] - tau[:-1]) / 3, tau[:-1] + 2 * (tau[1:] - tau[:-1]) / 3])
    np.testing.assert_allclose(f2, np.sort(np.concatenate([tau[1:], thirds])), rtol=0, atol=1e-15)
    assert np.all(np.diff(f2) > 0) and f2[-1] == 1.0
    s = op.OptimizeSettings(duration=T, nodes=N, friction=MU, friction_points=1)
    t = op.friction_times(s)
    assert len(t) == 1 + 6 * N + 1 and t[0] == 0.0 and t[-1] == T
    np.testing.assert_allclose(t[1:7], op.friction_fractions(1) * T / N, rtol=0, atol=1e-15)
    with pytest.raises(op.OptimizeError, match="friction_points|friction-points"):
        op.OptimizeSettings(friction_points=op.MAX_FRICTION_POINTS + 1)


@pytest.fixture(scope="module")
def known():
    """A simulated 2 s propulsion run on ``road``, sampled on 4 intervals: the known trajectory."""
    p = get_preset("seed").replace(resistance=resolve_resistance("road"))
    model = bike_pin.build_model(p)
    res, _ = scenarios.run("propulsion", "seed", duration=T + 0.5, switch_time=T, resistance="road")
    traj = op.trajectory_from_run(model, res, T, N, (np.inf, np.inf))
    return p, model, traj


@pytest.mark.parametrize("points", [0, 1, 2])
def test_friction_constraints_are_the_contact_forces_at_the_points_they_name(known, points):
    import casadi as ca

    p, model, traj = known
    settings = op.OptimizeSettings(duration=T, nodes=N, friction=MU, friction_points=points)
    fns = op.dynamics_functions(model)
    ny, nt = model.nq + model.n_speeds, model.n_tau
    Ycol, U = ca.MX.sym("Y", ny, 3 * N), ca.MX.sym("U", nt, N + 1)
    g, lb = op.friction_constraints(model, settings, fns, ca.DM(traj.y0), Ycol, U, compile=False)
    gv = np.asarray(ca.Function("g", [Ycol, U], [g])(traj.Y.T, traj.U.T)).ravel()
    times = op.friction_times(settings)
    m = len(times)
    assert gv.size == lb.size == 4 * m and m == 2 + 3 * (points + 1) * N
    n = gv[:2 * m].reshape(m, 2)
    slack = gv[2 * m:].reshape(m, 2)
    # the reference: the contact forces at the collocation polynomial and the linear torque, point by point
    contact = op.contact_function(model, fns)
    W = p.total_mass * p.gravity
    mu = settings.friction_headroom * MU
    nq = model.nq
    for i, t in enumerate(times[:-1]):  # the last column is T under the handover law's torque
        y = traj.y(t)
        c = np.asarray(contact(y[:nq], y[nq:], traj.u(t))).ravel() / W
        np.testing.assert_allclose(n[i], c[0:2], rtol=0, atol=1e-12)
        want = (mu * c[0:2]) ** 2 - c[2:4] ** 2 - c[4:6] ** 2
        np.testing.assert_allclose(slack[i], want, rtol=0, atol=1e-12)
    # and the points between differ from the collocation points: the forces vary within an interval
    assert np.ptp(n[:-1, 1]) > 1e-3
    # the study's report of the same points: the same forces
    tc, cc = op.trajectory_contact(model, traj, fns, points)
    np.testing.assert_allclose(tc, times[:-1], rtol=0, atol=1e-14)
    np.testing.assert_allclose(cc[:, 0, :] / W, n[:-1], rtol=0, atol=1e-12)
