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

Reads top to bottom: the keys, actor (and baseline), the return estimator, ReinforceLoss, the
complete-episode mask; the on-policy loop (``deeprl/loops/on_policy.py``) does the rest.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from deeprl.algos.contract import OnPolicyAlgorithm, OnPolicyConfig
from deeprl.config import BOOL, CHOICE, INT, key

if TYPE_CHECKING:
    from omegaconf import DictConfig


@dataclass
class ReinforceConfig(OnPolicyConfig):
    frames_per_batch: int = key(4096, INT(1), "frames per update, summed over env copies; only complete episodes count")
    baseline: bool = key(True, BOOL, "subtract a learned V(s) from the reward-to-go (the \"critic\" network)")
    value_loss: str = key("l2", CHOICE("l2", "smooth_l1"), "the baseline's regression loss")


def complete_episodes(data):
    """[envs, time] mask of the steps whose episode ends (done) at or after them in the batch."""
    done = data["next", "done"].squeeze(-1)
    return done.flip(-1).cummax(-1).values.flip(-1)


class Reinforce(OnPolicyAlgorithm):
    name = "reinforce"
    Config = ReinforceConfig

    def __init__(self, cfg: DictConfig, env, network=None):
        from torchrl.modules import ValueOperator
        from torchrl.objectives import ReinforceLoss

        from deeprl.nets.actor_critic import ZeroValue, advantage_estimator

        super().__init__(cfg, env, network)
        algo = cfg.algo
        self.build_actor_critic(env, network)
        baseline = self.critic
        if not algo.baseline:
            baseline = ValueOperator(ZeroValue(), in_keys=["observation"]).to(next(self.actor.parameters()).device)
            self.critic = None  # nothing to learn or checkpoint
        self.estimator = advantage_estimator(algo, baseline, "nstep")  # TD(1): the reward-to-go G_t
        self.loss_module = ReinforceLoss(self.actor, baseline, loss_critic_type=algo.value_loss, functional=False)
        self.loss_terms = {"loss/policy": "loss_actor"}
        if algo.baseline:
            self.loss_terms["loss/value"] = "loss_value"
        self.normalize_advantage = algo.normalize_advantage
        self.make_optimizer()

    def keep(self, data):
        return complete_episodes(data)
