"""Advantage actor-critic (A2C; the synchronous form of Mnih et al., 2016) from TorchRL parts.

The actor follows the policy gradient  grad log pi(a|s) * A(s, a);  the critic V(s) both learns
from the same batch and supplies the baseline, so A = (return estimate) - V(s). The return
estimate is either the n-step return (``advantage=nstep``: every step's discounted reward to
the end of its env copy's rollout, then V of the state there, i.e. TD(1) over the rollout, as
in A3C) or GAE(lambda) (``advantage=gae``). One gradient step per batch, no reuse of old data.

Actor and critic have separate torsos by default; ``algo.shared_torso=true`` feeds both heads
from one torso (the A3C paper's layout).

Reads top to bottom: envs, actor and critic, the advantage estimator, A2CLoss, annealing, then
the shared on-policy loop of ``pg_common``.
"""

from __future__ import annotations

from omegaconf import DictConfig
from torchrl.objectives import A2CLoss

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

    # Bootstraps from V(next state) through truncation and the rollout's end, not termination.
    advantage = advantage_estimator(algo, critic, algo.advantage)
    loss_module = A2CLoss(
        actor,
        critic,
        entropy_coeff=algo.entropy_coef,
        critic_coeff=algo.value_coef,
        loss_critic_type=algo.value_loss,
        functional=False,  # the modules' own parameters: no functional call per step
    )

    return train_on_policy(
        cfg, run, env, eval_env, actor, critic, loss_module, advantage,
        epochs=1,
        minibatches=1,
        loss_terms={"loss/policy": "loss_objective", "loss/value": "loss_critic", "loss/entropy": "loss_entropy"},
        on_update=linear_anneal(algo),
        normalize_advantage=algo.normalize_advantage,
    )
