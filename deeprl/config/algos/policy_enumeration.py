"""The keys of ``deeprl/algos/policy_enumeration.py``, and the rules between them."""

from __future__ import annotations

from dataclasses import dataclass

from deeprl.config.algos import algorithm
from deeprl.config.keys import INT, UNIT, key


@algorithm("policy_enumeration", "deeprl.algos.policy_enumeration:PolicyEnumeration", "tabular")
@dataclass
class PolicyEnumerationConfig:
    episodes: int = key(20, INT(1), "episodes each policy runs (env copies); its score is their mean return")
    max_policies: int = key(4096, INT(1), "refuse an MDP with more distinct policies than this (each one is run)")
    gamma: float = key(1.0, UNIT, "the discount of the comparison with value iteration (the score is the "
                                  "undiscounted return)")
