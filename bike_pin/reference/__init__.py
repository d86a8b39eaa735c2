"""Independent sympy (Kane's method) reference model; see :mod:`bike_pin.reference.model`.

sympy is an optional dependency: it is imported when a model is built.
"""
from bike_pin.reference.model import (  # noqa: F401
    Linearization,
    ReferenceModel,
    build_reference,
    from_project,
    parameter_vector,
    to_project,
)

__all__ = ["Linearization", "ReferenceModel", "build_reference", "from_project",
           "parameter_vector", "to_project"]
