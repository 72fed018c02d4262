"""Tabular methods, named as the course names them.

So far: planning with a known model (policy evaluation, value iteration, policy iteration).
"""

from deeprl.tabular.planning import (
    greedy_policy,
    policy_evaluation,
    policy_evaluation_iterative,
    policy_iteration,
    value_iteration,
)

__all__ = [
    "greedy_policy",
    "policy_evaluation",
    "policy_evaluation_iterative",
    "policy_iteration",
    "value_iteration",
]
