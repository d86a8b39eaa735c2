"""Re-exports made on first use (PEP 562): the ``__getattr__`` and ``__dir__`` of a package.

A package whose ``__init__`` re-exports names of its submodules, some heavy to import (Pinocchio,
SciPy, NumPy), maps each public name to the submodule that defines it and lets :func:`lazy_exports`
write the two module hooks; the first access imports the submodule and keeps the value in the
package's namespace.  :func:`lazy_function` does the same for one function of a heavy module
(SciPy's LAPACK wrappers on the numpy backend's path): imported on the first call, then called
directly.  Standard library only (what they import, they import when first used).
"""
from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping


def lazy_exports(package: str, table: Mapping[str, str], namespace: dict) -> tuple[Callable, Callable]:
    """The ``(__getattr__, __dir__)`` of ``package`` that re-export ``table``'s names on first use.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    table : mapping
        Public name -> the submodule (relative to ``package``) that defines it.
    namespace : dict
        The package's ``globals()``: a value is kept there once imported, and ``__dir__`` lists it
        with the package's ``__all__``.
    """

    def __getattr__(name: str):
        module = table.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module("." + module, package), name)
        namespace[name] = value
        return value

    def __dir__():
        return sorted(set(namespace) | set(namespace.get("__all__", ())))

    return __getattr__, __dir__


def lazy_function(module: str, name: str, namespace: dict) -> Callable:
    """A stand-in for ``module.name`` in ``namespace`` that imports it on its first call.

    The first call binds ``namespace[name]`` to the real function and calls it, so later calls
    (looked up in the module's globals) go straight to it.  Used as
    ``dposv = lazy_function("scipy.linalg.lapack", "dposv", globals())``: the compiled path never calls
    LAPACK from Python, and importing ``scipy.linalg`` costs more than a whole compiled run.
    """

    def first_call(*args, **kwargs):
        real = getattr(importlib.import_module(module), name)
        namespace[name] = real
        return real(*args, **kwargs)

    first_call.__name__ = first_call.__qualname__ = name
    first_call.__doc__ = f"``{module}.{name}``, imported on the first call."
    return first_call


__all__ = ["lazy_exports", "lazy_function"]
