"""Networks for continuous actions, from TorchRL parts: the squashed-Gaussian actor (SAC), the
deterministic tanh actor (TD3) and the critic Q(s, a).

The seam, continuous (docs/extending.md, "Custom networks"):

* an actor network is built as ``Net(obs_shape=..., num_outputs=...)`` like every network: its
  ``forward(obs)`` returns ``[batch, 2 * action_dim]`` for a Gaussian (mean, then the log-std's
  pre-image through TorchRL's ``NormalParamExtractor``) and ``[batch, action_dim]`` for TD3;
* a critic is built as ``Critic(obs_shape=..., action_dim=..., num_outputs=1)`` and its
  ``forward(observation, action)`` returns ``[batch, 1]``. :class:`QCritic` (the default)
  concatenates the two into deeprl's MLP.

Wrong output shapes are refused at start with the same one line as the other seams.
"""

from __future__ import annotations

import inspect
from typing import Any, Sequence

import torch
from omegaconf import DictConfig
from tensordict.nn import InteractionType, NormalParamExtractor, TensorDictModule, TensorDictSequential
from torch import nn
from torchrl.envs import ExplorationType, set_exploration_type
from torchrl.modules import ProbabilisticActor, TanhModule, TanhNormal, ValueOperator

from deeprl.config import ConfigError, resolve_device
from deeprl.nets import MLP, OneBatchDim, build_network, role_spec


class QCritic(nn.Module):
    """Q(s, a): the observation (flattened) and the action concatenated into deeprl's MLP (its keys:
    ``network.hidden_sizes``, ``activation``, ``layer_norm``)."""

    def __init__(self, obs_shape: Sequence[int], action_dim: int, num_outputs: int = 1,
                 hidden_sizes: Sequence[int] = (256, 256), activation: str = "relu", layer_norm: bool = False):
        super().__init__()
        width = int(torch.Size(obs_shape).numel())
        self.obs_ndim = len(obs_shape)
        self.mlp = MLP((width + action_dim,), num_outputs, hidden_sizes, activation, layer_norm)

    def forward(self, observation: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        flat = observation.float().flatten(start_dim=observation.ndim - self.obs_ndim)
        return self.mlp(torch.cat([flat, action.float()], -1))


class _TwoInputs(nn.Module):
    """Holds a critic to ``[batch, ...]`` inputs whatever leading dims the caller has (the replay
    buffer's samples are ``[batch]``, TorchRL's losses may add a Q-network dim in front)."""

    def __init__(self, net: nn.Module, obs_ndim: int):
        super().__init__()
        self.net, self.obs_ndim = net, obs_ndim

    def forward(self, observation: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        lead = observation.shape[: observation.ndim - self.obs_ndim]
        if len(lead) == 1:
            return self.net(observation, action)
        out = self.net(observation.reshape(-1, *observation.shape[len(lead):]), action.reshape(-1, action.shape[-1]))
        return out.reshape(*lead, *out.shape[1:])


def _actor_and_critic_specs(cfg: DictConfig, network) -> tuple[Any, Any]:
    """(actor spec, critic spec): ``{"actor": ..., "critic": ...}``, one actor spec, or the config.
    The critic is :class:`QCritic` unless given, with the MLP's keys where the network is deeprl's MLP
    (a network given for the actor alone is an actor: it takes no action)."""
    if isinstance(network, dict) and ("actor" in network or "critic" in network):
        actor, critic = role_spec(cfg, network, "actor"), role_spec(cfg, network, "critic")
    else:
        actor = cfg.network if network is None else network
        critic = cfg.network if network is None and _is_mlp(cfg.network) else {"_target_": "deeprl.nets.MLP"}
    if _is_mlp(critic):
        critic = {**{k: v for k, v in dict(critic).items() if k != "_python_api_"}, "_target_": "deeprl.nets.continuous.QCritic"}
    return actor, critic


def _is_mlp(spec) -> bool:
    return isinstance(spec, (dict, DictConfig)) and spec.get("_target_") == "deeprl.nets.MLP"


def build_critic(spec, obs_shape: Sequence[int], action_dim: int, device) -> nn.Module:
    """The critic from a module, a factory or a config node, called as ``(obs_shape=, action_dim=,
    num_outputs=1)``; its output on a probe batch must be ``[batch, 1]``."""
    if isinstance(spec, nn.Module):
        net = spec
    else:
        kwargs = dict(spec) if isinstance(spec, (dict, DictConfig)) else {}
        factory = spec if callable(spec) else None
        if factory is None:
            from hydra.utils import get_object

            factory = get_object(kwargs.pop("_target_"))
        try:
            net = factory(obs_shape=tuple(obs_shape), action_dim=action_dim, num_outputs=1, **kwargs)
        except TypeError as err:
            raise ConfigError(f"network: the critic must accept (obs_shape, action_dim, num_outputs, ...): {err}") from None
    if len(inspect.signature(net.forward).parameters) != 2:
        raise ConfigError("network: the critic's forward must take (observation, action)")
    net = net.to(device)
    with torch.no_grad():
        out = net(torch.zeros(2, *obs_shape, device=device), torch.zeros(2, action_dim, device=device))
    if not isinstance(out, torch.Tensor) or list(out.shape) != [2, 1]:
        actual = list(out.shape) if isinstance(out, torch.Tensor) else type(out).__name__
        raise ConfigError(f"network: critic output shape: expected [2, 1] (batch, 1 output) for observations "
                          f"[2, {', '.join(map(str, obs_shape))}] and actions [2, {action_dim}], got {actual}")
    return net


def continuous_spec(env, algo_name: str):
    """The env's unbatched action spec, which must be bounded and continuous (else one line)."""
    spec = env.action_spec_unbatched
    if spec.domain != "continuous" or not hasattr(spec, "space") or not hasattr(spec.space, "low"):
        raise ConfigError(f"env: {algo_name} needs continuous, bounded actions; this env's are {type(spec).__name__} "
                          f"(discrete: use dqn, ppo, a2c or reinforce)")
    return spec


def make_critic(cfg: DictConfig, env, network=None) -> ValueOperator:
    """Q(s, a) as a TorchRL ValueOperator reading ("observation", "action") and writing "state_action_value"."""
    device = resolve_device(cfg.device)
    obs_shape = env.observation_spec["observation"].shape[env.batch_dims:]
    action_dim = env.action_spec_unbatched.shape[-1]
    net = build_critic(_actor_and_critic_specs(cfg, network)[1], obs_shape, action_dim, device)
    return ValueOperator(_TwoInputs(net, len(obs_shape)), in_keys=["observation", "action"]).to(device)


def q_values(critics: Sequence[ValueOperator], observation: torch.Tensor, action: torch.Tensor,
             detached: bool = False) -> torch.Tensor:
    """``[critics, batch]``: each critic's Q(s, a). ``detached`` reads them with their parameters cut
    from the graph (an actor's loss then moves the actor and not the critics, under one optimizer)."""
    values = []
    for critic in critics:
        net = critic.module  # (observation, action) -> Q, [batch, 1]
        if detached:
            params = {name: p.detach() for name, p in net.named_parameters()}
            values.append(torch.func.functional_call(net, params, (observation, action)))
        else:
            values.append(net(observation, action))
    return torch.stack(values).squeeze(-1)


@torch.no_grad()
def check_finite_actions(actor, env) -> None:
    """Refuse an actor whose action on the env's zero observation is NaN or infinite (torch's
    distributions refuse NaN parameters with an error of their own: the same line)."""
    probe = env.fake_tensordict().select("observation")
    try:
        with set_exploration_type(ExplorationType.DETERMINISTIC):
            action = actor(probe)["action"]
        finite = bool(torch.isfinite(action).all())
    except ValueError:
        finite = False
    if not finite:
        raise ConfigError("network: the actor network's actions are not finite (NaN or inf) for observations of "
                          f"zeros, shape {list(probe['observation'].shape)}")


def make_tanh_normal_actor(cfg: DictConfig, env, network=None) -> ProbabilisticActor:
    """SAC's actor: the network's mean and scale through a Gaussian squashed by tanh into the
    action bounds (TorchRL's TanhNormal, whose log-probability includes the tanh correction)."""
    device = resolve_device(cfg.device)
    spec = env.action_spec_unbatched
    obs_shape = env.observation_spec["observation"].shape[env.batch_dims:]
    action_dim = spec.shape[-1]
    net = build_network(_actor_and_critic_specs(cfg, network)[0], obs_shape, 2 * action_dim, "actor network")
    body = nn.Sequential(OneBatchDim(net, len(obs_shape)), NormalParamExtractor())
    actor = ProbabilisticActor(
        TensorDictModule(body, in_keys=["observation"], out_keys=["loc", "scale"]),
        in_keys=["loc", "scale"],
        distribution_class=TanhNormal,
        distribution_kwargs={"low": spec.space.low.to(device), "high": spec.space.high.to(device)},
        default_interaction_type=InteractionType.RANDOM,
        spec=spec,
    ).to(device)
    check_finite_actions(actor, env)
    return actor


def make_tanh_actor(cfg: DictConfig, env, network=None) -> TensorDictSequential:
    """TD3's deterministic actor: the network's output through tanh, scaled into the action bounds."""
    device = resolve_device(cfg.device)
    spec = env.action_spec_unbatched
    obs_shape = env.observation_spec["observation"].shape[env.batch_dims:]
    net = build_network(_actor_and_critic_specs(cfg, network)[0], obs_shape, spec.shape[-1], "actor network")
    actor = TensorDictSequential(
        TensorDictModule(OneBatchDim(net, len(obs_shape)), in_keys=["observation"], out_keys=["param"]),
        TanhModule(in_keys=["param"], out_keys=["action"], spec=spec),
    ).to(device)
    check_finite_actions(actor, env)
    return actor
