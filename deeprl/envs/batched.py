"""What every batched torch env returns to TorchRL, written once: the reset and step outputs with
``terminated`` and ``truncated`` kept apart, and the episode bookkeeping that training and
evaluation read, kept by the env itself rather than by TorchRL transforms:

- ``step_count`` (int64 ``[N, 1]``): steps into the episode, as ``StepCounter`` writes it; a copy is
  *truncated* when it reaches the time limit ``max_steps`` (``None``: no limit), never terminated.
- ``episode_reward`` (float32 ``[N, 1]``): the return so far, as ``RewardSum`` writes it.

Same keys, specs and values as ``RewardSum() + StepCounter(max_steps)`` (tested), without the two
transforms' per-step Python.

:class:`BatchedEnv` is the base of every torch env here: an env writes ``restart`` and ``advance`` on
tensors, and TorchRL's ``_reset`` and ``_step`` are written once on them. :meth:`BatchedEnv.auto_reset_step`
and :class:`Rollout` step such an env with no TensorDict per step (``collector.backend=preallocated``).
"""

from __future__ import annotations

from typing import NamedTuple

import torch
from tensordict import TensorDict
from tensordict.base import TensorDictBase
from torchrl.data import Bounded, Categorical, Composite, Unbounded
from torchrl.envs import EnvBase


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


class BatchedEnv(EnvBase):
    """A batched torch env written as two tensor methods, with TorchRL's ``_reset`` and ``_step``
    written once on them (``reset_output`` and ``step_output``):

    - ``restart(mask)``: a fresh episode for the copies where ``mask`` (``[N]`` bool; None: all),
      returning the observations ``{key: [N, ...]}`` of every copy, the others' as they were (tested
      for every env against TorchRL's partial reset, which merges them by mask);
    - ``advance(action)``: one step of every copy on the action as ``action_spec`` holds it, returning
      ``(observations, reward [N], terminated [N])``.

    Both are plain tensor code with no TensorDict in them, so :meth:`compile_math` can hand them to
    ``torch.compile`` (inductor fuses each into one loop over the copies), and :meth:`auto_reset_step`
    can step the env without TorchRL's per-step TensorDict bookkeeping. Call :func:`declare_episode_specs`
    in ``__init__``."""

    def restart(self, mask: torch.Tensor | None) -> dict[str, torch.Tensor]:
        raise NotImplementedError

    def advance(self, action: torch.Tensor) -> tuple[dict[str, torch.Tensor], torch.Tensor, torch.Tensor]:
        raise NotImplementedError

    def compile_math(self, **kwargs) -> BatchedEnv:
        """``restart`` and ``advance`` through ``torch.compile`` (``kwargs``: its options), for TorchRL's
        steps and :meth:`auto_reset_step` alike. The math is the same code: the tests step both and compare."""
        self.restart = torch.compile(self.restart, **kwargs)
        self.advance = torch.compile(self.advance, **kwargs)
        return self

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs) -> TensorDictBase:
        mask = None if tensordict is None else tensordict.get("_reset", None)
        mask = None if mask is None else mask.reshape(self.batch_size[0])
        return reset_output(self, self.restart(mask), mask)

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        observations, reward, terminated = self.advance(tensordict["action"])
        return step_output(self, observations, reward, terminated)

    def auto_reset_step(self, action: torch.Tensor) -> AutoResetStep:
        """One step of every copy, then a fresh episode for each copy whose episode ended: what
        ``step_and_maybe_reset`` does, on tensors alone. TorchRL's version builds and merges
        TensorDicts at every step, ~1.9 ms per step at 4,096 copies for an env that does nothing
        (``benchmarks/rollout_floor.py``); this is the env's math and a dozen tensor ops. Same draws
        as TorchRL's (a restart runs only on a step where some copy's episode ended), so the same
        seed gives the same trajectory (tested)."""
        N = self.batch_size[0]
        observations, reward, terminated = self.advance(action)
        reward, terminated = reward.float().reshape(N, 1), terminated.reshape(N, 1)
        self.episode_steps = self.episode_steps + 1
        self.episode_return = self.episode_return + reward
        truncated = torch.zeros_like(terminated) if self.max_steps is None else self.episode_steps >= self.max_steps
        done = terminated | truncated
        step = AutoResetStep(observations, reward, terminated, truncated, self.episode_return, self.episode_steps,
                             observations)
        if not done.any():  # one sync per step: a restart draws from the env's generator only when TorchRL's would
            return step
        self.episode_steps = self.episode_steps * ~done
        self.episode_return = self.episode_return * ~done
        # every copy's observations: the others' as they are (restart's contract), so no merge by mask
        return step._replace(restarted=self.restart(done.reshape(N)))


class AutoResetStep(NamedTuple):
    """What :meth:`BatchedEnv.auto_reset_step` returns, ``[N, ...]`` each: the step's ``observations``
    (an ended episode's last ones), ``reward``, ``terminated`` and ``truncated`` (``[N, 1]``), the
    episodes' ``episode_reward`` and ``step_count`` at this step, and the observations the policy acts
    on next (``restarted``: a fresh episode's first ones where one ended)."""

    observations: dict[str, torch.Tensor]
    reward: torch.Tensor
    terminated: torch.Tensor
    truncated: torch.Tensor
    episode_reward: torch.Tensor
    step_count: torch.Tensor
    restarted: dict[str, torch.Tensor]


class Rollout:
    """``steps`` steps of a :class:`BatchedEnv` by a tensor policy, written into buffers allocated once.

    ``collect(policy)`` steps every copy ``steps`` times with :meth:`BatchedEnv.auto_reset_step`, the
    policy a function of the observations ``{key: [N, ...]}`` returning the action, and returns a
    TensorDict of batch ``[N, steps]`` (each copy's steps in order, as TorchRL's collectors give a
    batched env's) over the same buffers at every call: ``observation`` and the other observed keys,
    ``action``, the episode's ``episode_reward`` and ``step_count`` so far, the ``done`` flags (false: a
    step is always taken from a live episode), and under ``next`` the step's observations, ``reward``,
    ``terminated``, ``truncated``, ``done``, ``episode_reward`` and ``step_count``: TorchRL's collector's
    keys and values but its trajectory ids (tested). The next call goes on from where the last stopped.
    Nothing is allocated per step but the env's and the policy's own tensors: TorchRL's collectors
    and ``env.rollout`` build a TensorDict per step and stack them (``benchmarks/env_stages.py``).
    ``t`` is the step being taken, for a policy that stores its own outputs beside these."""

    def __init__(self, env: BatchedEnv, steps: int):
        if steps < 1:
            raise ValueError(f"steps: expected an integer >= 1, got {steps}")
        self.env, self.steps, self.t = env, steps, 0
        first = env.reset()
        self.observed = [k for k in env.observation_spec.keys() if k not in ("episode_reward", "step_count")]
        self.observations = {k: first[k] for k in self.observed}
        N, T = env.batch_size[0], steps

        def buffer(shape, dtype) -> torch.Tensor:  # time first, so that each step's write is one contiguous block
            return torch.empty((T, N, *shape), dtype=dtype, device=env.device)

        specs = {k: env.observation_spec[k] for k in self.observed}
        self.now = {k: buffer(spec.shape[1:], spec.dtype) for k, spec in specs.items()}
        self.now["action"] = buffer(env.action_spec.shape[1:], env.action_spec.dtype)
        self.now.update(episode_reward=buffer((1,), torch.float32), step_count=buffer((1,), torch.int64))
        self.flags = {k: torch.zeros(T, N, 1, dtype=torch.bool, device=env.device) for k in ("done", "terminated", "truncated")}
        self.next = {k: buffer(spec.shape[1:], spec.dtype) for k, spec in specs.items()}
        self.next.update(reward=buffer((1,), torch.float32), terminated=buffer((1,), torch.bool),
                         truncated=buffer((1,), torch.bool), done=buffer((1,), torch.bool),
                         episode_reward=buffer((1,), torch.float32), step_count=buffer((1,), torch.int64))

    def collect(self, policy) -> TensorDictBase:
        """``steps`` more steps of every copy."""
        now, nxt = self.now, self.next
        for t in range(self.steps):
            self.t = t
            action = policy(self.observations)
            for k in self.observed:
                now[k][t] = self.observations[k]
            now["action"][t] = action
            now["episode_reward"][t] = self.env.episode_return
            now["step_count"][t] = self.env.episode_steps
            step = self.env.auto_reset_step(action)
            for k in self.observed:
                nxt[k][t] = step.observations[k]
            nxt["reward"][t] = step.reward
            nxt["terminated"][t] = step.terminated
            nxt["truncated"][t] = step.truncated
            nxt["done"][t] = step.terminated | step.truncated
            nxt["episode_reward"][t] = step.episode_reward
            nxt["step_count"][t] = step.step_count
            self.observations = step.restarted
        # [N, T] views of the buffers: a consumer that needs them contiguous copies them once
        return TensorDict({**{k: v.transpose(0, 1) for k, v in {**now, **self.flags}.items()},
                           "next": {k: v.transpose(0, 1) for k, v in nxt.items()}},
                          batch_size=[self.env.batch_size[0], self.steps], device=self.env.device)


__all__ = ["AutoResetStep", "BatchedEnv", "Rollout", "declare_episode_specs", "reset_output", "step_output"]
