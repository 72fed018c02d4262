"""The algorithms: one module each in this package, one :class:`~deeprl.algos.contract.Algorithm`
subclass each (the contract), found here by name. An algorithm defined elsewhere joins in one of
two ways: an installed package declares it under the ``deeprl.algorithms`` entry-point group
(``myq = "myq:MyQ"`` in its ``pyproject.toml``; every command finds it, ``deeprl.evaluate`` and
``resume=`` included), or a Python program adds it with :func:`register`."""

from __future__ import annotations

import functools
import importlib
import pkgutil
from importlib.metadata import entry_points

from deeprl.algos.contract import Algorithm
from deeprl.config import error_line

ENTRY_POINTS = "deeprl.algorithms"  # the entry-point group an installed package declares its algorithms in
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


@functools.lru_cache(maxsize=1)  # once per process: the entry points are the installed packages'
def installed() -> tuple[dict[str, type[Algorithm]], dict[str, str]]:
    """The algorithms installed packages declare under :data:`ENTRY_POINTS`, and by name the reason
    each entry point that does not give an algorithm fails (it is left out, so that one broken package
    stops only the commands that name it)."""
    found: dict[str, type[Algorithm]] = {}
    broken: dict[str, str] = {}
    for entry in entry_points(group=ENTRY_POINTS):
        where = f"the {ENTRY_POINTS} entry point {entry.name} = {entry.value!r}"
        try:
            cls = entry.load()
        except Exception as err:  # the package's own import fails: say which and why, in one line
            broken[entry.name] = f"{where} does not load ({error_line(err)})"
            continue
        if not _concrete(cls) or cls.name != entry.name:
            broken[entry.name] = f"{where} is not an Algorithm subclass named {entry.name!r} (got {cls!r})"
            continue
        found[entry.name] = cls
    return found, broken


def algorithms() -> dict[str, type[Algorithm]]:
    """Every algorithm by its ``algo=`` name: the classes in this package's modules, then installed
    packages' (entry points), then registered ones."""
    found: dict[str, type[Algorithm]] = {}
    for module in pkgutil.iter_modules(__path__):
        for value in vars(importlib.import_module(f"{__name__}.{module.name}")).values():
            if _concrete(value) and value.__module__ == f"{__name__}.{module.name}":
                found[value.name] = value
    return {**found, **installed()[0], **_REGISTERED}


__all__ = ["ENTRY_POINTS", "Algorithm", "algorithms", "installed", "register", "unregister"]
