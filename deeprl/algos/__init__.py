"""The algorithms: one module each in this package, one :class:`~deeprl.algos.contract.Algorithm`
subclass each (the contract), found here by name. An algorithm defined elsewhere joins in one of
two ways: an installed package declares it under the ``deeprl.algorithms`` entry-point group
(``myq = "myq:MyQ"`` in its ``pyproject.toml``; every command finds it, ``deeprl.evaluate`` and
``resume=`` included), or a Python program adds it with :func:`register`."""

from __future__ import annotations

import dataclasses
import functools
import importlib
import pkgutil
from importlib.metadata import entry_points

from deeprl.algos.contract import Algorithm, OffPolicyAlgorithm, OnPolicyAlgorithm, OwnLoopAlgorithm, TabularAlgorithm
from deeprl.config import error_line

ENTRY_POINTS = "deeprl.algorithms"  # the entry-point group an installed package declares its algorithms in
_REGISTERED: dict[str, type[Algorithm]] = {}


# the families an algorithm belongs to: the two deep loops (deeprl/loops/), and the tabular methods' and policy
# search's own learn
FAMILIES = tuple(family.family for family in (OffPolicyAlgorithm, OnPolicyAlgorithm, TabularAlgorithm, OwnLoopAlgorithm))


def contract_gaps(cls: type) -> list[str]:
    """What ``cls`` lacks of the contract (``deeprl/algos/contract.py``): its abstract methods not
    written, and the class attributes it must set; empty when it keeps the contract."""
    if not (isinstance(cls, type) and issubclass(cls, Algorithm)):
        return [f"is not a subclass of {Algorithm.__module__}.Algorithm"]
    gaps = [f"{method}()" for method in sorted(getattr(cls, "__abstractmethods__", ()))]
    if not isinstance(getattr(cls, "name", None), str):
        gaps.append("name (its algo= name, a str)")
    if not dataclasses.is_dataclass(getattr(cls, "Config", None)):
        gaps.append("Config (the dataclass of its algo.* keys)")
    if getattr(cls, "family", None) not in FAMILIES:
        gaps.append(f"family (one of {', '.join(FAMILIES)}: subclass OffPolicyAlgorithm, OnPolicyAlgorithm, TabularAlgorithm "
                    "or OwnLoopAlgorithm)")
    return gaps


def _refusal(cls: type, gaps: list[str]) -> str:
    return f"{getattr(cls, '__qualname__', cls)!s} does not keep the algorithm contract: it lacks {', '.join(gaps)}"


def register(cls: type[Algorithm]) -> type[Algorithm]:
    """Add an algorithm class from outside ``deeprl/algos/`` (usable as a class decorator); one that
    lacks a piece of the contract is refused with a TypeError naming each piece."""
    gaps = contract_gaps(cls)
    if gaps:
        raise TypeError(f"register: {_refusal(cls, gaps)}")
    _REGISTERED[cls.name] = cls
    return cls


def unregister(name: str) -> None:
    """Remove an algorithm added with :func:`register`."""
    _REGISTERED.pop(name, None)


def _declared(cls: type) -> bool:
    """A class that declares an algorithm: an Algorithm subclass with its own ``name``."""
    return isinstance(cls, type) and issubclass(cls, Algorithm) and "name" in vars(cls)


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
        except (Exception, SystemExit) as err:  # the package's import fails, or exits: say which and why, in one
            # line (a SystemExit would stop every command, algo=dqn included); a signal still stops the command
            broken[entry.name] = f"{where} does not load ({error_line(err)})"
            continue
        gaps = contract_gaps(cls)
        if gaps:
            broken[entry.name] = f"{where}: {_refusal(cls, gaps)}"
            continue
        if cls.name != entry.name:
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
            if _declared(value) and value.__module__ == f"{__name__}.{module.name}":
                gaps = contract_gaps(value)
                if gaps:  # a module of deeprl's own: a bug to fix, said at once
                    raise TypeError(f"{value.__module__}: {_refusal(value, gaps)}")
                found[value.name] = value
    return {**found, **installed()[0], **_REGISTERED}


def catalogue():
    """The algorithms as the config layer takes them (:class:`deeprl.config.catalogue.Catalogue`):
    every one by name, and why each broken entry point does not load."""
    from deeprl.config.catalogue import Catalogue

    return Catalogue(algorithms(), installed()[1])


__all__ = ["ENTRY_POINTS", "FAMILIES", "Algorithm", "algorithms", "catalogue", "contract_gaps", "installed", "register",
           "unregister"]
