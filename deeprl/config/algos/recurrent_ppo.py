"""The keys of ``deeprl/algos/recurrent_ppo.py``, and the rules between them."""

from __future__ import annotations

from dataclasses import dataclass

from deeprl.config.algos import algorithm
from deeprl.config.algos.ppo import PPOConfig
from deeprl.config.envs import COURSE_ENVS
from deeprl.config.keys import CHOICE, INT, ConfigError, key


@algorithm("recurrent_ppo", "deeprl.algos.recurrent_ppo:RecurrentPPO", "on_policy")
@dataclass
class RecurrentPPOConfig(PPOConfig):
    recurrent: str = key("lstm", CHOICE("lstm", "gru"),
                         "lstm | gru: the policy and the critic each read the observations through their own "
                         "recurrent layer, whose features feed the network (memory, for a partially observed env)")
    recurrent_size: int = key(64, INT(1), "the LSTM's or GRU's hidden units")
    recurrent_layers: int = key(1, INT(1), "stacked LSTM or GRU layers")

    @classmethod
    def check(cls, cfg) -> None:
        super().check(cfg)
        algo = cfg.algo
        rollout = algo.frames_per_batch // cfg.env.num_envs  # each copy's steps per batch: one sequence
        if algo.minibatch_size % rollout:
            raise ConfigError(f"algo.minibatch_size: a recurrent policy's minibatches are whole env copies' "
                              f"rollouts; expected a multiple of frames_per_batch / env.num_envs ({rollout}), "
                              f"got {algo.minibatch_size}")
        if algo.shared_torso:
            raise ConfigError("algo.shared_torso: a recurrent policy and critic have a recurrent layer each; "
                              "expected false with algo=recurrent_ppo, got true")
        if algo.log_std == "gsde":
            raise ConfigError("algo.log_std: gsde's noise matrix is drawn on a feed-forward policy's features; "
                              "expected state_independent or state_dependent with algo=recurrent_ppo, got 'gsde'")
        if cfg.env.name in COURSE_ENVS:
            raise ConfigError(f"env: a course MDP's policy is scored state by state, without a history; "
                              f"algo=recurrent_ppo takes no course MDP, got env={cfg.env.name}")
