"""Networks that go wrong on purpose, for the divergence tests (importable as ``nan_networks``)."""

import torch
from torch import nn


class NaNAfter(nn.Module):
    """A linear network whose outputs turn NaN, and stay NaN, after ``calls`` training-mode forward
    passes (``calls=0``: NaN from the start)."""

    def __init__(self, obs_shape, num_outputs, calls: int = 40):
        super().__init__()
        self.layer = nn.Linear(obs_shape[0], num_outputs)
        self.calls, self.seen = calls, 0

    def forward(self, obs):
        out = self.layer(obs.float())
        self.seen += torch.is_grad_enabled()
        return out * float("nan") if self.seen > self.calls or self.calls == 0 else out


class RaisesAfter(nn.Module):
    """A linear network that raises a RuntimeError (a bug, not bad input) on its ``calls + 1``-th
    training-mode forward pass: a run that crashes mid-training."""

    def __init__(self, obs_shape, num_outputs, calls: int = 40):
        super().__init__()
        self.layer = nn.Linear(obs_shape[0], num_outputs)
        self.calls, self.seen = calls, 0

    def forward(self, obs):
        self.seen += torch.is_grad_enabled()
        if self.seen > self.calls:
            raise RuntimeError("a bug in the network\nits second line")
        return self.layer(obs.float())
