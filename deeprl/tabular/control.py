"""Active, model-free control on a batched tabular env (*Module 4: Reinforcement Learning*, 4.4-4.5).

``td_control`` runs N env copies of :class:`~deeprl.envs.tabular_env.TabularEnv` (from
``make_env``) and after every batched step applies one of

* ``qlearning``:      target r + gamma max_a' Q(s', a')             (off-policy)
* ``sarsa``:          target r + gamma Q(s', a'), a' the next action taken (on-policy)
* ``expected_sarsa``: target r + gamma sum_a' pi(a'|s') Q(s', a')
* ``linear_q``:       approximate Q-learning, Q(s, a) = w . f(s, a), w <- w + alpha delta f(s, a)

to every copy's transition at once. Exploration (see :mod:`deeprl.tabular.exploration`):
epsilon-greedy with a constant, linearly decaying or GLIE (epsilon = c / k in episode k) epsilon,
softmax, or the exploration function. Step size: constant alpha, or ``visits``: alpha / N(s, a)^p
with 1/2 < p <= 1 (Robbins-Monro, so with GLIE the estimates converge to Q*; p = 1 is the sample
average, which Q-learning forgets its first wrong targets from only slowly, hence p = 0.7).

``initial_value`` > 0 is optimism (Sutton & Barto 2.6): untried actions look good until tried.
On-policy SARSA needs it, or another way to keep visiting states that early, exploratory
episodes made look bad: their values stay those of the exploring policy otherwise.

Termination vs truncation: terminated transitions do not bootstrap; a time-limit truncation
bootstraps from the true last state (``("next", "state")``), not from the reset state.
"""

from __future__ import annotations

from typing import Callable

import torch
from tensordict import TensorDictBase
from torchrl.envs import EnvBase

from deeprl.tabular.exploration import action_probabilities, select_actions
from deeprl.tabular.td import expected_sarsa_update, linear_q_update, q_learning_update, sarsa_update

METHODS = ("qlearning", "sarsa", "expected_sarsa", "linear_q")
EPSILON_SCHEDULES = ("constant", "linear", "glie")
ALPHA_SCHEDULES = ("constant", "visits")


def grid_features(states, num_actions: int) -> torch.Tensor:
    """R&N's linear features for grid worlds: per action a block (1, x / width, y / height)."""
    xy = torch.tensor([[x, y] for x, y in states], dtype=torch.float64)
    base = torch.cat([torch.ones(len(states), 1, dtype=torch.float64), xy / xy.max(0).values], -1)  # [S, 3]
    f = torch.zeros(len(states), num_actions, num_actions * 3, dtype=torch.float64)
    for a in range(num_actions):
        f[:, a, 3 * a : 3 * a + 3] = base
    return f


def one_hot_features(num_states: int, num_actions: int) -> torch.Tensor:
    """One feature per (s, a): linear Q-learning on these is tabular Q-learning."""
    return torch.eye(num_states * num_actions, dtype=torch.float64).reshape(num_states, num_actions, -1)


class Explorer:
    """The behaviour policy: which selection rule, with which epsilon at this point."""

    def __init__(self, selection="epsilon_greedy", epsilon_schedule="constant", eps_start=0.1, eps_end=0.01,
                 eps_anneal_frames=10_000, glie_c=1.0, temperature=1.0, optimistic_reward=1.0, min_tries=1):
        if epsilon_schedule not in EPSILON_SCHEDULES:
            raise ValueError(f"epsilon_schedule: expected one of {', '.join(EPSILON_SCHEDULES)}, got {epsilon_schedule!r}")
        self.selection, self.schedule = selection, epsilon_schedule
        self.eps_start, self.eps_end, self.anneal = eps_start, eps_end, eps_anneal_frames
        self.glie_c, self.temperature = glie_c, temperature
        self.optimistic_reward, self.min_tries = optimistic_reward, min_tries

    def epsilon(self, frames: int, episode: float) -> float:
        if self.schedule == "constant":
            return self.eps_start
        if self.schedule == "linear":
            return self.eps_start + (self.eps_end - self.eps_start) * min(1.0, frames / self.anneal)
        # GLIE: epsilon_k = c / k in episode k of each copy. One schedule for all states: a per-state
        # c / N(s) leaves rarely visited states exploring longest, which holds SARSA's on-policy
        # values there down and keeps it off the optimal route.
        return min(1.0, self.glie_c / episode)

    def act(self, Q_rows, N_rows, frames, episode, gen, allowed_rows=None) -> torch.Tensor:
        return select_actions(
            Q_rows, N_rows, frames + 1, self.selection, gen, self.epsilon(frames, episode),
            self.temperature, optimistic_reward=self.optimistic_reward, min_tries=self.min_tries, allowed=allowed_rows,
        )

    def probabilities(self, Q_rows, frames, episode, allowed_rows=None) -> torch.Tensor:
        return action_probabilities(Q_rows, self.selection, self.epsilon(frames, episode), self.temperature,
                                    allowed=allowed_rows)


def td_control(
    env: EnvBase,
    method: str = "qlearning",
    total_frames: int = 100_000,
    alpha: float = 0.1,
    alpha_schedule: str = "constant",
    alpha_power: float = 0.7,
    gamma: float = 0.9,
    explorer: Explorer | None = None,
    features: torch.Tensor | None = None,
    initial_value: float = 0.0,
    seed: int = 0,
    state: dict | None = None,
    on_step: Callable[[dict, TensorDictBase], bool | None] | None = None,
) -> dict:
    """Learn Q on ``env`` (a batched TabularEnv from make_env) for ``total_frames`` frames.

    ``state`` (optional, to continue) holds ``Q``, ``N`` (visits per (s, a)), ``w`` (linear_q) and
    ``frames``; it is updated in place and returned. ``on_step(state, transition)`` is called after
    every batched step with that step's tensordict (``("next", "episode_reward")`` etc.); return
    True to stop early.
    """
    for name, value, choices in (("method", method, METHODS), ("alpha_schedule", alpha_schedule, ALPHA_SCHEDULES)):
        if value not in choices:
            raise ValueError(f"{name}: expected one of {', '.join(choices)}, got {value!r}")
    explorer = explorer or Explorer()
    mdp = env.base_env.mdp
    S, A = mdp.num_states, mdp.num_actions
    n_envs = env.batch_size[0]
    gen = torch.Generator().manual_seed(seed)
    if state is None:
        state = {"Q": torch.full((S, A), float(initial_value), dtype=torch.float64),
                 "N": torch.zeros(S, A, dtype=torch.float64), "frames": 0, "episodes": 0}
    Q, N, allowed = state["Q"], state["N"], mdp.available
    Q.masked_fill_(~allowed, -torch.inf)  # an action outside A(s) is worth -inf: never taken, never a target's max
    if method == "linear_q":
        features = one_hot_features(S, A) if features is None else features.to(torch.float64)
        state.setdefault("w", torch.zeros(features.shape[-1], dtype=torch.float64))
        Q.copy_((features @ state["w"]).masked_fill(~allowed, -torch.inf))

    td = env.reset()
    s = td["state"]
    episode = lambda: 1.0 + state["episodes"] / n_envs  # noqa: E731 (the episode number k of a copy)
    a = explorer.act(Q[s], N[s], state["frames"], episode(), gen, allowed[s])
    while state["frames"] < total_frames:
        td["action"] = a
        td, next_root = env.step_and_maybe_reset(td)
        s_next = td["next", "state"]
        r = td["next", "reward"].squeeze(-1).double()
        terminated = td["next", "terminated"].squeeze(-1)
        done = td["next", "done"].squeeze(-1)
        N.index_put_((s, a), torch.ones_like(r), accumulate=True)
        state["frames"] += n_envs
        state["episodes"] += int(done.sum())
        step = alpha / N[s, a] ** alpha_power if alpha_schedule == "visits" else alpha

        # The action each copy takes next: from the true next state (for SARSA's target), and
        # from the reset state where the episode ended.
        a_next = explorer.act(Q[s_next], N[s_next], state["frames"], episode(), gen, allowed[s_next])
        if method == "qlearning":
            delta = q_learning_update(Q, s, a, r, s_next, step, gamma, terminated)
        elif method == "sarsa":
            delta = sarsa_update(Q, s, a, r, s_next, a_next, step, gamma, terminated)
        elif method == "expected_sarsa":
            probs = explorer.probabilities(Q[s_next], state["frames"], episode(), allowed[s_next])
            delta = expected_sarsa_update(Q, s, a, r, s_next, probs, step, gamma, terminated)
        else:  # linear_q: one gradient step on w for the batch's mean semi-gradient
            delta = linear_q_update(state["w"], features, Q, s, a, r, s_next, step, gamma, terminated)
            Q.copy_((features @ state["w"]).masked_fill(~allowed, -torch.inf))
        state["last_delta"] = delta

        transition, td = td, next_root
        s = td["state"]
        a = torch.where(done, explorer.act(Q[s], N[s], state["frames"], episode(), gen, allowed[s]), a_next)
        if on_step is not None and on_step(state, transition):
            break
    return state
