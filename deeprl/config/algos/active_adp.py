"""The keys of ``deeprl/algos/active_adp.py``, and the rules between them."""

from __future__ import annotations

from dataclasses import dataclass

from deeprl.config.algos import algorithm
from deeprl.config.keys import FLOAT, INT, UNIT, Rule, key


@algorithm("active_adp", "deeprl.algos.active_adp:ActiveADP", "tabular")
@dataclass
class ActiveADPConfig:
    gamma: float = key(0.9, UNIT, "discount")
    min_tries: int = key(5, INT(1), "N_e: an action tried fewer times is worth R+ to the plan that picks actions")
    optimistic_value: float | None = key(None, Rule("float_or_null"),
                                         "R+; null: the largest reward seen, paid every step (r_max / (1 - gamma))")
    plan_every: int = key(1024, INT(1), "K: frames between plans (rounded up to whole batched steps)")
    tol: float = key(1e-8, FLOAT(0.0, low_open=True), "each plan's value iteration stops below this change")
    max_sweeps: int = key(1000, INT(1), "sweeps per plan at most")
    log_interval_frames: int = key(5000, INT(1), "frames between TensorBoard points")
