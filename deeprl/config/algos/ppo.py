"""The keys of ``deeprl/algos/ppo.py``, and the rules between them."""

from __future__ import annotations

from dataclasses import dataclass

from deeprl.config.algos import POLICY_GRADIENT, algorithm
from deeprl.config.algos.families import OnPolicyConfig, check_minibatches
from deeprl.config.keys import BOOL, CHOICE, FLOAT, INT, UNIT, Rule, key


@algorithm("ppo", "deeprl.algos.ppo:PPO", "on_policy", actions=POLICY_GRADIENT)
@dataclass
class PPOConfig(OnPolicyConfig):
    gae_lambda: float = key(0.95, UNIT, "GAE's lambda")
    minibatch_size: int = key(256, INT(1), "frames per gradient step (a divisor of frames_per_batch)")
    epochs: int = key(4, INT(1), "passes over each batch")
    clip_epsilon: float = key(0.2, FLOAT(0.0, 1.0, low_open=True), "the ratio's clip range")
    anneal_clip: bool = key(False, BOOL, "anneal clip_epsilon as the learning rate")
    entropy_coef: float = key(0.01, FLOAT(0.0), "weight of the entropy bonus")
    value_coef: float = key(0.5, FLOAT(0.0), "weight of the critic's loss")
    value_loss: str = key("l2", CHOICE("l2", "smooth_l1"), "the critic's regression loss")
    clip_value: float | None = key(None, Rule("float_or_null", 0.0, low_open=True),
                                   "null, or clip the value update to this range around the old value")

    @classmethod
    def check(cls, cfg) -> None:
        super().check(cfg)
        check_minibatches(cfg)
