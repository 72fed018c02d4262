"""``collector.backend=preallocated``: one of deeprl's torch envs (``deeprl.envs.batched.BatchedEnv``:
CartPole, Pendulum, the MinAtar games, the course MDPs) stepped through its tensor methods into
buffers allocated once, in the training process.

TorchRL's ``Collector`` builds a TensorDict per step (``step_and_maybe_reset`` with its partial reset)
and stacks a batch's steps at its end: at 4,096 copies that bookkeeping costs more than the env
(``benchmarks/env_stages.py``). TorchRL has no collector that writes into preallocated storage, so
this one is written here: :class:`deeprl.envs.batched.Rollout` steps the env, the policy is the
algorithm's own TensorDict module, called on each step's observations, and its outputs (the action,
its log-probability, ...) get their buffers from a first call. A batch is the ``[copies, steps]``
TensorDict TorchRL's collector gives, with the same keys, over the same buffers at every batch (the
loops finish with a batch before they ask for the next).
"""

from __future__ import annotations

import torch
from tensordict import TensorDict
from torchrl.envs.utils import ExplorationType, set_exploration_type

from deeprl.config import ConfigError
from deeprl.envs.batched import BatchedEnv, Rollout


class PreallocatedCollector:
    """Batches of ``frames_per_batch`` frames from ``env``'s copies, ``total_frames`` in all (whole batches),
    the first ``init_random_frames`` (whole batches) with random actions (TorchRL's collector's key)."""

    def __init__(self, env, policy, frames_per_batch: int, total_frames: int, init_random_frames: int | None = None):
        base = getattr(env, "base_env", env)
        transforms = list(getattr(env, "transform", ()))
        if not isinstance(base, BatchedEnv) or transforms:
            what = f"its transforms ({', '.join(type(t).__name__ for t in transforms)})" if transforms else type(base).__name__
            raise ConfigError(f"collector.backend: expected local for this env, got preallocated ({what}: "
                             "preallocated steps deeprl's torch envs alone, with no transform between them and the policy)")
        copies = base.batch_size[0]
        self.steps = -(-frames_per_batch // copies)  # whole steps of every copy, as TorchRL's collector rounds
        self.batches = -(-total_frames // (self.steps * copies))
        self.rollout = Rollout(base, self.steps)
        self.policy = policy
        self.random_batches = -(-(init_random_frames or 0) // (self.steps * copies))
        # the policy's own keys' buffers, [steps, copies, ...], from one call on the first observations (TorchRL's
        # collector makes the same dry run); zeros until the policy acts, as TorchRL's random-action batches hold
        with torch.no_grad(), set_exploration_type(ExplorationType.RANDOM):
            probe = policy(TensorDict(dict(self.rollout.observations), batch_size=base.batch_size))
        self.outputs = {key: torch.zeros((self.steps, *value.shape), dtype=value.dtype, device=value.device)
                        for key, value in probe.items(include_nested=True, leaves_only=True)
                        if key not in self.rollout.observations and key != "action"}

    def act(self, observations: dict[str, torch.Tensor]) -> torch.Tensor:
        """The policy on one step's observations; its outputs (but the observations) go to their buffers."""
        step = self.policy(TensorDict(dict(observations), batch_size=self.rollout.env.batch_size))
        t = self.rollout.t
        for key, buffer in self.outputs.items():
            buffer[t] = step[key]
        return step["action"]

    def random_action(self, observations: dict[str, torch.Tensor]) -> torch.Tensor:
        return self.rollout.env.action_spec.rand()  # as TorchRL's env.rand_action: the policy is not called

    def __iter__(self):
        for batch in range(self.batches):
            random = batch < self.random_batches
            with torch.no_grad(), set_exploration_type(ExplorationType.RANDOM):  # as TorchRL's collectors act
                data = self.rollout.collect(self.random_action if random else self.act)
            for key, buffer in self.outputs.items():
                data.set(key, buffer.transpose(0, 1))
            yield data

    def __len__(self) -> int:
        return self.batches

    def update_policy_weights_(self) -> None:
        """Nothing to send: the policy stepping the env is the learner's own module."""

    def shutdown(self) -> None:
        """Nothing to stop: no worker, no thread."""


__all__ = ["PreallocatedCollector"]
