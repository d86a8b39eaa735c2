r"""Generalized resistance forces ``Q(q, q_dot, N) = Q0 + N_rear Q_rear + N_front Q_front`` (numpy path).

The laws and their sources are in :mod:`bike_pin.params.resistance`; here each force becomes a
generalized force through the Jacobian of the body it acts on (Pinocchio's joint Jacobians,
world-aligned axes, Pinocchio's column order; :math:`J_{\omega,b}` maps :math:`\dot q` to the
angular velocity of body :math:`b`), and the whole is affine in the normal forces:

.. math::

   Q(q, \dot q, N) = Q_0 + N_r Q_r + N_f Q_f .

1. Rolling resistance and pivot friction are torques on wheel :math:`i` per unit normal force:

   .. math::

      Q_i = J_{\omega,i}^T \left( -C_{rr} R_i
      \tanh\!\left(\frac{\boldsymbol\omega_i \cdot \mathbf a_i}{\varepsilon_r}\right) \mathbf a_i -
      \mu_p r_p c \tanh\!\left(\frac{w_i}{\sqrt{\varepsilon_p^2 + (V_i / l_p)^2}}\right) \mathbf e_z
      \right) .

2. Air drag acts at the drag centre :math:`P`, fixed in the rear frame at the offset
   :math:`\mathbf r` (world axes) from the rear frame's joint origin :math:`O`, whose velocity is
   :math:`\mathbf v_P = J_P \dot q`:

   .. math::

      Q_0 \mathrel{+}= J_P^T \mathbf F, \qquad J_P = J_{v,O} - [\mathbf r]_\times J_{\omega,\gamma},

   with :math:`\mathbf F = -k \lVert\mathbf v_\mathrm{rel}\rVert_\varepsilon \mathbf v_\mathrm{rel}`
   and :math:`[\mathbf r]_\times` the cross-product matrix.
3. Damping acts on the steer and lean coordinates directly, and on each wheel against its spin
   relative to its frame, with the reaction on the frame:

   .. math::

      Q_{0,\delta} \mathrel{-}= c_\delta \dot\delta, \qquad Q_{0,\rho} \mathrel{-}= c_\rho \dot\rho, \qquad
      Q_0 \mathrel{+}= \left(J_{\omega,i} - J_{\omega,\mathrm{frame}(i)}\right)^T (-c_b\, w^b_i\, \mathbf a_i) .

The torques (1, 2) are free vectors: they add no vertical force, so the normal forces see only
the drag's vertical component :math:`F_z`.  Projected onto the independent speeds, :math:`Q`
adds to Eq. 9 the generalized force :math:`\Gamma^T Q`,

.. math::

   \tilde M \dot v + \tilde C + \tilde N = \tilde B \tau + \Gamma^T \left(Q_0 + N_r Q_r + N_f Q_f\right),

whose normal forces are solved together with the accelerations
(:mod:`bike_pin.dynamics.normal_forces`).  The power of each cause is :math:`\dot q \cdot Q_\mathrm{cause}`:
rolling :math:`-C_{rr} R_i N_i \tanh(\cdot)\, \boldsymbol\omega_i \cdot \mathbf a_i` (:math:`-C_{rr} N_i V`
in straight rolling), pivot :math:`-\mu_p r_p c N_i \tanh(\cdot)\, w_i`, drag
:math:`\mathbf F \cdot \mathbf v_P` (with a wind the air may also push), damping
:math:`-c_\delta \dot\delta^2 - c_\rho \dot\rho^2 - c_b \left((w^b_r)^2 + (w^b_f)^2\right)`.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from ..kinematics import LWA
from ..model import BicycleModel
from ..params.resistance import RESISTANCE_VECTOR

#: Index of each named entry of the resistance vector.
R = {name: k for k, name in enumerate(RESISTANCE_VECTOR)}


class ResistanceForces(NamedTuple):
    """The generalized resistance forces at one state, Pinocchio's coordinate order.

    Attributes
    ----------
    Q0 : ndarray, shape (nq,)
        Forces independent of the normal forces: drag and damping [N or N m].
    Qn : ndarray, shape (nq, 2)
        Forces per unit normal force (rear, front): rolling resistance and pivot friction [m or -].
    drag_z : float
        Vertical component of the drag force on the rear tree [N].
    power : ndarray, shape (6,)
        ``[c_roll_rear, c_roll_front, c_pivot_rear, c_pivot_front, P_air, P_damp]``: the rolling
        and pivot powers per unit normal force [W/N] and the drag and damping powers [W].
    """

    Q0: np.ndarray
    Qn: np.ndarray
    drag_z: float
    power: np.ndarray


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def resistance_forces(model: BicycleModel, pd, vp: np.ndarray, r) -> ResistanceForces:
    """The resistance's generalized forces at the kinematics in ``pd``.

    Parameters
    ----------
    model : BicycleModel
    pd : pinocchio.Data
        With the joint Jacobians (``computeJointJacobians``) and the placements of ``q``.
    vp : ndarray, shape (nq,)
        ``q_dot`` in Pinocchio's order.
    r : sequence of float
        The resistance vector (:meth:`bike_pin.params.Resistance.vector`).

    Returns
    -------
    ResistanceForces
    """
    pm = model.pin_model
    j = model.joint_ids
    prm = model.params
    nq = model.nq
    Q0 = np.zeros(nq)
    Qn = np.zeros((nq, 2))
    power = np.zeros(6)
    Jw = {}
    for name in ("psi_r", "gamma", "delta", "psi_f"):
        Jw[name] = pin.getJointJacobian(pm, pd, j[name], LWA)
    # 1-2. rolling resistance and pivot friction, per unit normal force
    crr, arm = r[R["rolling_coefficient"]], r[R["pivot_arm"]]
    for i, (wheel, radius) in enumerate((("psi_r", prm.rear_wheel.radius), ("psi_f", prm.front_wheel.radius))):
        J_ang = Jw[wheel][3:]
        omega = J_ang @ vp
        axle = pd.oMi[j[wheel]].rotation[:, 1]
        spin = float(omega @ axle)
        s = math.tanh(spin / r[R["rolling_smoothing"]])
        torque = (-crr * radius * s) * axle
        yaw = float(omega[2])
        rolling_rate = radius * spin / r[R["pivot_length"]]
        sp = math.tanh(yaw / math.sqrt(r[R["pivot_smoothing"]] ** 2 + rolling_rate * rolling_rate))
        torque[2] -= arm * sp
        Qn[:, i] = J_ang.T @ torque
        power[i] = -crr * radius * s * spin
        power[2 + i] = -arm * sp * yaw
    # 3. air drag at the drag centre P, fixed in the rear frame
    k = r[R["drag_coefficient"]]
    drag_z = 0.0
    if k != 0.0:
        oM = pd.oMi[j["gamma"]]
        arm_P = oM.rotation @ model.drag_offset
        J = Jw["gamma"]
        J_P = J[:3] - _skew(arm_P) @ J[3:]
        v_P = J_P @ vp
        v_rel = v_P - np.array([r[R["wind_x"]], r[R["wind_y"]], 0.0])
        eps = r[R["drag_smoothing"]]
        speed = math.sqrt(float(v_rel @ v_rel) + eps * eps)
        F = (-k * speed) * v_rel
        Q0 += J_P.T @ F
        drag_z = float(F[2])
        power[4] = float(F @ v_P)
    # 4. damping: steer and lean on their coordinates, the bearings on the wheels' relative spins
    tau_pin = model.tau_pin
    for col, name in enumerate(("steer_damping", "lean_damping")[: len(tau_pin)]):
        c = r[R[name]]
        if c != 0.0:
            rate = vp[tau_pin[col]]
            Q0[tau_pin[col]] -= c * rate
            power[5] -= c * rate * rate
    cb = r[R["bearing_damping"]]
    if cb != 0.0:
        for wheel, frame in (("psi_r", "gamma"), ("psi_f", "delta")):
            J_rel = Jw[wheel][3:] - Jw[frame][3:]
            axle = pd.oMi[j[wheel]].rotation[:, 1]
            w = float(axle @ (J_rel @ vp))
            Q0 += J_rel.T @ ((-cb * w) * axle)
            power[5] -= cb * w * w
    return ResistanceForces(Q0, Qn, drag_z, power)


__all__ = ["R", "ResistanceForces", "resistance_forces"]
