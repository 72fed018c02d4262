"""The keys of ``deeprl/algos/irl.py``, and the rules between them."""

from __future__ import annotations

from dataclasses import dataclass

from deeprl.config.algos import algorithm
from deeprl.config.keys import FLOAT, INT, UNIT, Rule, key


@algorithm("maxent_irl", "deeprl.algos.irl:MaxEntIRL", "tabular")
@dataclass
class MaxEntIRLConfig:
    expert: str = key("optimal", Rule("str"), "optimal (value iteration's policy) | a finished run's directory, same env")
    expert_episodes: int = key(100, INT(1), "demonstrated episodes")
    expert_noise: float = key(0.0, UNIT, "the demonstrations' chance of a uniformly random action at each step")
    iterations: int = key(200, INT(1), "gradient steps on theta")
    lr: float = key(0.1, FLOAT(0.0, low_open=True), "Adam's step size on theta")
    gamma: float = key(0.9, UNIT, "discount of the soft backup, of the plan on R_theta and of the comparison with value "
                                  "iteration")
    log_interval: int = key(10, INT(1), "iterations between plans on R_theta (irl/plan_return)")
