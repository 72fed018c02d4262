"""k-armed bandits (Bryan Pardo's *Reinforcement Learning*, "The Multi Armed Bandit Problem"; Sutton & Barto ch. 2).

Every learner here runs many independent bandit problems at once: estimates are ``[runs, k]``
tensors and one step of all runs is a handful of tensor ops, not a Python loop per run.

Estimate updates (Bryan Pardo's *Reinforcement Learning*): sample average ``Q(a) <- Q(a) + 1/N(a) [R - Q(a)]`` for a stationary
world, constant step size ``Q(a) <- Q(a) + alpha [R - Q(a)] = (1 - alpha) Q(a) + alpha R`` for a
changing one. Action selection: greedy, epsilon-greedy, softmax (Boltzmann) or UCB; ties are
broken at random.
"""

from __future__ import annotations

import torch

from deeprl.tabular.exploration import select_actions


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
    keep_rewards: bool = False,
) -> dict[str, torch.Tensor]:
    """The k-armed testbed: ``runs`` bandits with true values q*(a) ~ N(0, 1), rewards ~ N(q*(a), 1).

    Non-stationary (``stationary=False``): every q*(a) starts at 0 and takes an independent
    N(0, walk_std^2) random-walk step each time step. ``selection`` defaults to epsilon-greedy
    (greedy when ``epsilon == 0``). Returns per-step averages over runs: ``avg_reward`` and
    ``optimal_action`` (fraction of runs that took an arm with the highest true value); also the
    final ``estimates``, ``counts`` and ``q_star`` per run, and with ``keep_rewards`` every
    reward as ``rewards[run, step]``.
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
    rewards = torch.empty(runs, steps) if keep_rewards else None
    for t in range(1, steps + 1):
        action = select_actions(Q, N, t, selection, gen, epsilon, temperature, ucb_c)
        reward = q_star[rows, action] + torch.randn(runs, generator=gen)
        optimal = q_star[rows, action] == q_star.max(-1).values
        update_estimates(Q, N, action, reward, step_size)
        avg_reward[t - 1] = reward.mean()
        if rewards is not None:
            rewards[:, t - 1] = reward
        optimal_action[t - 1] = optimal.float().mean()
        if not stationary:
            q_star += walk_std * torch.randn(runs, k, generator=gen)
    out = {"avg_reward": avg_reward, "optimal_action": optimal_action, "estimates": Q, "counts": N, "q_star": q_star}
    if rewards is not None:
        out["rewards"] = rewards
    return out
