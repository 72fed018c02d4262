"""An algorithm that lives outside deeprl: one-step Q-learning with a replay buffer, no target
network (docs/extending.md, "Adding an algorithm"). Its package declares it under the ``deeprl.algorithms``
entry point (``pyproject.toml`` beside this file), so after ``pip install -e .`` here,
``python -m deeprl.train algo=myq`` trains it from any directory, and ``deeprl.evaluate`` and
``resume=`` find it too.

The update regresses Q(s, a) on  r + gamma * max_a' Q(s', a')  (no bootstrap past a termination),
in plain torch, with no target network: a sketch of the seam, not a tuned learner.
"""

from __future__ import annotations

from dataclasses import dataclass

from deeprl.algos.contract import Loss, OffPolicyAlgorithm, OffPolicyConfig
from deeprl.config import FLOAT, INT, UNIT, key


@dataclass
class MyQConfig(OffPolicyConfig):
    lr: float = key(1e-3, FLOAT(0.0, low_open=True), "Adam step size")
    gamma: float = key(0.99, UNIT, "discount")
    eps_anneal_frames: int = key(10_000, INT(1), "frames over which epsilon falls from 1 to 0.05")


class MyQ(OffPolicyAlgorithm):
    name = "myq"
    Config = MyQConfig
    actions = ("discrete",)  # one Q-value per action: an env with continuous actions is refused before it is built
    terms = ("td",)  # the names of its loss terms: TensorBoard's loss/td

    def __init__(self, cfg, env, network=None):
        from tensordict.nn import TensorDictSequential
        from torchrl.modules import EGreedyModule, QValueActor

        from deeprl.nets import build_network

        super().__init__(cfg, env, network)
        spec = env.action_spec_unbatched
        obs_shape = env.observation_spec["observation"].shape[env.batch_dims:]
        self.q_net = build_network(cfg.network if network is None else network, obs_shape, spec.space.n, "Q-network")
        self.actor = QValueActor(self.q_net, in_keys=["observation"], spec=spec)
        self.exploration = EGreedyModule(spec, eps_init=1.0, eps_end=0.05, annealing_num_steps=cfg.algo.eps_anneal_frames)
        self.policy = TensorDictSequential(self.actor, self.exploration)  # what the collector runs
        self.optimizer = self.adam(self.q_net.parameters(), lr=cfg.algo.lr)

    def checkpoint_components(self):
        return {"q_network": self.actor, "optimizer": self.optimizer, "exploration": self.exploration}

    def behaviour_policy(self):
        return self.policy

    def eval_policy(self):
        return self.actor  # greedy: argmax_a Q(s, a)

    def collected(self, frames):
        self.exploration.step(frames)  # the loop calls this after each batch: epsilon anneals with the frames

    def losses(self, batch):
        import torch

        q, action, after = self.q_net(batch["observation"]), batch["action"], batch["next"]
        # Q(s, a) of the action taken: actions are one-hot (CartPole) or indices (the pixel games)
        taken = (q * action).sum(-1) if action.shape == q.shape else q.gather(-1, action.unsqueeze(-1)).squeeze(-1)
        with torch.no_grad():  # the TD target y = r + gamma (1 - terminated) max_a' Q(s', a')
            best_next = self.q_net(after["observation"]).max(-1).values
            target = after["reward"].squeeze(-1) + self.cfg.algo.gamma * (~after["terminated"]).squeeze(-1) * best_next
        loss_td = (target - taken).square().mean()
        return Loss(loss_td, {"td": loss_td})  # the total, its terms by name (here one), no diagnostics

    def update(self, batch):
        loss = self.losses(batch)
        return self.loss_scalars(loss, self.gradient_step(loss.total, max_grad_norm=10.0))
