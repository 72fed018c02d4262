"""Action masking: an env that says which actions are valid in each state (an ``action_mask`` of
booleans, one per action, beside the observation) has its invalid actions never taken.

The rule is one line of torch: an invalid action's logit, or Q-value, is set to the lowest number
of its dtype before anything reads it, so a softmax gives it probability 0 and an argmax or a max
never picks it (``torch.finfo(dtype).min``, not ``-inf``: a terminal step's zero discount times it
is 0, not ``nan``). The distributions are TorchRL's ``MaskedCategorical`` and
``MaskedOneHotCategorical``, which apply it to their log-probabilities and entropy; the greedy and
epsilon-greedy actors are TorchRL's ``QValueActor`` and ``EGreedyModule`` with their
``action_mask_key``; and the env's ``ActionMask`` transform keeps its random actions valid."""

from __future__ import annotations

import torch

MASK = "action_mask"  # the valid actions, as PettingZoo and sb3-contrib name them; the envs and the nets read it


def has_action_mask(env) -> bool:
    """Whether ``env``'s observations carry an action mask."""
    return MASK in env.observation_spec.keys()


def masked(values: torch.Tensor, mask: torch.Tensor | None) -> torch.Tensor:
    """``values`` (logits or Q-values, one per action) with the invalid actions' at the dtype's lowest
    number; ``mask`` None: no mask, ``values`` as they are."""
    if mask is None:
        return values
    return values.masked_fill(~mask, torch.finfo(values.dtype).min)


__all__ = ["MASK", "has_action_mask", "masked"]
