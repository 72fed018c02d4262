"""Envs a user writes, registered nowhere: ``env=gym env.make=user_envs:<name>`` (tests/ is on the
subprocess's path, as a user's package is on theirs)."""

import gymnasium as gym
import numpy as np


class Corridor(gym.Env):
    """Walk right to the end of a corridor of ``length`` cells: -0.1 a step, +1 at the end (terminated)."""

    def __init__(self, length: int = 4):
        self.length = length
        self.observation_space = gym.spaces.Box(0.0, 1.0, (1,), np.float32)
        self.action_space = gym.spaces.Discrete(2)  # 0: left, 1: right

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.position = 0
        return np.array([0.0], np.float32), {}

    def step(self, action):
        self.position = max(0, self.position + (1 if int(action) == 1 else -1))
        end = self.position >= self.length
        return np.array([self.position / self.length], np.float32), (1.0 if end else -0.1), end, False, {}


def corridor_with_a_time_limit(length: int = 4, limit: int = 30) -> gym.Env:
    """A factory, as a user's ``make_env`` would be: its env's TimeLimit, no spec."""
    return gym.wrappers.TimeLimit(Corridor(length), limit)


def broken(**kwargs):
    raise RuntimeError("the simulator's licence file is missing\nsecond line")


class ManyButtons(Corridor):
    """Corridor's rewards, pressed with two buttons at once: a MultiDiscrete action space."""

    def __init__(self, length: int = 4):
        super().__init__(length)
        self.action_space = gym.spaces.MultiDiscrete([2, 2])

    def step(self, action):
        return super().step(action[0])


class Unbounded(Corridor):
    """A Box action space without bounds."""

    def __init__(self, length: int = 4):
        super().__init__(length)
        self.action_space = gym.spaces.Box(-np.inf, np.inf, (1,), np.float32)

    def step(self, action):
        return super().step(int(action[0] > 0))
