"""MuJoCo tasks through Gymnasium (the optional ``mujoco`` extra: ``pip install -e ".[mujoco]"``):
``env=mujoco env.id=HalfCheetah-v5``, any of Gymnasium's MuJoCo ids.

The copies step in one SyncVectorEnv (``deeprl.envs._gym_vector``: the true last observation of a
truncated episode is kept for its bootstrap), float64 observations are cast to float32
(``DoubleToFloat``), and two switches are TorchRL transforms:

* ``env.normalize_observations``: ``VecNormV2`` keeps a running mean and variance of the
  observations over all copies and feeds the agent the standardised observation. The statistics
  are a checkpoint component (:func:`checkpoint_components`), so resume and ``deeprl.evaluate`` see
  the same normalisation; the evaluation env shares the training env's statistics, frozen
  (:func:`share_observation_statistics`). The replay buffer holds the observations as they were
  normalised when collected.
* ``env.reward_scale``: TorchRL's ``RewardScaling`` multiplies the reward the agent learns from
  (SAC's "reward scale"), after ``RewardSum``, so ``episode_reward`` and every logged return stay
  in the task's own units. The evaluation env does not scale.
"""

from __future__ import annotations

import logging
import os
import warnings
from typing import Callable

import numpy as np
import torch
from tensordict import TensorDict
from torchrl.envs import DoubleToFloat, EnvBase, RewardScaling, RewardSum, StepCounter, TransformedEnv, VecNormV2

from deeprl.config import ConfigError, error_line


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
        with warnings.catch_warnings():  # "experimental for containers with non-empty batch-size":
            warnings.simplefilter("ignore")  # reduce_batch_dims is the batched use it was written for
            env.append_transform(VecNormV2(in_keys=["observation"], decay=0.99999, reduce_batch_dims=True))
    if reward_scale != 1.0:
        env.append_transform(RewardScaling(loc=0.0, scale=reward_scale))
    return env


def build(num_envs: int, device: str, **params) -> tuple[EnvBase, None]:
    """env=mujoco (registered in deeprl.config.envs): Gymnasium's TimeLimit truncates."""
    return make_mujoco(num_envs, device, **params), None


def _log_mujoco_warning(message: str) -> None:
    if "'settotalmass' is deprecated" not in message:
        logging.getLogger("deeprl.mujoco").warning("MuJoCo: %s", message)


def observation_normalizer(env: EnvBase) -> VecNormV2 | None:
    transforms = env.transform if isinstance(env, TransformedEnv) else []
    return next((t for t in transforms if isinstance(t, VecNormV2)), None)


def share_observation_statistics(source: EnvBase, target: EnvBase) -> None:
    """``target`` (the evaluation env) normalises with ``source``'s running statistics, the same
    tensors (updated in place as ``source`` steps), and never updates them itself."""
    ours, theirs = observation_normalizer(source), observation_normalizer(target)
    if ours is not None and theirs is not None:
        theirs.set_extra_state(ours.get_extra_state())  # wraps the same tensors, copies nothing
        theirs.freeze()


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


def freeze_observation_statistics(env: EnvBase) -> None:
    """``env`` stops updating its observation statistics (evaluation of a loaded checkpoint)."""
    normalizer = observation_normalizer(env)
    if normalizer is not None:
        normalizer.freeze()


class ObservationStatistics:
    """The observation normaliser's statistics as a checkpoint component. It loads in place: an
    env that shares the tensors (the evaluation env) sees the loaded values too, where VecNormV2's
    own ``load_state_dict`` would swap in new tensors."""

    def __init__(self, normalizer: VecNormV2):
        self.normalizer = normalizer

    def state_dict(self) -> dict[str, torch.Tensor]:
        return {k: v.clone() for k, v in self.normalizer.get_extra_state().items()}

    def load_state_dict(self, state: dict[str, torch.Tensor]) -> None:
        live = self.normalizer.get_extra_state()
        if set(live) != set(state):
            raise ValueError(f"observation statistics: expected {sorted(live)}, got {sorted(state)}")
        for k, tensor in live.items():
            tensor.copy_(state[k])


def checkpoint_components(env: EnvBase) -> dict[str, ObservationStatistics]:
    """What a checkpoint must hold of ``env`` itself: its observation statistics, if it normalises."""
    normalizer = observation_normalizer(env)
    return {} if normalizer is None else {"observation_statistics": ObservationStatistics(normalizer)}
