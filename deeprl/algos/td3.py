"""Twin Delayed DDPG (TD3; Fujimoto et al., 2018) from TorchRL parts, for continuous actions.

A deterministic actor mu(s) (tanh into the action bounds) maximises Q_1(s, mu(s)). Three fixes
over DDPG: clipped double Q (the critics regress  r + gamma (1 - terminated) min_i Q_target,i(s',
a'),  the smaller of two estimates, against the max's overestimation), target policy smoothing
(a' = mu_target(s') + clip(noise, -c, c), so the target does not exploit a sharp peak of Q), and
delayed actor updates (the actor and the targets move every ``policy_delay`` critic steps, once the
critics have caught up). Exploration adds Gaussian noise to mu(s), projected into the bounds.
Noise scales are in units of the action's half-range, as in the paper's [-1, 1] actions.

Reads top to bottom: the keys, the actor and its exploration, the twin critics, TD3Loss, the two
optimizers, then the critic update and the delayed actor update.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from deeprl.algos.contract import OffPolicyAlgorithm, OffPolicyConfig
from deeprl.config import CHOICE, FLOAT, INT, UNIT, Rule, key

if TYPE_CHECKING:
    from omegaconf import DictConfig


@dataclass
class TD3Config(OffPolicyConfig):
    batch_size: int = key(256, INT(1), "transitions per gradient step")
    updates_per_batch: int = key(64, INT(1), "critic steps per collected batch (one per frame)")
    lr: float = key(1e-3, FLOAT(0.0, low_open=True), "Adam step size of the actor and the critics")
    gamma: float = key(0.99, UNIT, "discount")
    tau: float = key(0.005, FLOAT(0.0, 1.0, low_open=True), "Polyak rate of the target networks")
    policy_delay: int = key(2, INT(1), "critic steps per actor (and target) step")
    exploration_noise: float = key(0.1, FLOAT(0.0), "std of the Gaussian added to mu(s) while collecting")
    policy_noise: float = key(0.2, FLOAT(0.0), "std of the target policy's smoothing noise")
    noise_clip: float = key(0.5, FLOAT(0.0), "the smoothing noise is clipped to +-noise_clip")
    loss: str = key("l2", CHOICE("l2", "smooth_l1"), "the critics' regression loss")
    max_grad_norm: float | None = key(None, Rule("float_or_null", 0.0, low_open=True), "clip the gradient norm (null: no clipping)")


class TD3(OffPolicyAlgorithm):
    name = "td3"
    Config = TD3Config
    actions = ("continuous",)  # a deterministic actor and Q(s, a) critics

    def __init__(self, cfg: DictConfig, env, network=None):
        from tensordict.nn import TensorDictSequential
        from torchrl.modules import AdditiveGaussianModule
        from torchrl.objectives import SoftUpdate, TD3Loss

        from deeprl.config import resolve_device
        from deeprl.nets.continuous import continuous_spec, make_critic, make_tanh_actor
        from deeprl.run import make_adam

        super().__init__(cfg, env, network)
        algo = self.algo = cfg.algo
        spec = continuous_spec(env, self.name)
        half_range = float((spec.space.high - spec.space.low).mean()) / 2
        # ---- the deterministic actor, and Gaussian exploration around it --------------------
        self.actor = make_tanh_actor(cfg, env, network)
        self.exploration = AdditiveGaussianModule(spec, sigma_init=algo.exploration_noise, sigma_end=algo.exploration_noise,
                                                  std=half_range, device=resolve_device(cfg.device))
        self.policy = TensorDictSequential(self.actor, self.exploration)
        # ---- twin critics, target smoothing, targets for actor and critics -----------------
        self.loss_module = TD3Loss(self.actor, make_critic(cfg, env, network), action_spec=spec,
                                   policy_noise=algo.policy_noise * half_range, noise_clip=algo.noise_clip * half_range,
                                   loss_function=algo.loss, delay_actor=True, delay_qvalue=True)
        self.loss_module.make_value_estimator(gamma=algo.gamma)
        self.target_updater = SoftUpdate(self.loss_module, tau=algo.tau)
        self.update_delay = algo.policy_delay
        # Two optimizers: the critics step every update, the actor every policy_delay-th.
        self.optimizer = make_adam(self.loss_module.qvalue_network_params.values(True, True), lr=algo.lr)
        self.actor_optimizer = make_adam(self.loss_module.actor_network_params.values(True, True), lr=algo.lr)

    def checkpoint_components(self) -> dict:
        return {"actor": self.actor, "loss": self.loss_module,  # the critics and both targets
                "target_updater": self.target_updater, "optimizer": self.optimizer, "actor_optimizer": self.actor_optimizer}

    def eval_policy(self):
        return self.actor

    def eval_components(self) -> dict:
        return {"actor": self.actor}

    def update(self, batch) -> dict:
        loss, _ = self.loss_module.value_loss(batch)
        return {"loss/qvalue": loss.detach(), "train/grad_norm": self.gradient_step(loss, self.algo.max_grad_norm)}

    def delayed_update(self, batch) -> dict:
        loss, _ = self.loss_module.actor_loss(batch)
        self.actor_optimizer.zero_grad(set_to_none=True)
        loss.backward()
        self.actor_optimizer.step()
        self.target_updater.step()
        return {"loss/actor": loss.detach()}
