"""Soft Actor-Critic (Haarnoja et al., 2018) from TorchRL parts, for continuous actions.

The actor is a Gaussian squashed by tanh into the action bounds; it maximises
E[ min_i Q_i(s, a) - alpha log pi(a|s) ], the return plus the policy's entropy weighted by the
temperature alpha. Twin Q-networks regress  r + gamma (1 - terminated) (min_i Q_target,i(s', a')
- alpha log pi(a'|s')),  a' ~ pi(.|s'), with target networks moved by Polyak averaging. alpha is
learnt too, toward a target entropy (-action_dim by default): it grows while the policy is more
certain than that and shrinks while it is less. Truncation bootstraps, termination does not.

Reads top to bottom: the keys, the actor and the twin critics, SACLoss with its target networks,
one optimizer over actor, critics and temperature, then one update. The off-policy loop
(``deeprl/loops/off_policy.py``) collects, replays, evaluates and checkpoints, as for DQN.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from deeprl.algos.contract import OffPolicyAlgorithm, OffPolicyConfig
from deeprl.config import CHOICE, FLOAT, INT, MAYBE_FLOAT, UNIT, Rule, key

if TYPE_CHECKING:
    from omegaconf import DictConfig


@dataclass
class SACConfig(OffPolicyConfig):
    frames_per_batch: int = key(64, INT(1), "frames collected between rounds of gradient steps")
    updates_per_batch: int = key(64, INT(1), "gradient steps per collected batch (one per frame: SAC's usual ratio)")
    batch_size: int = key(256, INT(1), "transitions per gradient step")
    lr: float = key(3e-4, FLOAT(0.0, low_open=True), "Adam step size of the actor and the critics")
    alpha_lr: float = key(3e-4, FLOAT(0.0, low_open=True), "Adam step size of the temperature")
    gamma: float = key(0.99, UNIT, "discount")
    tau: float = key(0.005, FLOAT(0.0, 1.0, low_open=True), "Polyak rate of the target critics")
    alpha_init: float = key(1.0, FLOAT(0.0, low_open=True), "the temperature at the start")
    target_entropy: float | None = key(None, MAYBE_FLOAT, "the entropy alpha steers toward (null: -action_dim)")
    loss: str = key("l2", CHOICE("l2", "smooth_l1"), "the critics' regression loss")
    max_grad_norm: float | None = key(None, Rule("float_or_null", 0.0, low_open=True), "clip the gradient norm (null: no clipping)")


class SAC(OffPolicyAlgorithm):
    name = "sac"
    Config = SACConfig
    actions = ("continuous",)  # a Gaussian actor and Q(s, a) critics

    def __init__(self, cfg: DictConfig, env, network=None):
        from torchrl.objectives import SACLoss, SoftUpdate

        from deeprl.nets.continuous import continuous_spec, make_critic, make_tanh_normal_actor
        from deeprl.run import make_adam

        super().__init__(cfg, env, network)
        algo = self.algo = cfg.algo
        spec = continuous_spec(env, self.name)
        # ---- the squashed-Gaussian actor explores by sampling; evaluation takes its mode ----
        self.actor = make_tanh_normal_actor(cfg, env, network)
        self.policy = self.actor
        # ---- twin critics (SACLoss stacks two copies) and their Polyak-averaged targets ------
        self.loss_module = SACLoss(
            self.actor,
            make_critic(cfg, env, network),
            num_qvalue_nets=2,
            loss_function=algo.loss,
            alpha_init=algo.alpha_init,
            target_entropy="auto" if algo.target_entropy is None else algo.target_entropy,
            action_spec=spec,
            delay_qvalue=True,
        )
        self.loss_module.make_value_estimator(gamma=algo.gamma)
        self.target_updater = SoftUpdate(self.loss_module, tau=algo.tau)
        networks = [p for name, p in self.loss_module.named_parameters() if name != "log_alpha"]
        self.optimizer = make_adam([{"params": networks, "lr": algo.lr},
                                    {"params": [self.loss_module.log_alpha], "lr": algo.alpha_lr}], lr=algo.lr)

    def checkpoint_components(self) -> dict:
        return {"actor": self.actor, "loss": self.loss_module,  # the critics, their targets and log(alpha)
                "target_updater": self.target_updater, "optimizer": self.optimizer}

    def eval_policy(self):
        return self.actor

    def eval_components(self) -> dict:
        return {"actor": self.actor}

    def update(self, batch) -> dict:
        out = self.loss_module(batch)
        grad_norm = self.gradient_step(out["loss_actor"] + out["loss_qvalue"] + out["loss_alpha"], self.algo.max_grad_norm)
        self.target_updater.step()
        return {"loss/actor": out["loss_actor"].detach(), "loss/qvalue": out["loss_qvalue"].detach(),
                "loss/alpha": out["loss_alpha"].detach(), "train/alpha": out["alpha"].detach(),
                "train/entropy": out["entropy"].detach(), "train/grad_norm": grad_norm}
