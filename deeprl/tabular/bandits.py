"""k-armed bandits (course deck "The Multi Armed Bandit Problem"; Sutton & Barto ch. 2).

Every learner here runs many independent bandit problems at once: estimates are ``[runs, k]``
tensors and one step of all runs is a handful of tensor ops, not a Python loop per run.

Estimate updates (deck): sample average ``Q(a) <- Q(a) + 1/N(a) [R - Q(a)]`` for a stationary
world, constant step size ``Q(a) <- Q(a) + alpha [R - Q(a)] = (1 - alpha) Q(a) + alpha R`` for a
changing one. Action selection: greedy, epsilon-greedy, softmax (Boltzmann) or UCB; ties are
broken at random.
"""

from __future__ import annotations

import math

import torch

SELECTIONS = ("greedy", "epsilon_greedy", "softmax", "ucb")


def update_estimates(
    Q: torch.Tensor, N: torch.Tensor, action: torch.Tensor, reward: torch.Tensor, step_size: float | None = None
) -> None:
    """In place: count the pull and move Q(action) toward the reward, for every run at once.

    ``step_size=None`` is the sample average (1/N); a number is a constant step size alpha.
    """
    if step_size is not None and not 0.0 < step_size <= 1.0:
        raise ValueError(f"step_size: expected a number in (0, 1] or None (sample average), got {step_size}")
    rows = torch.arange(Q.shape[0], device=Q.device)
    N[rows, action] += 1
    alpha = 1.0 / N[rows, action] if step_size is None else step_size
    Q[rows, action] += alpha * (reward - Q[rows, action])


def _argmax_random_ties(values: torch.Tensor, generator: torch.Generator) -> torch.Tensor:
    best = values == values.max(-1, keepdim=True).values
    return torch.multinomial(best.float(), 1, generator=generator).squeeze(-1)


def select_actions(
    Q: torch.Tensor,
    N: torch.Tensor,
    t: int,
    selection: str,
    generator: torch.Generator,
    epsilon: float = 0.1,
    temperature: float = 1.0,
    ucb_c: float = 2.0,
) -> torch.Tensor:
    """One action per run (``t`` is the 1-based step, for UCB's ln t)."""
    runs, k = Q.shape
    if selection == "greedy":
        return _argmax_random_ties(Q, generator)
    if selection == "epsilon_greedy":
        greedy = _argmax_random_ties(Q, generator)
        explore = torch.rand(runs, generator=generator) < epsilon
        return torch.where(explore, torch.randint(k, (runs,), generator=generator), greedy)
    if selection == "softmax":
        return torch.multinomial(torch.softmax(Q / temperature, -1), 1, generator=generator).squeeze(-1)
    if selection == "ucb":
        # Untried arms are maximising (infinite bonus), so each arm is tried once first.
        bonus = ucb_c * torch.sqrt(math.log(t) / N.clamp_min(1))
        return _argmax_random_ties(torch.where(N == 0, torch.inf, Q + bonus), generator)
    raise ValueError(f"selection: expected one of {', '.join(SELECTIONS)}, got {selection!r}")


def bandit_testbed(
    epsilon: float = 0.0,
    runs: int = 2000,
    steps: int = 1000,
    seed: int = 0,
    k: int = 10,
    selection: str | None = None,
    step_size: float | None = None,
    initial_value: float = 0.0,
    temperature: float = 1.0,
    ucb_c: float = 2.0,
    stationary: bool = True,
    walk_std: float = 0.01,
) -> dict[str, torch.Tensor]:
    """The k-armed testbed: ``runs`` bandits with true values q*(a) ~ N(0, 1), rewards ~ N(q*(a), 1).

    Non-stationary (``stationary=False``): every q*(a) starts at 0 and takes an independent
    N(0, walk_std^2) random-walk step each time step. ``selection`` defaults to epsilon-greedy
    (greedy when ``epsilon == 0``). Returns per-step averages over runs: ``avg_reward`` and
    ``optimal_action`` (fraction of runs that took an arm with the highest true value).
    """
    if not 0.0 <= epsilon <= 1.0:
        raise ValueError(f"epsilon: expected a probability in [0, 1], got {epsilon}")
    for label, value in (("runs", runs), ("steps", steps), ("k", k)):
        if value < 1:
            raise ValueError(f"{label}: expected an integer >= 1, got {value}")
    if temperature <= 0:
        raise ValueError(f"temperature: expected a number > 0, got {temperature}")
    if ucb_c < 0:
        raise ValueError(f"ucb_c: expected a number >= 0, got {ucb_c}")
    selection = selection or ("greedy" if epsilon == 0 else "epsilon_greedy")
    gen = torch.Generator().manual_seed(seed)
    q_star = torch.randn(runs, k, generator=gen) if stationary else torch.zeros(runs, k)
    Q = torch.full((runs, k), float(initial_value))
    N = torch.zeros(runs, k)
    rows = torch.arange(runs)
    avg_reward = torch.empty(steps)
    optimal_action = torch.empty(steps)
    for t in range(1, steps + 1):
        action = select_actions(Q, N, t, selection, gen, epsilon, temperature, ucb_c)
        reward = q_star[rows, action] + torch.randn(runs, generator=gen)
        optimal = q_star[rows, action] == q_star.max(-1).values
        update_estimates(Q, N, action, reward, step_size)
        avg_reward[t - 1] = reward.mean()
        optimal_action[t - 1] = optimal.float().mean()
        if not stationary:
            q_star += walk_std * torch.randn(runs, k, generator=gen)
    return {"avg_reward": avg_reward, "optimal_action": optimal_action, "estimates": Q, "counts": N, "q_star": q_star}
