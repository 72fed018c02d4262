"""Real Atari 2600 games through ale-py (the optional ``atari`` extra: ``pip install -e ".[atari]"``;
ale-py ships the ROMs), with the standard DQN preprocessing built from TorchRL transforms.

Per game (each copy is its own ``GymWrapper`` inside a ``SerialEnv``, so per-game transforms see
one game): :class:`NoopStarts` (up to 30 no-ops as a game starts), :class:`FireOnReset` (then FIRE,
where the game has it; ``env.fire_reset``), for the training env only :class:`EpisodicLife` (a lost
life ends the episode, the game goes on), ``TimeMaxPool`` over the
last two raw frames placed before ``FrameSkipTransform`` (each agent step repeats the action for 4
frames and sees the pixel-wise max of the last two, which removes Atari's sprite flicker), then
:class:`GrayResize` (luminance, area-averaged to 84x84, uint8). On the batch: ``CatFrames`` (the
last 4 frames along channels, under ``observation``) and ``SignTransform`` on the reward (clipping
to -1, 0, +1). The frames are made small inside each copy, so the batched env holds 84x84 frames
under ``pixels`` whatever it does: a rollout that stops stepping its finished copies (TorchRL's
partial steps, as an evaluation of many episodes does) fills their places from the previous
step's ``pixels``, which must have the copies' shape. The time limit is ALE's frame limit, per game: 27,000 agent steps = 108,000 frames, the
usual 30 minutes. ``env.backend=envpool`` gives the same preprocessing in EnvPool
(:mod:`deeprl.envs.envpool`).
"""

from __future__ import annotations

import functools

import gymnasium as gym
import torch
import torch.nn.functional as F
from tensordict import TensorDictBase
from torchrl.data import Bounded, Composite
from torchrl.envs import (
    CatFrames,
    Compose,
    FrameSkipTransform,
    GymWrapper,
    ObservationTransform,
    ParallelEnv,
    SerialEnv,
    SignTransform,
    TimeMaxPool,
    TransformedEnv,
)

from deeprl.config import ConfigError

LUMA = (0.299, 0.587, 0.114)


class GrayResize(ObservationTransform):
    """``[..., H, W, 3]`` uint8 frames -> ``[..., 1, size, size]`` uint8 luminance, area-averaged
    (torch only, so no torchvision)."""

    def __init__(self, size: int = 84, in_keys=("pixels",)):
        super().__init__(in_keys=list(in_keys), out_keys=list(in_keys))
        self.size = size

    def _apply_transform(self, frame: torch.Tensor) -> torch.Tensor:
        gray = (frame.float() * torch.tensor(LUMA, device=frame.device)).sum(-1)  # [..., H, W]
        lead = gray.shape[:-2]
        small = F.interpolate(gray.reshape(-1, 1, *gray.shape[-2:]), size=(self.size, self.size), mode="area")
        return small.reshape(*lead, 1, self.size, self.size).round().clamp(0, 255).to(torch.uint8)

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        return self._call(tensordict_reset)

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        for key in self.in_keys:
            old = observation_spec[key]
            shape = (*old.shape[:-3], 1, self.size, self.size)
            observation_spec[key] = Bounded(0, 255, shape=shape, dtype=torch.uint8, device=old.device)
        return observation_spec


class EpisodicLife(gym.Wrapper):
    """For the training env: a lost life ends the episode (``terminated``, so the value target stops
    there) and the next reset goes on with the same game; only a game over or ALE's time limit
    starts a new one. This is the DQN papers' protocol and EnvPool's ``episodic_life``.

    Written here because Gymnasium's ``AtariPreprocessing(terminal_on_life_loss=True)`` starts a
    new game at every reset, so training would only ever see the first life, and TorchRL's
    ``EndOfLifeTransform`` marks the life loss without ending the episode (its ``end-of-life`` also
    counts a truncation as an end, which the losses would then treat as a termination).

    It sits under the frame skip, so a life lost on any of an agent step's frames ends that step.
    """

    def __init__(self, env: gym.Env):
        super().__init__(env)
        self.lives_at_start = 0
        self.game_over = True

    def step(self, action):
        observation, reward, terminated, truncated, info = self.env.step(action)
        self.game_over = self.game_over or terminated or truncated
        life_lost = self.env.unwrapped.ale.lives() < self.lives_at_start
        return observation, reward, terminated or life_lost, truncated, info

    def reset(self, **kwargs):
        if self.game_over:
            observation, info = self.env.reset(**kwargs)
        else:  # the same game: one no-op moves past the frame the life was lost on
            observation, _, terminated, truncated, info = self.env.step(0)
            if terminated or truncated:
                observation, info = self.env.reset(**kwargs)
        self.game_over = False
        self.lives_at_start = self.env.unwrapped.ale.lives()
        return observation, info


class NoopStarts(gym.Wrapper):
    """Up to ``noop_max`` no-op actions (action 0) as a game starts, their number drawn uniformly from 1 to
    ``noop_max`` (Mnih et al. 2015's no-op starts; SB3's ``NoopResetEnv``, EnvPool's ``noop_max``), so
    that a game does not always start from the same frame. Written here because TorchRL's
    ``NoopResetEnv`` steps random actions (its parent's ``rand_step``), not no-ops, and Gymnasium's
    ``AtariPreprocessing`` bundles its no-ops with the frame skip and the resize."""

    def __init__(self, env: gym.Env, noop_max: int = 30):
        super().__init__(env)
        self.noop_max = noop_max

    def reset(self, **kwargs):
        observation, info = self.env.reset(**kwargs)
        for _ in range(int(self.unwrapped.np_random.integers(1, self.noop_max + 1))):
            observation, _, terminated, truncated, info = self.env.step(0)
            if terminated or truncated:
                observation, info = self.env.reset(**kwargs)
        return observation, info


class FireOnReset(gym.Wrapper):
    """Press FIRE (action 1) as a game starts, then action 2, each for ``frames`` frames (an agent
    step's worth), in games whose action 1 is FIRE (Breakout, Pong, ...): SB3's ``FireResetEnv``,
    EnvPool's ``use_fire_reset``. Without it, a young greedy policy that never presses FIRE plays
    the whole time limit (27,000 steps) with no ball in play. It wraps the game under
    :class:`EpisodicLife`, so it fires when a game starts, as EnvPool does, not after each lost life:
    there the agent presses FIRE itself (in evaluation, ``eval.epsilon``'s random actions do)."""

    def __init__(self, env: gym.Env, frames: int = 4):
        super().__init__(env)
        self.frames = frames

    @staticmethod
    def needed(env: gym.Env) -> bool:
        meanings = env.unwrapped.get_action_meanings()
        return len(meanings) >= 3 and meanings[1] == "FIRE"

    def reset(self, **kwargs):
        observation, info = self.env.reset(**kwargs)
        for action in (1, 2):
            for _ in range(self.frames):
                observation, _, terminated, truncated, info = self.env.step(action)
                if terminated or truncated:  # a game over while firing: start again, without firing
                    return self.env.reset(**kwargs)
        return observation, info


def make_atari(
    num_envs: int,
    device: str,
    id: str = "ALE/Pong-v5",
    max_episode_steps: int = 27_000,
    frame_skip: int = 4,
    noop_max: int = 30,
    frame_stack: int = 4,
    screen_size: int = 84,
    sticky: float = 0.25,
    life_loss_terminal: bool = False,
    parallel: bool = False,
    fire_reset: bool = False,
) -> TransformedEnv:
    try:
        import ale_py  # noqa: F401
    except ImportError:
        raise ConfigError("env: atari needs ale-py, which is not installed: pip install -e '.[atari]'") from None
    one_game = functools.partial(_one_game, id, device, max_episode_steps, frame_skip, noop_max, screen_size, sticky,
                                 life_loss_terminal, fire_reset)
    # ParallelEnv: one process per copy, built there from one_game (a partial of a module-level
    # function, so it pickles); SerialEnv: the copies one after another in this process
    copies = ParallelEnv(num_envs, one_game, device=device) if parallel else SerialEnv(num_envs, one_game, device=device)
    return TransformedEnv(
        copies,
        Compose(
            CatFrames(N=frame_stack, dim=-3, in_keys=["pixels"], out_keys=["observation"]),
            SignTransform(in_keys=["reward"], out_keys=["reward"]),
        ),
    )


def _one_game(id: str, device: str, max_episode_steps: int, frame_skip: int, noop_max: int, screen_size: int,
              sticky: float, life_loss_terminal: bool, fire_reset: bool = False):
    """One emulator with the per-game transforms (each copy its own no-ops, max-pool and life count)."""
    import ale_py

    gym.register_envs(ale_py)
    # frameskip=1: the frame skip (with max-pooling) is the transforms' job. ALE's frame limit is
    # the time limit (a truncation): it counts a whole game, across the lives EpisodicLife makes episodes of.
    game = gym.make(id, frameskip=1, repeat_action_probability=sticky,
                    max_num_frames_per_episode=max_episode_steps * frame_skip)
    if noop_max > 0:  # no-ops first, then FIRE (SB3's AtariWrapper's order): each as a game starts
        game = NoopStarts(game, noop_max)
    if fire_reset and FireOnReset.needed(game):
        game = FireOnReset(game, frames=frame_skip)
    game = GymWrapper(EpisodicLife(game) if life_loss_terminal else game, device=device)
    transforms = [TimeMaxPool(in_keys=["pixels"], T=2), FrameSkipTransform(frame_skip), GrayResize(screen_size)]
    return TransformedEnv(game, Compose(*transforms))


__all__ = ["EpisodicLife", "FireOnReset", "GrayResize", "NoopStarts", "make_atari"]
