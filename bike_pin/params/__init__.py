"""Physical parameters of the bicycle with rider (re-exports).

* :mod:`bike_pin.params.core`: the frozen dataclasses, presets, TOML files;
* :mod:`bike_pin.params.validation`: the one validation layer (errors and warnings);
* :mod:`bike_pin.params.bicycleparameters`: conversion to and from bicycleparameters
  (the one place for the frame signs) and the leaning-rider split.
"""
from .validation import InertiaWarning, ParameterError, ParameterWarning
from .core import (PRESETS, SEED_FRONT_FRAME_IXZ, SEED_FRONT_FRAME_IXZ_PRINTED, BicycleParams, Body, Geometry,
                   Matrix3, Rider, UnknownPresetError, Vector3, Wheel, build_section, dump_params_toml, get_preset,
                   load_params, meijaard2007, params_from_dict, resolve_params, seed)
from .bicycleparameters import (ImportedBicycle, from_bicycleparameters, import_bicycle, rigid_rider_limit,
                                to_benchmark_parameters)

__all__ = [
    "InertiaWarning", "ParameterError", "ParameterWarning", "PRESETS", "SEED_FRONT_FRAME_IXZ",
    "SEED_FRONT_FRAME_IXZ_PRINTED", "BicycleParams", "Body", "Geometry", "Matrix3", "Rider", "UnknownPresetError",
    "Vector3", "Wheel", "build_section", "dump_params_toml", "get_preset", "load_params", "meijaard2007",
    "params_from_dict", "resolve_params", "seed", "ImportedBicycle", "from_bicycleparameters", "import_bicycle",
    "rigid_rider_limit", "to_benchmark_parameters",
]
