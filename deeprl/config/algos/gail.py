"""The keys of ``deeprl/algos/gail.py``, and the rules between them."""

from __future__ import annotations

from dataclasses import dataclass

from deeprl.config.algos import algorithm
from deeprl.config.algos.ppo import PPOConfig
from deeprl.config.keys import CHOICE, FLOAT, INT, ConfigError, Rule, key


@algorithm("gail", "deeprl.algos.gail:GAIL", "on_policy")
@dataclass
class GAILConfig(PPOConfig):
    demonstrations: str | None = key(None, Rule("str_or_null"), "the expert's demonstrations: a directory that "
                                                                 "python -m deeprl.evaluate RUN --record wrote")
    discriminator_steps: int = key(10, INT(1), "Adam steps of the discriminator per collected batch")
    discriminator_batch: int = key(256, INT(1), "policy steps (and as many expert steps) per discriminator step")
    discriminator_lr: float = key(3e-4, FLOAT(0.0, low_open=True), "the discriminator's Adam step size")
    reward: str = key("positive", CHOICE("positive", "logit"), "positive: -log(1 - D) (Ho & Ermon) | logit: "
                                                                "log D - log(1 - D), with no survival bonus")

    @classmethod
    def check(cls, cfg) -> None:
        super().check(cfg)
        if cfg.algo.demonstrations is None:
            raise ConfigError("algo.demonstrations: expected a directory of demonstrations (python -m deeprl.evaluate "
                              "RUN --record), got null")
