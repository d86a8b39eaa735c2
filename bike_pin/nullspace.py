"""Velocity constraints A(q) (Eq. 2), the null space Gamma(q) (Eq. 3-4) and the drift term (Eq. 7-8).

Rows of ``A(q)`` (shape (9, nq)), all linear in ``q_dot``:

0-2. ``v_R - v_F``: velocity of the front-wheel centre through the rear
     tree minus through the front tree (time derivative of f1-f3) [m/s];
3-4. x and z components, in the axes of ``front_axle_R``, of
     ``omega_R - omega_F`` (front frame minus front roll link): the two
     axle directions turn together (f4, f5 differentiated) [rad/s];
5-6. horizontal velocity of the rear wheel's material point at its contact
     (rolling without slip, the seed's omega_1, omega_2) [m/s];
7-8. the same for the front wheel (omega_3, omega_4) [m/s].

The contact-point velocity is built from the wheel body's Jacobian,
``v_C = v_centre + omega x (p_C - p_centre)``, so it holds for any tree; for
the seed's coordinates it equals ``x_dot + R psi_dot cos(theta)`` etc.
exactly (a test checks this).

The drift ``A_dot(q, q_dot) q_dot`` is exact: it is assembled from
Pinocchio's frame accelerations at zero joint acceleration (no finite
differences), see :func:`drift`.
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin

from .kinematics import LWA, _cross, _skew, frame_jacobian, placement
from .model import BicycleData, BicycleModel, ModelError

#: A_k is called singular when |det A_k| / prod(row norms) (Hadamard's
#: ratio, 1 for orthogonal rows, 0 for dependent ones) falls below this.
SINGULAR_RATIO = 1e-12


class SingularConstraintError(ModelError):
    """A_k(q) is singular: the chosen independent speeds do not parametrize the motion here."""


def _contact_lever(model: BicycleModel, data: BicycleData, wheel: str, roll: str, radius: float):
    """Vector from the wheel centre to the geometric contact point, world [m]."""
    oW = placement(model, data, wheel)
    up = placement(model, data, roll).rotation[:, 2]  # in the wheel plane, perpendicular to the axle
    return -radius * up, oW


def constraint_matrix(model: BicycleModel, data: BicycleData, q: np.ndarray = None) -> np.ndarray:
    """The velocity-constraint matrix ``A(q)`` of Eq. 2, shape (9, nq), seed column order.

    Parameters
    ----------
    q : ndarray, shape (nq,), optional
        Configuration; if omitted, the kinematics already in ``data`` (from
        :func:`bike_pin.kinematics.update_kinematics`) are used.
    """
    if q is not None:
        pm, pd = model.pin_model, data.pin_data
        pin.computeJointJacobians(pm, pd, model.to_pin(np.asarray(q, float)))
        pin.updateFramePlacements(pm, pd)
    p = model.params
    JR = frame_jacobian(model, data, "front_axle_R")
    JF = frame_jacobian(model, data, "front_roll")  # non-spinning: psi_f drops out
    JF_hub = frame_jacobian(model, data, "front_hub")
    RR = placement(model, data, "front_axle_R").rotation
    rows = [JR[:3] - JF_hub[:3], (RR.T @ (JR[3:] - JF[3:]))[[0, 2]]]
    for wheel, roll, radius in (("rear_wheel", "rear_roll", p.rear_wheel.radius),
                                ("front_wheel", "front_roll", p.front_wheel.radius)):
        J = frame_jacobian(model, data, wheel)
        r, _ = _contact_lever(model, data, wheel, roll, radius)
        Jc = J[:3] - _skew(r) @ J[3:]
        rows.append(Jc[:2])
    return np.vstack(rows)


def null_space(model: BicycleModel, A: np.ndarray) -> np.ndarray:
    """``Gamma`` with ``q_dot = Gamma q_dot_d`` (Eq. 4), shape (nq, n_speeds).

    ``Gamma[k] = -A_k^{-1} A_d``, ``Gamma[d] = I``.

    Raises
    ------
    SingularConstraintError
        If ``A_k`` is singular (Hadamard ratio below :data:`SINGULAR_RATIO`).
    """
    Ak = A[:, model.idx_k]
    Ad = A[:, model.idx_d]
    ratio = abs(np.linalg.det(Ak)) / max(float(np.prod(np.linalg.norm(Ak, axis=1))), 1e-300)
    if not ratio > SINGULAR_RATIO:
        raise SingularConstraintError(
            f"A_k is singular (Hadamard ratio {ratio:.3e} < {SINGULAR_RATIO:.0e}): the speeds "
            f"{model.v_names} do not parametrize the admissible motions at this configuration"
        )
    G = np.zeros((model.nq, model.n_speeds))
    G[model.idx_k] = -np.linalg.solve(Ak, Ad)
    G[model.idx_d] = np.eye(model.n_speeds)
    return G


def gamma(model: BicycleModel, data: BicycleData, q: np.ndarray) -> np.ndarray:
    """``Gamma(q)``, shape (nq, n_speeds): the admissible velocities are its column span."""
    return null_space(model, constraint_matrix(model, data, q))


def drift(model: BicycleModel, data: BicycleData, q: np.ndarray, qdot: np.ndarray) -> np.ndarray:
    """The drift ``A_dot(q, q_dot) q_dot``, shape (9,), so that ``A q_ddot + drift = 0``.

    Exact: Pinocchio's forward kinematics with ``q_ddot = 0`` give each
    frame's acceleration, and the rows follow by differentiating the rows of
    :func:`constraint_matrix` in time:

    1. centre rows: classical accelerations ``a_R - a_F``;
    2. axle rows: ``S R_R^T [(alpha_R - alpha_F) - omega_R x (omega_R - omega_F)]``
       (from ``d/dt R_R^T = -R_R^T [omega_R]x``);
    3. contact rows: ``S [a_c + alpha x r + omega x (omega_roll x r)]`` with
       ``r = -R e_up`` fixed in the roll link, so ``r_dot = omega_roll x r``.

    Leaves ``data`` with the kinematics of ``(q, q_dot, 0)``.
    """
    pm, pd = model.pin_model, data.pin_data
    qp = model.to_pin(np.asarray(q, float))
    vp = model.to_pin(np.asarray(qdot, float))
    pin.forwardKinematics(pm, pd, qp, vp, data.zero_v)
    pin.updateFramePlacements(pm, pd)
    return _drift_from_data(model, data)


def _frame_motion(model, data, frame):
    fid = model.frame_ids[frame]
    pm, pd = model.pin_model, data.pin_data
    v = pin.getFrameVelocity(pm, pd, fid, LWA)
    a = pin.getFrameClassicalAcceleration(pm, pd, fid, LWA)
    return v.angular, a.linear, a.angular


def _drift_from_data(model: BicycleModel, data: BicycleData) -> np.ndarray:
    p = model.params
    wR, aR, alR = _frame_motion(model, data, "front_axle_R")
    wF, _, alF = _frame_motion(model, data, "front_roll")
    _, aH, _ = _frame_motion(model, data, "front_hub")
    RR = placement(model, data, "front_axle_R").rotation
    out = np.empty(9)
    out[0:3] = aR - aH
    out[3:5] = (RR.T @ ((alR - alF) - _cross(wR, wR - wF)))[[0, 2]]
    k = 5
    for wheel, roll, radius in (("rear_wheel", "rear_roll", p.rear_wheel.radius),
                                ("front_wheel", "front_roll", p.front_wheel.radius)):
        w, a, al = _frame_motion(model, data, wheel)
        w_roll, _, _ = _frame_motion(model, data, roll)
        r, _ = _contact_lever(model, data, wheel, roll, radius)
        acc = a + _cross(al, r) + _cross(w, _cross(w_roll, r))
        out[k:k + 2] = acc[:2]
        k += 2
    return out


def constraint_residuals(model: BicycleModel, data: BicycleData, q: np.ndarray, qdot: np.ndarray):
    """Holonomic and nonholonomic residuals of a state.

    Returns
    -------
    holonomic : ndarray, shape (5,)
        ``f(q)`` [m, -].
    nonholonomic : ndarray, shape (4,)
        Contact-point slip velocities, rows 5-8 of ``A(q) q_dot`` [m/s].
    """
    from .kinematics import holonomic_residual

    A = constraint_matrix(model, data, q)
    h = holonomic_residual(model, data, q, update=False)
    return h, (A @ np.asarray(qdot, float))[5:]
