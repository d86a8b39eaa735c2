r"""Normal and tangential contact forces from the constrained dynamics, solved with the resistance.

Every tree's contact point is its base: the coordinates have no vertical translation there, so
the ground's normal force :math:`N_i` is no multiplier of :math:`A(q)`.  Newton's law for each tree
gives it (z up, Pinocchio's convention :math:`M \ddot q + h = S^T \tau + A^T \lambda + Q`, in which
rows 0-2 of :math:`A` put :math:`+\lambda_{0:3}` on the rear tree at the front-wheel centre and
:math:`-\lambda_{0:3}` on the front tree, and rows 5-8 the horizontal ground forces
:math:`\lambda_{5:9}` on the wheels):

.. math::

   N_f = m_F (a_{F,z} + g) + \lambda_2, \qquad
   N_r = m_R (a_{R,z} + g) - \lambda_2 - F_z,

with :math:`m_T`, :math:`a_T` the mass and the mass-centre acceleration of each tree (the front
tree is the front wheel; the front frame hangs from the rear tree), :math:`F_z` the drag's
vertical component, and the axle-alignment rows 3-4 and the resistance torques free couples that
carry no vertical force.

The resistance depends on :math:`N` (rolling and pivot friction are proportional to it) and
:math:`N` on the accelerations: with the smooth laws of :mod:`bike_pin.dynamics.resistance` the
coupling is linear, so both are solved together, exactly, at every evaluation:

1. :math:`\tilde M \dot v = \tilde B \tau - (\tilde C + \tilde N) + \Gamma^T (Q_0 + Q_n N)`:
   :math:`\dot v` is affine in :math:`(1, \tau, N)`, solved for the :math:`1 + n_\tau + 2` columns
   with one Cholesky factorization;
2. :math:`\ddot q = \Gamma \dot v + c` and the multipliers of the rows of :math:`A`:
   :math:`A^T \lambda = M \ddot q + h - S^T \tau - Q`, whose :math:`k` rows give
   :math:`\lambda = A_k^{-T} (\ldots)_k` (:math:`A_k^{-1}` is already factorized for :math:`\Gamma`);
3. :math:`a_{T,z} = J_{\mathrm{com},T,z}\, \ddot q + a_{T,z}|_{\ddot q = 0}` (Pinocchio's subtree
   centre of mass);
4. the two equations above are :math:`N = n_0 + n_\tau \tau + K N`, so
   :math:`(I - K) N = n_0 + n_\tau \tau`, a 2x2 solve; everything else follows affinely, so
   :math:`\dot v = E + F \tau` and the contact forces :math:`C_0 + C_\tau \tau` stay affine in the
   input (the laws of :mod:`bike_pin.control` use :math:`(E, F)`).

The horizontal ground forces :math:`\lambda_{5:7}` (rear) and :math:`\lambda_{7:9}` (front), world
axes, split into the longitudinal (along the wheel's heading :math:`(\cos\theta_i, \sin\theta_i)`)
and the lateral (to its left) components.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pinocchio as pin

from ..model import BicycleModel, ModelError
from ..util.lazy import lazy_function
from .resistance import ResistanceForces

#: LAPACK ``dposv`` (SciPy's), imported on the first call (the compiled path never calls it).
dposv = lazy_function("scipy.linalg.lapack", "dposv", globals())


#: Rows of the contact-force vector ``C`` (shape (6,)): normal, longitudinal, lateral; rear, front.
CONTACT_ROWS = ("normal_rear", "normal_front", "longitudinal_rear", "longitudinal_front", "lateral_rear",
                "lateral_front")


class ContactForces(NamedTuple):
    """The ground's forces on the wheels at one state [N], each shape (2,) (rear, front).

    Attributes
    ----------
    normal : ndarray, shape (2,)
        Normal (vertical, up) forces ``N``; ``<= 0`` means the wheel would lift off.
    longitudinal : ndarray, shape (2,)
        Horizontal forces along each wheel's heading (positive forward).
    lateral : ndarray, shape (2,)
        Horizontal forces across each wheel's heading (positive to the left).
    """

    normal: np.ndarray
    longitudinal: np.ndarray
    lateral: np.ndarray

    @property
    def tangential(self) -> np.ndarray:
        """``|(longitudinal, lateral)|`` per wheel [N], shape (2,)."""
        return np.hypot(self.longitudinal, self.lateral)

    @property
    def utilization(self) -> np.ndarray:
        """Friction utilization ``|tangential| / normal`` per wheel [-], shape (2,); ``inf`` without load."""
        n = self.normal
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(n > 0.0, self.tangential / np.where(n > 0.0, n, 1.0), np.inf)

    def as_array(self) -> np.ndarray:
        """``[[normal], [longitudinal], [lateral]]``, shape (3, 2)."""
        return np.array([self.normal, self.longitudinal, self.lateral])


def contact_from_affine(C0: np.ndarray, CT: np.ndarray, tau: np.ndarray) -> ContactForces:
    """The contact forces ``C0 + CT tau`` (:data:`CONTACT_ROWS`) as :class:`ContactForces`."""
    c = C0 + CT @ tau
    return ContactForces(c[0:2].copy(), c[2:4].copy(), c[4:6].copy())


def dissipation_rates(C0: np.ndarray, CT: np.ndarray, power: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """Dissipated powers ``(rolling, air, pivot, damping)`` [W] at input ``tau``, shape (4,).

    ``-q_dot . Q_cause``: the rolling and pivot powers are proportional to the normal forces.
    """
    N = C0[:2] + CT[:2] @ tau
    return np.array([-(power[0] * N[0] + power[1] * N[1]), -power[4], -(power[2] * N[0] + power[3] * N[1]),
                     -power[5]])


def subtree_terms(model: BicycleModel, pd_com, qp: np.ndarray, vp: np.ndarray):
    """Masses, vertical mass-centre Jacobian rows and drifts of the two trees (rear, front).

    Returns
    -------
    mass : ndarray, shape (2,)
        [kg].
    J_z : ndarray, shape (2, nq)
        ``d a_z / d q_ddot`` of each tree's mass centre, Pinocchio's order.
    a_z0 : ndarray, shape (2,)
        ``a_z`` at ``q_ddot = 0`` [m/s^2].
    """
    pm = model.pin_model
    roots = (model.joint_ids["x_r"], model.joint_ids["x_f"])
    J_z = np.array([pin.jacobianSubtreeCenterOfMass(pm, pd_com, qp, j)[2] for j in roots])
    pin.centerOfMass(pm, pd_com, qp, vp, np.zeros(model.nq), True)
    mass = np.array([pd_com.mass[j] for j in roots])
    a_z0 = np.array([pd_com.acom[j][2] for j in roots])
    return mass, J_z, a_z0


def solve_with_resistance(model: BicycleModel, qp, G, Ak_inv, c, M, h, M_tilde, bias, B_tilde,
                          forces: ResistanceForces, subtree):
    """Accelerations, contact forces and dissipated powers, affine in the input (module docstring).

    All arrays in Pinocchio's coordinate order.

    Parameters
    ----------
    qp : ndarray, shape (nq,)
    G : ndarray, shape (nq, n_speeds)
        ``Gamma``.
    Ak_inv : ndarray, shape (9, 9)
        ``A_k^{-1}``.
    c, h : ndarray, shape (nq,)
        Constrained acceleration at ``v_dot = 0`` and ``C q_dot + g``.
    M : ndarray, shape (nq, nq)
    M_tilde, bias, B_tilde : ndarray
        Eq. 9's reduced terms.
    forces : ResistanceForces
    subtree : tuple
        :func:`subtree_terms`.

    Returns
    -------
    E : ndarray, shape (n_speeds,)
    F : ndarray, shape (n_speeds, n_tau)
        ``v_dot = E + F tau``.
    C0 : ndarray, shape (6,)
    CT : ndarray, shape (6, n_tau)
        Contact forces ``C0 + CT tau`` (:data:`CONTACT_ROWS`) [N].
    power : ndarray, shape (6,)
        As :class:`ResistanceForces`.
    """
    ns, nt = model.n_speeds, model.n_tau
    g = model.params.gravity
    K = 1 + nt + 2  # columns: constant, the inputs, the two normal forces
    Q0, Qn = forces.Q0, forces.Qn
    rhs = np.empty((ns, K))
    rhs[:, 0] = G.T @ Q0 - bias
    rhs[:, 1:1 + nt] = B_tilde
    rhs[:, 1 + nt:] = G.T @ Qn
    _, Vd, info = dposv(M_tilde, rhs)
    if info != 0:
        raise ModelError(f"reduced mass matrix is not positive definite (LAPACK info {info})")
    Qdd = G @ Vd
    Qdd[:, 0] += c
    # the generalized constraint forces A^T lambda = M q_ddot + h - S^T tau - Q, column by column
    Rc = M @ Qdd
    Rc[:, 0] += h - Q0
    Rc[model.tau_pin, 1 + np.arange(nt)] -= 1.0
    Rc[:, 1 + nt:] -= Qn
    lam = Ak_inv.T @ Rc[model.k_pin]  # (9, K)
    mass, J_z, a_z0 = subtree
    Az = J_z @ Qdd
    Az[:, 0] += a_z0 + g
    Nc = mass[:, None] * Az
    Nc[0] -= lam[2]
    Nc[1] += lam[2]
    Nc[0, 0] -= forces.drag_z
    # N = Nc[:, :1+nt] (1, tau) + Nc[:, 1+nt:] N: solve for N's own affine form
    Kn = Nc[:, 1 + nt:]
    IK = np.eye(2) - Kn
    Naff = np.linalg.solve(IK, Nc[:, :1 + nt])  # (2, 1 + nt)
    Vaff = Vd[:, :1 + nt] + Vd[:, 1 + nt:] @ Naff
    Haff = lam[5:9, :1 + nt] + lam[5:9, 1 + nt:] @ Naff  # world x, y: rear, front
    (_, _, ith, _), (_, _, jth, _) = model.roll_cols
    ct, st = np.cos(qp[ith]), np.sin(qp[ith])
    cf, sf = np.cos(qp[jth]), np.sin(qp[jth])
    C = np.empty((6, 1 + nt))
    C[0:2] = Naff
    C[2] = ct * Haff[0] + st * Haff[1]
    C[3] = cf * Haff[2] + sf * Haff[3]
    C[4] = -st * Haff[0] + ct * Haff[1]
    C[5] = -sf * Haff[2] + cf * Haff[3]
    return Vaff[:, 0].copy(), Vaff[:, 1:].copy(), C[:, 0].copy(), C[:, 1:].copy(), forces.power


__all__ = ["CONTACT_ROWS", "ContactForces", "contact_from_affine", "dissipation_rates", "solve_with_resistance",
           "subtree_terms"]
