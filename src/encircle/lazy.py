"""Packages whose public names are imported on first use (PEP 562), so importing one
costs nothing until a name is used: the command line starts without numpy or numba."""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Mapping

__all__ = ["lazy_names"]


def lazy_names(package: str, sources: Mapping[str, str]) -> tuple[Callable[[str], object], Callable[[], list[str]]]:
    """The module ``__getattr__`` and ``__dir__`` of ``package``, whose public names are
    the keys of ``sources``, each imported from the module it maps to on first use (and
    kept in the package after that, so the next look-up is a plain attribute); any other
    name is looked up as a sub-module (``encircle.geometry``)."""
    namespace = vars(sys.modules[package])

    def __getattr__(name: str) -> object:
        if name in sources:
            value = getattr(importlib.import_module(sources[name]), name)
            namespace[name] = value
            return value
        try:  # a sub-module, as an eager import would have left it: encircle.geometry
            return importlib.import_module(f"{package}.{name}")
        except ModuleNotFoundError as e:
            if e.name != f"{package}.{name}":
                raise  # the sub-module exists and needs what is not installed
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__() -> list[str]:
        return sorted(set(namespace) | set(sources))

    return __getattr__, __dir__
