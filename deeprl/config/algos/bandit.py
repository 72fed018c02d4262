"""The keys of ``deeprl/algos/bandit.py``, and the rules between them."""

from __future__ import annotations

from dataclasses import dataclass

from deeprl.config.algos import algorithm
from deeprl.config.keys import BOOL, CHOICE, FLOAT, INT, UNIT, ConfigError, Rule, key


@algorithm("bandit", "deeprl.algos.bandit:Bandit", "tabular")
@dataclass
class BanditConfig:
    selection: str = key("epsilon_greedy", CHOICE("greedy", "epsilon_greedy", "softmax", "ucb"), "how an arm is picked")
    epsilon: float = key(0.1, UNIT, "epsilon-greedy's exploration rate")
    step_size: float | None = key(None, Rule("float_or_null", 0.0, 1.0, low_open=True),
                                  "null: sample average 1/N(a); a number: constant step size")
    initial_value: float = key(0.0, FLOAT(), "Q_1(a); 5.0 = optimistic initial values")
    temperature: float = key(1.0, FLOAT(0.0, low_open=True), "softmax temperature")
    ucb_c: float = key(2.0, FLOAT(0.0), "UCB's exploration weight c")
    runs: int = key(2000, INT(1), "independent bandits")
    steps: int = key(1000, INT(1), "pulls per bandit")
    stationary: bool = key(True, BOOL, "false: q*(a) take random-walk steps (use a constant step size)")
    walk_std: float = key(0.01, FLOAT(0.0), "the random walk's step std")

    @classmethod
    def check(cls, cfg) -> None:
        if cfg.env.name != "bandit10":
            raise ConfigError(f"env: the bandit testbed runs on env=bandit10, got {cfg.env.name!r}")
