"""Soft Actor-Critic (Haarnoja et al., 2018), for continuous actions.

The actor is a Gaussian squashed by tanh into the action bounds; it maximises
E[ min_i Q_i(s, a) - alpha log pi(a|s) ], the return plus the policy's entropy weighted by the
temperature alpha. Twin Q-networks regress  r + gamma (1 - terminated) (min_i Q_target,i(s', a')
- alpha log pi(a'|s')),  a' ~ pi(.|s'), with target networks moved by Polyak averaging. alpha is
learnt too, toward a target entropy (-action_dim by default): it grows while the policy is more
certain than that and shrinks while it is less. Truncation bootstraps, termination does not.

Reads top to bottom (its keys: ``deeprl/config/algos/sac.py``): the actor, the twin critics and their targets, the temperature,
one optimizer over the three, then the soft target, the three losses and one update. The off-policy loop
(``deeprl/loops/off_policy.py``) collects, replays, evaluates and checkpoints, as for DQN.
"""

from __future__ import annotations

import copy
import math
from typing import TYPE_CHECKING

import torch

from deeprl.algos.contract import Loss, OffPolicyAlgorithm
from deeprl.algos.policy_gradient import rsample_with_log_prob
from deeprl.nets.actor_critic import greedy_policy
from deeprl.nets.continuous import continuous_spec, make_critic, make_tanh_normal_actor, q_values

if TYPE_CHECKING:
    from omegaconf import DictConfig


class SAC(OffPolicyAlgorithm):
    terms = ("qvalue", "actor", "alpha")

    def __init__(self, cfg: DictConfig, env, network=None):
        super().__init__(cfg, env, network)
        algo = self.algo = cfg.algo
        spec = self.action_spec = continuous_spec(env, self.name)
        # ---- the squashed-Gaussian actor explores by sampling; evaluation takes its mode ----
        self.actor = make_tanh_normal_actor(cfg, env, network)
        # ---- twin critics, each with its Polyak-averaged target ------------------------------
        self.critics = torch.nn.ModuleList([make_critic(cfg, env, network) for _ in range(2)])
        self.target_critics = copy.deepcopy(self.critics).requires_grad_(False)
        # ---- the temperature, learnt as log(alpha) so that alpha stays positive ---------------
        device = next(self.actor.parameters()).device
        self.temperature = torch.nn.ParameterDict({"log_alpha": torch.nn.Parameter(torch.tensor(math.log(algo.alpha_init),
                                                                                             device=device))})
        self.log_alpha = self.temperature["log_alpha"]
        self.target_entropy = -float(spec.shape[-1]) if algo.target_entropy is None else algo.target_entropy
        networks = [*self.actor.parameters(), *self.critics.parameters()]
        self.optimizer = self.adam([{"params": networks, "lr": algo.lr},
                                    {"params": [self.log_alpha], "lr": algo.alpha_lr}], lr=algo.lr)

    def checkpoint_components(self) -> dict:
        return {"actor": self.actor, "critics": self.critics, "target_critics": self.target_critics,
                "temperature": self.temperature, "optimizer": self.optimizer}

    def behaviour_policy(self):
        return self.actor  # it samples

    def eval_policy(self):
        """The squashed mean, computed from the actor's loc without building its distribution (PPO's greedy head)."""
        return greedy_policy(self.actor, self.action_spec)

    def eval_components(self) -> dict:
        return {"actor": self.actor}

    def soft_target(self, batch):
        """y = r + gamma (1 - terminated) (min_i Q_target,i(s', a') - alpha log pi(a'|s')),  a' ~ pi(.|s')."""
        after, alpha = batch["next"], self.log_alpha.detach().exp()
        with torch.no_grad():
            next_action, next_log_prob = rsample_with_log_prob(self.actor.get_dist(after.select("observation")))
            next_q = q_values(self.target_critics, after["observation"], next_action).min(0).values
            soft_value = next_q - alpha * next_log_prob  # V(s') of the maximum-entropy objective
            not_terminated = (~after["terminated"]).squeeze(-1).to(soft_value.dtype)
            return after["reward"].squeeze(-1) + self.algo.gamma * not_terminated * soft_value

    def losses(self, batch) -> Loss:
        """The critics', the actor's and the temperature's losses, each a mean over the minibatch, and their sum."""
        alpha = self.log_alpha.detach().exp()
        # the twin critics regress on the soft target: Sum_i (Q_i(s, a) - y)^2
        q = q_values(self.critics, batch["observation"], batch["action"])
        loss_qvalue = self.regression(q, self.soft_target(batch).expand_as(q), self.algo.loss).sum(0).mean()
        # the actor, reparameterised (a = tanh(mu + sigma eps) scaled), maximises min_i Q_i(s, a) - alpha log pi(a|s);
        # the critics are read with their parameters detached: this loss moves the actor only
        action, log_prob = rsample_with_log_prob(self.actor.get_dist(batch.select("observation")))
        loss_actor = (alpha * log_prob - q_values(self.critics, batch["observation"], action, detached=True).min(0).values).mean()
        # the temperature: alpha grows while the entropy -log pi is below its target, shrinks above it
        loss_alpha = (-self.log_alpha * (log_prob.detach() + self.target_entropy)).mean()
        # one step on the sum: each term's gradient reaches only its own parameters (the detachments above)
        return Loss(loss_qvalue + loss_actor + loss_alpha,
                    {"qvalue": loss_qvalue, "actor": loss_actor, "alpha": loss_alpha},
                    {"alpha": alpha, "entropy": -log_prob.detach().mean()})

    def update(self, batch) -> dict:
        loss = self.losses(batch)
        grad_norm = self.gradient_step(loss.total, self.algo.max_grad_norm)
        self.polyak(self.target_critics, self.critics, self.algo.tau)  # both twins: a ModuleList's parameters in order
        return self.loss_scalars(loss, grad_norm)
