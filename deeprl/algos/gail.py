"""GAIL, generative adversarial imitation learning (Ho & Ermon, 2016): inverse RL with a deep
reward, the deep counterpart of ``maxent_irl`` (*Module 4: Reinforcement Learning*, 4.7: infer the
reward the expert optimises, then learn to optimise it).

A discriminator D(s, a) = sigmoid(f_psi(s, a)) learns to tell the expert's steps from the policy's,

    L_D = -E_expert[log D(s, a)] - E_pi[log(1 - D(s, a))]

and the policy is trained by PPO on the reward the discriminator gives it, high where its steps
look like the expert's (``algo.reward``):

    positive:  r(s, a) = -log(1 - D(s, a)) = softplus f_psi(s, a)   (Ho & Ermon's)
    logit:     r(s, a) = log D(s, a) - log(1 - D(s, a)) = f_psi(s, a)  (AIRL's form, Fu et al., 2018)

At the optimum of the game pi's occupancy of (s, a) matches the expert's, which is what MaxEnt
IRL's gradient asks of its feature counts. The ``positive`` reward is never below 0, so on a task
that ends on failure (CartPole) it pays for staying alive whatever D has learnt: a survival bonus
that alone solves CartPole (Kostrikov et al., 2019). The ``logit`` reward is 0 where D cannot tell
the two apart and negative where the step looks like the policy's, so what it teaches is the
discriminator's; on CartPole it is the test that GAIL imitates.

Each batch: ``algo.discriminator_steps`` Adam steps on D, each on a minibatch of the batch's steps
against as many expert steps drawn from the demonstrations, then the batch's rewards from the
updated D, then PPO's epochs on them (``deeprl/algos/ppo.py``). The true reward is not read;
``train/episode_return`` and ``eval/episode_return`` report it. TensorBoard adds
``train/discriminator_loss``, ``train/expert_accuracy`` and ``train/policy_accuracy`` (the shares
of expert and policy steps D classifies right) and ``train/gail_reward`` (per step).

The demonstrations are a directory ``python -m deeprl.evaluate RUN --record`` wrote (format:
:mod:`deeprl.algos.experts`), copied into the run directory at the start so that a resumed run
reads its own. D sees the observation and the action (one-hot, for discrete actions) side by side:
vector observations only.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import torch

from deeprl.algos.experts import DEMONSTRATIONS, absolute_path, load_demonstrations, save_demonstrations
from deeprl.algos.imitation import action_index
from deeprl.algos.ppo import PPO
from deeprl.config import ConfigError
from deeprl.nets import OneBatchDim, build_network

if TYPE_CHECKING:
    import torch
    from omegaconf import DictConfig
    from tensordict import TensorDictBase

    from deeprl.config.files import Trust


def discriminator_loss(expert_logits: torch.Tensor, policy_logits: torch.Tensor) -> torch.Tensor:
    """-mean log D(expert) - mean log(1 - D(policy)), D = sigmoid(logit)."""
    logsigmoid = torch.nn.functional.logsigmoid
    return -logsigmoid(expert_logits).mean() - logsigmoid(-policy_logits).mean()


def gail_reward(logits: torch.Tensor, form: str) -> torch.Tensor:
    """``positive``: -log(1 - D) = -log sigmoid(-f) = softplus(f); ``logit``: log D - log(1 - D) = f."""
    return torch.nn.functional.softplus(logits) if form == "positive" else logits


class GAIL(PPO):


    def __init__(self, cfg: DictConfig, env, network=None):
        super().__init__(cfg, env, network)
        obs_shape = env.observation_spec["observation"].shape[env.batch_dims:]
        if len(obs_shape) != 1:
            raise ConfigError(f"env: gail's discriminator takes vector observations; {cfg.env.name}'s are "
                              f"{tuple(obs_shape)}")
        spec = self.action_spec
        self.discrete = spec.domain == "discrete"
        self.action_features = spec.space.n if self.discrete else spec.shape[-1]
        net = build_network(cfg.network if network is None else network, (obs_shape[0] + self.action_features,), 1,
                            "discriminator")
        self.discriminator = OneBatchDim(net, 1).to(next(self.actor.parameters()).device)
        self.discriminator_optimizer = torch.optim.Adam(self.discriminator.parameters(), lr=cfg.algo.discriminator_lr)
        self.demonstrations: TensorDictBase | None = None  # read_inputs
        self.expert: TensorDictBase | None = None
        self.scalars: dict = {}

    def read_inputs(self, env, trust: Trust) -> None:
        """The demonstrations, checked against the env: those ``algo.demonstrations`` names, or on
        resume the run's own copy."""
        resume = self.cfg.get("resume")
        path, key = (Path(resume) / DEMONSTRATIONS, "resume") if resume else \
            (absolute_path(self.cfg, "algo.demonstrations"), "algo.demonstrations")
        self.demonstrations = load_demonstrations(path, env, key=key, load_unverified=trust.unverified)

    def checkpoint_components(self) -> dict:
        return {**super().checkpoint_components(), "discriminator": self.discriminator,
                "discriminator_optimizer": self.discriminator_optimizer}

    def prepare(self, run, env, state: dict) -> None:
        """The demonstrations (read by :meth:`read_inputs`): copied into the run directory at the start,
        so that a resumed run reads them from there."""
        if not run.resuming:
            save_demonstrations(self.demonstrations, run.dir / DEMONSTRATIONS)
        self.expert = self.demonstrations.select("observation", "action").to(next(self.actor.parameters()).device)

    def logits(self, observation: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """f_psi(s, a) ``[...]``, D = sigmoid(f): the observation and the action side by side."""
        if self.discrete:
            action = torch.nn.functional.one_hot(action_index(action), self.action_features)
        return self.discriminator(torch.cat([observation.float(), action.float()], -1)).squeeze(-1)

    def update_discriminator(self, data: TensorDictBase) -> None:
        """``algo.discriminator_steps`` steps on L_D: the batch's steps against the expert's."""
        algo = self.cfg.algo
        policy, expert = data.reshape(-1), self.expert
        size = min(algo.discriminator_batch, policy.shape[0], expert.shape[0])
        for _ in range(algo.discriminator_steps):
            mine = policy[torch.randint(policy.shape[0], (size,), device=policy.device)]
            theirs = expert[torch.randint(expert.shape[0], (size,), device=expert.device)]
            expert_logits = self.logits(theirs["observation"], theirs["action"])
            policy_logits = self.logits(mine["observation"], mine["action"])
            loss = discriminator_loss(expert_logits, policy_logits)
            self.discriminator_optimizer.zero_grad(set_to_none=True)
            loss.backward()
            self.discriminator_optimizer.step()
        self.scalars = {"train/discriminator_loss": loss.detach(),
                        "train/expert_accuracy": (expert_logits > 0).float().mean(),
                        "train/policy_accuracy": (policy_logits < 0).float().mean()}

    def advantages(self, data: TensorDictBase) -> None:
        """D first learns from the batch, then the batch's rewards come from it."""
        self.update_discriminator(data)
        super().advantages(data)

    def training_reward(self, data: TensorDictBase) -> torch.Tensor:
        """r(s, a) of ``algo.reward`` for each step, ``[envs, time, 1]``."""
        with torch.no_grad():
            reward = gail_reward(self.logits(data["observation"], data["action"]), self.cfg.algo.reward)
        self.scalars["train/gail_reward"] = reward.mean()
        return reward[..., None]

    def batch_scalars(self, data: TensorDictBase) -> dict:
        return {**super().batch_scalars(data), **self.scalars}
