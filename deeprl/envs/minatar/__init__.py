"""Atari-like pixel games in torch, batched: MinAtar's layout (Young & Tian, 2019), N games per call.

Every game is a 10x10 grid with one binary channel per object type; observations are
``[N, C, 10, 10]`` booleans under ``observation`` (networks take them as 0/1 floats). One env object steps all N games in tensor
ops, on CPU or GPU. Actions are indices into the game's minimal action set (``GAMES[name].actions``).

Sticky actions (MinAtar's default, probability 0.1): with probability ``sticky`` a game repeats the
action it executed last step instead of the one chosen, so a policy cannot rely on exact timing.

Randomness is counter-based and per copy: copy i draws from a hash of (its seed, how many draws it
has made), and a copy's draws advance only when it acts or resets. So N games stepped in one call
play exactly the games N single-copy envs with seeds ``seed + i`` would play.

Each game is a :class:`GridGame` subclass that keeps its state as ``[N, ...]`` tensors and writes
three methods: ``_init(mask)`` (a fresh game where ``mask``), ``_advance(action)`` (one frame:
returns reward and terminated) and ``_render()`` (the channels). The batching, sticky actions,
specs, seeding and partial resets live here, once.
"""

from __future__ import annotations

import torch
from torchrl.data import Binary, Categorical, Composite, Unbounded

from deeprl.envs.batched import BatchedEnv, declare_episode_specs

SIZE = 10


class GridGame(BatchedEnv):
    """N copies of one 10x10 game as a batched TorchRL env."""

    channels: tuple[str, ...] = ()
    actions: tuple[str, ...] = ()

    def __init__(self, num_envs: int = 1, device: torch.device | str = "cpu", sticky: float = 0.1,
                 max_steps: int | None = None):
        super().__init__(device=device, batch_size=torch.Size([num_envs]))
        if not 0.0 <= sticky <= 1.0:
            raise ValueError(f"sticky: expected a probability in [0, 1], got {sticky}")
        N, C = num_envs, len(self.channels)
        self.sticky = float(sticky)
        self.observation_spec = Composite(
            observation=Binary(n=SIZE, shape=(N, C, SIZE, SIZE), dtype=torch.bool, device=self.device),
            shape=(N,),
            device=self.device,
        )
        self.action_spec = Categorical(len(self.actions), shape=(N,), dtype=torch.int64, device=self.device)
        self.reward_spec = Unbounded(shape=(N, 1), dtype=torch.float32, device=self.device)
        declare_episode_specs(self, max_steps)
        self.seeds = torch.arange(N, dtype=torch.int64, device=self.device)
        self.draws = torch.zeros(N, dtype=torch.int64, device=self.device)
        self.last_action = torch.zeros(N, dtype=torch.int64, device=self.device)
        self.rows = torch.arange(N, device=self.device)
        self._init(torch.ones(N, dtype=torch.bool, device=self.device))

    # ---- what a game writes -------------------------------------------------------------------
    def _init(self, mask: torch.Tensor) -> None:
        raise NotImplementedError

    def _advance(self, action: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        raise NotImplementedError

    def _render(self) -> torch.Tensor:
        raise NotImplementedError

    # ---- helpers for games --------------------------------------------------------------------
    def uniform(self, mask: torch.Tensor | None = None) -> torch.Tensor:
        """One uniform draw in [0, 1) per copy, ``[N]``; only the copies in ``mask`` (default:
        all) advance their counters, so the others' future draws are unchanged."""
        u = _hash(_hash(self.seeds & 0xFFFFFFFF) ^ (self.draws & 0xFFFFFFFF)).double() / 2**32
        self.draws = self.draws + (1 if mask is None else mask.long())
        return u

    def randint(self, high: int, mask: torch.Tensor | None = None) -> torch.Tensor:
        """One integer in [0, high) per copy, ``[N]``."""
        return (self.uniform(mask) * high).long().clamp_max(high - 1)

    def grid(self) -> torch.Tensor:
        """An empty ``[N, C, 10, 10]`` observation."""
        return torch.zeros(self.batch_size[0], len(self.channels), SIZE, SIZE, dtype=torch.bool, device=self.device)

    def paint(self, obs: torch.Tensor, channel: str, y: torch.Tensor, x: torch.Tensor, on=None) -> None:
        """Set one cell per game (``on``: which games) in ``channel``."""
        c = self.channels.index(channel)
        on = torch.ones_like(y, dtype=torch.bool) if on is None else on
        obs[self.rows, c, y.clamp(0, SIZE - 1), x.clamp(0, SIZE - 1)] = on

    # ---- TorchRL's side -----------------------------------------------------------------------
    def restart(self, mask: torch.Tensor | None) -> dict[str, torch.Tensor]:
        N = self.batch_size[0]
        mask = torch.ones(N, dtype=torch.bool, device=self.device) if mask is None else mask
        self._init(mask)
        self.last_action = torch.where(mask, torch.zeros_like(self.last_action), self.last_action)
        return {"observation": self._render()}

    def advance(self, action: torch.Tensor) -> tuple[dict[str, torch.Tensor], torch.Tensor, torch.Tensor]:
        action = action.reshape(self.batch_size[0]).long()
        if self.sticky > 0:
            action = torch.where(self.uniform() < self.sticky, self.last_action, action)
        self.last_action = action
        reward, terminated = self._advance(action)
        return {"observation": self._render()}, reward, terminated

    def _set_seed(self, seed: int | None) -> None:
        """Copy i gets seed ``seed + i`` and starts its draws afresh."""
        N = self.batch_size[0]
        self.seeds = (0 if seed is None else int(seed)) + torch.arange(N, dtype=torch.int64, device=self.device)
        self.draws = torch.zeros(N, dtype=torch.int64, device=self.device)


def _hash(x: torch.Tensor) -> torch.Tensor:
    """PCG hash of 32-bit values held in int64 (Jarzynski & Olano, 2020): products stay < 2^63."""
    state = (x * 747796405 + 2891336453) & 0xFFFFFFFF
    word = (((state >> ((state >> 28) + 4)) ^ state) * 277803737) & 0xFFFFFFFF
    return ((word >> 22) ^ word) & 0xFFFFFFFF


def rgb(observation: torch.Tensor, scale: int = 16) -> "numpy.ndarray":  # noqa: F821
    """One game's ``[C, 10, 10]`` observation as an RGB image ``[10 * scale, 10 * scale, 3]``
    (uint8), a colour per channel (later channels drawn on top), black background."""
    import numpy as np

    palette = torch.tensor(
        [[230, 230, 230], [230, 60, 60], [250, 180, 40], [60, 140, 250], [80, 200, 120], [200, 90, 220],
         [255, 255, 120], [120, 220, 220], [180, 180, 180], [255, 140, 140]], dtype=torch.uint8)
    image = torch.zeros(SIZE, SIZE, 3, dtype=torch.uint8)
    for c in range(observation.shape[0]):
        image[observation[c].cpu() > 0] = palette[c % len(palette)]
    return np.ascontiguousarray(image.repeat_interleave(scale, 0).repeat_interleave(scale, 1).numpy())


__all__ = ["GridGame", "SIZE", "rgb"]


