"""The algorithms: one module each in this package, one :class:`~deeprl.algos.contract.Algorithm`
subclass each (the contract), found here by name. An algorithm defined elsewhere joins with
:func:`register`."""

from __future__ import annotations

import importlib
import pkgutil

from deeprl.algos.contract import Algorithm

_REGISTERED: dict[str, type[Algorithm]] = {}


def register(cls: type[Algorithm]) -> type[Algorithm]:
    """Add an algorithm class from outside ``deeprl/algos/`` (usable as a class decorator)."""
    if not (isinstance(cls, type) and issubclass(cls, Algorithm) and isinstance(getattr(cls, "name", None), str)):
        raise TypeError(f"register: expected an Algorithm subclass with a name, got {cls!r}")
    _REGISTERED[cls.name] = cls
    return cls


def unregister(name: str) -> None:
    """Remove an algorithm added with :func:`register`."""
    _REGISTERED.pop(name, None)


def _concrete(cls: type) -> bool:
    return isinstance(cls, type) and issubclass(cls, Algorithm) and "name" in vars(cls) and not getattr(cls, "__abstractmethods__", ())


def algorithms() -> dict[str, type[Algorithm]]:
    """Every algorithm by its ``algo=`` name: the classes in this package's modules, then registered ones."""
    found: dict[str, type[Algorithm]] = {}
    for module in pkgutil.iter_modules(__path__):
        for value in vars(importlib.import_module(f"{__name__}.{module.name}")).values():
            if _concrete(value) and value.__module__ == f"{__name__}.{module.name}":
                found[value.name] = value
    return {**found, **_REGISTERED}


__all__ = ["Algorithm", "algorithms", "register", "unregister"]
