"""Utilities below every other layer (standard library and NumPy only).

* :mod:`bike_pin.util.ranges`: the valid range of a numeric option, its check and its words;
* :mod:`bike_pin.util.jsonable`: plain JSON values from results with NumPy inside;
* :mod:`bike_pin.util.files`: the output check made before any work, atomic writes, all-or-none outputs.

Re-exports only, each made on first use (PEP 562): importing :mod:`bike_pin.util.ranges` (as the
command line's parser does) does not import NumPy, which :mod:`~bike_pin.util.jsonable` needs.
"""
from .lazy import lazy_exports

#: Public name -> the submodule that defines it (imported on first access).
_LAZY = {
    **dict.fromkeys(("OutputPathError", "Outputs", "atomic_write", "check_output_path"), "files"),
    "to_jsonable": "jsonable",
    **dict.fromkeys(("Range", "finite_float", "in_range", "number"), "ranges"),
}

__all__ = sorted(_LAZY)


__getattr__, __dir__ = lazy_exports(__name__, _LAZY, globals())
