"""Sampled environments from a :class:`~deeprl.envs.mdp.TabularMDP`: one sampling rule, two faces.

``MDPSampler.step`` is the only place an MDP is turned into experience. ``TabularEnv`` (TorchRL,
batched: N copies stepped in one tensor op) and ``TabularGymEnv`` (Gymnasium, one copy, for
``gymnasium.make("deeprl/Gridworld-v0")``) both call it; they differ only in where the
random numbers come from.

How each reward convention is sampled, so that returns agree with the planners' utilities:

* ``"transition"``: s' ~ P(.|s, a), reward R(s, a, s') (+ noise), ``terminated`` on entering a
  terminal state. The discounted return from s has expectation V(s).
* ``"state"``: the reward of a step is R(s) of the state being left, and the episode goes on
  *into* a terminal state: the agent is in it for one more step ("exit", any action) that pays
  R(terminal) and terminates, as in the decks' DUE example (-0.04 x 5 then +1) and Berkeley's
  gridworld. The return from s is then R(s) + gamma R(s_1) + ... + gamma^T R(s_T), whose
  expectation is U(s) for every gamma, without the env knowing gamma.

Observations: ``observation`` is the one-hot state (float32, for networks) and ``state`` its
index (for tables). Actions are action indices.
"""

from __future__ import annotations

import gymnasium as gym
import torch
from torchrl.data import Categorical, Composite, Unbounded

from deeprl.envs.batched import BatchedEnv, declare_episode_specs
from deeprl.envs.course import COURSE_MDPS
from deeprl.envs.mdp import TabularMDP


class MDPSampler:
    """Reset and step rules of a tabular MDP for a batch of copies, given uniform draws."""

    def __init__(self, mdp: TabularMDP, device: torch.device | str = "cpu"):
        self.mdp = mdp
        self.device = torch.device(device)
        self.num_states, self.num_actions = mdp.num_states, mdp.num_actions
        self.exit_step = mdp.reward_convention == "state"
        P = mdp.P.to(self.device, torch.float64)
        # cumulative rows for inverse-CDF sampling; the last entry forced to 1 against rounding
        self.cdf = P.cumsum(-1)
        self.cdf[..., -1] = 1.0
        self.start_cdf = mdp.start.to(self.device, torch.float64).cumsum(-1)
        self.start_cdf[-1] = 1.0
        self.R = mdp.R.to(self.device, torch.float32)
        self.terminal = mdp.terminal.to(self.device)
        self.reward_std = float(mdp.reward_std)

    def reset(self, u: torch.Tensor) -> torch.Tensor:
        """Start states for uniforms ``u`` ([N] in [0, 1))."""
        return torch.searchsorted(self.start_cdf, u.double().unsqueeze(-1)).squeeze(-1).clamp_max(self.num_states - 1)

    def step(self, s: torch.Tensor, a: torch.Tensor, u: torch.Tensor, z: torch.Tensor):
        """``(s_next, reward, terminated)`` for states ``s``, actions ``a``, uniforms ``u`` and
        standard normals ``z`` (reward noise), all of shape [N]."""
        cdf = self.cdf[s, a]  # [N, S]
        s_next = torch.searchsorted(cdf, u.double().unsqueeze(-1)).squeeze(-1).clamp_max(self.num_states - 1)
        if self.exit_step:
            reward = self.R[s]
            leaving = self.terminal[s]  # the exit step out of a terminal state
            s_next = torch.where(leaving, s, s_next)
            terminated = leaving
        else:
            reward = self.R[s, a, s_next]
            terminated = self.terminal[s_next]
        if self.reward_std > 0:
            reward = reward + self.reward_std * z.to(reward.dtype)
        return s_next, reward, terminated


class TabularEnv(BatchedEnv):
    """A batched TorchRL env sampling a tabular MDP for ``num_envs`` copies at once."""

    def __init__(self, mdp: TabularMDP, num_envs: int = 1, device: torch.device | str = "cpu", max_steps: int | None = None):
        super().__init__(device=device, batch_size=torch.Size([num_envs]))
        self.mdp = mdp
        self.sampler = MDPSampler(mdp, self.device)
        N, S, A = num_envs, mdp.num_states, mdp.num_actions
        self.observation_spec = Composite(
            observation=Unbounded(shape=(N, S), dtype=torch.float32, device=self.device),
            state=Categorical(S, shape=(N,), dtype=torch.int64, device=self.device),
            shape=(N,),
            device=self.device,
        )
        self.action_spec = Categorical(A, shape=(N,), dtype=torch.int64, device=self.device)
        self.reward_spec = Unbounded(shape=(N, 1), dtype=torch.float32, device=self.device)
        declare_episode_specs(self, max_steps)
        self.state = torch.zeros(N, dtype=torch.int64, device=self.device)
        self.rng = torch.Generator(device=self.device)
        self.rng.manual_seed(0)

    def _observe(self, s: torch.Tensor) -> dict:
        one_hot = torch.nn.functional.one_hot(s, self.mdp.num_states).to(torch.float32)
        return {"observation": one_hot, "state": s}

    def restart(self, mask: torch.Tensor | None) -> dict[str, torch.Tensor]:
        N = self.batch_size[0]
        fresh = self.sampler.reset(torch.rand(N, generator=self.rng, device=self.device))
        self.state = fresh if mask is None else torch.where(mask, fresh, self.state)
        return self._observe(self.state)

    def advance(self, action: torch.Tensor) -> tuple[dict[str, torch.Tensor], torch.Tensor, torch.Tensor]:
        N = self.batch_size[0]
        u = torch.rand(N, generator=self.rng, device=self.device)
        z = torch.randn(N, generator=self.rng, device=self.device) if self.sampler.reward_std > 0 else u
        self.state, reward, terminated = self.sampler.step(self.state, action.reshape(N).long(), u, z)
        return self._observe(self.state), reward, terminated

    def _set_seed(self, seed: int | None) -> None:
        self.rng.manual_seed(0 if seed is None else int(seed))


class TabularGymEnv(gym.Env):
    """The same MDP as a single Gymnasium env (``Discrete`` states and actions)."""

    metadata = {"render_modes": ["ansi"], "render_fps": 4}

    def __init__(self, mdp: TabularMDP | None = None, course: str | None = None, render_mode: str | None = None, **params):
        if mdp is None:
            mdp = COURSE_MDPS[course](**params)
        self.mdp = mdp
        self.sampler = MDPSampler(mdp)
        self.observation_space = gym.spaces.Discrete(mdp.num_states)
        self.action_space = gym.spaces.Discrete(mdp.num_actions)
        self.render_mode = render_mode
        self.s = 0

    def reset(self, *, seed: int | None = None, options=None):
        super().reset(seed=seed)
        self.s = int(self.sampler.reset(torch.tensor([self.np_random.random()]))[0])
        return self.s, {}

    def step(self, action):
        if not self.action_space.contains(action):
            raise ValueError(f"{self.mdp.name}: action: expected an index in [0, {self.mdp.num_actions}), got {action!r}")
        u = torch.tensor([self.np_random.random()])
        z = torch.tensor([self.np_random.standard_normal()])
        s_next, reward, terminated = self.sampler.step(torch.tensor([self.s]), torch.tensor([int(action)]), u, z)
        self.s = int(s_next[0])
        return self.s, float(reward[0]), bool(terminated[0]), False, {}

    def render(self):
        if self.render_mode == "ansi":
            return f"{self.mdp.name}: state {self.mdp.states[self.s]!r}\n"
        return None


# Gymnasium ids: deeprl/<Name>-v0 for each course env (time limits as in the env configs).
GYM_IDS = {
    "gridworld": ("deeprl/Gridworld-v0", 100),
    "chain": ("deeprl/Chain-v0", 100),
    "five_state": ("deeprl/FiveState-v0", 100),
    "recycling": ("deeprl/RecyclingRobot-v0", 100),
    "bandit10": ("deeprl/Bandit10-v0", 2),
    "frozenlake": ("deeprl/FrozenLake-v0", 100),
    "cliffwalking": ("deeprl/CliffWalking-v0", 500),
    "taxi": ("deeprl/Taxi-v0", 200),
    "three_policies": ("deeprl/ThreePolicies-v0", 10),
    "goal_grid": ("deeprl/GoalGrid-v0", 100),
    "pacman": ("deeprl/PacMan-v0", 100),
}


def register_gym_envs() -> None:
    for course, (env_id, max_steps) in GYM_IDS.items():
        if env_id not in gym.registry:
            gym.register(
                env_id,
                entry_point="deeprl.envs.tabular_env:TabularGymEnv",
                kwargs={"course": course},
                max_episode_steps=max_steps,
            )


__all__ = ["MDPSampler", "TabularEnv", "TabularGymEnv", "GYM_IDS", "register_gym_envs"]
