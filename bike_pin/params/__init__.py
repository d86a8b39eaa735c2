"""Physical parameters of the bicycle with rider (re-exports).

* :mod:`bike_pin.params.validation`: the one validation layer (errors and warnings);
* :mod:`bike_pin.params.core`: the frozen dataclasses, one per body, with units;
* :mod:`bike_pin.params.resistance`: the resistance to motion (rolling, air, tyre pivot, damping), its named sets;
* :mod:`bike_pin.params.presets`: the seed's and Meijaard et al. 2007's parameter sets, the registry;
* :mod:`bike_pin.params.tables`: parameter sets as nested tables and TOML files;
* :mod:`bike_pin.params.bicycleparameters`: conversion to and from bicycleparameters
  (the one place for the frame signs) and the leaning-rider split;
* :mod:`bike_pin.params.resolve`: a preset name, a file or a bicycleparameters spec -> a parameter set;
* :mod:`bike_pin.params.design`: single numbers of a set by name (``trail``, ``rider.mass``...), for design sweeps;
* :mod:`bike_pin.params.limits`: what a rider can give (:data:`HUMAN_LIMITS`) and when a bicycle has fallen.

Re-exports only, each made on first use (PEP 562): the option classes that read a limit or a
resistance (and so ``bike-pin --help``) import no NumPy, which the parameter sets need.
"""
from ..util.lazy import lazy_exports

#: Public name -> the submodule that defines it (imported on first access).
_LAZY = {
    **dict.fromkeys(("ImportedBicycle", "from_bicycleparameters", "import_bicycle", "rigid_rider_limit",
                    "to_benchmark_parameters"), "bicycleparameters"),
    **dict.fromkeys(("BicycleParams", "Body", "Geometry", "Matrix3", "Rider", "Vector3", "Wheel",
                    "build_section"), "core"),
    **dict.fromkeys(("DESIGN_PARAMETERS", "apply_design", "design_value"), "design"),
    **dict.fromkeys(("PRESETS", "SEED_FRONT_FRAME_IXZ", "SEED_FRONT_FRAME_IXZ_PRINTED", "UnknownPresetError",
                    "get_preset", "meijaard2007", "seed"), "presets"),
    **dict.fromkeys(("DISSIPATION_CAUSES", "RESISTANCE_PRESETS", "RESISTANCE_VECTOR", "Resistance",
                    "UnknownResistanceError", "load_resistance", "resolve_resistance"), "resistance"),
    "resolve_params": "resolve",
    **dict.fromkeys(("dump_params_toml", "load_params", "params_from_dict"), "tables"),
    **dict.fromkeys(("InertiaWarning", "ParameterError", "ParameterWarning"), "validation"),
    **dict.fromkeys(("FALL_ANGLE", "HUMAN_LIMITS", "HumanLimits"), "limits"),
}

__all__ = sorted(_LAZY)


__getattr__, __dir__ = lazy_exports(__name__, _LAZY, globals())
