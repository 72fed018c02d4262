"""Plug your own critic Q(s, a) into SAC or TD3.

deeprl builds a critic as ``Critic(obs_shape=..., action_dim=..., num_outputs=1, **kwargs)`` and
calls ``forward(observation, action)`` with float tensors ``[batch, *obs_shape]`` and
``[batch, action_dim]``; it returns Q(s, a) ``[batch, 1]``. deeprl wraps it in TorchRL's
``ValueOperator`` reading ``("observation", "action")``; SAC and TD3 build two of them (the twin
critics) and keep a target copy of each. The actor is any network of the usual contract,
``Net(obs_shape=..., num_outputs=...)``: its ``forward(obs)`` returns ``[batch, 2 * action_dim]`` for
SAC (the Gaussian's mean and the pre-image of its scale) and ``[batch, action_dim]`` for TD3. A wrong
output shape, or an actor whose actions are NaN, is refused at start in one line.

    python examples/custom_sac_critic.py       # SAC on Pendulum with the critic below
"""

from __future__ import annotations

import math

import torch
from torch import nn


class LayerNormCritic(nn.Module):
    """The action joins the observation's features after the first layer (as in DDPG's critic),
    with layer normalisation keeping the features' scale steady as the replay data moves."""

    def __init__(self, obs_shape: tuple[int, ...], action_dim: int, num_outputs: int = 1, hidden: int = 256):
        super().__init__()
        self.observe = nn.Sequential(nn.Flatten(), nn.Linear(math.prod(obs_shape), hidden), nn.LayerNorm(hidden), nn.ReLU())
        self.head = nn.Sequential(nn.Linear(hidden + action_dim, hidden), nn.ReLU(), nn.Linear(hidden, num_outputs))

    def forward(self, observation: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        return self.head(torch.cat([self.observe(observation), action], -1))


if __name__ == "__main__":
    import deeprl

    # The tuned budget (configs/tuned/sac-pendulum.yaml), stopping at the first solving evaluation.
    summary = deeprl.learn("sac", env="pendulum", network={"critic": LayerNormCritic})
    print(f"mean return {summary['eval_return_mean']:.1f}, solved: {summary['solved']}")
