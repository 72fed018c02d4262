"""Planning with a known model (*CSE 478 Robot Autonomy: Reinforcement Learning*, value iteration; *INFOB2KI*, policy iteration).

Every method works on a :class:`~deeprl.envs.mdp.TabularMDP` through its one Bellman backup
``mdp.q_backup(U, gamma)``; utilities are indexed by state, policies are action indices.
"""

from __future__ import annotations

from typing import Callable

import torch

from deeprl.envs.mdp import TabularMDP, check_discount


def greedy_policy(mdp: TabularMDP, U: torch.Tensor, gamma: float) -> torch.Tensor:
    """pi(s) = argmax_a Q(s, a) for the utilities U (ties go to the first action)."""
    return mdp.q_backup(U, gamma).argmax(-1)


def _fix_terminals(mdp: TabularMDP, U: torch.Tensor) -> torch.Tensor:
    return torch.where(mdp.terminal, mdp.terminal_values(), U)


def value_iteration(
    mdp: TabularMDP,
    gamma: float,
    tol: float = 1e-10,
    max_sweeps: int = 100_000,
    sweeps: int | None = None,
    on_sweep: Callable[[int, torch.Tensor, float], None] | None = None,
) -> tuple[torch.Tensor, torch.Tensor]:
    """Sweep ``U_{i+1}(s) = max_a Q_i(s, a)`` from U_0 = 0 until the largest change is below ``tol``
    (or exactly ``sweeps`` times, to look at an early sweep). Returns ``(U, greedy policy)``.
    ``on_sweep(i, U, change)`` sees every sweep (for learning curves)."""
    check_discount(gamma)
    U = _fix_terminals(mdp, torch.zeros(mdp.num_states, dtype=mdp.P.dtype))
    for i in range(max_sweeps if sweeps is None else sweeps):
        new = _fix_terminals(mdp, mdp.q_backup(U, gamma).max(-1).values)
        change = (new - U).abs().max().item()
        U = new
        if on_sweep is not None:
            on_sweep(i + 1, U, change)
        if sweeps is None and change < tol:
            break
    else:
        if sweeps is None:
            raise RuntimeError(f"value_iteration: no convergence to tol={tol} in {max_sweeps} sweeps (gamma={gamma})")
    return U, greedy_policy(mdp, U, gamma)


def _policy_matrices(mdp: TabularMDP, policy: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """P_pi[s, s'] and r_pi[s] for a deterministic policy (an action index per state) or a
    stochastic one (probabilities ``[S, A]``)."""
    if policy.is_floating_point() and policy.ndim == 2:
        probs = policy.to(mdp.P.dtype)
        return (probs[:, :, None] * mdp.P).sum(1), (probs * mdp.expected_reward()).sum(1)
    rows = torch.arange(mdp.num_states)
    return mdp.P[rows, policy], mdp.expected_reward()[rows, policy]


def policy_evaluation(mdp: TabularMDP, policy: torch.Tensor, gamma: float) -> torch.Tensor:
    """U^pi exactly, by solving the linear Bellman equations (I - gamma P_pi) U = r_pi.

    ``policy``: an action index per state, or action probabilities ``[S, A]``.

    Terminal states are pinned to their fixed utility. With gamma = 1 the system is solvable when
    the policy reaches a terminal state with probability 1.
    """
    check_discount(gamma)
    P_pi, r_pi = _policy_matrices(mdp, policy)
    S = mdp.num_states
    A = torch.eye(S, dtype=P_pi.dtype) - gamma * P_pi
    b = r_pi.clone()
    term = mdp.terminal
    A[term] = 0.0
    A[term, term] = 1.0  # U(terminal) = its fixed value
    b[term] = mdp.terminal_values()[term]
    return torch.linalg.solve(A, b)


def start_value(mdp: TabularMDP, policy: torch.Tensor, gamma: float) -> float | None:
    """V^pi from the start distribution, sum_s start(s) U^pi(s), exactly; None where it is unbounded
    (gamma = 1 and a policy that may never reach a terminal state)."""
    try:
        value = float((mdp.start * policy_evaluation(mdp, policy, gamma)).sum())
    except torch.linalg.LinAlgError:
        return None
    return value if abs(value) < 1e12 else None


def policy_evaluation_iterative(
    mdp: TabularMDP, policy: torch.Tensor, gamma: float, tol: float = 1e-10, max_sweeps: int = 100_000
) -> torch.Tensor:
    """U^pi by repeated backups ``U(s) <- Q(s, pi(s))`` (the deck's simplified value iteration)."""
    check_discount(gamma)
    rows = torch.arange(mdp.num_states)
    U = _fix_terminals(mdp, torch.zeros(mdp.num_states, dtype=mdp.P.dtype))
    for _ in range(max_sweeps):
        new = _fix_terminals(mdp, mdp.q_backup(U, gamma)[rows, policy])
        if (new - U).abs().max().item() < tol:
            return new
        U = new
    raise RuntimeError(f"policy_evaluation_iterative: no convergence to tol={tol} in {max_sweeps} sweeps")


def policy_iteration(
    mdp: TabularMDP,
    gamma: float,
    policy: torch.Tensor | None = None,
    max_iterations: int = 10_000,
    on_iteration: Callable[[int, torch.Tensor, int], None] | None = None,
) -> tuple[torch.Tensor, torch.Tensor]:
    """Alternate exact evaluation and greedy improvement until the policy is stable.

    A policy changes in a state only when another action is strictly better (by more than a
    rounding margin), so it terminates instead of flipping between tied actions.
    Returns ``(U, policy)``; ``on_iteration(i, U, changed_states)`` sees every iteration.
    """
    check_discount(gamma)
    rows = torch.arange(mdp.num_states)
    policy = mdp.available.int().argmax(-1) if policy is None else policy.clone()  # each state's first action in A(s)
    for i in range(max_iterations):
        U = policy_evaluation(mdp, policy, gamma)
        Q = mdp.q_backup(U, gamma)
        best = Q.argmax(-1)
        improves = (Q[rows, best] > Q[rows, policy] + 1e-12) & ~mdp.terminal
        if on_iteration is not None:
            on_iteration(i + 1, U, int(improves.sum()))
        if not improves.any():
            return U, policy
        policy = torch.where(improves, best, policy)
    raise RuntimeError(f"policy_iteration: policy still changing after {max_iterations} iterations")


def policy_gap(mdp: TabularMDP, policy: torch.Tensor, gamma: float, tol: float = 1e-6) -> dict[str, float | None]:
    """How far a deterministic policy is from optimal (the yardstick for learners and DQN).

    ``optimal_action_fraction``: share of non-terminal states whose action is optimal (ties
    count); ``return_gap``: V*(start) - V^pi(start), expected discounted returns from the start
    distribution (None when V^pi is unbounded: gamma = 1 and the policy never terminates).
    """
    U_star, _ = value_iteration(mdp, gamma)
    Q_star = mdp.q_backup(U_star, gamma)
    rows = torch.arange(mdp.num_states)
    policy = policy.long().cpu()
    optimal = Q_star[rows, policy] >= Q_star.max(-1).values - tol
    live = ~mdp.terminal
    best, value = float((mdp.start * U_star).sum()), start_value(mdp, policy, gamma)
    gap = None if value is None else best - value
    return {
        "optimal_action_fraction": float(optimal[live].double().mean()),
        "return_gap": gap if gap is None else (0.0 if abs(gap) < 1e-9 else gap),  # below 1e-9: rounding, not a gap
        "optimal_start_value": best,
    }
