"""Velocity constraints A(q) (Eq. 2), the null space Gamma(q) (Eq. 3-4) and the drift term (Eq. 7-8).

Rows of ``A(q)`` (shape (9, nq)), all linear in ``q_dot``:

* rows 0-2, ``v_R - v_F``: velocity of the front-wheel centre through the rear
  tree minus through the front tree (time derivative of f1-f3) [m/s];
* rows 3-4: x and z components, in the axes of ``front_axle_R``, of
  ``omega_R - omega_F`` (front frame minus front roll link): the two
  axle directions turn together (f4, f5 differentiated) [rad/s];
* rows 5-6: horizontal velocity of the rear wheel's material point at its contact
  (rolling without slip, the seed's omega_1, omega_2) [m/s];
* rows 7-8: the same for the front wheel (omega_3, omega_4) [m/s].

The contact-point velocity is built from the wheel body's Jacobian,
``v_C = v_centre + omega x (p_C - p_centre)``, so it holds for any tree; for
the seed's coordinates it equals ``x_dot + R psi_dot cos(theta)`` etc.
exactly (a test checks this).

The drift ``A_dot(q, q_dot) q_dot`` is exact: it is assembled from
Pinocchio's frame accelerations at zero joint acceleration (no finite
differences), see :func:`drift`.
"""
from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from .kinematics import LWA, cross
from .model import BicycleData, BicycleModel, ModelError
from .model.contracts import check_data
from .util.lazy import lazy_function

#: LAPACK ``dgesv`` (SciPy's), imported on the first call (the compiled path never calls it).
dgesv = lazy_function("scipy.linalg.lapack", "dgesv", globals())


#: A_k is called singular when an entry of A_k^{-1} [A_d | I] exceeds this
#: (the rows of A have entries of order one: lengths of ~1 m, unit rows, so
#: ``|A_k^{-1}|`` measures the condition number).
SINGULAR_INVERSE = 1e12


class SingularConstraintError(ModelError):
    """A_k(q) is singular: the chosen independent speeds do not parametrize the motion here."""


def fill_constraint_rows(model: BicycleModel, data: BicycleData, qp: np.ndarray = None) -> np.ndarray:
    """Rows of ``A`` in Pinocchio's column order into ``data.A_pin`` (after joint Jacobians and frame placements).

    With ``qp`` (the configuration in Pinocchio's order) the rolling rows 5-8
    take the closed form of the seed's coordinates, ``x_dot + R psi_dot
    cos(theta)`` etc. -- the fast path of the dynamics; without it they are
    built from the wheel Jacobians and the geometric contact point (any tree).
    A test checks that both agree.
    """
    pm, pd = model.pin_model, data.pin_data
    f = model.frame_ids
    p = model.params
    # the fast path keeps its own buffer: its rolling rows have fixed sparsity
    A = data.A_fast if qp is not None else data.A_pin
    JR = pin.getFrameJacobian(pm, pd, f["front_axle_R"], LWA)
    # the hub is fixed on the front roll link (non-spinning: psi_f drops out), so its
    # angular rows are those of the roll link
    JH = pin.getFrameJacobian(pm, pd, f["front_hub"], LWA)
    RR = pd.oMf[f["front_axle_R"]].rotation
    A[0:3] = JR[:3] - JH[:3]
    A[3:5] = RR[:, ::2].T @ (JR[3:] - JH[3:])
    if qp is not None:
        (_, _, ith, ipsi), (_, _, jth, jpsi) = model.roll_cols
        Rr, Rf = p.rear_wheel.radius, p.front_wheel.radius
        # rows 5-8 hold ones at x, y (set once in BicycleData) and these four entries
        A[5, ipsi] = Rr * math.cos(qp[ith])
        A[6, ipsi] = Rr * math.sin(qp[ith])
        A[7, jpsi] = Rf * math.cos(qp[jth])
        A[8, jpsi] = Rf * math.sin(qp[jth])
        return A
    k = 5
    for wheel, roll, radius in (("rear_wheel", "rear_roll", p.rear_wheel.radius),
                                ("front_wheel", "front_roll", p.front_wheel.radius)):
        J = pin.getFrameJacobian(pm, pd, f[wheel], LWA)
        r = -radius * pd.oMf[f[roll]].rotation[:, 2]  # centre -> contact, in the wheel plane
        # horizontal components of v_centre + omega x r
        A[k] = J[0] + r[2] * J[4] - r[1] * J[5]
        A[k + 1] = J[1] + r[0] * J[5] - r[2] * J[3]
        k += 2
    return A


def constraint_matrix(model: BicycleModel, data: BicycleData, q: np.ndarray = None) -> np.ndarray:
    """The velocity-constraint matrix ``A(q)`` of Eq. 2, shape (9, nq), seed column order.

    Parameters
    ----------
    q : ndarray, shape (nq,), optional
        Configuration; if omitted, the kinematics already in ``data`` (from
        :func:`bike_pin.kinematics.update_kinematics`) are used.
    """
    check_data(model, data)
    if q is not None:
        pm, pd = model.pin_model, data.pin_data
        pin.computeJointJacobians(pm, pd, model.to_pin(np.asarray(q, float)))
        pin.updateFramePlacements(pm, pd)
    return fill_constraint_rows(model, data)[:, model.pin_pos].copy()


def solve_k(model: BicycleModel, Ak: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """``A_k^{-1} rhs`` (LAPACK ``dgesv``), shape of ``rhs``.

    Raises
    ------
    SingularConstraintError
        If ``A_k`` is singular: LAPACK finds a zero pivot, or the solution of
        ``[A_d | I]`` has an entry above :data:`SINGULAR_INVERSE`.
    """
    _, _, X, info = dgesv(Ak, rhs)
    big = np.abs(X).max()
    if info != 0 or not big < SINGULAR_INVERSE:
        raise SingularConstraintError(
            f"A_k is singular (|A_k^-1 [A_d | I]| = {big:.3e}, LAPACK info {info}): the speeds "
            f"{model.v_names} do not parametrize the admissible motions at this configuration"
        )
    return X


def null_space(model: BicycleModel, A: np.ndarray) -> np.ndarray:
    """``Gamma`` with ``q_dot = Gamma q_dot_d`` (Eq. 4), shape (nq, n_speeds).

    ``Gamma[k] = -A_k^{-1} A_d``, ``Gamma[d] = I``.

    Raises
    ------
    SingularConstraintError
        If ``A_k`` is singular (see :func:`solve_k`).
    """
    n = model.n_speeds
    X = solve_k(model, A[:, model.idx_k], np.hstack([A[:, model.idx_d], np.eye(9)]))
    G = np.zeros((model.nq, n))
    G[model.idx_k] = -X[:, :n]
    G[model.idx_d] = np.eye(n)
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
    check_data(model, data)
    pm, pd = model.pin_model, data.pin_data
    qp = model.to_pin(np.asarray(q, float))
    vp = model.to_pin(np.asarray(qdot, float))
    pin.forwardKinematics(pm, pd, qp, vp, data.zero_v)
    pin.updateFramePlacements(pm, pd)
    return drift_from_data(model, data)


def drift_from_data(model: BicycleModel, data: BicycleData, qp: np.ndarray = None,
                     vp: np.ndarray = None) -> np.ndarray:
    """Drift from the kinematics of ``(q, q_dot, 0)`` in ``data`` (frame placements of ``q`` current).

    With ``qp, vp`` (Pinocchio's order) the rolling rows take the closed form
    ``d/dt (R psi_dot cos theta) = -R psi_dot theta_dot sin theta`` etc.
    """
    pm, pd = model.pin_model, data.pin_data
    f = model.frame_ids
    p = model.params
    vel = pin.getFrameVelocity
    acc = pin.getFrameClassicalAcceleration
    aR = acc(pm, pd, f["front_axle_R"], LWA)
    aH = acc(pm, pd, f["front_hub"], LWA)  # angular part: that of the front roll link
    wR = vel(pm, pd, f["front_axle_R"], LWA).angular
    wF = vel(pm, pd, f["front_hub"], LWA).angular
    RR = pd.oMf[f["front_axle_R"]].rotation
    out = np.empty(9)
    out[0:3] = aR.linear - aH.linear
    # omega_R x (omega_R - omega_F) = omega_F x omega_R
    out[3:5] = RR[:, ::2].T @ ((aR.angular - aH.angular) - cross(wF, wR))
    if qp is not None:
        (_, _, ith, ipsi), (_, _, jth, jpsi) = model.roll_cols
        w = p.rear_wheel.radius * vp[ipsi] * vp[ith]
        out[5] = -w * math.sin(qp[ith])
        out[6] = w * math.cos(qp[ith])
        w = p.front_wheel.radius * vp[jpsi] * vp[jth]
        out[7] = -w * math.sin(qp[jth])
        out[8] = w * math.cos(qp[jth])
        return out
    k = 5
    for wheel, roll, radius, w_roll in (("rear_wheel", "rear_roll", p.rear_wheel.radius, None),
                                        ("front_wheel", "front_roll", p.front_wheel.radius, wF)):
        a = acc(pm, pd, f[wheel], LWA)
        w = vel(pm, pd, f[wheel], LWA).angular
        if w_roll is None:
            w_roll = vel(pm, pd, f[roll], LWA).angular
        r = -radius * pd.oMf[f[roll]].rotation[:, 2]
        tot = a.linear + cross(a.angular, r) + cross(w, cross(w_roll, r))
        out[k:k + 2] = tot[:2]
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
