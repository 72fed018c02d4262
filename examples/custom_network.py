"""Plug your own network into deeprl without editing deeprl.

The contract: deeprl builds your module as ``Net(obs_shape=..., num_outputs=..., **kwargs)``
and calls ``forward(obs)`` with a float tensor ``[batch, *obs_shape]``; it must return
``[batch, num_outputs]`` (for DQN: one Q-value per action).

From the CLI (run from the repository root so ``examples`` is importable):

    python -m deeprl.train algo=dqn network._target_=examples.custom_network.DuelingQNet +network.hidden=128

From Python:

    python examples/custom_network.py
"""

from __future__ import annotations

import math

import torch
from torch import nn


class DuelingQNet(nn.Module):
    """Dueling architecture (Wang et al., 2016): Q(s, a) = V(s) + A(s, a) - mean_a A(s, a), over a
    torso of ``layers`` ReLU layers of ``hidden`` units. The defaults are the default MLP's size (two
    layers of 128), which the tuned DQN config's large, fast steps suit: with one layer of 64 units
    the Q-values diverge there (mean Q past 3,000 where returns are at most 100, the greedy policy
    stuck on one action; docs/extending.md, "Custom networks")."""

    def __init__(self, obs_shape: tuple[int, ...], num_outputs: int, hidden: int = 128, layers: int = 2):
        super().__init__()
        blocks, width = [nn.Flatten()], math.prod(obs_shape)
        for _ in range(layers):
            blocks += [nn.Linear(width, hidden), nn.ReLU()]
            width = hidden
        self.torso = nn.Sequential(*blocks)
        self.value = nn.Linear(hidden, 1)
        self.advantage = nn.Linear(hidden, num_outputs)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        features = self.torso(obs)
        advantage = self.advantage(features)
        return self.value(features) + advantage - advantage.mean(dim=-1, keepdim=True)


if __name__ == "__main__":
    import deeprl

    # The tuned budget (configs/tuned/dqn-cartpole.yaml): up to 80k frames, stopping at the first solve.
    summary = deeprl.learn("dqn", env="cartpole", network=DuelingQNet)
    print(f"mean return {summary['eval_return_mean']:.1f}, solved: {summary['solved']}")
