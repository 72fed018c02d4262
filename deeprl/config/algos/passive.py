"""The keys of ``deeprl/algos/passive.py``, and the rules between them."""

from __future__ import annotations

from dataclasses import dataclass

from deeprl.config.algos import algorithm
from deeprl.config.keys import BOOL, CHOICE, FLOAT, INT, UNIT, key


@algorithm("adp", "deeprl.algos.passive:AdaptiveDynamicProgramming", "tabular")
@dataclass
class PassiveConfig:
    gamma: float = key(0.9, UNIT, "discount")
    policy: str = key("optimal", CHOICE("optimal", "random"), "optimal (value iteration's) | random (uniform)")
    log_interval_frames: int = key(5000, INT(1), "frames between comparisons with the exact U^pi")
    solved_error: float = key(0.05, FLOAT(0.0, low_open=True), "\"solved\": every seen state's estimate within this of the exact U^pi")


@algorithm("due", "deeprl.algos.passive:DirectUtilityEstimation", "tabular")
@dataclass
class DUEConfig(PassiveConfig):
    first_visit: bool = key(False, BOOL, "true: first visit per episode only; false: every visit")


@algorithm("td0", "deeprl.algos.passive:TD0", "tabular")
@dataclass
class TD0Config(PassiveConfig):
    alpha: float = key(1.0, FLOAT(0.0, 1.0, low_open=True), "step size; with alpha_schedule=visits: alpha / N(s)^alpha_power")
    alpha_schedule: str = key("visits", CHOICE("constant", "visits"), "constant | visits")
    alpha_power: float = key(0.7, FLOAT(0.5, 1.0, low_open=True), "in (0.5, 1]: Robbins-Monro")
