"""The keys of ``deeprl/algos/sac.py``, and the rules between them."""

from __future__ import annotations

from dataclasses import dataclass

from deeprl.config.algos import algorithm
from deeprl.config.algos.families import OffPolicyConfig
from deeprl.config.keys import CHOICE, FLOAT, INT, MAYBE_FLOAT, UNIT, Rule, key


# a Gaussian actor and Q(s, a) critics
@algorithm("sac", "deeprl.algos.sac:SAC", "off_policy", actions=("continuous",))
@dataclass
class SACConfig(OffPolicyConfig):
    frames_per_batch: int = key(64, INT(1), "frames collected between rounds of gradient steps")
    updates_per_batch: int = key(64, INT(1), "gradient steps per collected batch (one per frame: SAC's usual ratio)")
    batch_size: int = key(256, INT(1), "transitions per gradient step")
    lr: float = key(3e-4, FLOAT(0.0, low_open=True), "Adam step size of the actor and the critics")
    alpha_lr: float = key(3e-4, FLOAT(0.0, low_open=True), "Adam step size of the temperature")
    gamma: float = key(0.99, UNIT, "discount")
    tau: float = key(0.005, FLOAT(0.0, 1.0, low_open=True), "Polyak rate of the target critics")
    alpha_init: float = key(1.0, FLOAT(0.0, low_open=True), "the temperature at the start")
    target_entropy: float | None = key(None, MAYBE_FLOAT, "the entropy alpha steers toward (null: -action_dim)")
    loss: str = key("l2", CHOICE("l2", "smooth_l1"), "the critics' regression loss")
    max_grad_norm: float | None = key(None, Rule("float_or_null", 0.0, low_open=True), "clip the gradient norm (null: no clipping)")
