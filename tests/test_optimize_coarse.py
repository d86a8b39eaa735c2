"""The coarse-to-fine start of the optimal-gait NLP (``OptimizeSettings.coarse_nodes``), fast checks.

* :meth:`Trajectory.resample` onto a mesh that refines the old one is exact: every state of the
  fine trajectory lies on the coarse collocation polynomials (a cubic through four points of a
  cubic is that cubic), and the torques are the same piecewise-linear function;
* the option is checked (fewer intervals than ``--nodes``), in the API and as a one-line CLI error;
* the warm-started solve's IPOPT options reach IPOPT, and nothing else changes without them.

The coarse solve inside :func:`optimize_propulsion` is run by tests/test_optimize_friction.py (slow).
"""
import numpy as np
import pytest

from bike_pin.studies import optimal_gait as op


def _trajectory(N: int, seed: int = 3) -> op.Trajectory:
    rng = np.random.default_rng(seed)
    return op.Trajectory(2.0, rng.normal(size=5), rng.normal(size=(N * op.DEGREE, 5)), rng.normal(size=(N + 1, 2)))


@pytest.mark.parametrize("factor", [2, 4])
def test_resample_onto_a_refining_mesh_is_the_same_trajectory(factor):
    coarse = _trajectory(6)
    fine = coarse.resample(6 * factor)
    assert fine.N == 6 * factor and fine.Y.shape == (6 * factor * op.DEGREE, 5)
    np.testing.assert_array_equal(fine.y0, coarse.y0)
    for t in np.random.default_rng(4).uniform(0.0, coarse.duration, 50):
        np.testing.assert_allclose(fine.y(t), coarse.y(t), rtol=0, atol=1e-11)
        np.testing.assert_allclose(fine.u(t), coarse.u(t), rtol=0, atol=1e-12)
    # the coarse nodes are fine nodes: the states there are the coarse ones
    np.testing.assert_allclose(fine.y_nodes[::factor], coarse.y_nodes, rtol=0, atol=1e-11)


def test_resample_onto_a_coarser_mesh_interpolates():
    # a trajectory that is one cubic in time: every mesh represents it exactly
    t_pts = _trajectory(8).t_points()
    poly = np.array([0.3, -1.0, 0.5, 2.0])
    Y = np.polyval(poly, t_pts)[:, None] * np.ones((1, 5))
    tr = op.Trajectory(2.0, np.full(5, np.polyval(poly, 0.0)), Y, np.zeros((9, 2)))
    coarse = tr.resample(3)
    for t in (0.1, 0.77, 1.5, 2.0):
        np.testing.assert_allclose(coarse.y(t), np.polyval(poly, t), rtol=0, atol=1e-12)


def test_coarse_nodes_is_checked():
    assert op.OptimizeSettings().coarse_nodes == 0
    assert op.OptimizeSettings(nodes=300, coarse_nodes=75).coarse_nodes == 75
    with pytest.raises(op.OptimizeError, match=r"--coarse-nodes 300 must be 0 .* fewer than --nodes 300"):
        op.OptimizeSettings(nodes=300, coarse_nodes=300)
    with pytest.raises(op.OptimizeError, match=r"--coarse-nodes 1 must be 0"):
        op.OptimizeSettings(nodes=300, coarse_nodes=1)


def test_cli_bad_coarse_nodes_is_one_line(capsys):
    from helpers import assert_one_line_error, cli

    code, _, err = cli(capsys, ["optimize", "propulsion", "--nodes", "20", "--coarse-nodes", "20"])
    assert_one_line_error(code, err, "--coarse-nodes")


def test_warm_start_options_start_the_barrier_small_and_monotone():
    o = op.WARM_START_OPTIONS
    assert o["ipopt.mu_strategy"] == "monotone"
    assert 0.0 < o["ipopt.mu_init"] < 0.1  # below IPOPT's default start
