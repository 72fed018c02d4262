"""Advantage actor-critic (A2C; the synchronous form of Mnih et al., 2016).

The actor follows the policy gradient  grad log pi(a|s) * A(s, a);  the critic V(s) both learns
from the same batch and supplies the baseline, so A = (return estimate) - V(s). The return
estimate is either the n-step return (``advantage=nstep``: every step's discounted reward to
the end of its env copy's rollout, then V of the state there, i.e. TD(1) over the rollout, as
in A3C) or GAE(lambda) (``advantage=gae``). One gradient step per batch, no reuse of old data.

Actor and critic have separate torsos by default; ``algo.shared_torso=true`` feeds both heads
from one torso (the A3C paper's layout).

Reads top to bottom (its keys: ``deeprl/config/algos/a2c.py``): actor and critic, then the update: the policy gradient, the
critic's regression and the entropy bonus. The on-policy loop (``deeprl/loops/on_policy.py``)
collects and computes the advantages (``deeprl/algos/policy_gradient.py``: the formulas).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from deeprl.algos.contract import Loss, OnPolicyAlgorithm
from deeprl.algos.policy_gradient import entropy, standardised

if TYPE_CHECKING:
    from omegaconf import DictConfig


class A2C(OnPolicyAlgorithm):
    terms = ("policy", "value", "entropy")

    def __init__(self, cfg: DictConfig, env, network=None):
        super().__init__(cfg, env, network)
        self.advantage = "gae" if cfg.algo.advantage == "gae" else "returns"  # nstep: TD(1) over the rollout

    def losses(self, batch) -> Loss:
        """L = L_policy + c_V L_V - c_H H on a batch."""
        algo = self.cfg.algo
        advantage = batch["advantage"].squeeze(-1)  # A(s_t, a_t) = (return estimate) - V(s_t)
        if algo.normalize_advantage:
            advantage = standardised(advantage)
        dist = self.actor.get_dist(batch)
        # the actor ascends  grad log pi(a_t|s_t) A_t
        loss_policy = -(dist.log_prob(batch["action"]) * advantage).mean()
        # the critic regresses V(s_t) on the return estimate, weighted by value_coef
        loss_value = algo.value_coef * self.regression(self.value(batch["observation"]), batch["value_target"],
                                                       algo.value_loss).mean()
        if algo.entropy_coef == 0:
            return Loss(loss_policy + loss_value, {"policy": loss_policy, "value": loss_value})
        policy_entropy = entropy(dist).mean()  # an entropy bonus keeps the policy from collapsing early
        loss_entropy = -algo.entropy_coef * policy_entropy
        return Loss(loss_policy + loss_value + loss_entropy,
                    {"policy": loss_policy, "value": loss_value, "entropy": loss_entropy},
                    {"entropy": policy_entropy.detach()})
