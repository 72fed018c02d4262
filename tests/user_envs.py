"""Envs a user writes, registered nowhere: ``env=gym env.make=user_envs:<name>`` (tests/ is on the
subprocess's path, as a user's package is on theirs)."""

import gymnasium as gym
import numpy as np
import torch
from tensordict import TensorDict
from torchrl.data import Categorical, Composite
from torchrl.data import Unbounded as UnboundedSpec  # user_envs.Unbounded is an env
from torchrl.envs import EnvBase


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


class MaskedCorridor(gym.Env):
    """The corridor with a Dict observation (its position and its length, and the action mask) and a
    third action, a jump to the end worth +2, which is never valid: an env that checks no mask pays it
    anyway, so a policy that ignores the mask learns to jump. ``invalid`` counts the invalid actions
    taken by every copy in the process once it was seeded (TorchRL's wrapper checks an env with random
    actions as it wraps it, before a run seeds it); left is invalid at the corridor's start too. ``mask_in``:
    "observation" (the Dict's ``action_mask``), "info" (``info["action_mask"]``, as PettingZoo's and
    sb3-contrib's are) or "none"."""

    invalid = 0

    def __init__(self, length: int = 4, mask_in: str = "observation"):
        self.length, self.mask_in = length, mask_in
        parts = {"position": gym.spaces.Box(0.0, 1.0, (1,), np.float32), "length": gym.spaces.Discrete(10)}
        if mask_in == "observation":
            parts["action_mask"] = gym.spaces.MultiBinary(3)
        self.observation_space = gym.spaces.Dict(parts)
        self.action_space = gym.spaces.Discrete(3)  # 0: left, 1: right, 2: jump to the end (never valid)

    def mask(self) -> np.ndarray:
        return np.array([self.position > 0, 1, 0], np.int8)

    def observe(self):
        observation = {"position": np.array([self.position / self.length], np.float32), "length": self.length}
        if self.mask_in == "observation":
            observation["action_mask"] = self.mask()
        return observation, ({"action_mask": self.mask().astype(bool)} if self.mask_in == "info" else {})

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.seeded = getattr(self, "seeded", False) or seed is not None
        self.position = 0
        return self.observe()

    def step(self, action):
        action = int(action)
        if not self.mask()[action] and self.seeded:
            type(self).invalid += 1
        if action == 2:
            self.position = self.length
            return (*self.observe()[:1], 2.0, True, False, self.observe()[1])
        self.position = max(0, self.position + (1 if action == 1 else -1))
        end = self.position >= self.length
        observation, info = self.observe()
        return observation, (1.0 if end else -0.1), end, False, info


class Colours(gym.Env):
    """An image env: each step shows a red or a blue picture (H x W x 3 uint8); +1 for naming its
    colour (0: red, 1: blue), 10 steps an episode (its own TimeLimit's)."""

    def __init__(self, side: int = 40):
        self.side = side
        self.observation_space = gym.spaces.Box(0, 255, (side, side, 3), np.uint8)
        self.action_space = gym.spaces.Discrete(2)

    def picture(self) -> np.ndarray:
        self.colour = int(self.np_random.integers(2))
        image = np.zeros((self.side, self.side, 3), np.uint8)
        image[..., 0 if self.colour == 0 else 2] = 255
        return image

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.steps = 0
        return self.picture(), {}

    def step(self, action):
        reward = float(int(action) == self.colour)
        self.steps += 1
        return self.picture(), reward, False, self.steps >= 10, {}


class ColourAndFlip(Colours):
    """Colours' picture in a Dict beside a coin (``flip``, Discrete(2)): +1 for naming the picture's
    colour when the coin is 0 and the other colour when it is 1, so that a policy needs both parts."""

    def __init__(self, side: int = 6):
        super().__init__(side)
        self.observation_space = gym.spaces.Dict({"picture": gym.spaces.Box(0, 255, (side, side, 3), np.uint8),
                                                  "flip": gym.spaces.Discrete(2)})

    def observe(self, picture: np.ndarray) -> dict:
        self.flip = int(self.np_random.integers(2))
        return {"picture": picture, "flip": self.flip}

    def reset(self, *, seed=None, options=None):
        picture, info = super().reset(seed=seed)
        return self.observe(picture), info

    def step(self, action):
        target = self.colour ^ self.flip
        picture, _, terminated, truncated, info = super().step(action)
        return self.observe(picture), float(int(action) == target), terminated, truncated, info


class CellIndex(gym.ObservationWrapper):
    """A user's wrapper (``env.wrappers=user_envs:CellIndex``): the corridor's position as the cell's
    index, a uint8 vector (as MiniGrid's FlatObsWrapper gives its grid's indices)."""

    def __init__(self, env: gym.Env):
        super().__init__(env)
        self.cells = env.unwrapped.length
        self.observation_space = gym.spaces.Box(0, 255, (2,), np.uint8)

    def observation(self, observation):
        return np.array([round(float(observation[0]) * self.cells), self.cells], np.uint8)


class TorchCorridor(EnvBase):
    """The corridor as a TorchRL env of the user's (``env.make=user_envs:TorchCorridor``), unbatched:
    deeprl batches its copies; it has no time limit of its own."""

    def __init__(self, length: int = 4):
        super().__init__()
        self.length = length
        self.observation_spec = Composite(observation=UnboundedSpec(shape=(1,)))
        self.action_spec = Categorical(2)
        self.reward_spec = UnboundedSpec(shape=(1,))

    def _reset(self, tensordict=None):
        self.position = 0
        return TensorDict({"observation": torch.zeros(1)})

    def _step(self, tensordict):
        self.position = max(0, self.position + (1 if int(tensordict["action"]) == 1 else -1))
        end = self.position >= self.length
        return TensorDict({"observation": torch.tensor([self.position / self.length]),
                           "reward": torch.tensor([1.0 if end else -0.1]), "done": torch.tensor([end]),
                           "terminated": torch.tensor([end])})

    def _set_seed(self, seed):
        return seed
