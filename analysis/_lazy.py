"""Lazy re-exports for package ``__init__`` modules (PEP 562), written once."""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping


def lazy_exports(package: str, public: Mapping[str, str], namespace: dict) -> tuple[Callable, Callable, list[str]]:
    """Build ``__getattr__``, ``__dir__`` and ``__all__`` for a package that re-exports names.

    Parameters
    ----------
    package : str
        The package's ``__name__`` (for the error message).
    public : Mapping
        Public name -> dotted module that defines it.
    namespace : dict
        The package's ``globals()``; a name is cached there on first use.

    Returns
    -------
    tuple
        ``(__getattr__, __dir__, __all__)`` to assign in the package.
    """

    def __getattr__(name: str):
        module = public.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(module), name)
        namespace[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted(set(namespace) | set(public))

    return __getattr__, __dir__, sorted(public)
