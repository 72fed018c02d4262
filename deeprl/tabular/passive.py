"""Passive RL: learn U^pi of a fixed policy from experience (*Module 4: Reinforcement Learning*, 4.3).

* Direct utility estimation (DUE, "direct evaluation"): the average observed reward-to-go of
  every visit (or only the first visit per episode) of each state. Monte Carlo.
* Adaptive dynamic programming (ADP): count transitions to estimate P(s'|s,a) and the rewards,
  then solve the Bellman equations of the estimated MDP exactly.
* TD(0): :func:`deeprl.tabular.td.td0_update` after every step.

Experience comes as ``[N, T]`` tensors (N env copies or episodes, T steps): ``states``,
``rewards`` and ``ends`` (the episode ends after this step, by termination or truncation),
with ``valid`` marking real steps where episodes of different lengths were padded.
:func:`episodes_to_tensors` turns the decks' written episodes ``(s, a, r, s')`` into that form.
"""

from __future__ import annotations

from typing import Hashable, Sequence

import torch

from deeprl.envs.mdp import TabularMDP, check_discount, tabular_mdp
from deeprl.tabular.planning import policy_evaluation


def episodes_to_tensors(mdp: TabularMDP, episodes: Sequence[Sequence[tuple]]) -> dict[str, torch.Tensor]:
    """Written episodes ``[(s, a, r, s'), ...]`` with state and action names -> padded tensors."""
    E, T = len(episodes), max(len(ep) for ep in episodes)
    out = {
        "states": torch.zeros(E, T, dtype=torch.long),
        "actions": torch.zeros(E, T, dtype=torch.long),
        "rewards": torch.zeros(E, T, dtype=torch.float64),
        "next_states": torch.zeros(E, T, dtype=torch.long),
        "ends": torch.zeros(E, T, dtype=torch.bool),
        "terminated": torch.zeros(E, T, dtype=torch.bool),
        "valid": torch.zeros(E, T, dtype=torch.bool),
    }
    for e, episode in enumerate(episodes):
        for t, (s, a, r, s_next) in enumerate(episode):
            out["states"][e, t] = mdp.state_index(s)
            out["actions"][e, t] = mdp.action_index(a)
            out["rewards"][e, t] = float(r)
            out["next_states"][e, t] = mdp.state_index(s_next)
            out["valid"][e, t] = True
        out["ends"][e, len(episode) - 1] = True
        out["terminated"][e, len(episode) - 1] = bool(mdp.terminal[mdp.state_index(episode[-1][3])])
    return out


def rewards_to_go(rewards: torch.Tensor, ends: torch.Tensor, gamma: float) -> tuple[torch.Tensor, torch.Tensor]:
    """Discounted return from each step to its episode's end, and whether that end was seen.

    A reverse scan over T (vectorised over N). Steps of an episode still running at the end of
    the data have no complete return (``complete`` False).
    """
    check_discount(gamma)
    G = torch.zeros_like(rewards)
    complete = torch.zeros_like(ends)
    running = torch.zeros_like(rewards[:, 0])
    seen_end = torch.zeros_like(ends[:, 0])
    for t in range(rewards.shape[1] - 1, -1, -1):
        running = torch.where(ends[:, t], torch.zeros_like(running), gamma * running) + rewards[:, t]
        seen_end = seen_end | ends[:, t]
        G[:, t], complete[:, t] = running, seen_end
    return G, complete


def direct_utility_estimation(
    states: torch.Tensor,
    rewards: torch.Tensor,
    ends: torch.Tensor,
    num_states: int,
    gamma: float = 1.0,
    first_visit: bool = False,
    valid: torch.Tensor | None = None,
) -> tuple[torch.Tensor, torch.Tensor]:
    """DUE: ``(U, samples)`` with U(s) the mean reward-to-go over the visits of s (NaN if none)."""
    G, complete = rewards_to_go(rewards, ends, gamma)
    use = complete if valid is None else complete & valid
    if first_visit:
        # episode id per step: episodes end after `ends`, so the id increments one step later
        episode = torch.cumsum(ends.long(), 1) - ends.long()
        N, T = states.shape
        key = (torch.arange(N)[:, None] * (T + 1) + episode) * num_states + states
        first = torch.full((int(key.max()) + 1,), T, dtype=torch.long)
        time = torch.arange(T).expand(N, T)
        first.scatter_reduce_(0, key[use], time[use], reduce="amin")
        use = use & (first[key] == time)
    samples = torch.zeros(num_states, dtype=torch.long).index_put_((states[use],), torch.ones_like(states[use]), accumulate=True)
    total = torch.zeros(num_states, dtype=G.dtype).index_put_((states[use],), G[use], accumulate=True)
    U = torch.where(samples > 0, total / samples.clamp_min(1), torch.full_like(total, float("nan")))
    return U, samples


class ModelEstimate:
    """ADP's learned model: transition counts N(s, a, s') and summed rewards.

    Terminated transitions are counted into an extra absorbing state ``END`` (index S), so the
    estimate is a transition-reward MDP whatever the true MDP's convention: under "state"
    rewards, the exit step out of a terminal pays R(terminal) and goes to END.
    """

    def __init__(self, num_states: int, num_actions: int, dtype=torch.float64):
        self.S, self.A = num_states, num_actions
        self.counts = torch.zeros(num_states, num_actions, num_states + 1, dtype=dtype)
        self.reward_sums = torch.zeros_like(self.counts)

    def update(self, s, a, r, s_next, terminated=False) -> None:
        s, a, s_next = (torch.as_tensor(x, dtype=torch.long).reshape(-1) for x in (s, a, s_next))
        r = torch.as_tensor(r, dtype=self.counts.dtype).reshape(-1)
        to = torch.where(torch.as_tensor(terminated).reshape(-1).expand(s.shape), self.S, s_next)
        self.counts.index_put_((s, a, to), torch.ones_like(r), accumulate=True)
        self.reward_sums.index_put_((s, a, to), r, accumulate=True)

    def transition_estimate(self) -> torch.Tensor:
        """P^(s'|s,a) = N(s,a,s') / N(s,a); untried (s, a) go to END (worth 0 until seen)."""
        tried = self.counts.sum(-1, keepdim=True)
        P = self.counts / tried.clamp_min(1)
        P[..., self.S] += (tried.squeeze(-1) == 0).to(P.dtype)
        return P

    def mdp(self, states: Sequence[Hashable], actions: Sequence[str]) -> TabularMDP:
        P = torch.zeros(self.S + 1, self.A, self.S + 1, dtype=self.counts.dtype)
        R = torch.zeros_like(P)
        P[: self.S] = self.transition_estimate()
        P[self.S, :, self.S] = 1.0
        R[: self.S] = self.reward_sums / self.counts.clamp_min(1)
        terminal = torch.zeros(self.S + 1, dtype=torch.bool)
        terminal[self.S] = True
        return tabular_mdp((*states, "END"), actions, P, R, terminal, reward_convention="transition", name="adp_estimate")


def adaptive_dynamic_programming(
    model: ModelEstimate, policy: torch.Tensor, gamma: float, states: Sequence[Hashable], actions: Sequence[str]
) -> torch.Tensor:
    """ADP: U^pi of the estimated MDP by the exact linear solve (indexed like the true states).
    ``policy``: an action per state, or action probabilities ``[S, A]``."""
    estimate = model.mdp(states, actions)
    policy = torch.cat([policy, policy[:1]])  # END's action does not matter
    return policy_evaluation(estimate, policy, gamma)[: model.S]
