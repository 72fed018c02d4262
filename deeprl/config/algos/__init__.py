"""The algorithms deeprl ships, as the config layer knows them before anything is built.

An algorithm is its module under ``deeprl/algos/`` (the torch code, the lesson) and its keys here,
in the module of the same name: one dataclass of ``algo.*`` keys (each a
:func:`~deeprl.config.keys.key`), its ``check(cfg)`` classmethod for the rules between keys, and one
:func:`algorithm` line that registers it: its ``algo=`` name, its class by import path
(``"deeprl.algos.sac:SAC"``, imported only where a run is built), its family, the actions it learns
on and its network on the pixel games. Hydra composes ``algo=<name>`` from the dataclass and
validation reads the rest, without torch: the algorithm modules import torch at their top, and a
config error answers in well under a second. The envs' keys live in ``deeprl/config/envs.py`` for the
same reason."""

from __future__ import annotations

import importlib
import pkgutil
from dataclasses import dataclass, field
from typing import Any, Callable

# the families an algorithm belongs to: the two deep loops (deeprl/loops/), and the tabular methods' and
# the own-loop methods' (policy search, imitation) own learn()
FAMILIES = ("off_policy", "on_policy", "tabular", "own_loop")
BOTH = ("discrete", "continuous")
# and a MultiDiscrete space's actions (env=gym), which the actor-critic's factorised categorical takes
POLICY_GRADIENT = (*BOTH, "multi_discrete")


@dataclass(frozen=True)
class AlgorithmEntry:
    """What deeprl knows of algorithm ``name`` before building it (its class's attributes, which
    :class:`deeprl.algos.contract.Algorithm` copies from here)."""

    name: str
    Config: type  # the dataclass of its algo.* keys; its check(cfg) holds the rules between them
    build: str  # "module:Class", imported by load()
    family: str  # one of FAMILIES: which loop trains it
    actions: tuple[str, ...] = BOTH  # the action spaces it learns on: an env with others is refused before building
    pixel_network: str | None = None  # the network group on the pixel games when none is named (None: the MLP)
    loaded: Any = field(default=None, compare=False, repr=False)  # the class itself, for one registered as a class

    @property
    def own_loop(self) -> bool:
        """Whether its own ``learn(run, env, eval_env)`` trains it (no collector, no network to compile)."""
        return self.family in ("tabular", "own_loop")

    def check(self, cfg) -> None:
        """The rules between its keys (``Config.check``): raise ConfigError."""
        check = getattr(self.Config, "check", None)
        if check is not None:
            check(cfg)

    def load(self) -> type:
        """The algorithm's class, imported (torch with it)."""
        if self.loaded is not None:
            return self.loaded
        module, _, name = self.build.partition(":")
        return getattr(importlib.import_module(module), name)

    @classmethod
    def of_class(cls, algorithm: type) -> AlgorithmEntry:
        """The entry of a class that carries its own attributes (an installed package's, a registered one)."""
        return cls(algorithm.name, algorithm.Config, f"{algorithm.__module__}:{algorithm.__qualname__}", algorithm.family,
                   tuple(algorithm.actions), algorithm.pixel_network, loaded=algorithm)


ALGORITHMS: dict[str, AlgorithmEntry] = {}


def algorithm(name: str, build: str, family: str, actions: tuple[str, ...] = BOTH,
              pixel_network: str | None = None) -> Callable[[type], type]:
    """Register the keys dataclass it decorates as algorithm ``name`` (stacked, as algorithm each
    name: Q-learning, SARSA and expected SARSA share their keys)."""
    if family not in FAMILIES:
        raise ValueError(f"algorithm {name}: family must be one of {', '.join(FAMILIES)}, got {family!r}")

    def register(keys: type) -> type:
        ALGORITHMS[name] = AlgorithmEntry(name, keys, build, family, tuple(actions), pixel_network)
        return keys

    return register


def shipped() -> dict[str, AlgorithmEntry]:
    """Every algorithm deeprl ships, by name: this package's modules imported (keys only, no torch)."""
    for module in pkgutil.iter_modules(__path__):
        importlib.import_module(f"{__name__}.{module.name}")  # once: then Python's module cache answers
    return dict(ALGORITHMS)


def entry_of(cls: type) -> AlgorithmEntry | None:
    """The registration of the class at ``cls``'s import path (None: not one deeprl ships)."""
    path = f"{cls.__module__}:{cls.__qualname__}"
    shipped()
    return next((entry for entry in ALGORITHMS.values() if entry.build == path), None)


__all__ = ["ALGORITHMS", "BOTH", "POLICY_GRADIENT", "FAMILIES", "AlgorithmEntry", "algorithm", "entry_of", "shipped"]
