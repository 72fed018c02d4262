"""The pixel games by config name, and their Gymnasium face (``deeprl/Breakout-v0``, ...)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import torch
from tensordict import TensorDict

from deeprl.config.envs import ENVS
from deeprl.envs.minatar import SIZE, GridGame, rgb

# the pixel games registered in deeprl.config.envs, and each one's Gymnasium id (deeprl/<its class>-v0)
GAMES: dict[str, type[GridGame]] = {name: e.load() for name, e in ENVS.items() if e.family == "pixel"}
GYM_IDS = {name: f"deeprl/{game.__name__}-v0" for name, game in GAMES.items()}


class GridGameGymEnv(gym.Env):
    """One game as a Gymnasium env: the batched torch env with one copy, observations as uint8
    ``[C, 10, 10]`` 0/1 arrays, ``render_mode="rgb_array"`` for videos."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 15}

    def __init__(self, game: str, sticky: float = 0.1, render_mode: str | None = None):
        self.game = GAMES[game](1, "cpu", sticky=sticky)
        C = len(self.game.channels)
        self.observation_space = gym.spaces.Box(0, 1, (C, SIZE, SIZE), dtype=np.uint8)
        self.action_space = gym.spaces.Discrete(len(self.game.actions))
        self.render_mode = render_mode
        self._obs = None

    def _np(self, obs: torch.Tensor) -> np.ndarray:
        self._obs = obs[0]
        return obs[0].to(torch.uint8).numpy()

    def reset(self, *, seed: int | None = None, options=None):
        super().reset(seed=seed)
        if seed is not None:
            self.game.set_seed(seed)
        elif self._obs is None:  # unseeded first reset: draw a seed from Gymnasium's generator
            self.game.set_seed(int(self.np_random.integers(2**31)))
        return self._np(self.game.reset()["observation"]), {}

    def step(self, action):
        td = TensorDict({"action": torch.tensor([int(action)])}, batch_size=[1])
        out = self.game.step(td)["next"]
        return (self._np(out["observation"]), float(out["reward"]), bool(out["terminated"]), False, {})

    def render(self):
        return None if self._obs is None else rgb(self._obs)


def register_gym_envs() -> None:
    for game, env_id in GYM_IDS.items():
        if env_id not in gym.registry:
            gym.register(env_id, entry_point="deeprl.envs.minatar.games:GridGameGymEnv", kwargs={"game": game})


__all__ = ["GAMES", "GYM_IDS", "GridGameGymEnv", "register_gym_envs"]
