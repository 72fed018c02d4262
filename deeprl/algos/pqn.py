"""PQN, parallel Q-learning (Gallici et al., 2024, "Simplifying Deep Temporal Difference Learning"):
Q-learning over many env copies at once, with no replay buffer and no target network.

Each batch is a short rollout of every copy under epsilon-greedy. Its targets are Q(lambda)
returns, computed backwards over the rollout from the Q-network's own greedy values,

    G_t = r_t + gamma (1 - terminated_t) [ (1 - lambda) max_a Q(s_t+1, a) + lambda G_t+1 ]

with G_t+1 replaced by max_a Q(s_t+1, a) where an episode ends at t (a truncation still
bootstraps) and at the rollout's last step. Then a few epochs of minibatch regressions of
Q(s_t, a_t) on G_t, 1/2 (Q - G)^2. What stands in for DQN's replay buffer and target network: the
copies decorrelate the batch, and LayerNorm in the Q-network (``network.layer_norm=true``, which
the tuned configs set) keeps the bootstrapped regression stable. Epsilon falls linearly from
``algo.eps_start`` to ``algo.eps_end`` over the first ``algo.eps_decay`` of the budget; the step size
anneals to 0 with ``algo.anneal``.

It runs in the on-policy loop (``deeprl/loops/on_policy.py``): collect, targets (``advantages``),
epochs of minibatches (``losses``). TorchRL's TD(lambda) return estimator, with the greedy value
max_a Q as the state value, is the targets' test oracle.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import torch
from tensordict.nn import TensorDictSequential
from torchrl.modules import EGreedyModule, QValueActor

from deeprl.algos.contract import Loss, OnPolicyAlgorithm
from deeprl.algos.dqn import make_q_network
from deeprl.algos.imitation import action_index
from deeprl.config import resolve_device
from deeprl.nets import OneBatchDim
from deeprl.nets.masking import MASK, has_action_mask, masked

if TYPE_CHECKING:
    import torch
    from omegaconf import DictConfig
    from tensordict import TensorDictBase


def q_lambda_returns(reward: torch.Tensor, next_value: torch.Tensor, terminated: torch.Tensor, done: torch.Tensor,
                     gamma: float, lmbda: float) -> torch.Tensor:
    """G_t = r_t + gamma (1 - terminated_t) [(1 - lambda) V(s_t+1) + lambda G_t+1] over each copy's
    ``[time]`` axis (dim -2), ``next_value`` = V(s_t+1) = max_a Q(s_t+1, a); G_t+1 is V(s_t+1) where
    the episode ends at t (``done``) and at the rollout's last step."""
    not_terminated = (~terminated).to(reward.dtype)
    returns = reward.new_empty(reward.shape)
    future = next_value[..., -1, :]  # the rollout's end: bootstrap from V(s_T)
    for t in reversed(range(reward.shape[-2])):
        value = next_value[..., t, :]
        if t < reward.shape[-2] - 1:
            future = value.where(done[..., t, :], future)  # an episode ended at t: no G_t+1 from the next one
        future = reward[..., t, :] + gamma * not_terminated[..., t, :] * ((1 - lmbda) * value + lmbda * future)
        returns[..., t, :] = future
    return returns


class PQN(OnPolicyAlgorithm):
    terms = ("td",)


    def __init__(self, cfg: DictConfig, env, network=None):
        super().__init__(cfg, env, network)
        algo = cfg.algo
        self.epochs, self.minibatches = algo.epochs, algo.frames_per_batch // algo.minibatch_size

    def make_modules(self, cfg: DictConfig, env, network=None):
        """The Q-network, its greedy actor (argmax_a Q) and the epsilon-greedy policy the collector runs; no critic."""
        spec = env.action_spec_unbatched
        obs_ndim = len(env.observation_spec["observation"].shape) - env.batch_dims
        self.q_network = OneBatchDim(make_q_network(cfg, env, network), obs_ndim)  # the rollout's [envs, time, ...] too
        mask = MASK if has_action_mask(env) else None  # an env's valid actions: never another taken, nor bootstrapped from
        self.greedy = QValueActor(self.q_network, in_keys=["observation"], spec=spec, action_mask_key=mask)
        # its schedule is set from the budget's fraction (set_progress), not stepped
        self.exploration = EGreedyModule(spec, eps_init=cfg.algo.eps_start, eps_end=cfg.algo.eps_end,
                                         action_mask_key=mask).to(resolve_device(cfg.device))
        return TensorDictSequential(self.greedy, self.exploration), None

    def eval_policy(self):
        return self.greedy

    def set_progress(self, fraction: float) -> None:
        """The step size anneals (the family's rule); epsilon falls linearly over the first eps_decay of the budget."""
        super().set_progress(fraction)
        algo = self.cfg.algo
        left = max(0.0, 1.0 - fraction / algo.eps_decay)
        self.exploration.eps.fill_(algo.eps_end + (algo.eps_start - algo.eps_end) * left)

    def advantages(self, data: TensorDictBase) -> None:
        """The Q(lambda) targets ``value_target`` of the whole rollout ``[envs, time]``, before any update."""
        after = data["next"]
        with torch.no_grad():
            next_value = masked(self.q_network(after["observation"]), after.get(MASK, None)).max(-1, keepdim=True).values
        data["value_target"] = q_lambda_returns(self.training_reward(data), next_value, after["terminated"],
                                                after["done"], self.cfg.algo.gamma, self.cfg.algo.q_lambda)

    def losses(self, batch: TensorDictBase) -> Loss:
        """1/2 (Q(s, a) - G)^2 on a minibatch of steps."""
        q = self.q_network(batch["observation"]).gather(-1, action_index(batch["action"])[..., None])
        td_error = q - batch["value_target"]
        loss_td = 0.5 * td_error.square().mean()
        return Loss(loss_td, {"td": loss_td}, {"q_mean": q.detach().mean()})

    def batch_scalars(self, data: TensorDictBase) -> dict:
        return {**super().batch_scalars(data), "train/epsilon": self.exploration.eps}
