"""The keys of ``deeprl/algos/planning.py``, and the rules between them."""

from __future__ import annotations

from dataclasses import dataclass

from deeprl.config.algos import algorithm
from deeprl.config.keys import FLOAT, INT, UNIT, key


@algorithm("value_iteration", "deeprl.algos.planning:ValueIteration", "tabular")
@dataclass
class ValueIterationConfig:
    gamma: float = key(0.9, UNIT, "discount")
    tol: float = key(1e-10, FLOAT(0.0, low_open=True), "stop when the largest change of a sweep is below this")
    max_sweeps: int = key(100_000, INT(1), "sweeps at most")


@algorithm("policy_iteration", "deeprl.algos.planning:PolicyIteration", "tabular")
@dataclass
class PolicyIterationConfig:
    gamma: float = key(0.9, UNIT, "discount")
    max_iterations: int = key(1000, INT(1), "evaluation-improvement rounds at most")
