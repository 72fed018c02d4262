"""The heads that turn a network's outputs into Q-values: Rainbow's distribution of returns per action,
with or without its dueling streams (``deeprl/algos/rainbow.py`` has the losses that train them)."""

from __future__ import annotations

import torch
from torch import nn


class DistributionalQ(nn.Module):
    """observation -> per action, ``atoms`` numbers: C51's logits, QR-DQN's quantiles, or (``none``)
    Q itself; ``forward`` gives Q(s, .), what acting and Double DQN read. With ``dueling``, the
    network's first ``atoms`` outputs are V's and the rest A's."""

    def __init__(self, net: nn.Module, actions: int, atoms: int, kind: str, dueling: bool,
                 v_min: float = 0.0, v_max: float = 0.0):
        super().__init__()
        self.net, self.actions, self.atoms, self.kind, self.dueling = net, actions, atoms, kind, dueling
        device = next((p.device for p in net.parameters()), None)
        self.register_buffer("support", torch.linspace(v_min, v_max, atoms, device=device) if kind == "c51" else None)

    def distribution(self, obs: torch.Tensor) -> torch.Tensor:
        """``[batch, actions, atoms]``."""
        out = self.net(obs)
        if not self.dueling:
            return out.unflatten(-1, (self.actions, self.atoms))
        value = out[..., : self.atoms].unsqueeze(-2)
        advantage = out[..., self.atoms :].unflatten(-1, (self.actions, self.atoms))
        return value + advantage - advantage.mean(-2, keepdim=True)  # V + A - mean_a A

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        z = self.distribution(obs)
        if self.kind == "c51":
            return (z.softmax(-1) * self.support).sum(-1)  # Q = sum_i p_i z_i
        return z.mean(-1)  # QR-DQN: the quantiles' mean; none: the one value
