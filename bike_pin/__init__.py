"""bike_pin: a bicycle with a leaning rider, propelled by steering alone.

Re-exports only; see the modules for the algorithms:
:mod:`bike_pin.params` -> :mod:`bike_pin.urdf` -> :mod:`bike_pin.model` ->
:mod:`bike_pin.kinematics` / :mod:`bike_pin.nullspace` -> :mod:`bike_pin.dynamics`
-> :mod:`bike_pin.linear` | :mod:`bike_pin.control` | :mod:`bike_pin.simulate`.
"""
from .params import (BicycleParams, Body, Geometry, ParameterError, PRESETS, Rider, UnknownPresetError,
                     Wheel, get_preset, load_params, resolve_params)
from .model import BACKENDS, BicycleData, BicycleModel, ModelError, build_model, create_data
from .kinematics import (ConfigurationError, complete_configuration, contact_points, holonomic_residual,
                         project_configuration, reference_configuration, wheel_axles)
from .nullspace import SingularConstraintError, constraint_matrix, drift, gamma, null_space
from .dynamics import (ReducedTerms, energy, forward_dynamics, kkt_forward_dynamics, projected_state, reduced_terms,
                       rhs_jacobian)
from .linear import LinearModel, linearize, stable_intervals
from .simulate import Segment, SimulationResult, TerminalEvent, simulate

__version__ = "0.1.0"
