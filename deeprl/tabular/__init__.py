"""Tabular methods, named as the course names them.

So far: planning with a known model (policy evaluation, value iteration, policy iteration)
k-armed bandit learners with the testbed, and the TD update rules (TD(0), Q-learning,
SARSA, expected SARSA).
"""

from deeprl.tabular.bandits import bandit_testbed, select_actions, update_estimates
from deeprl.tabular.td import expected_sarsa_update, q_learning_update, sarsa_update, td0_update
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
    "td0_update",
    "q_learning_update",
    "sarsa_update",
    "expected_sarsa_update",
]
