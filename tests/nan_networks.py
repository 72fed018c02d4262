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
