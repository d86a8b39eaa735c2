"""Contracts of the public entry points: workspace, shapes, finiteness.

Cheap checks made once at the boundary (a few attribute reads and one
``isfinite``), never in the integrator's inner loop, which calls the
unchecked variants (:func:`bike_pin.dynamics.reduced_terms_unchecked`).
Lowest layer above :mod:`bike_pin.model`: kinematics and dynamics use it.
"""
from __future__ import annotations

import numbers

import numpy as np

from .model import BicycleData, BicycleModel, ModelError


class StateError(ModelError):
    """A state, input or workspace that does not fit the model (shape, finiteness, admissibility)."""


def check_data(model: BicycleModel, data: BicycleData) -> None:
    """Raise :class:`StateError` unless ``data`` is a workspace of a model of ``model``'s structure.

    A Pinocchio data of another model crashes the process (or raises
    ``boost::bad_get``): the structure is compared first.
    """
    if not isinstance(model, BicycleModel):
        raise StateError(f"model must be a BicycleModel (bike_pin.build_model), got {type(model).__name__}")
    if not isinstance(data, BicycleData):
        raise StateError(f"data must be a BicycleData (model.create_data()), got {type(data).__name__}")
    if (data.zero_v.shape[0] != model.nq or data.G_pin.shape[1] != model.n_speeds
            or len(data.pin_data.oMf) != model.pin_model.nframes):
        raise StateError(f"data was created by another model (nq = {data.zero_v.shape[0]}, "
                         f"expected {model.nq}): use model.create_data()")


def array(name: str, x, shape, names=None) -> np.ndarray:
    """``x`` as a finite float array of ``shape``, else :class:`StateError` naming ``name``."""
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise StateError(f"{name} must be an array of numbers, got {type(x).__name__}") from None
    if a.shape != tuple(shape):
        what = f" = {tuple(names)}" if names is not None else ""
        raise StateError(f"{name} must have shape {tuple(shape)}{what}, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise StateError(f"{name} must be finite, got {a.tolist()}")
    return a


#: Forward speeds every public function accepts [m/s] (the CLI's ``--speed`` range too): beyond
#: every bicycle, and far inside the range where the linear model's ``v**2`` terms overflow.
SPEED_LIMIT = 100.0


def check_speed(speed, name: str = "speed") -> float:
    """``speed`` as a float within ``+-SPEED_LIMIT`` [m/s], else :class:`StateError` naming ``name``.

    The one bound on a forward speed, for every public function that takes one.
    """
    if isinstance(speed, bool) or not isinstance(speed, numbers.Real):
        raise StateError(f"{name} must be a number [m/s], got {speed!r}")
    v = float(speed)
    if not -SPEED_LIMIT <= v <= SPEED_LIMIT:  # also rejects NaN
        raise StateError(f"{name} must be finite and within +-{SPEED_LIMIT:g} m/s, got {speed!r}")
    return v
