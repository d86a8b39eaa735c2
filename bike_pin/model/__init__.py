"""The model layer: URDF text, the model structure (``pin.Model`` + index maps), workspace, contracts.

* :mod:`bike_pin.model.urdf`: parameters -> URDF (two trees, plain-angle joints, visual geometry);
* :mod:`bike_pin.model.structure`: :class:`BicycleModel` (immutable) and :class:`BicycleData` (workspace);
* :mod:`bike_pin.model.contracts`: checks of shapes, finiteness, admissibility and speeds.

:func:`bike_pin.build_model` (in :mod:`bike_pin.backends`) builds a model with its backend.
Re-exports only, each made on first use (PEP 562): the URDF text (``bike-pin urdf``) needs no
Pinocchio, which the structure imports.
"""
from ..util.lazy import lazy_exports

#: Public name -> the submodule that defines it (imported on first access).
_LAZY = {
    **dict.fromkeys(("ADMISSIBLE_TOL", "SPEED_LIMIT", "StateError", "check_data", "check_speed", "check_state",
                     "check_tau", "raise_unless_admissible"), "contracts"),
    **dict.fromkeys(("Q_NAMES_RIDER", "TAU_NAMES_RIDER", "V_NAMES_RIDER", "BicycleData", "BicycleModel",
                     "ModelError", "build_numpy_model", "create_data"), "structure"),
    "urdf_string": "urdf",
}

__all__ = sorted(_LAZY)


__getattr__, __dir__ = lazy_exports(__name__, _LAZY, globals())
