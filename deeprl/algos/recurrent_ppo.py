"""PPO with memory: recurrent policies for partially observed envs (as CleanRL's
``ppo_atari_lstm.py`` and sb3-contrib's ``RecurrentPPO``).

The policy and the critic each read the observations through their own LSTM or GRU
(``deeprl/nets/recurrent.py``), whose features feed the network. The loss is PPO's
(``deeprl/algos/ppo.py``), unchanged; what changes is what it is computed on. Minibatches are whole
env copies' rollouts ``[copies, time]`` in order, and pi and V read each sequence from the hidden
state collected at its start, with gradients through time. Everything here is that plumbing:

- the transforms every env the policy acts in needs (``is_init`` and the hidden states' primers);
- the recurrent actor-critic, and the collector running the critic beside the actor, so that its
  hidden state is collected too;
- V(s_t) and V(s_t+1) of a rollout, and pi(.|s) of a minibatch, read through the sequences.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from deeprl.algos.ppo import PPO, PPOConfig
from deeprl.config import CHOICE, INT, ConfigError, key
from deeprl.config.envs import COURSE_ENVS

if TYPE_CHECKING:
    from omegaconf import DictConfig


@dataclass
class RecurrentPPOConfig(PPOConfig):
    recurrent: str = key("lstm", CHOICE("lstm", "gru"),
                         "lstm | gru: the policy and the critic each read the observations through their own "
                         "recurrent layer, whose features feed the network (memory, for a partially observed env)")
    recurrent_size: int = key(64, INT(1), "the LSTM's or GRU's hidden units")
    recurrent_layers: int = key(1, INT(1), "stacked LSTM or GRU layers")


class RecurrentPPO(PPO):
    name = "recurrent_ppo"
    Config = RecurrentPPOConfig
    sequences = True  # minibatches are whole env copies' rollouts [copies, time]

    @classmethod
    def check(cls, cfg: DictConfig) -> None:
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
        if cfg.env.name in COURSE_ENVS:
            raise ConfigError(f"env: a course MDP's policy is scored state by state, without a history; "
                              f"algo=recurrent_ppo takes no course MDP, got env={cfg.env.name}")

    @classmethod
    def policy_env_transforms(cls, cfg: DictConfig) -> list:
        from deeprl.nets.recurrent import recurrent_env_transforms

        return recurrent_env_transforms(cfg.algo)

    def make_modules(self, cfg: DictConfig, env, network=None):
        from deeprl.nets.recurrent import make_recurrent_actor_critic

        return make_recurrent_actor_critic(cfg, env, network)

    def collection_policy(self):
        from tensordict.nn import TensorDictSequential

        return TensorDictSequential(self.actor, self.critic)  # the critic's hidden state is collected too

    def state_value(self, batch):
        from deeprl.nets.recurrent import sequence_values

        return sequence_values(self.critic, batch)

    def values(self, data):
        from deeprl.nets.recurrent import next_values

        return self.state_value(data), next_values(self.critic, data)

    def policy(self, batch):
        """pi(.|s) over each copy's sequence, in order, from the hidden state collected at its start."""
        from deeprl.nets.recurrent import sequence_dist

        return sequence_dist(self.actor, batch)
