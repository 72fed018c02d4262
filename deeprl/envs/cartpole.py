"""CartPole in torch, batched: N carts stepped in one tensor op (CPU or GPU).

The dynamics of Gymnasium's CartPole-v1 (Barto, Sutton & Anderson 1983), Euler integration:
force +-10 N, cart 1 kg, pole 0.1 kg and half-length 0.5 m, tau = 0.02 s; the episode
terminates when |x| > 2.4 or |theta| > 12 degrees and is truncated at 500 steps.
Reward 1 per step, the terminating step included; the start state is uniform in +-0.05.
The state is kept in float64 like Gymnasium's, observations are float32, actions one-hot
(0: push left, 1: push right), as the Gymnasium env reads through TorchRL's GymWrapper.

With ``velocities=False`` the observation is the cart's position and the pole's angle alone,
``[x, theta]``: the task is partially observed, and a policy must remember the last observations to
tell which way the pole is falling (rl-zoo's "CartPole-v1 without velocities", CartPoleNoVel).
"""

from __future__ import annotations

import math

import torch
from torchrl.data import Bounded, Composite, OneHot, Unbounded

from deeprl.envs.batched import BatchedEnv, declare_episode_specs

GRAVITY, MASS_CART, MASS_POLE, HALF_LENGTH = 9.8, 1.0, 0.1, 0.5
TOTAL_MASS = MASS_CART + MASS_POLE
POLE_MASS_LENGTH = MASS_POLE * HALF_LENGTH
FORCE, TAU = 10.0, 0.02
THETA_LIMIT, X_LIMIT = 12 * 2 * math.pi / 360, 2.4
POSITIONS = [0, 2]  # x and theta: what a CartPole without velocities observes


def cartpole_step(state: torch.Tensor, push_right: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """One Euler step of Gymnasium's CartPole-v1 for a batch: ``(next state, terminated)``."""
    x, x_dot, theta, theta_dot = state.unbind(-1)
    force = torch.where(push_right, FORCE, -FORCE)
    cos, sin = torch.cos(theta), torch.sin(theta)
    temp = (force + POLE_MASS_LENGTH * theta_dot**2 * sin) / TOTAL_MASS
    theta_acc = (GRAVITY * sin - cos * temp) / (HALF_LENGTH * (4.0 / 3.0 - MASS_POLE * cos**2 / TOTAL_MASS))
    x_acc = temp - POLE_MASS_LENGTH * theta_acc * cos / TOTAL_MASS
    nxt = torch.stack([x + TAU * x_dot, x_dot + TAU * x_acc, theta + TAU * theta_dot, theta_dot + TAU * theta_acc], -1)
    terminated = (nxt[..., 0].abs() > X_LIMIT) | (nxt[..., 2].abs() > THETA_LIMIT)
    return nxt, terminated


class CartPoleEnv(BatchedEnv):
    """``num_envs`` CartPoles as one batched TorchRL env, truncated after ``max_steps`` steps."""

    def __init__(self, num_envs: int = 1, device: torch.device | str = "cpu", max_steps: int | None = 500,
                 velocities: bool = True):
        super().__init__(device=device, batch_size=torch.Size([num_envs]))
        N = num_envs
        high = torch.tensor([X_LIMIT * 2, torch.finfo(torch.float32).max, THETA_LIMIT * 2, torch.finfo(torch.float32).max])
        self.observed = slice(None) if velocities else POSITIONS
        high = high[self.observed]
        self.observation_spec = Composite(
            observation=Bounded(-high.expand(N, -1), high.expand(N, -1), shape=(N, len(high)), dtype=torch.float32,
                                device=self.device),
            shape=(N,),
            device=self.device,
        )
        self.action_spec = OneHot(2, shape=(N, 2), dtype=torch.int64, device=self.device)
        self.reward_spec = Unbounded(shape=(N, 1), dtype=torch.float32, device=self.device)
        declare_episode_specs(self, max_steps)
        self.state = torch.zeros(N, 4, dtype=torch.float64, device=self.device)
        self.rng = torch.Generator(device=self.device)
        self.rng.manual_seed(0)

    def restart(self, mask: torch.Tensor | None) -> dict[str, torch.Tensor]:
        N = self.batch_size[0]
        fresh = (torch.rand(N, 4, generator=self.rng, device=self.device, dtype=torch.float64) - 0.5) * 0.1
        self.state = fresh if mask is None else torch.where(mask.reshape(N, 1), fresh, self.state)
        return {"observation": self.state[:, self.observed].float()}

    def advance(self, action: torch.Tensor) -> tuple[dict[str, torch.Tensor], torch.Tensor, torch.Tensor]:
        N = self.batch_size[0]
        push_right = action.reshape(N, 2).argmax(-1) == 1
        self.state, terminated = cartpole_step(self.state, push_right)
        return {"observation": self.state[:, self.observed].float()}, torch.ones(N, device=self.device), terminated

    def _set_seed(self, seed: int | None) -> None:
        self.rng.manual_seed(0 if seed is None else int(seed))


def build(num_envs: int, device: str, max_episode_steps: int, velocities: bool) -> tuple[CartPoleEnv, None]:
    """env=cartpole (registered in deeprl.config.envs): the env keeps its own time limit."""
    return CartPoleEnv(num_envs, device, max_steps=max_episode_steps, velocities=velocities), None
