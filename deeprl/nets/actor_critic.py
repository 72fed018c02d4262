"""The policy-gradient family's actor and critic from TorchRL parts: a stochastic policy (logits ->
categorical distribution) and a state-value critic, on separate torsos or one shared torso, the
greedy policy read off the logits, and the advantage estimators (GAE, TD(1)).

Termination vs truncation: the value estimators bootstrap from ``("next", "state_value")`` unless
``("next", "terminated")``; a time-limit truncation keeps its bootstrap (the env keeps the true last
observation), and ``("next", "done")`` only cuts the trajectory.
"""

from __future__ import annotations

from typing import Any

import torch
from omegaconf import DictConfig
from tensordict.nn import TensorDictModule, TensorDictSequential
from torch import nn
from torchrl.data import Categorical as CategoricalSpec
from torchrl.modules import OneHotCategorical, ProbabilisticActor, ValueOperator
from torchrl.objectives.value import GAE, TD1Estimator

from deeprl.config import ConfigError, resolve_device
from deeprl.nets import ACTIVATIONS, OneBatchDim, build_network, role_spec


class ZeroValue(nn.Module):
    """V(s) = 0: a policy gradient without a baseline (the advantage is the return itself)."""

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return obs.new_zeros(obs.shape[:-1] + (1,))


def _distribution(name: str, action_spec):
    one_hot = not isinstance(action_spec, CategoricalSpec)
    if name == "auto":
        name = "one_hot_categorical" if one_hot else "categorical"
    if name == "categorical":
        if one_hot:
            raise ConfigError("algo.distribution: 'categorical' needs index actions; this env's actions are one-hot (use auto)")
        return torch.distributions.Categorical
    if name == "one_hot_categorical":
        if not one_hot:
            raise ConfigError("algo.distribution: 'one_hot_categorical' needs one-hot actions; this env's are indices (use auto)")
        return OneHotCategorical
    raise ConfigError(f"algo.distribution: expected auto, categorical or one_hot_categorical, got {name!r}")


class _Head(nn.Module):
    """A shared torso's features -> activation -> linear head."""

    def __init__(self, torso: nn.Module, features: int, outputs: int, activation: str):
        super().__init__()
        self.torso, self.act, self.head = torso, ACTIVATIONS[activation](), nn.Linear(features, outputs)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.head(self.act(self.torso(obs)))


def orthogonal_init(net: nn.Module, output_gain: float) -> None:
    """PPO's customary initialisation (Engstrom et al. 2020, "implementation matters"): orthogonal
    weights with gain sqrt(2) and zero biases for every hidden Linear/Conv2d, and ``output_gain`` for
    the last Linear (0.01 for the policy, so the first policy is near uniform; 1 for the critic)."""
    layers = [m for m in net.modules() if isinstance(m, (nn.Linear, nn.Conv2d))]
    for i, layer in enumerate(layers):
        last = i == len(layers) - 1 and isinstance(layer, nn.Linear)
        nn.init.orthogonal_(layer.weight, gain=output_gain if last else 2 ** 0.5)
        if layer.bias is not None:
            nn.init.zeros_(layer.bias)


def _network_specs(cfg: DictConfig, network) -> tuple[Any, Any]:
    """(actor spec, critic spec): a dict {"actor": ..., "critic": ...}, one spec for both, or the config."""
    if isinstance(network, dict) and ("actor" in network or "critic" in network):
        return role_spec(cfg, network, "actor"), role_spec(cfg, network, "critic")
    spec = cfg.network if network is None else network
    if isinstance(spec, nn.Module):
        raise ConfigError("network: an actor-critic needs two networks; pass a class or factory, or "
                          "{'actor': module, 'critic': module}")
    return spec, spec


def make_actor_critic(cfg: DictConfig, env, network=None) -> tuple[ProbabilisticActor, ValueOperator]:
    """The stochastic policy (logits -> distribution over actions) and the state-value critic.

    Separate torsos by default (``network`` built twice: ``num_outputs`` = actions, then 1);
    with ``algo.shared_torso`` one torso with ``algo.torso_features`` outputs feeds two heads.
    """
    algo = cfg.algo
    device = resolve_device(cfg.device)
    obs_shape = env.observation_spec["observation"].shape[env.batch_dims:]
    action_spec = env.action_spec_unbatched
    if action_spec.domain != "discrete":
        raise ConfigError(f"env: {algo.name} here takes discrete actions only; this env's are continuous "
                          f"({type(action_spec).__name__} of shape {list(action_spec.shape)}): use sac or td3")
    num_actions = action_spec.space.n
    actor_spec, critic_spec = _network_specs(cfg, network)
    if algo.shared_torso:
        torso = build_network(actor_spec, obs_shape, algo.torso_features, "shared torso")
        activation = cfg.network.get("activation", "tanh") if isinstance(cfg.network, DictConfig) else "tanh"
        policy_net = _Head(torso, algo.torso_features, num_actions, activation)
        value_net = _Head(torso, algo.torso_features, 1, activation)
    else:
        policy_net = build_network(actor_spec, obs_shape, num_actions, "actor network")
        value_net = build_network(critic_spec, obs_shape, 1, "critic network")
    if algo.init == "orthogonal":
        for net, gain in ((value_net, 1.0), (policy_net, 0.01)):
            orthogonal_init(net, gain)
    policy_net, value_net = OneBatchDim(policy_net, len(obs_shape)), OneBatchDim(value_net, len(obs_shape))
    actor = ProbabilisticActor(
        TensorDictModule(policy_net, in_keys=["observation"], out_keys=["logits"]),
        in_keys=["logits"],
        distribution_class=_distribution(algo.distribution, action_spec),
        return_log_prob=True,  # the behaviour log-probabilities PPO's ratio needs
        spec=action_spec,
    ).to(device)
    critic = ValueOperator(value_net, in_keys=["observation"]).to(device)
    return actor, critic


def greedy_policy(actor: ProbabilisticActor, action_spec) -> TensorDictSequential:
    """The actor's most probable action, read off its logits without building the distribution
    (what ``ProbabilisticActor`` returns in deterministic mode, at a fraction of the cost): the
    evaluation loop's policy, where each step's overhead is the price."""
    logits_module = actor[0]  # observation -> logits
    one_hot = not isinstance(action_spec, CategoricalSpec)

    def most_probable(logits: torch.Tensor) -> torch.Tensor:
        best = logits.argmax(-1)
        action = nn.functional.one_hot(best, logits.shape[-1]) if one_hot else best
        return action.to(action_spec.dtype)

    return TensorDictSequential(logits_module, TensorDictModule(most_probable, in_keys=["logits"], out_keys=["action"]))


def advantage_estimator(algo: DictConfig, critic: ValueOperator, kind: str):
    """TorchRL's estimator of advantages and value targets: ``gae`` (GAE(lambda)) or ``nstep``
    (TD(1): discounted rewards to the end of the episode or of the rollout, bootstrapped from
    V there). Both bootstrap through truncation and the rollout's end, never through termination."""
    if kind == "gae":
        return GAE(gamma=algo.gamma, lmbda=algo.gae_lambda, value_network=critic, average_gae=False)
    return TD1Estimator(gamma=algo.gamma, value_network=critic)
