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

from typing import TYPE_CHECKING

from tensordict.nn import TensorDictSequential

from deeprl.algos.ppo import PPO
from deeprl.nets.recurrent import make_recurrent_actor_critic, next_values, recurrent_env_transforms, sequence_dist, sequence_values

if TYPE_CHECKING:
    from omegaconf import DictConfig


class RecurrentPPO(PPO):
    sequences = True  # minibatches are whole env copies' rollouts [copies, time]
    masks_actions = False  # its recurrent actor's distribution is not masked (deeprl/nets/recurrent.py)


    @classmethod
    def policy_env_transforms(cls, cfg: DictConfig) -> list:
        return recurrent_env_transforms(cfg.algo)

    def make_modules(self, cfg: DictConfig, env, network=None):
        return make_recurrent_actor_critic(cfg, env, network)

    def collection_policy(self):
        return TensorDictSequential(self.actor, self.critic)  # the critic's hidden state is collected too

    def state_value(self, batch):
        return sequence_values(self.critic, batch)

    def values(self, data):
        return self.state_value(data), next_values(self.critic, data)

    def policy(self, batch):
        """pi(.|s) over each copy's sequence, in order, from the hidden state collected at its start."""
        return sequence_dist(self.actor, batch)
