"""REINFORCE (Williams, 1992) from TorchRL parts: Monte-Carlo policy gradient.

The gradient of the expected return is  E[ sum_t grad log pi(a_t|s_t) * G_t ],  G_t the
discounted reward-to-go of the episode from step t. It needs whole episodes: a step enters the
loss only once its episode has ended inside the batch (the rest of an unfinished episode is
collected, but does not count). With ``algo.baseline=true`` a learned V(s) is subtracted,
G_t - V(s_t), which leaves the gradient unbiased and lowers its variance; V is regressed on G_t.
Without it the "critic" is a constant zero and the advantage is G_t itself.

G_t comes from TorchRL's TD(1) estimator: the discounted sum of rewards to the end of the
episode. An episode cut by the time limit (truncated) adds gamma^k V(s_end) with the baseline,
0 without; a terminated one adds nothing.

Reads top to bottom: envs, actor (and baseline), the return estimator, ReinforceLoss, the
complete-episode mask, then the shared on-policy loop of ``pg_common``.
"""

from __future__ import annotations

import torch
from omegaconf import DictConfig
from torch import nn
from torchrl.modules import ValueOperator
from torchrl.objectives import ReinforceLoss

from deeprl.algos.pg_common import (
    advantage_estimator,
    linear_anneal,
    make_actor_critic,
    make_eval_policy,
    train_on_policy,
)
from deeprl.run import Run, seeded_envs

__all__ = ["make_eval_policy", "train"]


class _Zero(nn.Module):
    """V(s) = 0: REINFORCE without a baseline."""

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return obs.new_zeros(obs.shape[:-1] + (1,))


def complete_episodes(data) -> torch.Tensor:
    """[envs, time] mask of the steps whose episode ends (done) at or after them in the batch."""
    done = data["next", "done"].squeeze(-1)
    return done.flip(-1).cummax(-1).values.flip(-1)


def train(cfg: DictConfig, run: Run, network=None) -> dict:
    algo = cfg.algo
    env, eval_env = seeded_envs(cfg)
    actor, critic = make_actor_critic(cfg, env, network)
    if not algo.baseline:
        critic = ValueOperator(_Zero(), in_keys=["observation"]).to(next(actor.parameters()).device)

    returns = advantage_estimator(algo, critic, "nstep")  # TD(1): the reward-to-go G_t
    loss_module = ReinforceLoss(actor, critic, loss_critic_type=algo.value_loss, functional=False)

    terms = {"loss/policy": "loss_actor"}
    if algo.baseline:
        terms["loss/value"] = "loss_value"
    return train_on_policy(
        cfg, run, env, eval_env, actor, critic if algo.baseline else None, loss_module, returns,
        epochs=1,
        minibatches=1,
        loss_terms=terms,
        on_update=linear_anneal(algo),
        keep=complete_episodes,
        normalize_advantage=algo.normalize_advantage,
    )
