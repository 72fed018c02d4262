"""A trained policy back in the user's code: ``deeprl.load(run_dir)`` and ``agent.act(observation)``,
as Stable-Baselines3's ``PPO.load(path).predict(obs)``; ``deeprl.evaluate_policy(agent, env)`` scores it
on a Gymnasium env of the user's, as SB3's ``evaluate_policy`` does.

The policy is the one ``deeprl.evaluate`` runs (the run's newest checkpoint that verifies, under the
same trust rules), on the run's own env: the env's observation normaliser, if it has one, is applied
to the raw observations ``act`` is given, and a recurrent policy's hidden state is carried by the
caller, as Gymnasium users carry SB3-contrib's ``lstm_states``."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
from tensordict import TensorDict
from torchrl.data import OneHot
from torchrl.envs import GrayScale, Resize, TensorDictPrimer, ToTensorImage, TransformedEnv
from torchrl.envs.utils import ExplorationType, set_exploration_type

from deeprl.config.gym_ids import import_modules, made_env
from deeprl.envs.gym_env import MASK, VectorAndMask
from deeprl.envs.normalisation import observation_normalizer
from deeprl.envs.spaces import action_kind_of
from deeprl.evaluate import run_on_its_env
from deeprl.nets.masking import has_action_mask


class Agent:
    """A run's trained policy, acting on observations given one at a time or as a batch."""

    def __init__(self, cfg, env, policy):
        self.cfg, self.env, self.policy = cfg, env, policy
        self.observation_spec = env.observation_spec["observation"]
        self.observation_shape = tuple(self.observation_spec.shape[env.batch_dims:])
        self.discrete = action_kind_of(env.action_spec) == "discrete"
        self.one_hot = isinstance(env.action_spec, OneHot)
        self.normalizer = observation_normalizer(env)
        # a recurrent policy's hidden state: the entries its env's primers add (zeros at every reset)
        transforms = env.transform if isinstance(env, TransformedEnv) else []
        self.state_keys = [k for t in transforms if isinstance(t, TensorDictPrimer) for k in t.primers.keys()]
        self.masked = has_action_mask(env)
        # env=gym's image observations: the raw H x W x C uint8 frame goes through the env's own transforms
        self.image_transforms = [t for t in transforms if isinstance(t, (ToTensorImage, GrayScale, Resize))]
        self.dict_observation = dict_observation(cfg)  # env=gym's Dict observation, made one vector as training made it

    @property
    def recurrent(self) -> bool:
        """Whether :meth:`act` takes and returns a hidden state."""
        return bool(self.state_keys)

    def initial_state(self, batch: int = 1) -> TensorDict:
        """The hidden state at an episode's start (zeros), for ``batch`` observations."""
        specs = self.env.observation_spec
        return TensorDict({k: torch.zeros(batch, *specs[k].shape[self.env.batch_dims:], dtype=specs[k].dtype,
                                          device=self.env.device) for k in self.state_keys}, batch_size=[batch])

    @torch.no_grad()
    def act(self, observation, state: TensorDict | None = None, deterministic: bool = True, episode_start=None,
            action_mask=None):
        """The action for ``observation`` (one, or a batch along the first axis; NumPy or torch; raw:
        the run's normalisation, if any, is applied here; a Dict observation as the env gives it, one
        at a time). Discrete actions come back as indices (Gymnasium's ``Discrete``), continuous ones
        in the action space's bounds; NumPy in, NumPy out.

        A recurrent policy (:attr:`recurrent`) takes its ``state`` (None: an episode's start) and
        returns ``(action, state)``; ``episode_start`` (booleans, one per observation) resets the
        state of the observations that begin an episode. A policy trained with an action mask
        (:attr:`masked`) takes the valid actions' booleans, ``action_mask`` (in a Dict observation
        already, or from ``info["action_mask"]``), and never picks another."""
        td, numpy, single = self.policy_input(observation, action_mask)
        if self.recurrent:
            batch = td.shape[0]
            starts = torch.zeros(batch, 1, dtype=torch.bool, device=td.device) if episode_start is None else \
                torch.as_tensor(np.asarray(episode_start), device=td.device).reshape(batch, 1).bool()
            if state is None:
                state, starts = self.initial_state(batch), torch.ones_like(starts)
            td.update(state.clone())
            td["is_init"] = starts
        mode = ExplorationType.DETERMINISTIC if deterministic else ExplorationType.RANDOM
        with set_exploration_type(mode):
            out = self.policy(td)
        action = out["action"]
        if self.one_hot:  # Gymnasium's Discrete takes the index
            action = action.argmax(-1)
        if single:
            action = action[0]
        action = action.cpu().numpy() if numpy else action
        if not self.recurrent:
            return action
        following = out.get("next", out)  # TorchRL's recurrent modules write the state after the step under "next"
        return action, state.clone().update(following.select(*(k for k in self.state_keys if k in following.keys())))


    def policy_input(self, observation, action_mask) -> tuple[TensorDict, bool, bool]:
        """(what the policy reads of ``observation`` and ``action_mask``: a batch of observations,
        normalised as in training, and the mask; whether they came as NumPy; whether as one)."""
        if isinstance(observation, dict):
            if self.dict_observation is None:
                raise ValueError("observation: expected an array; this policy's env observes one vector, got a dict")
            observation, info = self.dict_observation.vector(observation, {})
            action_mask = info.get(MASK, action_mask)
        if self.masked and action_mask is None:
            raise ValueError("action_mask: this policy was trained on an env that masks its actions; give the valid "
                             "actions' booleans, agent.act(observation, action_mask=...)")
        numpy = not isinstance(observation, torch.Tensor)
        obs = torch.as_tensor(np.asarray(observation) if numpy else observation, device=self.env.device)
        if self.image_transforms and obs.dtype == torch.uint8 and obs.ndim in (3, 4):  # one raw image, or a batch
            single = obs.ndim == 3
            image = TensorDict(observation=obs.unsqueeze(0) if single else obs, batch_size=[1 if single else obs.shape[0]])
            for transform in self.image_transforms:
                image = transform(image)
            obs = image["observation"]
        else:
            obs = obs.to(self.observation_spec.dtype)
            single = tuple(obs.shape) == self.observation_shape
            if single:
                obs = obs.unsqueeze(0)
        if tuple(obs.shape[1:]) != self.observation_shape:
            raise ValueError(f"observation: expected shape {self.observation_shape} (or a batch of them), got {tuple(obs.shape)}")
        if self.normalizer is not None:  # the checkpoint's statistics, the inverse of VecNormV2's own denorm
            obs = (obs - self.normalizer.loc["observation"]) / self.normalizer.scale["observation"]
        td = TensorDict({"observation": obs}, batch_size=[obs.shape[0]], device=self.env.device)
        if self.masked:
            td[MASK] = torch.as_tensor(np.asarray(action_mask), device=obs.device).bool().reshape(obs.shape[0], -1)
        return td, numpy, single


def dict_observation(cfg) -> VectorAndMask | None:
    """For a run on ``env=gym`` whose env observes a ``Dict``: the wrapper that made it one vector in
    training, around one copy of the env (its spaces), to read the user's Dict observations alike."""
    if cfg.env.name != "gym":
        return None
    import gymnasium as gym

    import_modules(cfg.env.imports)  # the run's env was built already: its modules are imported, this finds them
    probe = made_env(cfg.env.id, cfg.env.make, cfg.env.kwargs, cfg.env.max_episode_steps, cfg.env.get("wrappers"))
    try:  # its flatten reads the spaces alone: the copy is closed
        return VectorAndMask(probe) if isinstance(getattr(probe, "observation_space", None), gym.spaces.Dict) else None
    finally:
        probe.close()


def load(run_dir: str | Path, network=None, *, trust_run_code: bool = False, load_unverified: bool = False) -> Agent:
    """The trained policy of ``run_dir`` (its newest checkpoint that verifies), under the rules of
    ``deeprl.evaluate``: ``network`` for a Python-API network, ``trust_run_code`` for a config that
    names code (a network, an env's factory), ``load_unverified`` for a checkpoint without digests."""
    cfg, env, policy = run_on_its_env(run_dir, 1, network, None, trust_run_code, load_unverified)
    return Agent(cfg, env, policy)


def evaluate_policy(agent: Agent, env, episodes: int = 10, deterministic: bool = True, seed: int | None = None) -> tuple[float, float]:
    """``(mean, std)`` of the return of ``episodes`` episodes of ``agent`` on ``env``, a ``gymnasium.Env``
    of the user's (a Gymnasium id is made with ``gym.make``); episode ``i`` is reset with ``seed + i``
    where ``seed`` is given."""
    import gymnasium as gym

    if isinstance(env, str):
        env = gym.make(env)
    if not isinstance(episodes, int) or isinstance(episodes, bool) or episodes < 1:
        raise ValueError(f"episodes: expected an integer >= 1, got {episodes!r}")
    returns = []
    for episode in range(episodes):
        observation, info = env.reset(seed=None if seed is None else seed + episode)
        state, total, done = None, 0.0, False
        while not done:
            mask = info.get(MASK)  # an env that gives its action mask in info (one in a Dict observation is read there)
            if agent.recurrent:
                action, state = agent.act(observation, state, deterministic=deterministic, action_mask=mask)
            else:
                action = agent.act(observation, deterministic=deterministic, action_mask=mask)
            observation, reward, terminated, truncated, info = env.step(action.item() if agent.discrete else action)
            total, done = total + float(reward), terminated or truncated
        returns.append(total)
    values = np.asarray(returns)
    return float(values.mean()), float(values.std())


__all__ = ["Agent", "evaluate_policy", "load"]
