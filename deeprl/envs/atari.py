"""Real Atari 2600 games through ale-py (the optional ``atari`` extra: ``pip install -e ".[atari]"``;
ale-py ships the ROMs), with the standard DQN preprocessing built from TorchRL transforms.

Per game (each copy is its own ``GymEnv`` inside a ``SerialEnv``, so per-game transforms see one
game): ``NoopResetEnv`` (up to 30 random no-ops after a reset), ``TimeMaxPool`` over the last two
raw frames placed before ``FrameSkipTransform`` (each agent step repeats the action for 4 frames
and sees the pixel-wise max of the last two, which removes Atari's sprite flicker), and, for the
training env only, the end of a life as the end of an episode (``EndOfLifeTransform``, then
:class:`TerminateOnLifeLoss`). On the batch: :class:`GrayResize` (luminance, area-averaged to
84x84, uint8), ``CatFrames`` (the last 4 frames along channels, under ``observation``) and
``SignTransform`` on the reward (clipping to -1, 0, +1). The time limit is ``make_env``'s
StepCounter (27,000 agent steps = 108,000 frames, the usual 30 minutes).
"""

from __future__ import annotations

import functools

import torch
import torch.nn.functional as F
from tensordict import TensorDictBase
from torchrl.data import Bounded, Composite
from torchrl.envs import (
    CatFrames,
    Compose,
    EndOfLifeTransform,
    FrameSkipTransform,
    GymEnv,
    NoopResetEnv,
    ObservationTransform,
    ParallelEnv,
    SerialEnv,
    SignTransform,
    TimeMaxPool,
    Transform,
    TransformedEnv,
)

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


class TerminateOnLifeLoss(Transform):
    """Ends the episode (``terminated``) when a life is lost, for the training env: the value
    target stops there. ``EndOfLifeTransform``'s ``end-of-life`` is (life lost) or done, and done
    includes the time limit, so a truncation stays a truncation here."""

    def _step(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase) -> TensorDictBase:
        life_lost = next_tensordict["end-of-life"] & ~next_tensordict["truncated"]
        next_tensordict["terminated"] = next_tensordict["terminated"] | life_lost
        next_tensordict["done"] = next_tensordict["done"] | life_lost
        return next_tensordict


def make_atari(
    num_envs: int,
    device: str,
    id: str = "ALE/Pong-v5",
    frame_skip: int = 4,
    noop_max: int = 30,
    frame_stack: int = 4,
    screen_size: int = 84,
    sticky: float = 0.25,
    life_loss_terminal: bool = False,
    parallel: bool = False,
) -> TransformedEnv:
    try:
        import ale_py  # noqa: F401
    except ImportError:
        raise ValueError("env=atari needs ale-py: pip install -e '.[atari]'") from None
    one_game = functools.partial(_one_game, id, device, frame_skip, noop_max, sticky, life_loss_terminal)
    # ParallelEnv: one process per copy, built there from one_game (a partial of a module-level
    # function, so it pickles); SerialEnv: the copies one after another in this process
    copies = ParallelEnv(num_envs, one_game, device=device) if parallel else SerialEnv(num_envs, one_game, device=device)
    return TransformedEnv(
        copies,
        Compose(
            GrayResize(screen_size),
            CatFrames(N=frame_stack, dim=-3, in_keys=["pixels"], out_keys=["observation"]),
            SignTransform(in_keys=["reward"], out_keys=["reward"]),
        ),
    )


def _one_game(id: str, device: str, frame_skip: int, noop_max: int, sticky: float, life_loss_terminal: bool):
    """One emulator with the per-game transforms (each copy its own no-ops, max-pool and life count)."""
    import ale_py
    import gymnasium as gym

    gym.register_envs(ale_py)
    # frameskip=1: the frame skip (with max-pooling) is the transforms' job
    game = GymEnv(id, frameskip=1, repeat_action_probability=sticky, device=device)
    transforms = [NoopResetEnv(noops=noop_max, random=True), TimeMaxPool(in_keys=["pixels"], T=2),
                  FrameSkipTransform(frame_skip)]
    if life_loss_terminal:
        transforms += [EndOfLifeTransform(), TerminateOnLifeLoss()]
    return TransformedEnv(game, Compose(*transforms))


__all__ = ["GrayResize", "TerminateOnLifeLoss", "make_atari"]
