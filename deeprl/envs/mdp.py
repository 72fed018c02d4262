"""The tabular MDP: one definition that planning (and, later, the sampled envs) derive from.

An MDP is ``<S, A, P(s' | s, a), R, start>`` plus a terminal mask. The course decks use two
reward conventions, and both are supported:

* ``"state"`` — R(s), received in state s (Russell & Norvig's 4x3 world, -0.04 per step). The
  utility of a terminal state is its reward; elsewhere ``U(s) = R(s) + gamma * max_a sum_s'
  P(s'|s,a) U(s')``.
* ``"transition"`` — R(s, a, s'), received on the transition (the chain and golf examples).
  Terminal states are worth 0; elsewhere ``V(s) = max_a sum_s' P(s'|s,a) [R(s,a,s') + gamma V(s')]``.

``q_backup`` is the one Bellman backup both conventions share; every planner calls it.

Rewards may be noisy (``reward_std`` > 0, e.g. a bandit's arms): ``R`` holds the mean, the
sampled envs add Gaussian noise, planners use the mean.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Hashable, Sequence

import torch

CONVENTIONS = ("state", "transition")
ROW_SUM_TOLERANCE = 1e-6


@dataclass(frozen=True)
class TabularMDP:
    """Named states and actions, ``P[s, a, s']``, rewards, terminal mask and start distribution.

    ``R`` has shape ``[S]`` under the ``"state"`` convention and ``[S, A, S]`` under
    ``"transition"``. Terminal states' rows of ``P`` are ignored (the episode ends there).
    """

    states: tuple[Hashable, ...]
    actions: tuple[str, ...]
    P: torch.Tensor
    R: torch.Tensor
    terminal: torch.Tensor
    start: torch.Tensor
    reward_convention: str = "state"
    name: str = "mdp"
    reward_std: float = 0.0
    allowed: torch.Tensor | None = None  # [S, A] bool: the actions A(s) of each state (None: every action everywhere)

    def __post_init__(self) -> None:
        S, A = len(self.states), len(self.actions)
        if len(set(self.states)) != S:
            raise ValueError(f"{self.name}: state names must be unique")
        if len(set(self.actions)) != A:
            raise ValueError(f"{self.name}: action names must be unique")
        if self.reward_convention not in CONVENTIONS:
            raise ValueError(
                f"{self.name}: reward_convention: expected one of {', '.join(CONVENTIONS)}, got {self.reward_convention!r}"
            )
        expected_r = (S,) if self.reward_convention == "state" else (S, A, S)
        for label, tensor, shape in (
            ("P", self.P, (S, A, S)),
            ("R", self.R, expected_r),
            ("terminal", self.terminal, (S,)),
            ("start", self.start, (S,)),
        ):
            if tuple(tensor.shape) != shape:
                raise ValueError(f"{self.name}: {label}: expected shape {list(shape)}, got {list(tensor.shape)}")
        if (self.P < 0).any():
            s, a, s2 = (self.P < 0).nonzero()[0].tolist()
            raise ValueError(f"{self.name}: P[{self.states[s]!r}, {self.actions[a]!r}, {self.states[s2]!r}] is negative")
        sums = self.P.sum(-1)
        bad = ((sums - 1).abs() > ROW_SUM_TOLERANCE) & ~self.terminal[:, None]
        if bad.any():
            s, a = bad.nonzero()[0].tolist()
            raise ValueError(
                f"{self.name}: transition row P[{self.states[s]!r}, {self.actions[a]!r}, :] sums to "
                f"{sums[s, a].item():.6g}, expected 1"
            )
        self._check_allowed()
        if self.reward_std < 0:
            raise ValueError(f"{self.name}: reward_std: expected a number >= 0, got {self.reward_std}")
        if abs(self.start.sum().item() - 1) > ROW_SUM_TOLERANCE or (self.start < 0).any():
            raise ValueError(f"{self.name}: start distribution sums to {self.start.sum().item():.6g}, expected 1")

    def _check_allowed(self) -> None:
        if self.allowed is None:
            return
        S, A = self.num_states, self.num_actions
        if tuple(self.allowed.shape) != (S, A) or self.allowed.dtype != torch.bool:
            raise ValueError(f"{self.name}: allowed: expected a bool mask of shape {[S, A]}, got "
                             f"{self.allowed.dtype} of shape {list(self.allowed.shape)}")
        stuck = ~self.allowed.any(-1) & ~self.terminal
        if stuck.any():
            raise ValueError(f"{self.name}: state {self.states[int(stuck.nonzero()[0])]!r} allows no action")

    @property
    def num_states(self) -> int:
        return len(self.states)

    @property
    def num_actions(self) -> int:
        return len(self.actions)

    def state_index(self, state: Hashable) -> int:
        try:
            return self.states.index(state)
        except ValueError:
            raise KeyError(f"{self.name}: unknown state {state!r}; states are {list(self.states)}") from None

    def action_index(self, action: str) -> int:
        try:
            return self.actions.index(action)
        except ValueError:
            raise KeyError(f"{self.name}: unknown action {action!r}; actions are {list(self.actions)}") from None

    def terminal_values(self) -> torch.Tensor:
        """The fixed utility of terminal states: R(s) under "state", 0 under "transition"."""
        if self.reward_convention == "state":
            return torch.where(self.terminal, self.R, torch.zeros_like(self.R))
        return torch.zeros(self.num_states, dtype=self.P.dtype)

    @property
    def available(self) -> torch.Tensor:
        """``[S, A]`` bool: the actions A(s) each state offers (every action, unless ``allowed`` says otherwise)."""
        return torch.ones(self.num_states, self.num_actions, dtype=torch.bool) if self.allowed is None else self.allowed

    def uniform_policy(self) -> torch.Tensor:
        """``[S, A]``: the uniformly random policy over each state's actions A(s)."""
        allowed = self.available.to(self.P.dtype)
        return allowed / allowed.sum(-1, keepdim=True).clamp_min(1)

    def q_backup(self, U: torch.Tensor, gamma: float) -> torch.Tensor:
        """One Bellman backup: ``Q[s, a]`` from utilities ``U[s]`` (terminal rows are not meaningful).
        An action outside A(s) is worth -inf: no max takes it, no greedy policy picks it."""
        check_discount(gamma)
        if self.reward_convention == "state":
            Q = self.R[:, None] + gamma * self.P @ U
        else:
            Q = (self.P * (self.R + gamma * U[None, None, :])).sum(-1)
        return Q if self.allowed is None else Q.masked_fill(~self.allowed, -torch.inf)

    def expected_reward(self) -> torch.Tensor:
        """``r[s, a]``: the expected immediate reward of taking a in s (for the linear solve)."""
        if self.reward_convention == "state":
            return self.R[:, None].expand(self.num_states, self.num_actions)
        return (self.P * self.R).sum(-1)


def check_discount(gamma: float) -> None:
    if not 0.0 <= gamma <= 1.0:
        raise ValueError(f"gamma: expected a discount in [0, 1], got {gamma}")


def tabular_mdp(
    states: Sequence[Hashable],
    actions: Sequence[str],
    P,
    R,
    terminal=None,
    start=None,
    reward_convention: str = "state",
    name: str = "mdp",
    reward_std: float = 0.0,
    allowed=None,
) -> TabularMDP:
    """Build a :class:`TabularMDP` from array-likes; defaults: no terminals, start in state 0, every
    action in every state (``allowed``: an ``[S, A]`` mask of the actions A(s) each state offers)."""
    S = len(states)
    P = torch.as_tensor(P, dtype=torch.float64)
    R = torch.as_tensor(R, dtype=torch.float64)
    terminal = torch.zeros(S, dtype=torch.bool) if terminal is None else torch.as_tensor(terminal, dtype=torch.bool)
    if start is None:
        start = torch.zeros(S, dtype=torch.float64)
        start[0] = 1.0
    start = torch.as_tensor(start, dtype=torch.float64)
    allowed = None if allowed is None else torch.as_tensor(allowed, dtype=torch.bool)
    return TabularMDP(tuple(states), tuple(actions), P, R, terminal, start, reward_convention, name, reward_std, allowed)
