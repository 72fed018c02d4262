"""The keys of ``deeprl/algos/hill_climbing.py``, and the rules between them."""

from __future__ import annotations

from dataclasses import dataclass

from deeprl.config.algos import algorithm
from deeprl.config.keys import CHOICE, FLOAT, INT, UNIT, Rule, key


# its policies score one logit per action
@algorithm("hill_climbing", "deeprl.algos.hill_climbing:HillClimbing", "own_loop", actions=("discrete",))
@dataclass
class HillClimbingConfig:
    iterations: int = key(50, INT(1), "perturb-score-step rounds")
    tests: int = key(16, INT(1), "N: perturbed settings scored per iteration (Kohl & Stone: 15)")
    episodes: int = key(8, INT(1), "episodes each setting runs (env copies); its score is their mean return")
    epsilon: float = key(0.1, FLOAT(0.0, low_open=True), "each delta_i is -epsilon, 0 or +epsilon")
    step: float | None = key(None, Rule("float_or_null", 0.0, low_open=True),
                             "how far theta moves per iteration: null is epsilon (the deck's rule)")
    update: str = key("sign", CHOICE("sign", "normalized"),
                      "sign: each theta_i by +-step towards its best average (the deck) | normalized: Kohl & Stone's "
                      "A_i = avg+ - avg-, scaled to length step")
    policy: str = key("auto", CHOICE("auto", "linear", "softmax"),
                      "auto (softmax on course MDPs, linear elsewhere) | linear: argmax_a theta_a . [o, 1] | "
                      "softmax: pi(a|o) ~ exp(theta_a . o), sampled")
    init_std: float = key(0.0, FLOAT(0.0), "theta_0 ~ N(0, init_std^2); 0: all zeros")
    gamma: float = key(1.0, UNIT, "course MDPs: the discount of the comparison with value iteration (the score is "
                                  "the undiscounted return)")
