"""Pendulum in torch, batched: N pendulums stepped in one tensor op (CPU or GPU).

The dynamics of Gymnasium's Pendulum-v1: a rod of mass 1 kg and length 1 m under gravity g (10
m/s^2), a torque u in [-max_torque, max_torque] (2 N m) at its pivot, dt = 0.05 s, the angular
velocity clipped to +-8 rad/s. The reward is -(theta^2 + 0.1 theta_dot^2 + 0.001 u^2), theta
normalised to [-pi, pi) (0 is upright), so the best return is 0; no episode terminates, each is
truncated at 200 steps. The start state is uniform in theta in [-pi, pi], theta_dot in [-1, 1].
Observations (cos theta, sin theta, theta_dot) in float32; the state is kept in float64 like
Gymnasium's. A torque outside the bounds is clipped to them, as Gymnasium does.
"""

from __future__ import annotations

import math

import torch
from torchrl.data import Bounded, Composite, Unbounded

from deeprl.envs.batched import BatchedEnv, declare_episode_specs

MASS, LENGTH, DT, MAX_SPEED = 1.0, 1.0, 0.05, 8.0


def angle_normalize(theta: torch.Tensor) -> torch.Tensor:
    return ((theta + math.pi) % (2 * math.pi)) - math.pi


def pendulum_step(state: torch.Tensor, torque: torch.Tensor, g: float, max_torque: float) -> tuple[torch.Tensor, torch.Tensor]:
    """One step of Gymnasium's Pendulum-v1 for a batch ``[N, 2]`` of (theta, theta_dot): ``(next state, reward)``."""
    theta, theta_dot = state.unbind(-1)
    u = torque.clamp(-max_torque, max_torque)
    costs = angle_normalize(theta) ** 2 + 0.1 * theta_dot**2 + 0.001 * u**2
    new_theta_dot = theta_dot + (3 * g / (2 * LENGTH) * torch.sin(theta) + 3.0 / (MASS * LENGTH**2) * u) * DT
    new_theta_dot = new_theta_dot.clamp(-MAX_SPEED, MAX_SPEED)
    return torch.stack([theta + new_theta_dot * DT, new_theta_dot], -1), -costs


def observe(state: torch.Tensor) -> torch.Tensor:
    theta, theta_dot = state.unbind(-1)
    return torch.stack([torch.cos(theta), torch.sin(theta), theta_dot], -1).float()


class PendulumEnv(BatchedEnv):
    """``num_envs`` pendulums as one batched TorchRL env, truncated after ``max_steps`` steps."""

    def __init__(self, num_envs: int = 1, device: torch.device | str = "cpu", max_steps: int | None = 200,
                 g: float = 10.0, max_torque: float = 2.0):
        if not max_torque > 0:
            raise ValueError(f"max_torque: expected a number > 0, got {max_torque}")
        super().__init__(device=device, batch_size=torch.Size([num_envs]))
        N = num_envs
        self.g, self.max_torque = float(g), float(max_torque)
        high = torch.tensor([1.0, 1.0, MAX_SPEED])
        self.observation_spec = Composite(
            observation=Bounded(-high.expand(N, 3), high.expand(N, 3), shape=(N, 3), dtype=torch.float32, device=self.device),
            shape=(N,),
            device=self.device,
        )
        self.action_spec = Bounded(-self.max_torque, self.max_torque, shape=(N, 1), dtype=torch.float32, device=self.device)
        self.reward_spec = Unbounded(shape=(N, 1), dtype=torch.float32, device=self.device)
        declare_episode_specs(self, max_steps)
        self.state = torch.zeros(N, 2, dtype=torch.float64, device=self.device)
        self.rng = torch.Generator(device=self.device)
        self.rng.manual_seed(0)

    def restart(self, mask: torch.Tensor | None) -> dict[str, torch.Tensor]:
        N = self.batch_size[0]
        high = torch.tensor([math.pi, 1.0], dtype=torch.float64, device=self.device)
        fresh = (torch.rand(N, 2, generator=self.rng, device=self.device, dtype=torch.float64) * 2 - 1) * high
        self.state = fresh if mask is None else torch.where(mask.reshape(N, 1), fresh, self.state)
        return {"observation": observe(self.state)}

    def advance(self, action: torch.Tensor) -> tuple[dict[str, torch.Tensor], torch.Tensor, torch.Tensor]:
        N = self.batch_size[0]
        self.state, reward = pendulum_step(self.state, action.reshape(N).to(torch.float64), self.g, self.max_torque)
        terminated = torch.zeros(N, dtype=torch.bool, device=self.device)  # a pendulum never falls for good
        return {"observation": observe(self.state)}, reward, terminated

    def _set_seed(self, seed: int | None) -> None:
        self.rng.manual_seed(0 if seed is None else int(seed))


def build(num_envs: int, device: str, max_episode_steps: int, g: float, max_torque: float) -> tuple[PendulumEnv, None]:
    """env=pendulum (registered in deeprl.config.envs): the env keeps its own time limit."""
    return PendulumEnv(num_envs, device, max_steps=max_episode_steps, g=g, max_torque=max_torque), None
