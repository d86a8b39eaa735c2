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

Resistance: a model whose parameters carry a non-zero resistance (``model.dissipative``) adds
the generalized resistance forces of :mod:`bike_pin.dynamics.resistance` and solves the normal
forces with them (:mod:`bike_pin.dynamics.normal_forces`); its ``(E, F)`` include them.  A
conservative model takes exactly the code path above (the seed's model, bit for bit).

Backends: the functions here are the readable reference (numpy glue over
Pinocchio's Python bindings).  A model built with the compiled backend
(``model.compiled``, see :mod:`bike_pin.compiled`) evaluates the same math
in generated C: :func:`reduced_terms`, :func:`bike_pin.dynamics.energy`,
:func:`projected_state` and :func:`rhs_jacobian` dispatch to it, so the
layers above never branch on the backend.
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..kinematics import closure_coordinates, holonomic_residual, project_configuration_unchecked
from ..model import BicycleData, BicycleModel, ModelError
from ..model.contracts import check_model, check_state, check_tau, raise_unless_admissible
from ..nullspace import drift_from_data, fill_constraint_rows, solve_k
from ..util.lazy import lazy_function
from .normal_forces import ContactForces, contact_from_affine, dissipation_rates, solve_with_resistance, subtree_terms
from .resistance import ResistanceForces, resistance_forces

#: LAPACK ``dposv`` (SciPy's), imported on the first call (the compiled path never calls it).
dposv = lazy_function("scipy.linalg.lapack", "dposv", globals())


class ReducedTerms:
    """One evaluation of the reduced dynamics at ``(q, v)``.

    Attributes
    ----------
    q : ndarray, shape (nq,)
    v : ndarray, shape (n_speeds,)
        Independent speeds ``(phi_r_dot, psi_r_dot, delta_dot[, rho_dot])``.
    qdot : ndarray, shape (nq,)
        ``Gamma v`` (seed order).
    M_tilde : ndarray, shape (n_speeds, n_speeds)
        ``Gamma^T M Gamma``.
    bias_tilde : ndarray, shape (n_speeds,)
        ``C~ + N~ = Gamma^T (h + M c)``.
    B_tilde : ndarray, shape (n_speeds, n_tau)
        ``Gamma^T S^T``.
    A, Gamma, c, M, h, drift : ndarray
        Seed-ordered ``A (9, nq)``, ``Gamma (nq, n)``, the constrained
        acceleration at ``v_dot = 0`` ``c (nq,)``, the tree mass matrix
        ``M (nq, nq)``, bias ``h = C q_dot + g (nq,)`` and ``A_dot q_dot (9,)``
        (computed on first access from the Pinocchio-ordered arrays).
    C_tilde, N_tilde : ndarray, shape (n_speeds,)
        Velocity (quadratic) and gravity parts of ``bias_tilde``; ``N~``
        costs one extra Pinocchio call on first access.

    ``M_tilde``, ``bias_tilde``, ``C_tilde`` and ``N_tilde`` are the conservative terms of Eq. 9
    (as the linearization of Eq. 10 uses them); with resistance, ``affine()``,
    ``accelerations()`` and ``derivative()`` include it, and ``contact(tau)`` gives the contact
    forces of every model.
    """

    __slots__ = ("model", "q", "v", "qdot", "M_tilde", "bias_tilde", "B_tilde", "_A_pin", "_G_pin",
                 "_c_pin", "_M_pin", "_h_pin", "_drift", "_qp", "_vp", "_N_tilde", "_EF", "_Ak_inv", "_contact",
                 "_power")

    def __init__(self, model, q, v, qp, vp, A_pin, G_pin, c_pin, M_pin, h_pin, drift, M_tilde, bias_tilde,
                 B_tilde, Ak_inv=None):
        self.model = model
        self.q, self.v, self._qp, self._vp = q, v, qp, vp
        self._A_pin, self._G_pin, self._c_pin = A_pin.copy(), G_pin, c_pin
        self._M_pin, self._h_pin, self._drift = M_pin, h_pin, drift
        self.M_tilde, self.bias_tilde, self.B_tilde = M_tilde, bias_tilde, B_tilde
        self.qdot = vp[model.pin_pos]
        self._N_tilde = None
        self._EF = None
        self._Ak_inv = Ak_inv
        # (C0, CT) of the contact forces and the power coefficients: set with resistance, else on demand
        self._contact = None
        self._power = None

    # seed-ordered views, computed on demand (not needed by the integrator)
    @property
    def A(self) -> np.ndarray:
        return self._A_pin[:, self.model.pin_pos]

    @property
    def Gamma(self) -> np.ndarray:
        return self._G_pin[self.model.pin_pos]

    @property
    def c(self) -> np.ndarray:
        return self._c_pin[self.model.pin_pos]

    @property
    def M(self) -> np.ndarray:
        pos = self.model.pin_pos
        return self._M_pin[np.ix_(pos, pos)]

    @property
    def h(self) -> np.ndarray:
        return self._h_pin[self.model.pin_pos]

    @property
    def drift(self) -> np.ndarray:
        return self._drift

    @property
    def N_tilde(self) -> np.ndarray:
        if self._N_tilde is None:
            pm = self.model.pin_model
            g = pin.computeGeneralizedGravity(pm, pm.createData(), self._qp)
            self._N_tilde = self._G_pin.T @ g
        return self._N_tilde

    @property
    def C_tilde(self) -> np.ndarray:
        return self.bias_tilde - self.N_tilde

    def _solve(self, rhs: np.ndarray) -> np.ndarray:
        _, x, info = dposv(self.M_tilde, rhs)
        if info != 0:
            raise ModelError(f"reduced mass matrix is not positive definite (LAPACK info {info})")
        return x

    def accelerations(self, tau: np.ndarray) -> np.ndarray:
        """``v_dot`` for inputs ``tau``, shape (n_speeds,).

        Parameters
        ----------
        tau : array_like, shape (n_tau,)
            Finite inputs ``(tau_delta[, tau_rho])`` [N m].

        Reuses ``(E, F)`` when a controller has asked for them at this state.

        Raises
        ------
        StateError
            ``tau`` of the wrong shape or not finite.
        """
        tau = check_tau(self.model, tau)
        return self.accelerations_unchecked(tau)

    def accelerations_unchecked(self, tau: np.ndarray) -> np.ndarray:
        """:meth:`accelerations` without the input checks (the integrator's hot path)."""
        if self._EF is not None:
            E, F = self._EF
            return E + F @ tau
        return self._solve(self.B_tilde @ tau - self.bias_tilde)

    def derivative(self, tau: np.ndarray) -> np.ndarray:
        """``(q_dot, v_dot, P[, D_dot])``: the integrator's state derivative.

        Shape (nq + n_speeds + 1,), or (nq + n_speeds + 5,) with resistance: ``P = tau . q_dot``
        of the actuated coordinates is the inputs' power [W], ``D_dot`` the dissipated powers
        (rolling, air, pivot, damping) [W] (:func:`bike_pin.dynamics.normal_forces.dissipation_rates`).
        """
        nq, n = len(self.qdot), len(self.v)
        if self._power is not None:
            out = np.empty(nq + n + 5)
            out[nq + n + 1:] = dissipation_rates(*self._contact, self._power, tau)
        else:
            out = np.empty(nq + n + 1)
        out[:nq] = self.qdot
        out[nq:nq + n] = self.accelerations_unchecked(tau)
        out[nq + n] = tau @ self.qdot[self.model.idx_tau]
        return out

    def contact(self, tau: np.ndarray) -> ContactForces:
        """The contact forces at input ``tau`` (shape (n_tau,), unchecked) [N].

        Exact: from the constrained dynamics, with the resistance they cause
        (:mod:`bike_pin.dynamics.normal_forces`); a conservative model computes them on first call.
        """
        if self._contact is None:
            self._contact = _conservative_contact(self)
        return contact_from_affine(*self._contact, tau)

    def dissipation(self, tau: np.ndarray) -> np.ndarray:
        """Dissipated powers (rolling, air, pivot, damping) [W] at ``tau``, shape (4,); zero without resistance."""
        if self._power is None:
            return np.zeros(4)
        return dissipation_rates(*self._contact, self._power, tau)

    def affine(self):
        """``(E, F)`` with ``v_dot = E + F tau`` (Eq. 11, 15), shapes (n_speeds,), (n_speeds, n_tau)."""
        if self._EF is None:
            rhs = np.empty((self.M_tilde.shape[0], 1 + self.B_tilde.shape[1]))
            rhs[:, 0] = -self.bias_tilde
            rhs[:, 1:] = self.B_tilde
            sol = self._solve(rhs)
            self._EF = (sol[:, 0], sol[:, 1:])
        return self._EF


def _check_admissible(model: BicycleModel, data: BicycleData, q: np.ndarray, at=None) -> None:
    """Holonomic residual from the placements already computed at ``at`` (default ``q``; no new kinematics).

    ``at`` is ``q`` translated (:func:`~bike_pin.kinematics.closure_coordinates`) when the placements are
    of it; the tolerance is ``q``'s.
    """
    at = q if at is None else at
    raise_unless_admissible(model, q, float(np.max(np.abs(holonomic_residual(model, data, at, update=False)))))


def reduced_terms(model: BicycleModel, data: BicycleData, q: np.ndarray, v: np.ndarray) -> ReducedTerms:
    """Evaluate Eq. 9 at an admissible ``q`` and speeds ``v`` (with the model's backend).

    Returns
    -------
    ReducedTerms or bike_pin.compiled.CompiledTerms
        Both give ``qdot``, ``affine()`` and ``accelerations(tau)``; the
        compiled terms compute the other attributes on first access with
        :func:`numpy_reduced_terms`.  Also stored in ``data.terms``.

    Raises
    ------
    SingularConstraintError
        If ``A_k(q)`` is singular.
    """
    check_model(model)
    if model.compiled is None:
        return numpy_reduced_terms(model, data, q, v)
    q, v, _ = check_state(model, q, v, data=data)
    _check_admissible_compiled(model, q)
    terms = model.compiled.reduced_terms(model, q, v)
    data.terms = terms
    return terms


def _check_admissible_compiled(model: BicycleModel, q: np.ndarray) -> None:
    """:func:`_check_admissible` with the compiled residual (the same translation-invariant closure)."""
    raise_unless_admissible(model, q, model.compiled.residual(q))


def numpy_reduced_terms(model: BicycleModel, data: BicycleData, q: np.ndarray, v: np.ndarray) -> ReducedTerms:
    """Evaluate ``M~, C~ + N~, B~`` of Eq. 9 at an admissible ``q`` and speeds ``v`` (numpy path).

    Works in Pinocchio's joint order throughout (one permutation in, one
    out) and factorizes ``A_k`` once for ``Gamma`` and the drift correction.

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

    Raises
    ------
    StateError
        ``q`` or ``v`` of the wrong shape or not finite, ``q`` not admissible
        (residual above :data:`ADMISSIBLE_TOL`), ``data`` of another model.
    SingularConstraintError
        If ``A_k(q)`` is singular.
    """
    q, v, _ = check_state(model, q, v, data=data)
    return _reduced_terms(model, data, q, v, True)


def reduced_terms_unchecked(model: BicycleModel, data: BicycleData, q: np.ndarray,
                            v: np.ndarray) -> ReducedTerms:
    """:func:`reduced_terms` without the entry-point checks: the integrator's hot path.

    ``q`` (admissible, shape (nq,)) and ``v`` (shape (n_speeds,)) must be
    float arrays already checked by the caller.
    """
    if model.compiled is not None:
        terms = model.compiled.reduced_terms(model, q, v)
        if data is not None:
            data.terms = terms
        return terms
    return _reduced_terms(model, data, q, v, False)


def _reduced_terms(model, data, q, v, check: bool) -> ReducedTerms:
    pm, pd = model.pin_model, data.pin_data
    n = len(model.v_names)
    # the common planar translation removed, as in the compiled backend (its generator's shifted_pin_q):
    # far from the origin Pinocchio's placements lost the digits of the distance (the accelerations moved by
    # 1.7e-12 at 1 km, 5.3e-9 at 1000 km); the dynamics do not depend on where on the road the bicycle is
    qs = closure_coordinates(model, q)
    qp = qs[model.seed_of_pin]
    # 1. kinematics at q: Jacobians -> A, then Gamma = [I; -A_k^{-1} A_d]
    pin.computeJointJacobians(pm, pd, qp)
    pin.updateFramePlacements(pm, pd)
    if check:
        _check_admissible(model, data, q, qs)
    A = fill_constraint_rows(model, data, qp)
    Ak = A[:, model.k_pin]
    rhs = data.rhs_k
    rhs[:, :n] = A[:, model.d_pin]
    X = solve_k(model, Ak, rhs)  # A_k^{-1} [A_d | I]
    G = data.G_pin.copy()
    G[model.k_pin] = -X[:, :n]
    Ak_inv = X[:, n:]
    vp = G @ v
    # 2. second-order kinematics with zero joint acceleration -> exact drift
    pin.forwardKinematics(pm, pd, qp, vp, data.zero_v)
    dr = drift_from_data(model, data, qp, vp)
    c = np.zeros(model.nq)
    c[model.k_pin] = -Ak_inv @ dr
    # 3. tree dynamics: M (CRBA) and h = C q_dot + g (RNEA at zero acceleration)
    M = pin.crba(pm, pd, qp)
    if not model.crba_symmetric:
        M = np.triu(M) + np.triu(M, 1).T
    h = pin.nonLinearEffects(pm, pd, qp, vp)
    GT = G.T
    Mt = GT @ (M @ G)
    bias = GT @ (h + M @ c)
    Bt = G[model.tau_pin].T
    terms = ReducedTerms(model, q, v, qp, vp, A, G, c, M, h, dr, Mt, bias, Bt, Ak_inv)
    if model.dissipative:
        # 4. the resistance at (q, q_dot) (joint Jacobians and placements of q are in pd), solved
        #    together with the normal forces it depends on
        forces = resistance_forces(model, pd, vp, model.params.resistance.vector())
        E, F, C0, CT, power = solve_with_resistance(model, qp, G, Ak_inv, c, M, h, Mt, bias, Bt, forces,
                                                    subtree_terms(model, data.pin_data_com, qp, vp))
        terms._EF = (E, F)
        terms._contact = (C0, CT)
        terms._power = power
    data.terms = terms
    return terms


def _conservative_contact(terms: ReducedTerms):
    """``(C0, CT)`` of a conservative model's contact forces at the state of ``terms`` (on demand)."""
    model = terms.model
    pm = model.pin_model
    qp, vp = terms._qp, terms._vp
    Ak_inv = terms._Ak_inv
    if Ak_inv is None:  # pragma: no cover - every ReducedTerms made here carries it
        raise ModelError("these reduced terms carry no A_k factorization")
    nq = model.nq
    forces = ResistanceForces(np.zeros(nq), np.zeros((nq, 2)), 0.0, np.zeros(6))
    _, _, C0, CT, _ = solve_with_resistance(model, qp, terms._G_pin, Ak_inv, terms._c_pin, terms._M_pin,
                                            terms._h_pin, terms.M_tilde, terms.bias_tilde, terms.B_tilde, forces,
                                            subtree_terms(model, pm.createData(), qp, vp))
    return C0, CT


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
    check_model(model)
    tau = check_tau(model, tau)
    return reduced_terms(model, data, q, v).accelerations(tau)


def projected_state(model: BicycleModel, data: BicycleData, y: np.ndarray, tol: float):
    """The integrator's state evaluation: project ``q = y[:nq]``, then Eq. 9 there.

    Parameters
    ----------
    y : ndarray, shape (>= nq + n_speeds,)
        ``(q, v, ...)`` as integrated (``q`` slightly off the constraints).
    tol : float
        Newton tolerance of the projection [m, -].

    Returns
    -------
    q : ndarray, shape (nq,)
        Admissible configuration.
    v : ndarray, shape (n_speeds,)
    terms : ReducedTerms or CompiledTerms
    correction : float
        ``max |q - y[:nq]|`` [m, rad].
    """
    if model.compiled is not None:
        return model.compiled.state(model, y, tol)
    q_in = y[: model.nq]
    q = project_configuration_unchecked(model, data, q_in, tol=tol)
    v = y[model.nq:model.nq + model.n_speeds]
    terms = reduced_terms_unchecked(model, data, q, v)
    return q, v, terms, float(np.max(np.abs(q - q_in)))


#: Relative step of the finite-difference Jacobian (central differences: error ~ h^2 + eps/h).
JACOBIAN_FD_STEP = 1e-6


def rhs_jacobian(model: BicycleModel, data: BicycleData, q: np.ndarray, v: np.ndarray, tau: np.ndarray,
                 method: str = None, dissipation: bool = False) -> np.ndarray:
    """Jacobian of ``(q_dot, v_dot) = (Gamma(q) v, E + F tau)`` w.r.t. ``(q, v, tau)`` (with the resistance).

    Parameters
    ----------
    method : {"exact", "finite-difference"}, optional
        ``"exact"`` (compiled backend only: derivatives of the generated
        expressions); ``"finite-difference"``: central differences of
        :func:`reduced_terms` (``q`` is not re-projected: the Jacobian of the
        formula, as the exact one).  Default: exact where available.
    dissipation : bool
        Also the rows of the dissipated powers (rolling, air, pivot, damping) [W]; a model
        with resistance only.

    Returns
    -------
    ndarray, shape (nq + n_speeds [+ 4], nq + n_speeds + n_tau)
    """
    check_model(model)
    q, v, tau = check_state(model, q, v, tau, data=data, check_workspace=model.compiled is None)
    if dissipation and not model.dissipative:
        raise ModelError("the dissipation rows need a model with resistance (params.resistance not zero)")
    if method is None:
        method = "exact" if model.compiled is not None else "finite-difference"
    if method == "exact":
        if model.compiled is None:
            raise ModelError("the exact Jacobian needs the compiled backend (build_model(..., backend='compiled'))")
        return model.compiled.jacobian(q, v, tau, dissipation)
    if method != "finite-difference":
        raise ModelError(f"unknown Jacobian method {method!r}; valid: exact, finite-difference")
    nq, ns = model.nq, model.n_speeds
    x = np.concatenate([q, v, tau])

    def f(x):
        # off the constraints by the step: the formula's Jacobian, unchecked
        t = reduced_terms_unchecked(model, data, x[:nq], x[nq:nq + ns])
        u = x[nq + ns:]
        parts = [t.qdot, t.accelerations_unchecked(u)]
        if dissipation:
            parts.append(t.dissipation(u))
        return np.concatenate(parts)

    J = np.empty((nq + ns + (4 if dissipation else 0), x.size))
    for j in range(x.size):
        h = JACOBIAN_FD_STEP * max(1.0, abs(x[j]))
        xp, xm = x.copy(), x.copy()
        xp[j] += h
        xm[j] -= h
        J[:, j] = (f(xp) - f(xm)) / (2 * h)
    return J
