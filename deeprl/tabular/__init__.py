"""Tabular methods, named as the course names them.

So far: planning with a known model (policy evaluation, value iteration, policy iteration)
and k-armed bandit learners with the testbed.
"""

from deeprl.tabular.bandits import bandit_testbed, select_actions, update_estimates
from deeprl.tabular.planning import (
    greedy_policy,
    policy_evaluation,
    policy_evaluation_iterative,
    policy_iteration,
    value_iteration,
)

__all__ = [
    "bandit_testbed",
    "select_actions",
    "update_estimates",
    "greedy_policy",
    "policy_evaluation",
    "policy_evaluation_iterative",
    "policy_iteration",
    "value_iteration",
]
