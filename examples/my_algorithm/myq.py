"""An algorithm that lives outside deeprl: one-step Q-learning with a replay buffer, no target
network (docs/extending.md, "Adding an algorithm"). Its package declares it under the ``deeprl.algorithms``
entry point (``pyproject.toml`` beside this file), so after ``pip install -e .`` here,
``python -m deeprl.train algo=myq`` trains it from any directory, and ``deeprl.evaluate`` and
``resume=`` find it too.

The update, Q(s, a) <- r + gamma * max_a' Q(s', a') (zero past a termination), is TorchRL's
``DQNLoss`` without a delayed copy: a sketch of the seam, not a tuned learner.
"""

from __future__ import annotations

from dataclasses import dataclass

from deeprl.algos.contract import OffPolicyAlgorithm, OffPolicyConfig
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

    def __init__(self, cfg, env, network=None):
        from tensordict.nn import TensorDictSequential
        from torchrl.modules import EGreedyModule, QValueActor
        from torchrl.objectives import DQNLoss

        from deeprl.nets import build_network
        from deeprl.run import make_adam

        super().__init__(cfg, env, network)
        spec = env.action_spec_unbatched
        obs_shape = env.observation_spec["observation"].shape[env.batch_dims:]
        q_net = build_network(cfg.network if network is None else network, obs_shape, spec.space.n, "Q-network")
        self.actor = QValueActor(q_net, in_keys=["observation"], spec=spec)
        self.exploration = EGreedyModule(spec, eps_init=1.0, eps_end=0.05, annealing_num_steps=cfg.algo.eps_anneal_frames)
        self.policy = TensorDictSequential(self.actor, self.exploration)  # what the collector runs
        self.loss_module = DQNLoss(self.actor, delay_value=False, action_space=spec)
        self.loss_module.make_value_estimator(gamma=cfg.algo.gamma)
        self.optimizer = make_adam(self.loss_module.parameters(), lr=cfg.algo.lr)

    def checkpoint_components(self):
        return {"q_network": self.actor, "optimizer": self.optimizer, "exploration": self.exploration}

    def eval_policy(self):
        return self.actor  # greedy: argmax_a Q(s, a)

    def collected(self, frames):
        self.exploration.step(frames)  # the loop calls this after each batch: epsilon anneals with the frames

    def update(self, batch):
        loss = self.loss_module(batch)["loss"]
        return {"loss/td": loss.detach(), "train/grad_norm": self.gradient_step(loss, max_grad_norm=10.0)}
