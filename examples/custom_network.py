"""Plug your own network into deeprl without editing deeprl.

The contract: deeprl builds your module as ``Net(obs_shape=..., num_outputs=..., **kwargs)``
and calls ``forward(obs)`` with a float tensor ``[batch, *obs_shape]``; it must return
``[batch, num_outputs]`` (for DQN: one Q-value per action).

From the CLI (run from the repository root so ``examples`` is importable):

    python -m deeprl.train algo=dqn network._target_=examples.custom_network.DuelingQNet +network.hidden=64

From Python:

    python examples/custom_network.py
"""

from __future__ import annotations

import math

import torch
from torch import nn


class DuelingQNet(nn.Module):
    """Dueling architecture (Wang et al., 2016): Q(s, a) = V(s) + A(s, a) - mean_a A(s, a)."""

    def __init__(self, obs_shape: tuple[int, ...], num_outputs: int, hidden: int = 128):
        super().__init__()
        self.torso = nn.Sequential(nn.Flatten(), nn.Linear(math.prod(obs_shape), hidden), nn.ReLU())
        self.value = nn.Linear(hidden, 1)
        self.advantage = nn.Linear(hidden, num_outputs)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        features = self.torso(obs)
        advantage = self.advantage(features)
        return self.value(features) + advantage - advantage.mean(dim=-1, keepdim=True)


if __name__ == "__main__":
    import deeprl

    summary = deeprl.learn("dqn", env="cartpole", network=DuelingQNet, overrides=["total_frames=20000"])
    print(summary["eval_return_mean"])
