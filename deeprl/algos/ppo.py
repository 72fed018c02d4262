"""Proximal Policy Optimization (Schulman et al., 2017).

A policy-gradient method that reuses each batch for several epochs of minibatch steps without
letting the policy move far: the clipped objective  min(r A, clip(r, 1 - eps, 1 + eps) A),
r = pi(a|s) / pi_old(a|s), stops paying for moving r outside [1 - eps, 1 + eps]. Advantages
from GAE(lambda) (standardised per minibatch), a value loss for the critic, an entropy bonus,
optional value clipping, linear annealing of the learning rate and of eps, gradient clipping.

Reads top to bottom (its keys: ``deeprl/config/algos/ppo.py``): actor and critic, annealing, then one minibatch update: the
ratio, the clipped surrogate, the value loss, the entropy bonus and the diagnostics. The on-policy
loop (``deeprl/loops/on_policy.py``) collects, computes GAE (``deeprl/algos/policy_gradient.py``),
runs the epochs of updates, evaluates and checkpoints.

``algo=recurrent_ppo`` (``deeprl/algos/recurrent_ppo.py``) is this loss with a recurrent policy and critic.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import torch

from deeprl.algos.contract import Loss, OnPolicyAlgorithm
from deeprl.algos.policy_gradient import entropy, standardised

if TYPE_CHECKING:
    from omegaconf import DictConfig


class PPO(OnPolicyAlgorithm):
    terms = ("policy", "value", "entropy")


    def __init__(self, cfg: DictConfig, env, network=None):
        super().__init__(cfg, env, network)
        algo = cfg.algo
        self.epochs, self.minibatches = algo.epochs, algo.frames_per_batch // algo.minibatch_size
        # a tensor, so that annealing it does not recompile a compiled update
        self.clip_epsilon = torch.tensor(algo.clip_epsilon, device=next(self.actor.parameters()).device)

    def set_progress(self, fraction: float) -> None:
        super().set_progress(fraction)
        left = 1.0 - fraction if self.cfg.algo.anneal_clip else 1.0
        self.clip_epsilon.fill_(self.cfg.algo.clip_epsilon * left)

    def policy(self, batch):
        """pi(.|s) over the minibatch's steps (recurrent PPO reads them as sequences)."""
        return self.actor.get_dist(batch)

    def losses(self, batch) -> Loss:
        """L = L_clip + c_V L_V - c_H H on a minibatch, with its diagnostics."""
        algo, eps = self.cfg.algo, self.clip_epsilon
        advantage = batch["advantage"].squeeze(-1)
        if algo.normalize_advantage:
            advantage = standardised(advantage)
        dist = self.policy(batch)
        # log r = log pi(a|s) - log pi_old(a|s), pi_old the policy that collected the batch
        log_ratio = dist.log_prob(batch["action"]) - batch["action_log_prob"]
        # the clipped surrogate  min(r A, clip(r, 1 - eps, 1 + eps) A)  (clipped in log space, as TorchRL does)
        clipped_log_ratio = log_ratio.clamp((1 - eps).log(), (1 + eps).log())
        surrogate = (log_ratio.exp() * advantage).minimum(clipped_log_ratio.exp() * advantage)
        loss_policy = -surrogate.mean()
        # the critic's loss, (V(s) - V_target)^2, optionally no better than with V clipped to V_old +- clip_value
        value = self.state_value(batch)
        loss_value = self.regression(value, batch["value_target"], algo.value_loss)
        if algo.clip_value is not None:
            old = batch["state_value"]
            clipped_value = old + (value - old).clamp(-algo.clip_value, algo.clip_value)
            loss_value = loss_value.maximum(self.regression(clipped_value, batch["value_target"], algo.value_loss))
        loss_value = algo.value_coef * loss_value.mean()
        # diagnostics: E[log pi_old - log pi] (the KL's simple estimator) and how often r was clipped
        diagnostics = {"approx_kl": -log_ratio.detach().mean(),
                       "clip_fraction": (clipped_log_ratio != log_ratio).float().mean()}
        if algo.entropy_coef == 0:  # no entropy term without its bonus (a TanhNormal's costs a sample per step)
            return Loss(loss_policy + loss_value, {"policy": loss_policy, "value": loss_value}, diagnostics)
        policy_entropy = entropy(dist).mean()
        loss_entropy = -algo.entropy_coef * policy_entropy  # the bonus: maximise H, minimise -c_H H
        return Loss(loss_policy + loss_value + loss_entropy,
                    {"policy": loss_policy, "value": loss_value, "entropy": loss_entropy},
                    {**diagnostics, "entropy": policy_entropy.detach()})
