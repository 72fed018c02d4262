"""Deep Q-Network (Mnih et al., 2015): Q-learning with a neural network.

The TD target  y = r + gamma * max_a' Q_target(s', a')  is regressed by Q(s, a). Two ideas make
it stable: experience replay (learn from random minibatches of past transitions, not the
correlated latest ones) and a target network (a copy of Q that holds the target still, moved
softly by Polyak averaging or copied every few hundred steps). Double DQN picks a' with the
online network and values it with the target one, removing the max operator's upward bias.

Termination vs truncation: the TD target bootstraps through truncation (time limit, the
state still has a future) and not through termination (the episode really ended): it reads
("next", "terminated"), and the env keeps the two apart.

n-step returns (``algo.n_steps`` > 1, as in Rainbow): the replay buffer's windows (TorchRL's
MultiStepTransform) turn the reward into  r_t + gamma r_t+1 + ... + gamma^(k-1) r_t+k-1  and the
"next" entries into those of step t+k, k = n or fewer where the episode ends inside the window;
the target then discounts its bootstrap by gamma^k.

The decks' DQN, a frozen target copied periodically, the squared error and no Double DQN, is
``configs/deck/dqn.yaml`` (``+deck=dqn``).

Reads top to bottom (its keys: ``deeprl/config/algos/dqn.py``): the Q-network and its epsilon-greedy policy, n-step windows, the
target network, then the TD target, the loss and one update. The off-policy loop
(``deeprl/loops/off_policy.py``) collects, replays, evaluates and checkpoints.
"""

from __future__ import annotations

import copy
from typing import TYPE_CHECKING

import torch
from tensordict.nn import TensorDictSequential
from torchrl.data import Categorical
from torchrl.envs import MultiStepTransform
from torchrl.modules import EGreedyModule, QValueActor

from deeprl.algos.contract import Loss, OffPolicyAlgorithm
from deeprl.config import ConfigError, resolve_device
from deeprl.nets import build_network
from deeprl.nets.masking import MASK, has_action_mask, masked

if TYPE_CHECKING:
    from omegaconf import DictConfig

# Entries of a collected batch that the update never reads (the actor's outputs, the episode bookkeeping,
# the collector's trajectory ids): kept out of the replay buffer's memory and checkpoints.
NOT_REPLAYED = ("action_value", "chosen_action_value", "episode_reward", "step_count", "collector",
                ("next", "episode_reward"), ("next", "step_count"), ("next", "original_reward"))


def make_q_network(cfg: DictConfig, env, network=None, per_action: int = 1, shared: int = 0):
    """The Q-network (``network`` or ``cfg.network``), observation -> one Q-value per action: or
    ``per_action`` outputs for each action and ``shared`` more (Rainbow's atoms, its dueling value)."""
    obs_shape = env.observation_spec["observation"].shape[env.batch_dims :]
    action_spec = env.action_spec_unbatched
    if action_spec.domain != "discrete":
        raise ConfigError(f"env: dqn needs discrete actions; this env's are continuous ({type(action_spec).__name__} "
                          f"of shape {list(action_spec.shape)}): use sac, td3, ppo, a2c or reinforce")
    q_net = build_network(cfg.network if network is None else network, obs_shape,
                          action_spec.space.n * per_action + shared, "Q-network")
    return q_net.to(resolve_device(cfg.device))


def make_n_step(algo: DictConfig):
    """The replay buffer's n-step windows (``algo.n_steps`` > 1), stitched across batches per env
    copy: ``.inv(batch)`` returns the batch's steps n behind, their "next" entries from the
    window's last step. Only "done" cuts the windows; "terminated"/"truncated" are gathered with
    the observation, so a window that ends in a termination does not bootstrap (with TorchRL's
    default done_keys they would keep step t's flags and bootstrap from the terminal state)."""
    if algo.n_steps == 1:
        return None
    return MultiStepTransform(algo.n_steps, algo.gamma, done_key="done", done_keys=["done"])


class DQN(OffPolicyAlgorithm):
    terms = ("td",)
    masks_actions = True  # its greedy and epsilon-greedy actions, and the max of its targets, over valid actions


    def __init__(self, cfg: DictConfig, env, network=None):
        super().__init__(cfg, env, network)
        algo = self.algo = cfg.algo
        spec = env.action_spec_unbatched
        # ---- Q-network, its greedy actor and the epsilon-greedy behaviour policy ---------------
        self.q_network = self.build_q_network(cfg, env, network)
        self.one_hot = not isinstance(spec, Categorical)  # actions as one-hot vectors, or as indices
        mask = MASK if has_action_mask(env) else None  # an env's valid actions: never another taken, nor bootstrapped from
        self.actor = QValueActor(self.q_network, in_keys=["observation"], spec=spec, action_mask_key=mask)  # argmax_a Q(s, a)
        self.exploration = EGreedyModule(spec, eps_init=algo.eps_start, eps_end=algo.eps_end, action_mask_key=mask,
                                         annealing_num_steps=algo.eps_anneal_frames).to(resolve_device(cfg.device))
        self.policy = TensorDictSequential(self.actor, self.exploration)
        self.n_step = make_n_step(algo)  # None for 1-step targets
        # ---- the target network: a copy of Q, moved softly every update or copied every interval --
        self.target_network = copy.deepcopy(self.q_network).requires_grad_(False)
        if algo.target_update == "hard":
            self.update_delay = algo.target_update_interval  # the loop calls delayed_update that often
        # its step size decays to algo.lr_end with the budget (the family's set_progress): late, small steps
        # keep a solved policy from being unlearned when the buffer fills with only successful episodes.
        self.optimizer = self.adam(self.q_network.parameters(), lr=algo.lr)

    def build_q_network(self, cfg: DictConfig, env, network=None):
        """observation -> Q(s, .), one value per action (Rainbow's holds a distribution per action)."""
        return make_q_network(cfg, env, network)

    def checkpoint_components(self) -> dict:
        return {"q_network": self.actor, "target_network": self.target_network, "optimizer": self.optimizer,
                "exploration": self.exploration}  # epsilon

    def behaviour_policy(self):
        return self.policy

    def eval_policy(self):
        return self.actor

    def eval_components(self) -> dict:
        return {"q_network": self.actor}

    def collected(self, frames: int) -> None:
        self.exploration.step(frames)

    def replayable(self, data):
        ready = data if self.n_step is None else self.n_step.inv(data)  # n-step: the batch's steps n behind
        return None if ready is None else ready.reshape(-1).exclude(*NOT_REPLAYED)  # None until n steps are in

    def batch_scalars(self, data) -> dict:
        q_values = data.get("chosen_action_value", None)  # absent during random warm-up
        return {**super().batch_scalars(data), "train/epsilon": self.exploration.eps,
                "train/q_mean": q_values.mean() if q_values is not None else None}

    def chosen(self, q_values, action):
        """Q(s, a) of the actions taken, one-hot or indices."""
        if self.one_hot:
            return (q_values * action).sum(-1)
        return q_values.gather(-1, action.unsqueeze(-1)).squeeze(-1)

    def td_target(self, batch):
        """y = r + gamma^k (1 - terminated) Q_target(s', a'), a' = argmax_a Q(s', a) with Double DQN,
        argmax_a Q_target(s', a) without; k = 1, or the n-step window's length. With an action mask,
        a' is a valid action of s'."""
        after = batch["next"]
        mask = after.get(MASK, None)
        with torch.no_grad():
            next_q_target = masked(self.target_network(after["observation"]), mask)
            if self.algo.double_dqn:  # the online network picks a', the target network values it
                best = masked(self.q_network(after["observation"]), mask).argmax(-1, keepdim=True)
                next_value = next_q_target.gather(-1, best).squeeze(-1)
            else:
                next_value = next_q_target.max(-1).values
            steps = batch.get("steps_to_next_obs", None)  # the n-step window's k
            discount = self.algo.gamma if steps is None else self.algo.gamma ** steps.squeeze(-1)
            not_terminated = (~after["terminated"]).squeeze(-1).to(next_value.dtype)
            return after["reward"].squeeze(-1) + discount * not_terminated * next_value

    def losses(self, batch) -> Loss:
        """The TD error's loss, mean over the minibatch: (y - Q(s, a))^2, or Huber's (``algo.loss``)."""
        q_value = self.chosen(self.q_network(batch["observation"]), batch["action"])
        loss_td = self.regression(q_value, self.td_target(batch), self.algo.loss).mean()
        return Loss(loss_td, {"td": loss_td})

    def update(self, batch) -> dict:
        loss = self.losses(batch)
        grad_norm = self.gradient_step(loss.total, self.algo.max_grad_norm)
        if self.algo.target_update == "soft":
            self.polyak(self.target_network, self.q_network, self.algo.tau)
        return self.loss_scalars(loss, grad_norm)

    def delayed_update(self, batch) -> dict:
        """Every ``target_update_interval`` updates (``target_update=hard``): copy Q into the target."""
        self.target_network.load_state_dict(self.q_network.state_dict())
        return {}
