"""The friction an optimum needs: contact forces along the collocated trajectory and along its replay.

:func:`trajectory_contact` evaluates the exact contact forces of the NLP
(:func:`~bike_pin.studies.optimal_gait.transcription.contact_function`) at the start and at every
collocation point of a :class:`~bike_pin.studies.optimal_gait.transcription.Trajectory`;
:func:`friction_needs` reduces contact forces sampled in time to what the tyres must supply: the
peak friction utilization ``|tangential| / normal`` and the least normal force per wheel, and
(for a run sampled in time) the fraction of the time above a utilization of 1 and above the
friction coefficient given.
"""
from __future__ import annotations

import numpy as np

from ...model import BicycleModel
from ...simulation.contact import UNLOADED_UTILIZATION, WHEELS
from .transcription import (
    Trajectory,
    casadi_module,
    contact_function,
    dynamics_functions,
    friction_fractions,
    radau_coefficients,
)


def trajectory_contact(model: BicycleModel, traj: Trajectory, functions=None, points: int | None = None):
    """``(t, c)``: times [s] and contact forces [N] at the start and every collocation point.

    ``c`` has shape (n, 3, 2): ``[normal, longitudinal, lateral] x [rear, front]`` (the
    layout of :attr:`bike_pin.simulation.SimulationResult.contact_forces`), from the NLP's own
    contact function at the collocated state and the piecewise-linear torques; ``n = 1 + N d``.
    With ``points`` (:attr:`OptimizeSettings.friction_points
    <bike_pin.studies.optimal_gait.OptimizeSettings>`), at the start and every friction point
    instead (:meth:`Trajectory.t_friction`): the collocated state at the collocation points, the
    collocation polynomial (:meth:`Trajectory.y`) between them.
    """
    ca = casadi_module()
    fns = dynamics_functions(model) if functions is None else functions
    nq = model.nq
    if points is None:
        t = np.concatenate([[0.0], traj.t_points()])
        Y = np.vstack([traj.y0, traj.Y])
    else:
        tau_c, _ = radau_coefficients(traj.degree)
        s = friction_fractions(points, traj.degree)
        t = np.concatenate([[0.0], traj.t_friction(points)])
        rows = [traj.y0]
        for k in range(traj.N):
            for sj in s:
                hit = np.flatnonzero(np.abs(tau_c[1:] - sj) < 1e-14)
                rows.append(traj.Y[k * traj.degree + hit[0]] if hit.size else traj.y((k + sj) * traj.h))
        Y = np.vstack(rows)
    U = np.array([traj.u(ti) for ti in t])
    cf = contact_function(model, fns).map(len(t))
    c = np.asarray(cf(ca.DM(Y[:, :nq].T), ca.DM(Y[:, nq:].T), ca.DM(U.T))).T
    return t, c.reshape(len(t), 3, 2)


def utilization(c: np.ndarray) -> np.ndarray:
    """``|tangential| / normal`` per sample and wheel, shape (n, 2).

    A wheel without load counts as :data:`bike_pin.simulation.contact.UNLOADED_UTILIZATION`.
    """
    normal = c[:, 0, :]
    tangential = np.hypot(c[:, 1, :], c[:, 2, :])
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(normal > 0.0, tangential / np.where(normal > 0.0, normal, 1.0), UNLOADED_UTILIZATION)


def friction_needs(t: np.ndarray, c: np.ndarray, friction: float | None = None, until: float | None = None,
                   fractions: bool = True) -> dict:
    """What the tyres must supply along samples ``(t, c)`` (``c`` as :func:`trajectory_contact`'s).

    Parameters
    ----------
    t : ndarray, shape (n,)
        Sample times [s].
    c : ndarray, shape (n, 3, 2)
        Contact forces [N].
    friction : float, optional
        A friction coefficient: the fraction of the time above it is reported.
    until : float, optional
        Only the samples at or before ``until`` [s].
    fractions : bool
        Report the fractions of the time (samples in time order; each sample counts for the time
        to the next, the last for none).

    Returns
    -------
    dict
        ``peak_utilization`` and ``min_normal_force`` per wheel (``rear``, ``front``) [-], [N];
        with ``fractions``: ``fraction_above_1`` and, with ``friction``, ``fraction_above_friction``
        per wheel (of the time spanned, [-]); ``friction`` as given.
    """
    t = np.asarray(t, dtype=float)
    c = np.asarray(c, dtype=float)
    if until is not None:
        keep = t <= until + 1e-9
        t, c = t[keep], c[keep]
    u = utilization(c)
    out = {"peak_utilization": {w: float(np.max(u[:, i])) for i, w in enumerate(WHEELS)},
           "min_normal_force": {w: float(np.min(c[:, 0, i])) for i, w in enumerate(WHEELS)},
           "friction": friction}
    if fractions:
        dt = np.diff(t)
        span = float(np.sum(dt))

        def frac(limit):
            if span <= 0.0:
                return {w: 0.0 for w in WHEELS}
            return {w: float(np.sum(dt[u[:-1, i] > limit]) / span) for i, w in enumerate(WHEELS)}

        out["fraction_above_1"] = frac(1.0)
        if friction is not None:
            out["fraction_above_friction"] = frac(friction)
    return out


def worst(needs: dict, key: str = "peak_utilization") -> float:
    """The worse wheel of ``needs[key]``: the larger peak utilization, or the smaller normal force."""
    vals = needs[key].values()
    return float(min(vals) if key == "min_normal_force" else max(vals))


__all__ = ["friction_needs", "trajectory_contact", "utilization", "worst"]
