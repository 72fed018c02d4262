"""Proximal Policy Optimization (Schulman et al., 2017) from TorchRL parts.

A policy-gradient method that reuses each batch for several epochs of minibatch steps without
letting the policy move far: the clipped objective  min(r A, clip(r, 1 - eps, 1 + eps) A),
r = pi(a|s) / pi_old(a|s), stops paying for moving r outside [1 - eps, 1 + eps]. Advantages
from GAE(lambda) (normalised per minibatch), a value loss for the critic, an entropy bonus,
optional value clipping, linear annealing of the learning rate and of eps, gradient clipping.

Reads top to bottom: envs, actor and critic, GAE, ClipPPOLoss, annealing, then the shared
on-policy loop of ``pg_common``.
"""

from __future__ import annotations

from omegaconf import DictConfig
from torchrl.objectives import ClipPPOLoss

from deeprl.algos.pg_common import (
    advantage_estimator,
    linear_anneal,
    make_actor_critic,
    make_eval_policy,
    train_on_policy,
)
from deeprl.run import Run, seeded_envs

__all__ = ["make_eval_policy", "train"]


def train(cfg: DictConfig, run: Run, network=None) -> dict:
    algo = cfg.algo
    env, eval_env = seeded_envs(cfg)
    actor, critic = make_actor_critic(cfg, env, network)

    # GAE over each copy's [time] axis: bootstraps through truncation, not through termination.
    advantage = advantage_estimator(algo, critic, "gae")
    loss_module = ClipPPOLoss(
        actor,
        critic,
        clip_epsilon=algo.clip_epsilon,
        entropy_coeff=algo.entropy_coef,
        critic_coeff=algo.value_coef,
        loss_critic_type=algo.value_loss,
        normalize_advantage=algo.normalize_advantage,
        clip_value=algo.clip_value,
        functional=False,  # the modules' own parameters: no functional call per step (no meta-RL here)
        log_explained_variance=False,  # logged once per batch by train_on_policy instead
    )

    def anneal_clip(left: float) -> None:
        loss_module.clip_epsilon.fill_(algo.clip_epsilon * (left if algo.anneal_clip else 1.0))

    return train_on_policy(
        cfg, run, env, eval_env, actor, critic, loss_module, advantage,
        epochs=algo.epochs,
        minibatches=algo.frames_per_batch // algo.minibatch_size,
        loss_terms={"loss/policy": "loss_objective", "loss/value": "loss_critic", "loss/entropy": "loss_entropy"},
        on_update=linear_anneal(algo, also=anneal_clip),
    )
