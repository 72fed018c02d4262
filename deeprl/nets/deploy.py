"""A run's greedy policy as one plain module, observation -> action: what ``python -m deeprl.export``
traces into a file (``deeprl/export.py``)."""

from __future__ import annotations

import torch
from tensordict import TensorDict
from torch import nn


class GreedyPolicy(nn.Module):
    """observation ``[batch, *shape]`` -> the greedy action of ``policy`` (a TensorDict module reading
    ``observation`` and writing ``action``), with the env's observation statistics, if it normalises
    (TorchRL's VecNormV2, frozen), in front as constants: ``(observation - loc) / scale``, its
    standard-normal affine map. With ``index_actions`` (an env whose actions are one-hot, as TorchRL's
    CartPole's are), the action comes out as its index, ``[batch]``: what Gymnasium's ``Discrete``
    space takes, and every other runtime a deployed policy meets."""

    def __init__(self, policy, obs_ndim: int, normalizer=None, index_actions: bool = False):
        super().__init__()
        self.policy, self.obs_ndim, self.index_actions = policy, obs_ndim, index_actions
        loc = scale = None
        if normalizer is not None:
            loc, scale = (s["observation"].detach().clone() for s in (normalizer.loc, normalizer.scale))
        self.register_buffer("loc", loc)
        self.register_buffer("scale", scale)

    def forward(self, observation: torch.Tensor) -> torch.Tensor:
        if self.loc is not None:
            observation = (observation - self.loc) / self.scale
        batch = observation.shape[: observation.ndim - self.obs_ndim]
        action = self.policy(TensorDict({"observation": observation}, batch_size=batch))["action"]
        return action.argmax(-1) if self.index_actions else action
