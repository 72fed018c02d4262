"""What every batched torch env returns to TorchRL, written once: the reset and step outputs with
``terminated`` and ``truncated`` kept apart, and the episode bookkeeping that training and
evaluation read, kept by the env itself rather than by TorchRL transforms:

- ``step_count`` (int64 ``[N, 1]``): steps into the episode, as ``StepCounter`` writes it; a copy is
  *truncated* when it reaches the time limit ``max_steps`` (``None``: no limit), never terminated.
- ``episode_reward`` (float32 ``[N, 1]``): the return so far, as ``RewardSum`` writes it.

Same keys, specs and values as ``RewardSum() + StepCounter(max_steps)`` (tested), without the two
transforms' per-step Python.
"""

from __future__ import annotations

import torch
from tensordict import TensorDict
from tensordict.base import TensorDictBase
from torchrl.data import Bounded, Categorical, Composite, Unbounded


def declare_episode_specs(env, max_steps: int | None) -> None:
    """Call in ``__init__`` after the observation spec: the done flags and the bookkeeping entries."""
    N, device = env.batch_size[0], env.device
    if max_steps is not None and max_steps < 1:
        raise ValueError(f"max_episode_steps: expected an integer >= 1 or None, got {max_steps}")
    flag = Categorical(2, shape=(N, 1), dtype=torch.bool, device=device)
    env.done_spec = Composite(done=flag, terminated=flag.clone(), truncated=flag.clone(), shape=(N,), device=device)
    env.observation_spec["episode_reward"] = Unbounded(shape=(N, 1), dtype=torch.float32, device=device)
    high = torch.iinfo(torch.int64).max if max_steps is None else max_steps
    env.observation_spec["step_count"] = Bounded(0, high, shape=(N, 1), dtype=torch.int64, device=device)
    env.max_steps = max_steps
    env.episode_steps = torch.zeros(N, 1, dtype=torch.int64, device=device)
    env.episode_return = torch.zeros(N, 1, dtype=torch.float32, device=device)


def reset_output(env, observations: dict[str, torch.Tensor], mask: torch.Tensor | None = None) -> TensorDictBase:
    """``observations`` of a (partial: ``mask`` [N]) reset; the reset copies' counters restart."""
    N = env.batch_size[0]
    if mask is None:  # new tensors, never in-place: earlier outputs hold the old ones
        env.episode_steps = torch.zeros_like(env.episode_steps)
        env.episode_return = torch.zeros_like(env.episode_return)
    else:
        keep = ~mask.reshape(N, 1)
        env.episode_steps = env.episode_steps * keep
        env.episode_return = env.episode_return * keep
    done = torch.zeros(N, 1, dtype=torch.bool, device=env.device)
    return TensorDict({**observations, "done": done, "terminated": done.clone(), "truncated": done.clone(),
                       "episode_reward": env.episode_return, "step_count": env.episode_steps},
                      batch_size=env.batch_size, device=env.device)


def step_output(env, observations: dict[str, torch.Tensor], reward: torch.Tensor, terminated: torch.Tensor) -> TensorDictBase:
    """One step's ``observations``, ``reward`` and ``terminated`` (``[N]`` or ``[N, 1]``); truncated
    at the time limit (both flags can be set on the same step, as with ``StepCounter``)."""
    N = env.batch_size[0]
    reward, terminated = reward.float().reshape(N, 1), terminated.reshape(N, 1)
    env.episode_steps = env.episode_steps + 1
    env.episode_return = env.episode_return + reward
    truncated = torch.zeros_like(terminated) if env.max_steps is None else env.episode_steps >= env.max_steps
    return TensorDict(
        {**observations, "reward": reward, "done": terminated | truncated, "terminated": terminated,
         "truncated": truncated, "episode_reward": env.episode_return, "step_count": env.episode_steps},
        batch_size=env.batch_size, device=env.device,
    )


__all__ = ["declare_episode_specs", "reset_output", "step_output"]
