"""REINFORCE (Williams, 1992): Monte-Carlo policy gradient.

The gradient of the expected return is  E[ sum_t grad log pi(a_t|s_t) * G_t ],  G_t the
discounted reward-to-go of the episode from step t. It needs whole episodes: a step enters the
loss only once its episode has ended inside the batch (the rest of an unfinished episode is
collected, but does not count). With ``algo.baseline=true`` a learned V(s) is subtracted,
G_t - V(s_t), which leaves the gradient unbiased and lowers its variance; V is regressed on G_t.

G_t is the discounted sum of rewards to the end of the episode (``discounted_returns`` in
``deeprl/algos/policy_gradient.py``). An episode cut by the time limit (truncated) adds
gamma^k V(s_end) with the baseline, 0 without; a terminated one adds nothing.

The decks' form, Sum_t grad log pi(a_t|s_t) G_t with no baseline and no standardisation, is
``configs/deck/reinforce.yaml`` (``+deck=reinforce``).

Reads top to bottom (its keys: ``deeprl/config/algos/reinforce.py``): actor (and baseline), the complete-episode mask, then the update;
the on-policy loop (``deeprl/loops/on_policy.py``) collects, computes G_t and runs it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from deeprl.algos.contract import Loss, OnPolicyAlgorithm
from deeprl.algos.policy_gradient import standardised

if TYPE_CHECKING:
    from omegaconf import DictConfig


def complete_episodes(data):
    """[envs, time] mask of the steps whose episode ends (done) at or after them in the batch."""
    done = data["next", "done"].squeeze(-1)
    return done.flip(-1).cummax(-1).values.flip(-1)


class Reinforce(OnPolicyAlgorithm):
    terms = ("policy", "value")
    advantage = "returns"  # G_t, minus V(s_t) with the baseline

    def learns_critic(self, cfg: DictConfig) -> bool:
        return cfg.algo.baseline  # without it the advantage is G_t itself

    def keep(self, data):
        return complete_episodes(data)

    def losses(self, batch) -> Loss:
        """L = L_policy (+ L_V, the baseline's) on a batch of complete episodes' steps."""
        algo = self.cfg.algo
        advantage = batch["advantage"].squeeze(-1)  # G_t - b(s_t)
        if algo.normalize_advantage:
            advantage = standardised(advantage)
        log_prob = self.actor.get_dist(batch).log_prob(batch["action"])  # log pi(a_t|s_t)
        # ascend  Sum_t grad log pi(a_t|s_t) (G_t - b(s_t)):  descend its negative mean over the steps
        loss_policy = -(log_prob * advantage).mean()
        if self.critic is None:
            return Loss(loss_policy, {"policy": loss_policy})
        # the baseline V(s_t) regresses on G_t
        loss_value = self.regression(self.value(batch["observation"]), batch["value_target"], algo.value_loss).mean()
        return Loss(loss_policy + loss_value, {"policy": loss_policy, "value": loss_value})
