"""Action selection for tables of action values, batched over rows (runs or env copies).

``Q`` and ``N`` are ``[rows, actions]``: a bandit run's estimates and pull counts, or the
rows ``Q[s]`` / ``N[s]`` of the current states of many env copies. Ties break at random.

* ``greedy``: argmax Q.
* ``epsilon_greedy``: a uniformly random action with probability epsilon (a number, or one per
  row, e.g. a GLIE schedule ``epsilon = c / N(s)``), else greedy.
* ``softmax`` (Boltzmann): P(a) proportional to exp(Q(a) / temperature).
* ``ucb``: argmax Q(a) + c sqrt(ln t / N(a)); untried actions first.
* ``exploration_function`` (R&N's optimism in the face of uncertainty): act greedily on
  f(Q, N) = R+ if N < N_e else Q, so every action is tried N_e times before it is judged.

``allowed`` (``[rows, actions]`` bool, optional) restricts each row to its state's actions A(s):
a random pick is uniform over them, and an action outside them (its Q is -inf) is never chosen.
"""

from __future__ import annotations

import math

import torch

SELECTIONS = ("greedy", "epsilon_greedy", "softmax", "ucb", "exploration_function")


def _argmax_random_ties(values: torch.Tensor, generator: torch.Generator) -> torch.Tensor:
    best = values == values.max(-1, keepdim=True).values
    return torch.multinomial(best.float(), 1, generator=generator).squeeze(-1)


def select_actions(
    Q: torch.Tensor,
    N: torch.Tensor,
    t: int,
    selection: str,
    generator: torch.Generator,
    epsilon: float | torch.Tensor = 0.1,
    temperature: float = 1.0,
    ucb_c: float = 2.0,
    optimistic_reward: float = 1.0,
    min_tries: int = 1,
    allowed: torch.Tensor | None = None,
) -> torch.Tensor:
    """One action per row (``t`` is the 1-based step, for UCB's ln t)."""
    rows, k = Q.shape
    if selection == "greedy":
        return _argmax_random_ties(Q, generator)
    if selection == "epsilon_greedy":
        greedy = _argmax_random_ties(Q, generator)
        explore = torch.rand(rows, generator=generator, device=Q.device) < epsilon
        if allowed is None:
            anything = torch.randint(k, (rows,), generator=generator, device=Q.device)
        else:
            anything = torch.multinomial(allowed.float(), 1, generator=generator).squeeze(-1)
        return torch.where(explore, anything, greedy)
    if selection == "softmax":
        logits = (Q - Q.max(-1, keepdim=True).values) / temperature  # shifted: no overflow
        return torch.multinomial(torch.softmax(logits, -1), 1, generator=generator).squeeze(-1)
    if selection == "ucb":
        # Untried arms are maximising (infinite bonus), so each arm is tried once first.
        bonus = ucb_c * torch.sqrt(math.log(max(t, 1)) / N.clamp_min(1))
        untried = N == 0 if allowed is None else (N == 0) & allowed
        return _argmax_random_ties(torch.where(untried, torch.inf, Q + bonus), generator)
    if selection == "exploration_function":
        untried = N < min_tries if allowed is None else (N < min_tries) & allowed
        return _argmax_random_ties(torch.where(untried, torch.full_like(Q, optimistic_reward), Q), generator)
    raise ValueError(f"selection: expected one of {', '.join(SELECTIONS)}, got {selection!r}")


def action_probabilities(
    Q: torch.Tensor, selection: str, epsilon: float | torch.Tensor = 0.1, temperature: float = 1.0,
    allowed: torch.Tensor | None = None,
) -> torch.Tensor:
    """pi(a | s) of the epsilon-greedy / softmax / greedy policy (for expected SARSA's target)."""
    rows, k = Q.shape
    best = (Q == Q.max(-1, keepdim=True).values).to(Q.dtype)
    greedy = best / best.sum(-1, keepdim=True)
    if selection == "softmax":
        return torch.softmax((Q - Q.max(-1, keepdim=True).values) / temperature, -1)
    if selection == "epsilon_greedy":
        eps = torch.as_tensor(epsilon, dtype=Q.dtype, device=Q.device).reshape(-1, 1)
        uniform = torch.full_like(Q, 1.0 / k) if allowed is None else allowed / allowed.sum(-1, keepdim=True)
        return (1 - eps) * greedy + eps * uniform
    return greedy
