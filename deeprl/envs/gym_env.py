"""``env=gym``: any Gymnasium env, registered (``env.id``) or the user's own (``env.make``), its
``env.num_envs`` copies in one of Gymnasium's vector envs, through TorchRL's ``GymWrapper``.

The vector env (:func:`deeprl.envs.vector_env`) autoresets in the same step (``AutoresetMode.SAME_STEP``): a step that ends an
episode returns its true final observation in ``("next", "observation")``, so a truncated
transition bootstraps from the state it reached, not from the next episode's first one, and
``terminated`` and ``truncated`` come apart from Gymnasium's own flags. Float64 observations are
cast to float32 (``DoubleToFloat``), and ``env.normalize_observations`` standardises them
(:mod:`deeprl.envs.normalisation`). Which algorithms take the env is read off its spaces as it is
built (:mod:`deeprl.envs.spaces`)."""

from __future__ import annotations

import functools

import gymnasium as gym
import numpy as np
import torch
from torchrl.envs import (
    ActionMask,
    CatFrames,
    DoubleToFloat,
    DTypeCastTransform,
    EnvBase,
    GrayScale,
    Resize,
    RewardSum,
    SerialEnv,
    StepCounter,
    ToTensorImage,
    TransformedEnv,
)

from deeprl.config import ConfigError
from deeprl.config.gym_ids import import_modules, is_image_space, made_env
from deeprl.envs import vector_env
from deeprl.envs.normalisation import normalise_observations, normalise_rewards
from deeprl.nets.masking import MASK  # the valid actions, as PettingZoo and sb3-contrib name them


def image_part(space: gym.spaces.Dict) -> str | None:
    """The name of a ``Dict`` observation's image part (H x W x C ``uint8``, C: 1, 3 or 4), or None."""
    return next((name for name, part in space.spaces.items() if is_image_space(part)), None)


class VectorAndMask(gym.Wrapper):
    """A ``Dict`` observation as the one vector deeprl's networks take, with its action mask apart:
    an image part first, its H x W x C numbers as they are (``network=image_and_vector`` takes them
    back apart), then every other part but the mask flattened and concatenated by Gymnasium's
    ``spaces.flatten`` (a Discrete part one-hot), as SB3's MultiInputPolicy reads the vector parts,
    and the mask moved to ``info["action_mask"]``, where GymWrapper reads it as it reads
    PettingZoo's. Per copy, before the vector env: TorchRL's reader of a vector env's final
    observations takes a Box observation, not a Dict (it iterates a Dict's final observations as a
    batch and fails)."""

    def __init__(self, env: gym.Env):
        super().__init__(env)
        space = env.observation_space
        self.image = image_part(space)
        self.parts = gym.spaces.Dict({name: part for name, part in space.spaces.items() if name not in (MASK, self.image)})
        flat = [gym.spaces.flatten_space(self.parts)] if self.parts.spaces else []
        if self.image is not None:
            flat.insert(0, gym.spaces.flatten_space(space.spaces[self.image]))
        low, high = np.concatenate([f.low for f in flat]), np.concatenate([f.high for f in flat])
        self.observation_space = gym.spaces.Box(low.astype(np.float32), high.astype(np.float32), dtype=np.float32)

    def vector(self, observation: dict, info: dict) -> tuple[np.ndarray, dict]:
        if MASK in observation:
            info = {**info, MASK: np.asarray(observation[MASK]).astype(bool)}
        parts = [gym.spaces.flatten(self.parts, {name: observation[name] for name in self.parts})] if self.parts.spaces else []
        if self.image is not None:
            parts.insert(0, np.asarray(observation[self.image]).reshape(-1))
        return np.concatenate(parts).astype(np.float32), info

    def reset(self, **kwargs):
        return self.vector(*self.env.reset(**kwargs))

    def step(self, action):
        observation, reward, terminated, truncated, info = self.env.step(action)
        observation, info = self.vector(observation, info)
        return observation, reward, terminated, truncated, info


def check_dict_parts(space: gym.spaces.Dict, what: str) -> None:
    """A ``Dict`` observation's parts that :class:`VectorAndMask` cannot make a vector of: one line."""
    images = [name for name, part in space.spaces.items() if isinstance(part, gym.spaces.Box) and len(part.shape) == 3
              and part.dtype == np.uint8]
    if len(images) > 1 or (images and image_part(space) is None):
        raise ConfigError(f"env: {what}'s observation has image parts {', '.join(map(repr, images))}; deeprl's networks "
                          "take one image of 1, 3 or 4 channels beside vector parts (drop or merge the others in env.make's factory)")
    for name, part in space.spaces.items():
        if name == MASK or name in images:
            continue
        if not isinstance(part, (gym.spaces.Box, gym.spaces.Discrete, gym.spaces.MultiBinary, gym.spaces.MultiDiscrete)):
            raise ConfigError(f"env: {what}'s observation part {name!r} is {part}; a Dict observation's parts must be "
                              "Box, Discrete, MultiBinary or MultiDiscrete (drop it, or encode it, in env.make's factory)")


def _as_vector(make_one) -> gym.Env:
    return VectorAndMask(make_one())


def is_image(spec, batch_dims: int) -> bool:
    """Whether an observation spec is an image as Gymnasium's envs draw them: H x W x C uint8 (C: 1, 3 or 4)."""
    shape = spec.shape[batch_dims:]
    return len(shape) == 3 and spec.dtype == torch.uint8 and shape[-1] in (1, 3, 4)


def images(env: TransformedEnv, grayscale: bool, size: int | None, frame_stack: int) -> None:
    """An image observation as deeprl's CNNs read it, with TorchRL's transforms: C x H x W floats in
    [0, 1] (ToTensorImage), gray (GrayScale), resized (Resize), the last frames stacked (CatFrames)."""
    env.append_transform(ToTensorImage(in_keys=["observation"]))
    if grayscale:
        env.append_transform(GrayScale(in_keys=["observation"]))
    if size is not None:
        env.append_transform(Resize(size, size, in_keys=["observation"]))
    if frame_stack > 1:  # on the env's side, as the pixel games stack: a stack in replay never spans two episodes
        env.append_transform(CatFrames(N=frame_stack, dim=-3, in_keys=["observation"]))


def as_the_networks_read(env: TransformedEnv, grayscale: bool, size: int | None, frame_stack: int) -> None:
    """The observation as float32: float64 cast down, an image as deeprl's CNNs read it (:func:`images`),
    integers that are not an image (MiniGrid's flattened grid of indices) as the numbers themselves."""
    env.append_transform(DoubleToFloat())
    observation = env.observation_spec["observation"]
    if is_image(observation, env.batch_dims):
        images(env, grayscale, size, frame_stack)
        return
    asked = [key for key, value in (("env.grayscale", grayscale), ("env.image_size", size), ("env.frame_stack", frame_stack > 1))
             if value]
    if asked:  # a Dict's image part included: it reaches image_and_vector as the env draws it
        shape = list(observation.shape[env.batch_dims:])
        raise ConfigError(f"{asked[0]}: transforms an image observation (H x W x C uint8); this env's observation is "
                          f"{shape} {str(observation.dtype).removeprefix('torch.')} (a Dict's image part is taken as drawn)")
    if not observation.dtype.is_floating_point:
        env.append_transform(DTypeCastTransform(observation.dtype, torch.float32, in_keys=["observation"]))


def build(num_envs: int, device: str, id: str | None, make: str | None, kwargs: dict, imports: str | None,
          vectorization: str, max_episode_steps: int | None, normalize_observations: bool, grayscale: bool = False,
          image_size: int | None = None, frame_stack: int = 1, normalize_rewards: bool = False,
          wrappers: str | None = None) -> tuple[EnvBase, int | None]:
    """``num_envs`` copies of the env (registered in deeprl.config.envs) and the time limit make_env's
    StepCounter applies: none for a Gymnasium env, which its TimeLimit truncates (the spec's, or
    ``max_episode_steps``'s), ``max_episode_steps`` for a TorchRL env of the user's."""
    import_modules(imports)
    one = functools.partial(made_env, id, make, dict(kwargs), max_episode_steps, wrappers)
    probe = one()  # in this process: a factory that raises is one line here, not a worker's traceback
    if isinstance(probe, EnvBase):  # a TorchRL env of the user's: TorchRL batches its copies
        probe.close()
        if probe.batch_size:
            raise ConfigError(f"env.make: expected a gymnasium.Env or an unbatched TorchRL env (env.num_envs makes "
                              f"the copies), got a TorchRL env of batch size {list(probe.batch_size)}")
        env = TransformedEnv(SerialEnv(num_envs, one, device=device))
        time_limit = max_episode_steps  # Gymnasium's TimeLimit is not there: make_env's StepCounter truncates
    elif isinstance(probe, gym.Env):
        time_limit = None  # Gymnasium's TimeLimit truncates (the spec's, or max_episode_steps's)
        probe.close()
        if isinstance(probe.observation_space, gym.spaces.Dict):
            check_dict_parts(probe.observation_space, f"gym ({id or make})")
            one = functools.partial(_as_vector, one)
        base = vector_env(one, num_envs, device, vectorization)
        env = base if isinstance(base, TransformedEnv) else TransformedEnv(base)
    else:
        raise ConfigError(f"env.make: expected a factory that returns a gymnasium.Env, got a {type(probe).__name__}")
    as_the_networks_read(env, grayscale, image_size, frame_stack)
    if MASK in env.observation_spec.keys():  # in the observation's Dict, or in info (GymWrapper reads both)
        mask = env.observation_spec[MASK]
        if mask.dtype != torch.bool:  # 0/1 integers, as PettingZoo's MultiBinary masks are
            env.append_transform(DTypeCastTransform(mask.dtype, torch.bool, in_keys=[MASK]))
        env.append_transform(ActionMask())  # the env's own random actions (warm-up) are valid ones
    if normalize_observations:
        normalise_observations(env)
    if normalize_rewards:  # after the episode's books, which keep the task's own rewards
        env.append_transform(RewardSum())
        env.append_transform(StepCounter(max_steps=time_limit))
        normalise_rewards(env)
    return env, time_limit
