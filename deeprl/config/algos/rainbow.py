"""The keys of ``deeprl/algos/rainbow.py``, and the rules between them."""

from __future__ import annotations

from dataclasses import dataclass

from deeprl.config.algos import algorithm
from deeprl.config.algos.dqn import DQNConfig
from deeprl.config.keys import BOOL, CHOICE, FLOAT, INT, UNIT, ConfigError, key


# a return distribution per action
@algorithm("rainbow", "deeprl.algos.rainbow:Rainbow", "off_policy", actions=("discrete",), pixel_network="minatar_cnn")
@dataclass
class RainbowConfig(DQNConfig):
    n_steps: int = key(3, INT(1), "TD target over n rewards, then bootstrap (Rainbow's 3)")
    distributional: str = key("c51", CHOICE("c51", "qr", "none"),
                              "c51 (probabilities on fixed atoms) | qr (quantiles, QR-DQN) | none (Q, DQN's TD error)")
    atoms: int = key(51, INT(2), "C51's atoms on [v_min, v_max] | QR-DQN's quantiles")
    v_min: float = key(-10.0, FLOAT(), "C51: the lowest return the atoms cover (Rainbow's Atari -10)")
    v_max: float = key(10.0, FLOAT(), "C51: the highest return the atoms cover")
    dueling: bool = key(True, BOOL, "a value and an advantage stream, Q = V + A - mean_a A")
    prioritized: bool = key(True, BOOL, "replay in proportion to priority^alpha, losses weighted by importance")
    priority_alpha: float = key(0.5, UNIT, "how much the priorities count (0: uniform replay)")
    priority_beta: float = key(0.4, UNIT, "the importance weights' exponent at the start, rising linearly to 1")
    noisy: bool = key(True, BOOL, "noisy linear layers explore instead of epsilon-greedy")
    noisy_std: float = key(0.5, FLOAT(0.0, low_open=True), "a noisy layer's initial sigma, times 1/sqrt(inputs)")
    eps_start: float = key(0.0, UNIT, "epsilon-greedy: initial exploration rate (0: noisy nets explore)")
    eps_end: float = key(0.0, UNIT, "epsilon-greedy: final exploration rate")

    @classmethod
    def check(cls, cfg) -> None:
        super().check(cfg)
        a = cfg.algo
        if a.distributional == "c51" and a.v_min >= a.v_max:
            raise ConfigError(f"algo.v_min: expected < algo.v_max ({a.v_max}), got {a.v_min}")
        if not a.noisy and a.eps_start == 0:
            raise ConfigError("algo.eps_start: expected > 0 with algo.noisy=false (nothing else explores), got 0.0")
