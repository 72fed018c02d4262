"""Tabular methods, named as the course names them.

* planning with a known model: ``policy_evaluation`` (exact) and ``policy_evaluation_iterative``,
  ``value_iteration``, ``policy_iteration``, ``policy_gap`` (distance of a policy to the optimum);
* passive learning of U^pi: ``direct_utility_estimation`` (DUE), ``ModelEstimate`` +
  ``adaptive_dynamic_programming`` (ADP), ``td0_update`` (TD(0));
* active control: ``td_control`` (Q-learning, SARSA, expected SARSA, linear approximate
  Q-learning over a batched env) with ``Explorer`` (epsilon-greedy constant/linear/GLIE, softmax,
  exploration function), and the single update rules;
* feature sets for linear Q-learning: ``register_features``, ``feature_table`` (``FEATURES``);
* k-armed bandits: ``bandit_testbed``, ``select_actions``, ``update_estimates``.
"""

from deeprl.tabular.bandits import bandit_testbed, update_estimates
from deeprl.tabular.control import Explorer, td_control
from deeprl.tabular.exploration import action_probabilities, select_actions
from deeprl.tabular.features import FEATURES, feature_table, register_features
from deeprl.tabular.passive import (
    ModelEstimate,
    adaptive_dynamic_programming,
    direct_utility_estimation,
    episodes_to_tensors,
)
from deeprl.tabular.planning import (
    greedy_policy,
    policy_evaluation,
    policy_evaluation_iterative,
    policy_gap,
    policy_iteration,
    start_value,
    value_iteration,
)
from deeprl.tabular.td import (
    expected_sarsa_update,
    linear_q_update,
    q_learning_update,
    sarsa_update,
    td0_update,
)

__all__ = [
    "bandit_testbed",
    "select_actions",
    "action_probabilities",
    "update_estimates",
    "greedy_policy",
    "policy_evaluation",
    "policy_evaluation_iterative",
    "policy_gap",
    "policy_iteration",
    "start_value",
    "value_iteration",
    "direct_utility_estimation",
    "episodes_to_tensors",
    "ModelEstimate",
    "adaptive_dynamic_programming",
    "td_control",
    "Explorer",
    "td0_update",
    "q_learning_update",
    "sarsa_update",
    "expected_sarsa_update",
    "linear_q_update",
    "FEATURES",
    "feature_table",
    "register_features",
]
