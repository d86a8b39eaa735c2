"""Re-exports made on first use (PEP 562): the ``__getattr__`` and ``__dir__`` of a package.

A package whose ``__init__`` re-exports names of its submodules, some heavy to import (Pinocchio,
SciPy, NumPy), maps each public name to the submodule that defines it and lets :func:`lazy_exports`
write the two module hooks; the first access imports the submodule and keeps the value in the
package's namespace.  Standard library only.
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


__all__ = ["lazy_exports"]
