"""The algorithms: one module each in this package, one :class:`~deeprl.algos.contract.Algorithm`
subclass each (the contract), its keys and its registration in the config layer's module of the same
name (``deeprl/config/algos/``). An algorithm defined elsewhere joins in one of two ways: an
installed package declares it under the ``deeprl.algorithms`` entry point group (``myq = "myq:MyQ"``
in its ``pyproject.toml``; every command finds it, ``deeprl.evaluate`` and ``resume=`` included), or
a Python program adds it with :func:`register`.

This module imports no algorithm, and so no torch, until a class is asked for: the CLI composes and
validates a config from :func:`catalogue` (the registrations), and imports the one class it builds."""

from __future__ import annotations

import dataclasses
import functools
from importlib.metadata import entry_points

from deeprl.config import error_line
from deeprl.config.algos import FAMILIES, AlgorithmEntry, shipped
from deeprl.config.catalogue import Catalogue
from deeprl.config.envs import installed_envs

ENTRY_POINTS = "deeprl.algorithms"  # the entry-point group an installed package declares its algorithms in
_REGISTERED: dict[str, type] = {}


def contract_gaps(cls: type) -> list[str]:
    """What ``cls`` lacks of the contract (``deeprl/algos/contract.py``): its abstract methods not
    written, and the class attributes it must set; empty when it keeps the contract."""
    from deeprl.algos.contract import Algorithm  # here, not at the top: the contract imports torch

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
    if "check" in vars(cls):
        gaps.append("check on its Config (the rules between keys are the keys dataclass's classmethod check(cls, cfg))")
    return gaps


def _refusal(cls: type, gaps: list[str]) -> str:
    return f"{getattr(cls, '__qualname__', cls)!s} does not keep the algorithm contract: it lacks {', '.join(gaps)}"


def register(cls: type) -> type:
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


@functools.lru_cache(maxsize=1)  # once per process: the entry points are the installed packages'
def installed() -> tuple[dict[str, type], dict[str, str]]:
    """The algorithms installed packages declare under :data:`ENTRY_POINTS`, and by name the reason
    each entry point that does not give an algorithm fails (it is left out, so that one broken package
    stops only the commands that name it)."""
    found: dict[str, type] = {}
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


def catalogue() -> Catalogue:
    """The algorithms as the config layer takes them: every one by name (deeprl's registrations, then
    installed packages', then registered ones), and why each broken entry point does not load. Only
    installed packages' modules are imported here."""
    found, broken = installed()
    installed_envs()  # and installed packages' envs: the env group's options, before anything composes
    return Catalogue({**shipped(), **{name: AlgorithmEntry.of_class(cls) for name, cls in {**found, **_REGISTERED}.items()}},
                     broken)


def algorithms() -> dict[str, type]:
    """Every algorithm's class by its ``algo=`` name, each imported (torch with them); a class of
    deeprl's own that does not keep the contract is a bug, raised at once."""
    classes = {}
    for name, entry in catalogue().found.items():
        cls = classes[name] = entry.load()
        gaps = contract_gaps(cls)
        if gaps:
            raise TypeError(f"{cls.__module__}: {_refusal(cls, gaps)}")
    return classes


__all__ = ["ENTRY_POINTS", "FAMILIES", "algorithms", "catalogue", "contract_gaps", "installed", "register", "unregister"]
