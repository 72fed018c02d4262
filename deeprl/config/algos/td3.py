"""The keys of ``deeprl/algos/td3.py``, and the rules between them."""

from __future__ import annotations

from dataclasses import dataclass

from deeprl.config.algos import algorithm
from deeprl.config.algos.families import OffPolicyConfig
from deeprl.config.keys import CHOICE, FLOAT, INT, UNIT, Rule, key


# a deterministic actor and Q(s, a) critics
@algorithm("td3", "deeprl.algos.td3:TD3", "off_policy", actions=("continuous",))
@dataclass
class TD3Config(OffPolicyConfig):
    batch_size: int = key(256, INT(1), "transitions per gradient step")
    updates_per_batch: int = key(64, INT(1), "critic steps per collected batch (one per frame)")
    lr: float = key(1e-3, FLOAT(0.0, low_open=True), "Adam step size of the actor and the critics")
    gamma: float = key(0.99, UNIT, "discount")
    tau: float = key(0.005, FLOAT(0.0, 1.0, low_open=True), "Polyak rate of the target networks")
    policy_delay: int = key(2, INT(1), "critic steps per actor (and target) step")
    exploration: str = key("gaussian", CHOICE("gaussian", "ornstein_uhlenbeck"),
                           "the noise added to mu(s) while collecting: independent per step, or correlated in time")
    exploration_noise: float = key(0.1, FLOAT(0.0), "the exploration noise's std (sigma of the Ornstein-Uhlenbeck process)")
    policy_noise: float = key(0.2, FLOAT(0.0), "std of the target policy's smoothing noise")
    noise_clip: float = key(0.5, FLOAT(0.0), "the smoothing noise is clipped to +-noise_clip")
    loss: str = key("l2", CHOICE("l2", "smooth_l1"), "the critics' regression loss")
    max_grad_norm: float | None = key(None, Rule("float_or_null", 0.0, low_open=True), "clip the gradient norm (null: no clipping)")
