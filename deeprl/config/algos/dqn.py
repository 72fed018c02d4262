"""The keys of ``deeprl/algos/dqn.py``, and the rules between them."""

from __future__ import annotations

from dataclasses import dataclass

from deeprl.config.algos import algorithm
from deeprl.config.algos.families import OffPolicyConfig
from deeprl.config.keys import BOOL, CHOICE, FLOAT, INT, UNIT, ConfigError, Rule, key


# one Q-value per action
@algorithm("dqn", "deeprl.algos.dqn:DQN", "off_policy", actions=("discrete",), pixel_network="minatar_cnn")
@dataclass
class DQNConfig(OffPolicyConfig):
    lr: float = key(1e-3, FLOAT(0.0, low_open=True), "Adam step size")
    gamma: float = key(0.99, UNIT, "discount")
    n_steps: int = key(1, INT(1), "TD target over n rewards, then bootstrap (Rainbow's multi-step returns)")
    eps_start: float = key(1.0, UNIT, "epsilon-greedy: initial exploration rate")
    eps_end: float = key(0.05, UNIT, "epsilon-greedy: final exploration rate")
    eps_anneal_frames: int = key(10_000, INT(1), "frames over which epsilon decays linearly")
    loss: str = key("smooth_l1", CHOICE("smooth_l1", "l2"), "TD error loss: smooth_l1 (Huber) or l2")
    double_dqn: bool = key(True, BOOL, "choose a' with the online net, value it with the target net")
    target_update: str = key("soft", CHOICE("soft", "hard"),
                             "soft (Polyak, tau per step) | hard (copy every target_update_interval steps)")
    tau: float = key(0.005, FLOAT(0.0, 1.0, low_open=True), "soft target update rate")
    target_update_interval: int = key(500, INT(1), "gradient steps between hard target copies")
    max_grad_norm: float | None = key(10.0, Rule("float_or_null", 0.0, low_open=True), "clip the gradient norm (null: no clipping)")

    @classmethod
    def check(cls, cfg) -> None:
        super().check(cfg)
        if cfg.algo.eps_end > cfg.algo.eps_start:
            raise ConfigError(f"algo.eps_end: expected <= algo.eps_start ({cfg.algo.eps_start}), got {cfg.algo.eps_end}")
