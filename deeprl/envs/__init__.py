"""The one door to every environment: ``make_env(name, num_envs, device, seed)``.

``cartpole`` is CartPole-v1's dynamics in torch (:mod:`deeprl.envs.cartpole`), all copies in one
tensor op; ``cartpole_gym`` is Gymnasium's, through a SyncVectorEnv. The course's tabular MDPs
(:mod:`deeprl.envs.course`) through :class:`~deeprl.envs.tabular_env.TabularEnv`, which samples
all copies in one tensor op. Every env comes back as a batched TorchRL env (``batch_size == [num_envs]``) with
``terminated`` and ``truncated`` kept apart, plus two bookkeeping entries that training
and evaluation read: ``episode_reward`` (running return) and ``step_count`` (running episode
length, truncating at the time limit). The torch envs keep them themselves
(:mod:`deeprl.envs.batched`); Gymnasium and ALE envs get TorchRL's ``RewardSum`` and ``StepCounter``.
"""

from __future__ import annotations

import logging

import gymnasium as gym
import torch
from torchrl.envs import (
    CatFrames,
    EnvBase,
    GymWrapper,
    RewardSum,
    StepCounter,
    TransformedEnv,
)

from deeprl.config import ENV_SHARED_KEYS, env_defaults
from deeprl.config.envs import ENVS, installed_envs
from deeprl.envs.course import COURSE_MDPS
from deeprl.envs.mdp import TabularMDP
from deeprl.envs.minatar.games import register_gym_envs as register_pixel_gym_envs
from deeprl.envs.normalisation import checkpoint_components as env_checkpoint_components
from deeprl.envs.normalisation import freeze_observation_statistics, share_observation_statistics
from deeprl.envs.tabular_env import TabularEnv, register_gym_envs

# TorchRL's GymWrapper announces at INFO level that CartPole's empty info dict has no specs.
logging.getLogger("torchrl").setLevel(logging.WARNING)


VECTOR_ENVS = {"sync": gym.vector.SyncVectorEnv, "async": gym.vector.AsyncVectorEnv}


def vector_env(make_one, num_envs: int, device: str, vectorization: str = "sync") -> EnvBase:
    """``num_envs`` copies of ``make_one()`` (a Gymnasium env) in one of Gymnasium's vector envs, through
    TorchRL's GymWrapper. SyncVectorEnv steps the copies in this process: on 2 cores it beats
    subprocesses (``async``: one each, for a slow step). SAME_STEP autoreset puts the true final
    observation in ("next", obs), so truncated transitions bootstrap from the real last state, not
    from the reset state."""
    vec = VECTOR_ENVS[vectorization]([make_one] * num_envs, autoreset_mode=gym.vector.AutoresetMode.SAME_STEP)
    return GymWrapper(vec, device=device)


def gym_vector(env_id: str, num_envs: int, device: str, wrap=None, **make_kwargs) -> EnvBase:
    """:func:`vector_env` of Gymnasium's ``env_id``, ``wrap`` (a Gymnasium wrapper) around each copy."""
    wrap = wrap or (lambda env: env)
    return vector_env(lambda: wrap(gym.make(env_id, **make_kwargs)), num_envs, device)


# The builders (deeprl.config.envs registers each by its path) take every parameter without a default:
# make_env fills them from the env's keys (deeprl.config.env_defaults: the env's dataclass or YAML), the one
# definition the CLI composes too.


def build_cartpole_gym(num_envs: int, device: str, max_episode_steps: int, velocities: bool):
    # Gymnasium's TimeLimit truncates; make_env adds no limit of its own.
    return gym_vector("CartPole-v1", num_envs, device, wrap=None if velocities else positions_only,
                      max_episode_steps=max_episode_steps), None


def positions_only(env: gym.Env) -> gym.Env:
    """CartPole observing [x, theta] alone (Gymnasium has no wrapper that drops observation entries)."""
    from deeprl.envs.cartpole import POSITIONS

    space = env.observation_space
    kept = gym.spaces.Box(space.low[POSITIONS], space.high[POSITIONS], dtype=space.dtype)
    return gym.wrappers.TransformObservation(env, lambda obs: obs[POSITIONS], kept)


def build_pendulum_gym(num_envs: int, device: str, max_episode_steps: int):
    # Gymnasium's TimeLimit truncates; GymWrapper reads the float64 rewards as float32, as the torch pendulum's
    return gym_vector("Pendulum-v1", num_envs, device, max_episode_steps=max_episode_steps), None


def build_atari(num_envs: int, device: str, backend: str, parallel: bool, **params):
    # ale-py and EnvPool are optional (the atari and envpool extras); each counts the time limit per game
    if backend == "envpool":
        from deeprl.envs.envpool import make_envpool_atari

        return make_envpool_atari(num_envs, device, **params), None
    from deeprl.envs.atari import make_atari

    return make_atari(num_envs, device, parallel=parallel, **params), None


def make_mdp(name: str, **params) -> TabularMDP:
    """The course MDP behind env ``name``: ``params`` over the env config's defaults."""
    defaults = {k: v for k, v in env_defaults(name).items() if k != "max_episode_steps"}
    params = {k: tuple(v) if isinstance(v, list) else v for k, v in {**defaults, **params}.items()}  # YAML lists
    return COURSE_MDPS[name](**params)


def _pixel_game(game: type, num_envs: int, device: str, max_episode_steps: int, sticky: float, frame_stack: int):
    game = game(num_envs, device, sticky=sticky, max_steps=max_episode_steps)
    if frame_stack < 1:
        raise ValueError(f"frame_stack: expected an integer >= 1, got {frame_stack}")
    if frame_stack == 1:
        return game
    # The last k frames along the channel axis: [N, k * C, 10, 10]. Stacking on the env side
    # puts whole stacks in the replay buffer, so a sampled stack never spans two episodes;
    # at a reset the stack is the first frame repeated.
    return TransformedEnv(game, CatFrames(N=frame_stack, dim=-3, in_keys=["observation"]))


def _build(name: str, num_envs: int, device: str, params: dict) -> tuple[EnvBase, int | None]:
    """Env ``name`` as its registry entry (deeprl.config.envs.ENVS) says its family builds it."""
    entry = ENVS[name]
    if entry.family == "course":
        max_episode_steps = params.pop("max_episode_steps")
        return TabularEnv(make_mdp(name, **params), num_envs, device, max_steps=max_episode_steps), None
    if entry.family == "pixel":
        return _pixel_game(entry.load(), num_envs, device, **params), None
    return entry.load()(num_envs=num_envs, device=device, **params)


def frame_function(env_cfg, eval_env: EnvBase):
    """The evaluation videos' observation -> RGB frame for env ``env_cfg.name`` (None: no videos)."""
    entry = ENVS[env_cfg.name]
    return entry.load("frames")(env_cfg, eval_env) if entry.frames is not None else None


register_gym_envs()
register_pixel_gym_envs()


def env_names() -> list[str]:
    return sorted(ENVS)


def make_env(
    name: str,
    num_envs: int = 1,
    device: str | torch.device = "cpu",
    seed: int | None = None,
    **kwargs,
) -> EnvBase:
    """Build env ``name`` as a batched TorchRL env of ``num_envs`` copies.

    ``kwargs`` are the env's own parameters (``max_episode_steps``; for course envs also the MDP
    builder's arguments, e.g. ``living_reward`` and ``noise`` for the gridworld); those not given
    take their values from the env's keys (``deeprl.config.env_defaults``), so ``make_env(name)`` is the env that
    ``python -m deeprl.train env=<name>`` trains on. With ``seed``, copy ``i`` is seeded with ``seed + i``.
    """
    installed_envs()  # installed packages' envs (the deeprl.envs entry points)
    if name not in ENVS:
        raise ValueError(f"unknown env {name!r}; known envs: {', '.join(env_names())}")
    if not isinstance(num_envs, int) or isinstance(num_envs, bool):
        raise TypeError(f"num_envs: expected an integer >= 1, got {num_envs!r} ({type(num_envs).__name__})")
    if num_envs < 1:
        raise ValueError(f"num_envs: expected an integer >= 1, got {num_envs}")
    base, time_limit = _build(name, num_envs, str(device), {**env_defaults(name), **kwargs})
    env = base if isinstance(base, TransformedEnv) else TransformedEnv(base)
    if "step_count" not in env.observation_spec.keys():  # the torch envs (and mujoco's builder) keep their own books
        env.append_transform(RewardSum())
        env.append_transform(StepCounter(max_steps=time_limit))  # a time limit truncates, never terminates
    if seed is not None:
        env.set_seed(seed)
    return env


def env_kwargs(env_cfg) -> dict:
    """The env-specific parameters of an ``env`` config node (everything but the shared keys)."""
    return {k: v for k, v in env_cfg.items() if k not in ENV_SHARED_KEYS}


__all__ = ["make_env", "make_mdp", "env_names", "env_kwargs", "frame_function", "ENVS", "env_checkpoint_components",
           "freeze_observation_statistics", "share_observation_statistics"]
