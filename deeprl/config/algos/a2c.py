"""The keys of ``deeprl/algos/a2c.py``, and the rules between them."""

from __future__ import annotations

from dataclasses import dataclass

from deeprl.config.algos import POLICY_GRADIENT, algorithm
from deeprl.config.algos.families import OnPolicyConfig
from deeprl.config.keys import CHOICE, FLOAT, INT, UNIT, key


@algorithm("a2c", "deeprl.algos.a2c:A2C", "on_policy", actions=POLICY_GRADIENT)
@dataclass
class A2CConfig(OnPolicyConfig):
    frames_per_batch: int = key(128, INT(1), "frames per update, summed over env copies (frames_per_batch / num_envs steps each)")
    advantage: str = key("gae", CHOICE("gae", "nstep"), "gae | nstep (TD(1) to the end of each copy's rollout, bootstrapped there)")
    gae_lambda: float = key(0.95, UNIT, "GAE's lambda (advantage=gae)")
    entropy_coef: float = key(0.01, FLOAT(0.0), "weight of the entropy bonus")
    value_coef: float = key(0.5, FLOAT(0.0), "weight of the critic's loss")
    value_loss: str = key("l2", CHOICE("l2", "smooth_l1"), "the critic's regression loss")
