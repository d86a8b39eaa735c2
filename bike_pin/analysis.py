"""Stability analysis against forward speed, open and closed loop.

Open loop uses the Eq. 10 matrices of :func:`bike_pin.linear.linearize`.
Closed loop substitutes a control law into the *nonlinear* reduced
dynamics and linearizes the resulting vector field about upright
straight-ahead motion at each speed (central differences with Richardson
extrapolation, configurations completed by Newton's method).

The rear-wheel angle ``psi_r`` is cyclic and its speed decouples at
upright: both only contribute zero eigenvalues, which are excluded from
the stability verdict (``excluded_modes`` in the output says so).
"""
from __future__ import annotations

from typing import Callable, Dict, Optional

import numpy as np

from .dynamics import reduced_terms
from .kinematics import project_configuration, reference_configuration
from .linear import FD_STEP, LinearModel, linearize, stable_intervals
from .model import BicycleModel, build_model

EXCLUDED = "psi_r and psi_r_dot excluded: psi_r is cyclic and its speed decouples at upright (zero eigenvalues)"


def closed_loop_jacobian(model: BicycleModel, law: Optional[Callable], speed: float,
                         step: float = FD_STEP) -> np.ndarray:
    """Linearization of the closed-loop nonlinear vector field at upright, speed ``speed``.

    State ``x = (q_d, v)`` without ``psi_r``/``psi_r_dot``: e.g.
    ``(phi_r, delta, rho, phi_r_dot, delta_dot, rho_dot)``.

    Parameters
    ----------
    law : callable ``(t, q, v, terms) -> tau`` or None
        Evaluated at ``t = 0``.
    speed : float
        Forward speed [m/s].

    Returns
    -------
    ndarray, shape (2m, 2m)
    """
    data = model.create_data()
    q0 = reference_configuration(model)
    names = [n for n in model.v_names if n != "psi_r"]
    iq = np.array([model.idx[n] for n in names])
    iv = np.array([model.v_names.index(n) for n in names])
    m = len(names)
    v0 = np.zeros(model.n_speeds)
    v0[model.v_names.index("psi_r")] = -speed / model.params.rear_wheel.radius

    def field(x):
        q = q0.copy()
        q[iq] += x[:m]
        q = project_configuration(model, data, q, polish=True)
        v = v0.copy()
        v[iv] += x[m:]
        terms = reduced_terms(model, data, q, v)
        tau = np.zeros(model.n_tau) if law is None else np.asarray(law(0.0, q, v, terms), float)
        vdot = terms.accelerations(tau)
        return np.concatenate([v[iv], vdot[iv]])

    J = np.zeros((2 * m, 2 * m))
    for j in range(2 * m):
        def d(h):
            e = np.zeros(2 * m)
            e[j] = h
            return (field(e) - field(-e)) / (2 * h)

        J[:, j] = (4 * d(step / 2) - d(step)) / 3
    return J


def _open_loop(model: BicycleModel):
    lin = linearize(model)

    def eig(v):
        return lin.eigenvalues(v, include_cyclic=False)

    return eig


#: controller name -> factory(model) -> eigenvalue function of speed.
#: Closed-loop entries are added by the controller analysis.
CONTROLLER_ANALYSES: Dict[str, Callable] = {"open": _open_loop}


def stability_analysis(params, speeds, controller: str = "open") -> dict:
    """Eigenvalues against speed and the stable speed intervals.

    Parameters
    ----------
    params : BicycleParams or str
    speeds : array_like, shape (N,)
        Forward speeds [m/s].
    controller : str
        A key of :data:`CONTROLLER_ANALYSES`.

    Returns
    -------
    dict
        ``params, controller, speeds, eigenvalues`` (N lists of complex),
        ``stable_intervals`` (``[v_lo, v_hi]`` refined to 1e-10 m/s,
        ``None`` for an end outside the range), ``excluded_modes``.
    """
    from .control.gains import GainError

    if controller not in CONTROLLER_ANALYSES:
        raise GainError(f"unknown controller {controller!r}; valid: {', '.join(CONTROLLER_ANALYSES)}")
    model = build_model(params)
    eig = CONTROLLER_ANALYSES[controller](model)
    speeds = np.asarray(speeds, dtype=float)
    evs = [eig(v) for v in speeds]

    def max_re(v):
        return float(np.max(eig(v).real))

    intervals = stable_intervals(max_re, speeds) if speeds.size > 1 else (
        [[None, None]] if max_re(speeds[0]) < 0 else [])
    return {"params": model.params.name, "controller": controller, "speeds": speeds,
            "eigenvalues": evs, "stable_intervals": intervals, "excluded_modes": EXCLUDED}
