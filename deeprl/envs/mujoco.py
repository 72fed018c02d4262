"""MuJoCo tasks through Gymnasium (the optional ``mujoco`` extra: ``pip install -e ".[mujoco]"``):
``env=mujoco env.id=HalfCheetah-v5``, any of Gymnasium's MuJoCo ids.

The copies step in one SyncVectorEnv (``deeprl.envs._gym_vector``: the true last observation of a
truncated episode is kept for its bootstrap), float64 observations are cast to float32
(``DoubleToFloat``), and two switches are TorchRL transforms:

* ``env.normalize_observations``: ``VecNormV2`` keeps a running mean and variance of the
  observations over all copies and feeds the agent the standardised observation
  (:mod:`deeprl.envs.normalisation`: its statistics in every checkpoint, shared with the evaluation
  env, frozen).
* ``env.reward_scale``: TorchRL's ``RewardScaling`` multiplies the reward the agent learns from
  (SAC's "reward scale"), after ``RewardSum``, so ``episode_reward`` and every logged return stay
  in the task's own units. The evaluation env does not scale.
"""

from __future__ import annotations

import logging
import os
from typing import Callable

import numpy as np
import torch
from tensordict import TensorDict
from torchrl.envs import DoubleToFloat, EnvBase, RewardScaling, RewardSum, StepCounter, TransformedEnv

from deeprl.config import ConfigError, error_line
from deeprl.envs.normalisation import normalise_observations, observation_normalizer


def make_mujoco(num_envs: int, device: str, id: str, max_episode_steps: int, normalize_observations: bool,
                reward_scale: float) -> EnvBase:
    """``num_envs`` copies of Gymnasium's MuJoCo task ``id``."""
    from deeprl.envs import gym_vector

    try:
        import mujoco  # the extra; Gymnasium's own error names a different package
    except ImportError:
        raise ConfigError('env=mujoco: needs the mujoco extra: pip install -e ".[mujoco]"') from None
    # MuJoCo prints its warnings to stderr and appends them to MUJOCO_LOG.TXT in the working
    # directory; through Python's logging instead, without the deprecation that MuJoCo >= 3.3 raises
    # for every env built from Gymnasium's own model files ('settotalmass'), which no user can act on.
    mujoco.set_mju_user_warning(_log_mujoco_warning)
    try:
        base = gym_vector(id, num_envs, device, max_episode_steps=max_episode_steps)
    except Exception as err:  # gymnasium.error.NameNotFound, ... : Gymnasium's message names the id
        raise ConfigError(f"env.id: expected a Gymnasium MuJoCo id such as HalfCheetah-v5, got {id!r} "
                          f"({error_line(err)})") from None
    env = base if isinstance(base, TransformedEnv) else TransformedEnv(base)  # GymWrapper may give either
    env.append_transform(DoubleToFloat())
    env.append_transform(RewardSum())
    env.append_transform(StepCounter())  # Gymnasium's TimeLimit truncates; this only counts
    if normalize_observations:
        normalise_observations(env)
    if reward_scale != 1.0:
        env.append_transform(RewardScaling(loc=0.0, scale=reward_scale))
    return env


def build(num_envs: int, device: str, **params) -> tuple[EnvBase, None]:
    """env=mujoco (registered in deeprl.config.envs): Gymnasium's TimeLimit truncates."""
    return make_mujoco(num_envs, device, **params), None


def _log_mujoco_warning(message: str) -> None:
    if "'settotalmass' is deprecated" not in message:
        logging.getLogger("deeprl.mujoco").warning("MuJoCo: %s", message)


def frame_function(env_cfg, eval_env: EnvBase, size: int = 160) -> Callable[[torch.Tensor], np.ndarray] | None:
    """One copy's observation -> the simulator's picture of that state, for evaluation videos; None
    where the task's observation does not hold its state or nothing can render here (one log line).

    The observation is Gymnasium's ``observation_structure``: the joint positions (less the first
    ``skipped_qpos``, the x (and y) position, drawn at 0: the tracking camera follows the body
    anyway), then the joint velocities. A normalising env's observations are mapped back first."""
    import gymnasium as gym

    os.environ.setdefault("MUJOCO_GL", "egl")  # headless machines: Gymnasium's default (glfw) needs a display
    try:
        simulator = gym.make(env_cfg.id, render_mode="rgb_array", width=size, height=size)
        simulator.reset(seed=0)
        simulator.render()
    except Exception as err:  # no OpenGL backend: mujoco.FatalError, AttributeError, ImportError, ...
        logging.getLogger("deeprl.mujoco").warning("no evaluation videos: MuJoCo cannot render here (%s: %s)",
                                                   type(err).__name__, str(err).splitlines()[0] if str(err) else "")
        return None
    structure = getattr(simulator.unwrapped, "observation_structure", None) or {}
    if "qpos" not in structure or "qvel" not in structure:
        return None
    skipped, nq, nv = structure.get("skipped_qpos", 0), structure["qpos"], structure["qvel"]
    normalizer = observation_normalizer(eval_env)

    def frame(observation: torch.Tensor) -> np.ndarray:
        if normalizer is not None:
            observation = normalizer.denorm(TensorDict(observation=observation.unsqueeze(0)))["observation"][0]
        values = observation.double().cpu().numpy()
        simulator.unwrapped.set_state(np.concatenate([np.zeros(skipped), values[:nq]]), values[nq:nq + nv])
        return simulator.render()

    return frame


