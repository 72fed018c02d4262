"""Advantage actor-critic (A2C; the synchronous form of Mnih et al., 2016) from TorchRL parts.

The actor follows the policy gradient  grad log pi(a|s) * A(s, a);  the critic V(s) both learns
from the same batch and supplies the baseline, so A = (return estimate) - V(s). The return
estimate is either the n-step return (``advantage=nstep``: every step's discounted reward to
the end of its env copy's rollout, then V of the state there, i.e. TD(1) over the rollout, as
in A3C) or GAE(lambda) (``advantage=gae``). One gradient step per batch, no reuse of old data.

Actor and critic have separate torsos by default; ``algo.shared_torso=true`` feeds both heads
from one torso (the A3C paper's layout).

Reads top to bottom: the keys, actor and critic, the advantage estimator, A2CLoss; the on-policy
loop (``deeprl/loops/on_policy.py``) does the rest.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from deeprl.algos.contract import OnPolicyAlgorithm, OnPolicyConfig
from deeprl.config import CHOICE, FLOAT, INT, UNIT, key

if TYPE_CHECKING:
    from omegaconf import DictConfig


@dataclass
class A2CConfig(OnPolicyConfig):
    frames_per_batch: int = key(128, INT(1), "frames per update, summed over env copies (frames_per_batch / num_envs steps each)")
    advantage: str = key("gae", CHOICE("gae", "nstep"), "gae | nstep (TD(1) to the end of each copy's rollout, bootstrapped there)")
    gae_lambda: float = key(0.95, UNIT, "GAE's lambda (advantage=gae)")
    entropy_coef: float = key(0.01, FLOAT(0.0), "weight of the entropy bonus")
    value_coef: float = key(0.5, FLOAT(0.0), "weight of the critic's loss")
    value_loss: str = key("l2", CHOICE("l2", "smooth_l1"), "the critic's regression loss")


class A2C(OnPolicyAlgorithm):
    name = "a2c"
    Config = A2CConfig

    def __init__(self, cfg: DictConfig, env, network=None):
        from torchrl.objectives import A2CLoss

        from deeprl.nets.actor_critic import advantage_estimator

        super().__init__(cfg, env, network)
        algo = cfg.algo
        self.build_actor_critic(env, network)
        # Bootstraps from V(next state) through truncation and the rollout's end, not termination.
        self.estimator = advantage_estimator(algo, self.critic, algo.advantage)
        self.loss_module = A2CLoss(
            self.actor,
            self.critic,
            entropy_coeff=algo.entropy_coef,
            # no entropy term at all without its bonus: a TanhNormal's entropy is a Monte Carlo estimate (one
            # more sample and log-prob per step, a quarter of a PPO step on Pendulum)
            entropy_bonus=algo.entropy_coef > 0,
            critic_coeff=algo.value_coef,
            loss_critic_type=algo.value_loss,
            functional=False,  # the modules' own parameters: no functional call per step
        )
        self.loss_terms = {"loss/policy": "loss_objective", "loss/value": "loss_critic", "loss/entropy": "loss_entropy"}
        self.normalize_advantage = algo.normalize_advantage  # once per batch (one update per batch)
        self.make_optimizer()
