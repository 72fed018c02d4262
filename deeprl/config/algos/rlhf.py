"""The keys of ``deeprl/algos/rlhf.py``, and the rules between them."""

from __future__ import annotations

from dataclasses import dataclass

from deeprl.config.algos import algorithm
from deeprl.config.algos.ppo import PPOConfig
from deeprl.config.keys import FLOAT, INT, UNIT, ConfigError, Rule, key


# its reward model compares segments of a categorical policy's; its supervised policy gives logits
@algorithm("rlhf", "deeprl.algos.rlhf:RLHF", "on_policy", actions=("discrete",))
@dataclass
class RLHFConfig(PPOConfig):
    sft: str | None = key(None, Rule("str_or_null"), "the supervised policy: a finished behaviour_cloning run's directory "
                                                      "(any run whose policy gives logits), on the same env and network")
    comparisons: int = key(500, INT(1), "labelled pairs of segments the reward model is fitted on")
    test_comparisons: int = key(1000, INT(1), "held-out pairs, from fresh episodes, the reward model is scored on")
    segment_length: int = key(25, INT(1), "steps per segment (fewer where the episode terminates first)")
    segment_episodes: int = key(64, INT(1), "episodes of the supervised policy the segments are cut from (each set)")
    segment_epsilon: float = key(0.0, UNIT, "chance of a uniformly random action while collecting segments")
    labeller_temperature: float = key(1.0, FLOAT(0.0), "T of the Boltzmann labeller, P(A > B) = sigmoid((R_A - R_B) / T); "
                                                       "0: the higher true return always")
    reward_updates: int = key(2000, INT(1), "Adam steps of the reward model's fit, on minibatches of 64 pairs")
    reward_lr: float = key(1e-3, FLOAT(0.0, low_open=True), "the reward model's Adam step size")
    # 0.02: InstructGPT's (Ouyang et al., 2022); on CartPole from a weak clone 0.1 holds the policy near the clone
    kl_coef: float = key(0.02, FLOAT(0.0), "beta: the reward is r_hat - beta (log pi - log pi_sft); 0: no KL penalty")

    @classmethod
    def check(cls, cfg) -> None:
        super().check(cfg)
        if cfg.algo.sft is None:
            raise ConfigError("algo.sft: expected a finished run's directory (the supervised policy: "
                              "python -m deeprl.train algo=behaviour_cloning ...), got null")
