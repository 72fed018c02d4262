"""Proximal Policy Optimization (Schulman et al., 2017) from TorchRL parts.

A policy-gradient method that reuses each batch for several epochs of minibatch steps without
letting the policy move far: the clipped objective  min(r A, clip(r, 1 - eps, 1 + eps) A),
r = pi(a|s) / pi_old(a|s), stops paying for moving r outside [1 - eps, 1 + eps]. Advantages
from GAE(lambda) (normalised per minibatch), a value loss for the critic, an entropy bonus,
optional value clipping, linear annealing of the learning rate and of eps, gradient clipping.

Reads top to bottom: the keys, actor and critic, GAE, ClipPPOLoss, annealing; the on-policy loop
(``deeprl/loops/on_policy.py``) collects, runs the epochs of updates, evaluates and checkpoints.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from deeprl.algos.contract import OnPolicyAlgorithm, OnPolicyConfig
from deeprl.config import BOOL, CHOICE, FLOAT, INT, UNIT, ConfigError, Rule, key

if TYPE_CHECKING:
    from omegaconf import DictConfig


@dataclass
class PPOConfig(OnPolicyConfig):
    gae_lambda: float = key(0.95, UNIT, "GAE's lambda")
    minibatch_size: int = key(256, INT(1), "frames per gradient step (a divisor of frames_per_batch)")
    epochs: int = key(4, INT(1), "passes over each batch")
    clip_epsilon: float = key(0.2, FLOAT(0.0, 1.0, low_open=True), "the ratio's clip range")
    anneal_clip: bool = key(False, BOOL, "anneal clip_epsilon as the learning rate")
    entropy_coef: float = key(0.01, FLOAT(0.0), "weight of the entropy bonus")
    value_coef: float = key(0.5, FLOAT(0.0), "weight of the critic's loss")
    value_loss: str = key("l2", CHOICE("l2", "smooth_l1"), "the critic's regression loss")
    clip_value: float | None = key(None, Rule("float_or_null", 0.0, low_open=True),
                                   "null, or clip the value update to this range around the old value")


class PPO(OnPolicyAlgorithm):
    name = "ppo"
    Config = PPOConfig

    @classmethod
    def check(cls, cfg: DictConfig) -> None:
        super().check(cfg)
        a = cfg.algo
        if a.minibatch_size > a.frames_per_batch or a.frames_per_batch % a.minibatch_size:
            raise ConfigError(f"algo.minibatch_size: expected a divisor of algo.frames_per_batch ({a.frames_per_batch}), "
                              f"got {a.minibatch_size}")

    def __init__(self, cfg: DictConfig, env, network=None):
        from torchrl.objectives import ClipPPOLoss

        from deeprl.nets.actor_critic import advantage_estimator

        super().__init__(cfg, env, network)
        algo = cfg.algo
        self.build_actor_critic(env, network)
        # GAE over each copy's [time] axis: bootstraps through truncation, not through termination.
        self.estimator = advantage_estimator(algo, self.critic, "gae")
        self.loss_module = ClipPPOLoss(
            self.actor,
            self.critic,
            clip_epsilon=algo.clip_epsilon,
            entropy_coeff=algo.entropy_coef,
            # no entropy term at all without its bonus: a TanhNormal's entropy is a Monte Carlo estimate (one
            # more sample and log-prob per step, a quarter of a PPO step on Pendulum)
            entropy_bonus=algo.entropy_coef > 0,
            critic_coeff=algo.value_coef,
            loss_critic_type=algo.value_loss,
            normalize_advantage=algo.normalize_advantage,  # per minibatch, inside the loss
            clip_value=algo.clip_value,
            functional=False,  # the modules' own parameters: no functional call per step (no meta-RL here)
            log_explained_variance=False,  # the loop logs it once per batch instead
        )
        self.loss_terms = {"loss/policy": "loss_objective", "loss/value": "loss_critic", "loss/entropy": "loss_entropy"}
        self.epochs, self.minibatches = algo.epochs, algo.frames_per_batch // algo.minibatch_size
        self.make_optimizer()

    def set_progress(self, fraction: float) -> None:
        super().set_progress(fraction)
        left = 1.0 - fraction if self.cfg.algo.anneal_clip else 1.0
        self.loss_module.clip_epsilon.fill_(self.cfg.algo.clip_epsilon * left)
