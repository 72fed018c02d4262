"""Policy search: learn a policy by rewarding whole policies (Bryan Pardo's *Reinforcement Learning*,
"Learning Policies Directly" and "An Example: Learning to Walk"; *Module 4*, 4.6).

Nothing is learned per action. A policy is run for whole episodes, and its mean return is its score.
Two algorithms search this way, each in its module: ``policy_enumeration``
(``deeprl/algos/policy_enumeration.py``) tries every deterministic policy of a course MDP, and
``hill_climbing`` (``deeprl/algos/hill_climbing.py``) climbs a parameterised policy by perturbing it.
What they share is here: the score of several policies at once, each over its episodes, in one
rollout of one batched env.
"""

from __future__ import annotations

import torch
from torchrl.envs import ExplorationType

from deeprl.run.evaluator import first_episodes


def scores(env, policy, settings: int, episodes: int, max_steps: int) -> tuple[torch.Tensor, int]:
    """(each setting's mean return over its ``episodes`` copies' first episodes ``[settings]``, the
    frames the rollout stepped). A softmax policy samples its actions (TorchRL's random exploration)."""
    rollout, returns, _ = first_episodes(env, policy, max_steps, ExplorationType.RANDOM)
    return returns.double().reshape(settings, episodes).mean(-1).cpu(), rollout.numel()
