"""Reduced nonlinear dynamics (Eq. 5-9) and a KKT cross-check.

Lagrange-d'Alembert (Eq. 5): ``M q_ddot + C(q)[q_dot, q_dot] + N(q) + A^T lambda = tau``.
With ``q_dot = Gamma v`` (``v`` the independent speeds ``q_dot_d``) the
accelerations are ``q_ddot = Gamma v_dot + c`` where ``c`` solves the
acceleration-level constraints ``A c = -A_dot q_dot`` with ``c_d = 0``
(Eq. 7-8: ``c_k = -A_k^{-1} A_dot q_dot``).  Pre-multiplying by
``Gamma^T`` removes the multipliers (Eq. 9)::

    M~ v_dot + C~ + N~ = tau~,
    M~ = Gamma^T M Gamma,  C~ = Gamma^T (C q_dot + M c),
    N~ = Gamma^T g(q),     tau~ = Gamma^T S^T tau = B~ tau,

``S^T`` placing ``(tau_delta, tau_rho)`` on the ``delta``, ``rho`` rows.
Pinocchio supplies ``M`` (CRBA), ``C q_dot + g`` (RNEA with zero
acceleration) and ``g`` (generalized gravity).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .kinematics import update_kinematics
from .model import BicycleData, BicycleModel, ModelError
from .nullspace import _drift_from_data, constraint_matrix, null_space


@dataclass
class ReducedTerms:
    """One evaluation of the reduced dynamics at ``(q, v)``.

    Attributes
    ----------
    q : ndarray, shape (nq,)
    v : ndarray, shape (n_speeds,)
        Independent speeds ``(phi_r_dot, psi_r_dot, delta_dot[, rho_dot])``.
    A : ndarray, shape (9, nq)
    Gamma : ndarray, shape (nq, n_speeds)
    qdot : ndarray, shape (nq,)
        ``Gamma v``.
    c : ndarray, shape (nq,)
        Acceleration at ``v_dot = 0`` required by the constraints.
    M : ndarray, shape (nq, nq)
        Full mass matrix [kg, kg m, kg m^2].
    h : ndarray, shape (nq,)
        Bias ``C q_dot + g`` of the unconstrained trees.
    M_tilde : ndarray, shape (n_speeds, n_speeds)
    C_tilde : ndarray, shape (n_speeds,)
        ``Gamma^T (C q_dot + M c)``, quadratic in ``v``.
    N_tilde : ndarray, shape (n_speeds,)
        ``Gamma^T g(q)``, gravity.
    B_tilde : ndarray, shape (n_speeds, n_tau)
        ``Gamma^T S^T``.
    """

    q: np.ndarray
    v: np.ndarray
    A: np.ndarray
    Gamma: np.ndarray
    qdot: np.ndarray
    c: np.ndarray
    M: np.ndarray
    h: np.ndarray
    M_tilde: np.ndarray
    C_tilde: np.ndarray
    N_tilde: np.ndarray
    B_tilde: np.ndarray
    drift: np.ndarray

    def accelerations(self, tau: np.ndarray) -> np.ndarray:
        """``v_dot`` for inputs ``tau``, shape (n_speeds,)."""
        return np.linalg.solve(self.M_tilde, self.B_tilde @ tau - self.C_tilde - self.N_tilde)

    def affine(self):
        """``(E, F)`` with ``v_dot = E + F tau`` (Eq. 11, 15), shapes (n_speeds,), (n_speeds, n_tau)."""
        rhs = np.column_stack([-(self.C_tilde + self.N_tilde), self.B_tilde])
        sol = np.linalg.solve(self.M_tilde, rhs)
        return sol[:, 0], sol[:, 1:]


def _check_state(model: BicycleModel, q, v, tau=None):
    q = np.asarray(q, dtype=float)
    v = np.asarray(v, dtype=float)
    if q.shape != (model.nq,):
        raise ModelError(f"q must have shape ({model.nq},), got {q.shape}")
    if v.shape != (model.n_speeds,):
        raise ModelError(f"v must have shape ({model.n_speeds},) = {model.v_names}, got {v.shape}")
    if tau is not None:
        tau = np.asarray(tau, dtype=float)
        if tau.shape != (model.n_tau,):
            raise ModelError(f"tau must have shape ({model.n_tau},) = {model.tau_names}, got {tau.shape}")
    return q, v, tau


def reduced_terms(model: BicycleModel, data: BicycleData, q: np.ndarray, v: np.ndarray) -> ReducedTerms:
    """Evaluate ``M~, C~, N~, B~`` of Eq. 9 at an admissible ``q`` and speeds ``v``.

    Parameters
    ----------
    q : ndarray, shape (nq,)
        Admissible configuration (holonomic constraints satisfied), seed order.
    v : ndarray, shape (n_speeds,)
        Independent speeds [rad/s].

    Returns
    -------
    ReducedTerms
        Also stored in ``data.terms`` for reuse by controllers.
    """
    q, v, _ = _check_state(model, q, v)
    pm, pd = model.pin_model, data.pin_data
    qp = model.to_pin(q)
    # kinematics at (q, 0, 0) for the Jacobians, then A and Gamma
    pin.computeJointJacobians(pm, pd, qp)
    pin.updateFramePlacements(pm, pd)
    A = constraint_matrix(model, data)
    G = null_space(model, A)
    qdot = G @ v
    vp = qdot[model.seed_of_pin]
    # second-order kinematics with zero acceleration -> exact drift
    pin.forwardKinematics(pm, pd, qp, vp, data.zero_v)
    pin.updateFramePlacements(pm, pd)
    dr = _drift_from_data(model, data)
    c = np.zeros(model.nq)
    c[model.idx_k] = -np.linalg.solve(A[:, model.idx_k], dr)
    pos = model.pin_pos
    Mp = pin.crba(pm, pd, qp)
    Mp = np.triu(Mp) + np.triu(Mp, 1).T
    M = Mp[np.ix_(pos, pos)]
    h = pin.nonLinearEffects(pm, pd, qp, vp)[pos]
    g = pin.computeGeneralizedGravity(pm, pd, qp)[pos]
    GT = G.T
    Mt = GT @ M @ G
    Ct = GT @ (h - g + M @ c)
    Nt = GT @ g
    Bt = G[model.idx_tau].T
    terms = ReducedTerms(q=q, v=v, A=A, Gamma=G, qdot=qdot, c=c, M=M, h=h, M_tilde=Mt,
                         C_tilde=Ct, N_tilde=Nt, B_tilde=Bt, drift=dr)
    data.terms = terms
    return terms


def forward_dynamics(model: BicycleModel, data: BicycleData, q: np.ndarray, v: np.ndarray,
                     tau: np.ndarray) -> np.ndarray:
    """Accelerations of the independent speeds, ``v_dot = f(q, v, tau)`` (Eq. 9).

    Parameters
    ----------
    q : ndarray, shape (nq,)
        Admissible configuration, seed order [m, rad].
    v : ndarray, shape (n_speeds,)
        ``(phi_r_dot, psi_r_dot, delta_dot[, rho_dot])`` [rad/s].
    tau : ndarray, shape (n_tau,)
        ``(tau_delta[, tau_rho])`` [N m].

    Returns
    -------
    ndarray, shape (n_speeds,)
        [rad/s^2].
    """
    _, _, tau = _check_state(model, q, v, tau)
    return reduced_terms(model, data, q, v).accelerations(tau)


def kkt_forward_dynamics(model: BicycleModel, data: BicycleData, q: np.ndarray, v: np.ndarray,
                         tau: np.ndarray):
    """Second route: the constrained dynamics with Lagrange multipliers.

    Solves ``M q_ddot + h = S^T tau + A^T lambda``, ``A q_ddot = -A_dot q_dot``
    with Pinocchio's ``forwardDynamics`` (its own KKT factorization), in
    Pinocchio's coordinate order.  Shares only ``A`` and the drift with the
    null-space route.

    Returns
    -------
    q_ddot : ndarray, shape (nq,)
        Seed order.
    lam : ndarray, shape (9,)
        Constraint forces conjugate to the rows of ``A`` [N, N m].
    """
    q, v, tau = _check_state(model, q, v, tau)
    pm, pd = model.pin_model, data.pin_data
    qp = model.to_pin(q)
    update_kinematics(model, data, q)
    A = constraint_matrix(model, data)
    G = null_space(model, A)
    qdot = G @ v
    vp = qdot[model.seed_of_pin]
    pin.forwardKinematics(pm, pd, qp, vp, data.zero_v)
    pin.updateFramePlacements(pm, pd)
    dr = _drift_from_data(model, data)
    tau_full = np.zeros(model.nq)
    tau_full[model.idx_tau] = tau
    Ap = A[:, model.seed_of_pin]
    ddq_p = pin.forwardDynamics(pm, pd, qp, vp, tau_full[model.seed_of_pin], Ap, dr, 0.0)
    lam = np.array(pd.lambda_c).copy()
    return np.asarray(ddq_p)[model.pin_pos], lam


def energy(model: BicycleModel, data: BicycleData, q: np.ndarray, qdot: np.ndarray) -> float:
    """Total mechanical energy ``T + V`` [J], potential zero at ``z = 0``."""
    pm, pd = model.pin_model, data.pin_data
    qp = model.to_pin(np.asarray(q, float))
    vp = model.to_pin(np.asarray(qdot, float))
    T = pin.computeKineticEnergy(pm, pd, qp, vp)
    V = pin.computePotentialEnergy(pm, pd, qp)
    return float(T + V)
