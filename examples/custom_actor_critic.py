"""Plug your own actor and critic into the policy-gradient agents (ppo, a2c, reinforce).

The contract is DQN's (``examples/custom_network.py``): deeprl builds each network as
``Net(obs_shape=..., num_outputs=..., **kwargs)`` and calls ``forward(obs)`` on a float tensor
``[batch, *obs_shape]``. The actor's network returns the logits ``[batch, num_actions]``; the
critic's returns V(s) ``[batch, 1]``. deeprl wraps them in TorchRL's ``ProbabilisticActor`` and
``ValueOperator``. A wrong output shape is refused at start, with the expected and actual shapes.

Three ways to plug in:

* one class for both (built twice, ``num_outputs`` = actions for the actor, 1 for the critic):
      python -m deeprl.train algo=ppo network._target_=examples.custom_actor_critic.LayerNormMLP
* one shared torso (built once with ``num_outputs = algo.torso_features``; deeprl adds the heads),
  with a smaller weight on the critic's loss: its squared errors (returns in the hundreds) would
  otherwise swamp the policy's gradient in the shared layers (docs/extending.md, "Custom networks"):
      python -m deeprl.train algo=ppo algo.shared_torso=true algo.value_coef=0.05 \
          network._target_=examples.custom_actor_critic.LayerNormMLP
* two different networks, from Python: ``network={"actor": ..., "critic": ...}``
      python examples/custom_actor_critic.py
"""

from __future__ import annotations

import math

import torch
from torch import nn


class LayerNormMLP(nn.Module):
    """Linear -> LayerNorm -> tanh blocks: layer normalisation keeps the features' scale steady
    as the policy's data distribution moves."""

    def __init__(self, obs_shape: tuple[int, ...], num_outputs: int, hidden: int = 64, layers: int = 2):
        super().__init__()
        blocks, width = [nn.Flatten()], math.prod(obs_shape)
        for _ in range(layers):
            blocks += [nn.Linear(width, hidden), nn.LayerNorm(hidden), nn.Tanh()]
            width = hidden
        self.body = nn.Sequential(*blocks)
        self.out = nn.Linear(width, num_outputs)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.out(self.body(obs))


class WideCritic(nn.Module):
    """A larger value network than the actor: the critic's regression usually wants more capacity."""

    def __init__(self, obs_shape: tuple[int, ...], num_outputs: int = 1, hidden: int = 256):
        super().__init__()
        self.net = nn.Sequential(
            nn.Flatten(), nn.Linear(math.prod(obs_shape), hidden), nn.ReLU(), nn.Linear(hidden, num_outputs)
        )

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.net(obs)


if __name__ == "__main__":
    import deeprl

    # The tuned budget (configs/tuned/ppo-cartpole.yaml): up to 200k frames, stopping at the first solve.
    summary = deeprl.learn("ppo", env="cartpole", network={"actor": LayerNormMLP, "critic": WideCritic})
    print(f"mean return {summary['eval_return_mean']:.1f}, solved: {summary['solved']}")
