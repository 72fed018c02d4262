"""Twin Delayed DDPG (TD3; Fujimoto et al., 2018), for continuous actions.

A deterministic actor mu(s) (tanh into the action bounds) maximises Q_1(s, mu(s)). Three fixes
over DDPG: clipped double Q (the critics regress  r + gamma (1 - terminated) min_i Q_target,i(s',
a'),  the smaller of two estimates, against the max's overestimation), target policy smoothing
(a' = mu_target(s') + clip(noise, -c, c), so the target does not exploit a sharp peak of Q), and
delayed actor updates (the actor and the targets move every ``policy_delay`` critic steps, once the
critics have caught up). Exploration adds Gaussian noise to mu(s) (or, with ``exploration``, an
Ornstein-Uhlenbeck process: noise correlated in time), projected into the bounds.
Noise scales are in units of the action's half-range, as in the paper's [-1, 1] actions.

Reads top to bottom (its keys: ``deeprl/config/algos/td3.py``): the actor and its exploration, the twin critics, the targets, the
two optimizers, then the smoothed target, the critics' and the actor's losses, the critic update
and the delayed actor update.
"""

from __future__ import annotations

import copy
from typing import TYPE_CHECKING

import torch
from tensordict.nn import TensorDictSequential
from torchrl.envs import InitTracker
from torchrl.modules import AdditiveGaussianModule, OrnsteinUhlenbeckProcessModule

from deeprl.algos.contract import Loss, OffPolicyAlgorithm
from deeprl.config import resolve_device
from deeprl.nets.continuous import continuous_spec, make_critic, make_tanh_actor, q_values

if TYPE_CHECKING:
    from omegaconf import DictConfig


class TD3(OffPolicyAlgorithm):
    terms = ("qvalue", "actor")  # the critics' at every update, the actor's at the delayed ones

    def __init__(self, cfg: DictConfig, env, network=None):
        super().__init__(cfg, env, network)
        algo = self.algo = cfg.algo
        spec = continuous_spec(env, self.name)
        device = resolve_device(cfg.device)
        self.low, self.high = spec.space.low.to(device), spec.space.high.to(device)
        half_range = float((spec.space.high - spec.space.low).mean()) / 2
        # ---- the deterministic actor, and the noise it explores with --------------------------
        self.actor = make_tanh_actor(cfg, env, network)
        if algo.exploration == "gaussian":  # independent at every step
            self.exploration = AdditiveGaussianModule(spec, sigma_init=algo.exploration_noise, sigma_end=algo.exploration_noise,
                                                      std=half_range, device=device)
        else:  # noise_t = noise_{t-1} - theta noise_{t-1} dt + sigma sqrt(dt) N(0, 1), zeroed at each episode's start
            # (is_init): pushes that last many steps, which an env like MountainCarContinuous needs to be explored.
            # theta 0.15 and dt 0.01 are DDPG's (Lillicrap et al., 2015), TorchRL's and SB3's defaults alike.
            self.exploration = OrnsteinUhlenbeckProcessModule(spec, eps_init=1.0, eps_end=1.0, theta=0.15, dt=0.01,
                                                              sigma=algo.exploration_noise * half_range, device=device)
        self.policy = TensorDictSequential(self.actor, self.exploration)
        # ---- twin critics; targets of the actor and of both critics, Polyak-averaged ----------
        self.critics = torch.nn.ModuleList([make_critic(cfg, env, network) for _ in range(2)])
        self.target_actor = copy.deepcopy(self.actor).requires_grad_(False)
        self.target_critics = copy.deepcopy(self.critics).requires_grad_(False)
        self.policy_noise, self.noise_clip = algo.policy_noise * half_range, algo.noise_clip * half_range
        self.update_delay = algo.policy_delay  # the loop calls delayed_update every policy_delay-th update
        # Two optimizers: the critics step every update, the actor every policy_delay-th.
        self.optimizer = self.adam(self.critics.parameters(), lr=algo.lr)
        self.actor_optimizer = self.adam(self.actor.parameters(), lr=algo.lr)

    @classmethod
    def policy_env_transforms(cls, cfg: DictConfig) -> list:
        # the Ornstein-Uhlenbeck process restarts where an episode does: TorchRL's module reads is_init
        return [InitTracker()] if cfg.algo.exploration == "ornstein_uhlenbeck" else []

    def replayable(self, data):
        process = getattr(self.exploration, "ou", None)  # the process's state rides in the batch: not a transition's
        if process is None:
            return data.reshape(-1)
        return data.reshape(-1).exclude("is_init", ("next", "is_init"), process.noise_key, process.steps_key)

    def checkpoint_components(self) -> dict:
        return {"actor": self.actor, "critics": self.critics, "target_actor": self.target_actor,
                "target_critics": self.target_critics, "optimizer": self.optimizer, "actor_optimizer": self.actor_optimizer}

    def behaviour_policy(self):
        return self.policy

    def eval_policy(self):
        return self.actor

    def eval_components(self) -> dict:
        return {"actor": self.actor}

    def smoothed_next_value(self, batch):
        """min_i Q_target,i(s', a'),  a' = mu_target(s') + clip(N(0, policy_noise), -noise_clip, noise_clip),
        kept in the action bounds: target policy smoothing with clipped double Q."""
        observation = batch["next", "observation"]
        with torch.no_grad():
            noise = (torch.randn_like(batch["action"]) * self.policy_noise).clamp(-self.noise_clip, self.noise_clip)
            next_action = self.target_actor(batch["next"].select("observation"))["action"]
            next_action = (next_action + noise).clamp(self.low, self.high)
            return q_values(self.target_critics, observation, next_action).min(0).values

    def critic_loss(self, batch) -> Loss:
        """Sum_i (Q_i(s, a) - y)^2, mean over the minibatch,  y = r + gamma (1 - terminated) min_i Q_target,i(s', a')."""
        after = batch["next"]
        not_terminated = (~after["terminated"]).squeeze(-1).float()
        target = after["reward"].squeeze(-1) + self.algo.gamma * not_terminated * self.smoothed_next_value(batch)
        q = q_values(self.critics, batch["observation"], batch["action"])
        loss_qvalue = self.regression(q, target.expand_as(q), self.algo.loss).sum(0).mean()
        return Loss(loss_qvalue, {"qvalue": loss_qvalue})

    def actor_loss(self, batch) -> Loss:
        """-Q_1(s, mu(s)), mean over the minibatch: the actor climbs the first critic."""
        action = self.actor(batch.select("observation"))["action"]
        loss_actor = -q_values(self.critics[:1], batch["observation"], action, detached=True)[0].mean()
        return Loss(loss_actor, {"actor": loss_actor})

    def update(self, batch) -> dict:
        loss = self.critic_loss(batch)
        return self.loss_scalars(loss, self.gradient_step(loss.total, self.algo.max_grad_norm))

    def delayed_update(self, batch) -> dict:
        """Every ``policy_delay``-th update: one actor step (its gradient clipped as the critics' is), then the targets move."""
        loss = self.actor_loss(batch)
        grad_norm = self.gradient_step(loss.total, self.algo.max_grad_norm, self.actor_optimizer)
        self.polyak(self.target_actor, self.actor, self.algo.tau)
        self.polyak(self.target_critics, self.critics, self.algo.tau)  # both twins: a ModuleList's parameters in order
        return {**self.loss_scalars(loss), **({} if grad_norm is None else {"train/actor_grad_norm": grad_norm})}
