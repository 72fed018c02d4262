"""Rainbow (Hessel et al., 2018): DQN with the six extensions that combine best. Each is a key, and
``algo=rainbow`` turns them all on; switched off one by one they give the algorithms Rainbow was
built from (``algo.distributional=qr algo.dueling=false algo.prioritized=false algo.noisy=false
algo.n_steps=1`` is QR-DQN).

* **Double DQN** (``algo.double_dqn``, DQN's): the online network picks a* = argmax_a Q(s', a), the
  target network values it.
* **n-step returns** (``algo.n_steps``, DQN's; 3 here): the target bootstraps after k <= n rewards,
  r_t + gamma r_t+1 + ... + gamma^(k-1) r_t+k-1, with discount gamma^k.
* **A distribution of returns per action** (``algo.distributional``), instead of its mean Q(s, a):

  - ``c51`` (Bellemare et al., 2017): probabilities p_i(s, a) on ``algo.atoms`` fixed atoms z_i, evenly
    spaced on [``algo.v_min``, ``algo.v_max``]; Q(s, a) = sum_i p_i z_i. The target moves each atom
    to r + gamma^k z_j (clipped to the support) with the probability p_j(s', a*) that the target
    network gives it, and splits that mass between the two atoms around it in proportion to
    closeness; the loss is the cross-entropy  -sum_i m_i log p_i(s, a)  of that projection m.
  - ``qr`` (QR-DQN, Dabney et al., 2018): ``algo.atoms`` quantiles theta_i(s, a) at the midpoints
    tau_i = (2i + 1) / 2N; Q(s, a) = mean_i theta_i. The target quantiles are r + gamma^k theta_j(s', a*),
    and each theta_i regresses on all of them by the quantile Huber loss
    sum_i mean_j |tau_i - 1{u_ij < 0}| L(u_ij),  u_ij = T theta_j - theta_i
    (L: Huber's with ``algo.loss=smooth_l1``, kappa = 1; the square with ``l2``).
  - ``none``: DQN's TD error, (y - Q(s, a)) through ``algo.loss``.
* **A dueling head** (``algo.dueling``, Wang et al., 2016): the network's outputs are a value stream
  V(s) and an advantage stream A(s, a), per atom, combined as  V + A - mean_a A  (so V is the mean
  over actions, and A says only how actions differ). The streams share the network's layers up to
  its last linear layer, so any network (``network=...``) can carry the head: it is asked for
  (actions + 1) x atoms outputs.
* **Prioritized replay** (``algo.prioritized``, Schaul et al., 2016; ``deeprl/run/replay_priorities.py``):
  a transition is replayed with probability proportional to p^alpha (``algo.priority_alpha``), p its
  last loss (new ones get the largest priority so far); each sample's loss is weighted by the
  importance weight  (N P(i))^-beta / max_j (N P(j))^-beta, beta rising linearly from
  ``algo.priority_beta`` to 1 over the budget, which removes the bias where learning settles.
* **Noisy nets** (``algo.noisy``, Fortunato et al., 2018; TorchRL's NoisyLinear): every linear layer
  of the network becomes w = mu + sigma * epsilon with learned mu and sigma and factorised Gaussian
  noise epsilon, resampled before each update. The collector acts greedily on the noisy network
  (one noise sample a batch, shared by the copies), evaluation on mu alone, and epsilon-greedy is
  off (``algo.eps_start=0``): the network learns how much to explore, state by state.

Reads top to bottom (its keys: ``deeprl/config/algos/rainbow.py``): the noisy layers, the three losses (each a function of tensors,
tested against a hand computation, C51's against TorchRL's DistributionalDQNLoss and QR-DQN's against
sb3-contrib's), then the update that weights them and hands back the priorities. The head that reads
the network's outputs as a distribution per action, dueling or not, is ``deeprl/nets/heads.py``;
the prioritized sampler is ``deeprl/run/replay_priorities.py``. Everything else is DQN's
(``deeprl/algos/dqn.py``) and the off-policy loop's.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import torch
from torch import nn
from torchrl.envs import ExplorationType, set_exploration_type
from torchrl.modules import NoisyLinear, reset_noise

from deeprl.algos.contract import Loss
from deeprl.algos.dqn import DQN, make_q_network
from deeprl.config import ConfigError
from deeprl.nets.heads import DistributionalQ
from deeprl.nets.masking import MASK, masked
from deeprl.run.replay_priorities import PRIORITY, ProportionalSampler

if TYPE_CHECKING:
    import torch
    from omegaconf import DictConfig
    from torch import nn

    from deeprl.nets.heads import DistributionalQ


# ---- noisy layers -----------------------------------------------------------------------------------

def with_noisy_layers(net: nn.Module, std: float) -> nn.Module:
    """``net`` with each of its ``torch.nn.Linear`` layers replaced by TorchRL's NoisyLinear of the same
    shape, freshly initialised, in place (convolutions stay: Rainbow's noise is in the fully connected
    layers)."""
    def noisy(layer: nn.Linear) -> NoisyLinear:
        return NoisyLinear(layer.in_features, layer.out_features, bias=layer.bias is not None,
                           device=layer.weight.device, std_init=std)

    if type(net) is nn.Linear:
        return noisy(net)
    replaced = 0
    for parent in list(net.modules()):
        for name, child in list(parent.named_children()):
            if type(child) is nn.Linear:
                setattr(parent, name, noisy(child))
                replaced += 1
    if not replaced:
        raise ConfigError(f"algo.noisy: expected a network with torch.nn.Linear layers to make noisy, got "
                          f"{type(net).__name__} with none (set algo.noisy=false)")
    return net


def pick(dist: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
    """``dist[b, action[b]]``: ``[batch, actions, atoms]`` -> ``[batch, atoms]``, ``action`` indices ``[batch]``."""
    return dist.gather(-2, action[:, None, None].expand(-1, 1, dist.shape[-1])).squeeze(-2)


# ---- the losses, per transition ------------------------------------------------------------------

def c51_projection(reward: torch.Tensor, discount: torch.Tensor, next_probs: torch.Tensor,
                   support: torch.Tensor) -> torch.Tensor:
    """m: atom z_j moved to r + discount * z_j (``discount`` = gamma^k (1 - terminated)), clipped to
    the support, its probability ``next_probs[:, j]`` split between the two atoms around it as
    (z_u - Tz)/dz and (Tz - z_l)/dz; ``[batch, atoms]``, each row summing to 1."""
    atoms, v_min, v_max = support.numel(), support[0], support[-1]
    tz = (reward + discount * support).clamp(v_min, v_max)
    b = ((tz - v_min) / (support[1] - v_min)).clamp(0, atoms - 1)  # where Tz falls, in atoms
    low, up = b.floor(), b.ceil()
    m = next_probs.new_zeros(next_probs.shape)
    m.scatter_add_(-1, low.long(), next_probs * (up - b + (up == low)))  # on an atom: all its mass there
    m.scatter_add_(-1, up.long(), next_probs * (b - low))
    return m


def c51_loss(logits: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """The cross-entropy  -sum_i m_i log p_i(s, a)  of the projected target ``m``, per transition."""
    return -(target * logits.log_softmax(-1)).sum(-1)


def quantile_loss(quantiles: torch.Tensor, target: torch.Tensor, regression) -> torch.Tensor:
    """sum_i mean_j |tau_i - 1{u_ij < 0}| L(u_ij), u_ij = target_j - theta_i, tau_i = (2i + 1) / 2N:
    the quantile regression loss of ``quantiles`` ``[batch, N]`` on ``target`` ``[batch, N']``, per
    transition (``regression(x, y)``: L(y - x) elementwise)."""
    n = quantiles.shape[-1]
    tau = (torch.arange(n, device=quantiles.device, dtype=quantiles.dtype) + 0.5) / n
    theta, target = quantiles.unsqueeze(-1), target.unsqueeze(-2)  # [batch, i, 1], [batch, 1, j]
    weight = (tau.unsqueeze(-1) - (target < theta).to(theta.dtype)).abs()  # below the quantile: 1 - tau
    return (weight * regression(theta, target)).mean(-1).sum(-1)


class Rainbow(DQN):


    def __init__(self, cfg: DictConfig, env, network=None):
        super().__init__(cfg, env, network)
        algo = self.algo
        self.sampler = (ProportionalSampler(algo.buffer_size, alpha=algo.priority_alpha, beta=algo.priority_beta)
                        if algo.prioritized else None)

    def build_q_network(self, cfg: DictConfig, env, network=None) -> DistributionalQ:
        algo = cfg.algo
        atoms = 1 if algo.distributional == "none" else algo.atoms
        net = make_q_network(cfg, env, network, per_action=atoms, shared=atoms if algo.dueling else 0)
        if algo.noisy:
            net = with_noisy_layers(net, algo.noisy_std)
        return DistributionalQ(net, env.action_spec_unbatched.space.n, atoms, algo.distributional, algo.dueling,
                               algo.v_min, algo.v_max)

    def replay_sampler(self):
        return self.sampler

    def set_progress(self, fraction: float) -> None:
        super().set_progress(fraction)
        if self.sampler is not None:  # beta -> 1: the importance weights correct fully by the end
            self.sampler.beta = self.algo.priority_beta + (1.0 - self.algo.priority_beta) * fraction

    def batch_scalars(self, data) -> dict:
        scalars = super().batch_scalars(data)
        if self.sampler is not None:
            scalars["train/priority_beta"] = self.sampler.beta
        if self.algo.noisy:  # how much the network still explores: its sigmas' mean size
            sigmas = [p.abs().mean() for n, p in self.q_network.named_parameters() if n.endswith("weight_sigma")]
            scalars["train/noisy_sigma"] = torch.stack(sigmas).mean().detach()
        return scalars

    def chosen_distribution(self, dist: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """The ``[batch, atoms]`` of the actions taken, one-hot or indices."""
        return (dist * action.unsqueeze(-1)).sum(-2) if self.one_hot else pick(dist, action)

    def bootstrap(self, batch) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """The targets' r ``[batch, 1]``, gamma^k (1 - terminated) ``[batch, 1]``, and the target network's
        output at (s', a*) ``[batch, atoms]``: a* = argmax_a Q(s', a) by the online network with
        Double DQN, by the target network without; a valid action of s' where the env masks them."""
        after = batch["next"]
        with torch.no_grad():
            chooser = self.q_network if self.algo.double_dqn else self.target_network
            best = masked(chooser(after["observation"]), after.get(MASK, None)).argmax(-1)
            next_dist = pick(self.target_network.distribution(after["observation"]), best)
            steps = batch.get("steps_to_next_obs", None)  # the n-step window's k, [batch]
            discount = self.algo.gamma if steps is None else self.algo.gamma ** steps.reshape(-1, 1).to(next_dist.dtype)
            discount = discount * (~after["terminated"]).to(next_dist.dtype)
            return after["reward"].to(next_dist.dtype), discount, next_dist

    def transition_losses(self, batch) -> tuple[torch.Tensor, torch.Tensor]:
        """Each transition's loss, and its new priority (the loss; |TD error| for ``none``)."""
        kind = self.algo.distributional
        if kind == "none":
            q_value = self.chosen(self.q_network(batch["observation"]), batch["action"])
            target = self.td_target(batch)
            return self.regression(q_value, target, self.algo.loss), (target - q_value).abs()
        online = self.chosen_distribution(self.q_network.distribution(batch["observation"]), batch["action"])
        reward, discount, next_dist = self.bootstrap(batch)
        if kind == "c51":
            loss = c51_loss(online, c51_projection(reward, discount, next_dist.softmax(-1), self.q_network.support))
        else:
            loss = quantile_loss(online, reward + discount * next_dist,
                                 lambda x, y: self.regression(x, y, self.algo.loss))
        return loss, loss

    def losses(self, batch) -> Loss:
        """The transitions' losses, weighted by prioritized replay's importance weights, mean over the
        minibatch. Each transition's new priority goes into ``batch``, where the sampler reads it back."""
        with set_exploration_type(ExplorationType.RANDOM):  # the noisy layers use their noise (not mu alone)
            per_transition, priority = self.transition_losses(batch)
        weight = batch.get("priority_weight", None)  # prioritized replay's importance weights
        loss_td = (per_transition if weight is None else per_transition * weight).mean()
        if self.sampler is not None:
            batch.set(PRIORITY, priority.detach())
        return Loss(loss_td, {"td": loss_td})

    def update(self, batch) -> dict:
        if self.algo.noisy:  # fresh noise for this update, in both networks
            self.q_network.apply(reset_noise)
            self.target_network.apply(reset_noise)
        return super().update(batch)  # DQN's: one step on the loss, the soft target's move
