"""The keys of ``deeprl/algos/pqn.py``, and the rules between them."""

from __future__ import annotations

from dataclasses import dataclass

from deeprl.config.algos import algorithm
from deeprl.config.algos.families import OnPolicyLoopConfig, check_minibatches
from deeprl.config.keys import FLOAT, INT, UNIT, ConfigError, key


# one Q-value per action
@algorithm("pqn", "deeprl.algos.pqn:PQN", "on_policy", actions=("discrete",), pixel_network="minatar_cnn")
@dataclass
class PQNConfig(OnPolicyLoopConfig):
    # 10: the paper's; the family's 0.5 is PPO's
    max_grad_norm: float = key(10.0, FLOAT(0.0, low_open=True), "clip the gradient norm")
    q_lambda: float = key(0.65, UNIT, "lambda of the Q(lambda) targets (0: one-step Q-learning targets)")
    # 4 epochs of minibatches of 128 (32 steps a batch of 1024): with 2 of 256 CartPole did not learn in 200k frames
    epochs: int = key(4, INT(1), "passes over each batch")
    minibatch_size: int = key(128, INT(1), "frames per gradient step (a divisor of frames_per_batch)")
    eps_start: float = key(1.0, UNIT, "epsilon-greedy: initial exploration rate")
    eps_end: float = key(0.05, UNIT, "epsilon-greedy: final exploration rate")
    eps_decay: float = key(0.25, FLOAT(0.0, 1.0, low_open=True), "the share of total_frames over which epsilon decays")

    @classmethod
    def check(cls, cfg) -> None:
        super().check(cfg)
        check_minibatches(cfg)
        a = cfg.algo
        if a.eps_end > a.eps_start:
            raise ConfigError(f"algo.eps_end: expected <= algo.eps_start ({a.eps_start}), got {a.eps_end}")
