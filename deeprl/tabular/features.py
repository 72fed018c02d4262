"""Feature sets for approximate (linear) Q-learning, Q(s, a) = w . f(s, a), pluggable the way networks
are: ``algo.features=<name>`` picks one registered here, and a program adds its own with
:func:`register_features` (a name, so a run's config names no code). A feature set maps a course MDP
to its q-state features ``[S, A, F]``.

* ``onehot``: one feature per (s, a), on which linear Q-learning is tabular Q-learning;
* ``grid``: R&N's (1, x, y) per action, on the grid worlds;
* ``pacman``: the decks' Pac-Man features (:func:`deeprl.envs.pacman.pacman_features`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Callable

from deeprl.config import ConfigError

if TYPE_CHECKING:
    import torch

    from deeprl.envs.mdp import TabularMDP

FEATURES: dict[str, Callable[[TabularMDP], torch.Tensor]] = {}


def register_features(name: str):
    """Register ``function(mdp) -> [S, A, F]`` as ``algo.features=<name>`` (usable as a decorator)."""

    def add(function: Callable[[TabularMDP], torch.Tensor]) -> Callable[[TabularMDP], torch.Tensor]:
        FEATURES[name] = function
        return function

    return add


def feature_table(name: str, mdp: TabularMDP) -> torch.Tensor:
    """The features ``[S, A, F]`` (float64) of feature set ``name`` on ``mdp``; an unknown name is one line."""
    import torch

    if name not in FEATURES:
        raise ConfigError(f"algo.features: expected one of {', '.join(sorted(FEATURES))} (or a name given to "
                          f"deeprl.tabular.register_features), got {name!r}")
    f = torch.as_tensor(FEATURES[name](mdp), dtype=torch.float64)
    if f.ndim != 3 or tuple(f.shape[:2]) != (mdp.num_states, mdp.num_actions):
        raise ConfigError(f"algo.features: {name!r} must give [S, A, F] = [{mdp.num_states}, {mdp.num_actions}, F] "
                          f"features, got shape {list(f.shape)}")
    return f


@register_features("onehot")
def onehot(mdp: TabularMDP) -> torch.Tensor:
    from deeprl.tabular.control import one_hot_features

    return one_hot_features(mdp.num_states, mdp.num_actions)


@register_features("grid")
def grid(mdp: TabularMDP) -> torch.Tensor:
    from deeprl.tabular.control import grid_features

    return grid_features(mdp.states, mdp.num_actions)


@register_features("pacman")
def pacman(mdp: TabularMDP) -> torch.Tensor:
    from deeprl.envs.pacman import pacman_features

    if mdp.name != "pacman":
        raise ConfigError(f"algo.features: 'pacman' reads a Pac-Man maze's states, got env={mdp.name}")
    return pacman_features(mdp)
