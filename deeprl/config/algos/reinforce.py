"""The keys of ``deeprl/algos/reinforce.py``, and the rules between them."""

from __future__ import annotations

from dataclasses import dataclass

from deeprl.config.algos import POLICY_GRADIENT, algorithm
from deeprl.config.algos.families import OnPolicyConfig
from deeprl.config.keys import BOOL, CHOICE, INT, key


@algorithm("reinforce", "deeprl.algos.reinforce:Reinforce", "on_policy", actions=POLICY_GRADIENT)
@dataclass
class ReinforceConfig(OnPolicyConfig):
    frames_per_batch: int = key(4096, INT(1), "frames per update, summed over env copies; only complete episodes count")
    baseline: bool = key(True, BOOL, "subtract a learned V(s) from the reward-to-go (the \"critic\" network)")
    value_loss: str = key("l2", CHOICE("l2", "smooth_l1"), "the baseline's regression loss")
