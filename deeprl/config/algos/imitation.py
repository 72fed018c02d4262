"""The keys of ``deeprl/algos/imitation.py``, and the rules between them."""

from __future__ import annotations

from dataclasses import dataclass

from deeprl.config.algos import algorithm
from deeprl.config.keys import BOOL, FLOAT, INT, UNIT, Rule, key


# the clone is a classifier of the expert's actions
@algorithm("behaviour_cloning", "deeprl.algos.imitation:BehaviourCloning", "own_loop", actions=("discrete",))
@dataclass
class BehaviourCloningConfig:
    expert: str = key("optimal", Rule("str"), "optimal (value iteration's policy, on a course MDP) | a finished run's "
                                               "directory, on the same env")
    demonstrations: str | None = key(None, Rule("str_or_null"), "a directory of demonstrations (python -m deeprl.evaluate "
                                                                 "RUN --record); null: record algo.expert_episodes")
    expert_episodes: int = key(10, INT(1), "episodes recorded from the expert when algo.demonstrations is null")
    updates: int = key(1000, INT(1), "gradient steps per fit, on minibatches drawn from D")
    batch_size: int = key(256, INT(1), "(observation, action) pairs per gradient step")
    lr: float = key(3e-3, FLOAT(0.0, low_open=True), "Adam's step size")
    gamma: float = key(0.9, UNIT, "course MDPs: the discount of value iteration's expert and of the comparison with it")


# the clone is a classifier of the expert's actions
@algorithm("dagger", "deeprl.algos.imitation:DAgger", "own_loop", actions=("discrete",))
@dataclass
class DAggerConfig(BehaviourCloningConfig):
    iterations: int = key(10, INT(1), "rounds of run the mixture, label with the expert, fit on all of D")
    episodes: int = key(10, INT(1), "episodes of the mixture per iteration (env copies)")
    beta: float = key(0.5, UNIT, "beta_i = beta^i: how often iteration i takes the expert's action (0: the clone's only)")
    refit: bool = key(False, BOOL, "true: each iteration fits a freshly initialised clone on all of D, as Ross et al. "
                                   "train a new classifier; false: the fit goes on from the last iteration's weights")
