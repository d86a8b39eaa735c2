"""Compiled dynamics generated from Pinocchio's own algorithms with CasADi.

What it is
----------
The reduced dynamics of :mod:`bike_pin.dynamics` -- the same Pinocchio
model (built from the URDF by :mod:`bike_pin.model`) and the same math:
``A(q)`` from the two closure frames' Jacobians and the closed-form rolling
rows, ``Gamma = [I; -A_k^{-1} A_d]``, the exact drift from frame
accelerations at zero joint acceleration, Eq. 9 with a Cholesky solve of
``M~`` -- is instantiated on the scalar ``casadi::SX`` with Pinocchio's C++
templates (``pinocchio/autodiff/casadi.hpp``, shipped in the ``pin`` wheel).
This gives one expression graph per function, from which CasADi writes C:

* ``(q_dot, E, F)`` with ``v_dot = E + F tau``, and ``(q_dot, v_dot)``;
* the holonomic residual ``f(q)`` and its Jacobian w.r.t. the dependent
  coordinates, so the Newton projection runs in C (same algorithm and
  tolerances as :func:`bike_pin.kinematics.project_configuration`);
* the energy ``T + V`` and the exact Jacobian ``d(q_dot, v_dot)/d(q, v, tau)``.

A thin CPython extension (``wrapper.c``, buffer protocol, no CasADi on the
call path) calls the C: about 1 us per evaluation against ~37 us for the
numpy path (``make bench`` measures it).  All kinematics are evaluated with
the common planar translation removed (``x_r, y_r`` subtracted from both
wheels' ``x, y``), so round-off does not grow with the distance travelled.

Parameters are inputs, not constants (design decision)
------------------------------------------------------
Every number of the model that depends on the bicycle's parameters (joint
placements, axes, body inertias, wheel radii, gravity: 43 numbers for the
seed bicycle) is an entry of a symbolic vector ``p``; the numbers that do not
(identity rotations, the structural zeros of a laterally symmetric
bicycle) stay constants, so the generated code is as lean as with baked-in
parameters (:mod:`bike_pin.compiled.spec`).  One build therefore serves
every bicycle of the same *structure* (rider or not, same zero pattern);
switching to another bicycle fills ``p`` at load time (milliseconds) instead
of compiling ~1 min of generated C, and derivatives w.r.t. the parameters
are available to optimizers from the CasADi Functions.  Baking the
parameters in would need that compile (measured ``build_s`` in the
benchmark) for every parameter set, above the 10 s budget.

Builds and cache
----------------
Built automatically on first use (:mod:`bike_pin.compiled.build`): the
generator once per toolchain (a few minutes), the generated C once per
structure (about a minute), in the per-user cache ``~/.cache/bike_pin``
(``$BIKE_PIN_CACHE_DIR`` overrides it), keyed by the sources, the model
structure and the ``pin``/``casadi``/Python/compiler versions; concurrent
processes serialize on a file lock and builds are published by an atomic
rename.  The C++ compiler is ``$BIKE_PIN_CXX``, else ``$CXX``, else ``c++``;
without one, :func:`bike_pin.build_model` falls back to the numpy backend
with one :class:`CompiledBackendWarning`.

API
---
``bike_pin.build_model(params, backend="compiled" | "numpy")``: the backend
is a property of the model (``model.backend``, ``model.compiled``);
:mod:`bike_pin.dynamics` and :mod:`bike_pin.kinematics` dispatch on it.

``casadi_functions(model)`` returns a :class:`CasadiFunctions` whose
attributes are ``casadi.Function`` objects with the parameter vector bound
(pure functions of the state; ``q`` in the seed order ``model.q_names``,
``v`` in ``model.v_names``, ``tau`` in ``model.tau_names``):

* ``rhs(q[nq], v[ns], tau[nt]) -> (qdot[nq], vdot[ns])``
* ``ef(q, v) -> (qdot, E[ns], F[ns x nt])``
* ``holonomic(q) -> (r[5], J_dep[5 x 5])`` (w.r.t. ``gamma, x_f, y_f, theta_f, phi_f``)
* ``energy(q, qdot[nq]) -> E``
* ``jac_rhs(q, v, tau) -> d(qdot, vdot)/d(q, v, tau)`` ((nq+ns) x (nq+ns+nt), sparse)
* ``terms(q, v) -> (qdot, M_tilde, bias_tilde, B_tilde)``

and ``.parametric`` holds the same functions with ``p`` as last input.
"""
from .backend import CasadiFunctions, CompiledBackend, CompiledBackendWarning, CompiledTerms, load_backend
from .build import BuildError, CompilerNotFoundError, cache_dir
from .spec import UnsupportedModelError, model_spec


def casadi_functions(model) -> CasadiFunctions:
    """The CasADi Functions of ``model`` (built with the compiled backend if it has none yet).

    Parameters
    ----------
    model : BicycleModel

    Returns
    -------
    CasadiFunctions

    Raises
    ------
    BuildError
        If the backend cannot be built.
    """
    backend = model.compiled
    if backend is None:
        from ..model import _build_numpy_model

        backend = load_backend(model, _build_numpy_model, required=True)
    return backend.casadi_functions()


__all__ = ["BuildError", "CasadiFunctions", "CompiledBackend", "CompiledBackendWarning", "CompiledTerms",
           "CompilerNotFoundError", "UnsupportedModelError", "cache_dir", "casadi_functions", "load_backend",
           "model_spec"]
