"""A memory task in torch, batched: remember a cue through a delay, then choose by it (the T-maze
of Bakker, 2001; bsuite's "memory length").

Each episode shows a cue, left or right at random, on its first observation only. Then ``delay``
observations show nothing, and the last one shows only that the choice is due. The action taken
there scores +1 if it names the cue and -1 if not, and ends the episode (terminated); every other
action scores 0 and changes nothing. An episode is ``delay + 1`` steps.

Observations are ``[cue is left, cue is right, choose now]`` (float32 0/1), actions one-hot
(0: left, 1: right). With ``delay >= 1`` the choice's observation ``[0, 0, 1]`` is the same
whatever the cue, so any policy of the observation alone (feed-forward) names the cue half the
time: its expected return is 0, while a policy that remembers the first observation scores 1.
"""

from __future__ import annotations

import torch
from torchrl.data import Bounded, Composite, OneHot, Unbounded

from deeprl.envs.batched import BatchedEnv, declare_episode_specs


class MemoryEnv(BatchedEnv):
    """``num_envs`` copies of the cue-delay-choice task with ``delay`` blank steps."""

    def __init__(self, num_envs: int = 1, device: torch.device | str = "cpu", delay: int = 8):
        super().__init__(device=device, batch_size=torch.Size([num_envs]))
        if delay < 0:
            raise ValueError(f"delay: expected an integer >= 0, got {delay}")
        N, self.delay = num_envs, delay
        self.observation_spec = Composite(
            observation=Bounded(0.0, 1.0, shape=(N, 3), dtype=torch.float32, device=self.device), shape=(N,),
            device=self.device)
        self.action_spec = OneHot(2, shape=(N, 2), dtype=torch.int64, device=self.device)
        self.reward_spec = Unbounded(shape=(N, 1), dtype=torch.float32, device=self.device)
        declare_episode_specs(self, None)  # each episode ends itself after delay + 1 steps
        self.cue = torch.zeros(N, dtype=torch.int64, device=self.device)  # 0: left, 1: right
        self.t = torch.zeros(N, dtype=torch.int64, device=self.device)  # steps taken in the episode
        self.rng = torch.Generator(device=self.device)
        self.rng.manual_seed(0)

    def observe(self) -> torch.Tensor:
        """The cue at the episode's first step, the choice flag at its last (at once when ``delay`` is 0)."""
        first, last = self.t == 0, self.t == self.delay
        cue = torch.nn.functional.one_hot(self.cue, 2).float() * first.unsqueeze(-1)
        return torch.cat([cue, last.float().unsqueeze(-1)], -1)

    def restart(self, mask: torch.Tensor | None) -> dict[str, torch.Tensor]:
        N = self.batch_size[0]
        fresh = torch.randint(0, 2, (N,), generator=self.rng, device=self.device)
        self.cue = fresh if mask is None else torch.where(mask, fresh, self.cue)
        self.t = torch.zeros_like(self.t) if mask is None else torch.where(mask, 0, self.t)
        return {"observation": self.observe()}

    def advance(self, action: torch.Tensor) -> tuple[dict[str, torch.Tensor], torch.Tensor, torch.Tensor]:
        N = self.batch_size[0]
        choice = action.reshape(N, 2).argmax(-1)
        choosing = self.t == self.delay
        reward = torch.where(choosing, torch.where(choice == self.cue, 1.0, -1.0), 0.0)
        self.t = self.t + 1
        return {"observation": self.observe()}, reward, choosing

    def _set_seed(self, seed: int | None) -> None:
        self.rng.manual_seed(0 if seed is None else int(seed))


def build(num_envs: int, device: str, delay: int) -> tuple[MemoryEnv, None]:
    """env=memory (registered in deeprl.config.envs): episodes end themselves, no time limit."""
    return MemoryEnv(num_envs, device, delay), None
