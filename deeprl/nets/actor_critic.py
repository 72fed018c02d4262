"""The policy-gradient family's actor and critic from TorchRL parts: a stochastic policy (logits ->
categorical distribution for discrete actions; mean and std -> Gaussian for continuous ones) and a
state-value critic, on separate torsos or one shared torso, and the greedy policy read off the
distribution's parameters. The returns and advantages they learn from are in
``deeprl/algos/policy_gradient.py``.
"""

from __future__ import annotations

from typing import Any

import torch
from omegaconf import DictConfig
from tensordict.nn import AddStateIndependentNormalScale, NormalParamExtractor, TensorDictModule, TensorDictSequential
from torch import nn
from torchrl.data import Categorical as CategoricalSpec
from torchrl.modules import (
    IndependentNormal,
    MaskedCategorical,
    MaskedOneHotCategorical,
    OneHotCategorical,
    ProbabilisticActor,
    TanhNormal,
    ValueOperator,
)

from deeprl.config import ConfigError, resolve_device
from deeprl.nets import ACTIVATIONS, MLP, OneBatchDim, build_network, role_spec
from deeprl.nets.continuous import check_finite_actions
from deeprl.nets.masking import MASK, has_action_mask, masked

GSDE_FEATURES = "gsde_features"  # phi(s), the last hidden features gSDE's noise is drawn on (log_std=gsde)


def categorical(name: str, action_spec, mask: bool = False):
    """The discrete policy's distribution over ``action_spec``'s actions (indices or one-hot): ``name`` is
    ``algo.distribution`` (``auto`` picks the one that fits the spec); ``mask``: its masked form, where
    the env gives an action mask (:mod:`deeprl.nets.masking`)."""
    one_hot = not isinstance(action_spec, CategoricalSpec)
    if name == "auto":
        name = "one_hot_categorical" if one_hot else "categorical"
    if name in GAUSSIANS:
        raise ConfigError(f"algo.distribution: {name!r} needs continuous actions; this env's are discrete "
                          f"({type(action_spec).__name__}): use auto, categorical or one_hot_categorical")
    if name == "categorical":
        if one_hot:
            raise ConfigError("algo.distribution: 'categorical' needs index actions; this env's are one-hot (use auto)")
        return MaskedCategorical if mask else torch.distributions.Categorical
    if not one_hot:
        raise ConfigError("algo.distribution: 'one_hot_categorical' needs one-hot actions; this env's are indices (use auto)")
    return MaskedOneHotCategorical if mask else OneHotCategorical


class FactorisedCategorical(torch.distributions.Distribution):
    """A policy over a MultiDiscrete space's actions: one categorical per sub-action, independent
    given the state, their logits side by side in the network's output (``nvec`` of them each).
    pi(a|s) = prod_i pi_i(a_i|s): log pi is the sum of the sub-actions' log-probabilities, and the
    entropy the sum of theirs. TorchRL has no distribution of a MultiDiscrete action's indices."""

    arg_constraints: dict = {}

    def __init__(self, logits: torch.Tensor, nvec: tuple[int, ...]):
        self.nvec = tuple(int(n) for n in nvec)
        self.parts = [torch.distributions.Categorical(logits=part) for part in logits.split(self.nvec, -1)]
        super().__init__(batch_shape=logits.shape[:-1], event_shape=torch.Size([len(self.nvec)]), validate_args=False)

    def sample(self, sample_shape=torch.Size()) -> torch.Tensor:
        return torch.stack([part.sample(sample_shape) for part in self.parts], -1)

    def log_prob(self, action: torch.Tensor) -> torch.Tensor:
        return sum(part.log_prob(a) for part, a in zip(self.parts, action.unbind(-1)))

    def entropy(self) -> torch.Tensor:
        return sum(part.entropy() for part in self.parts)

    @property
    def mode(self) -> torch.Tensor:
        """Each sub-action's most probable value (TorchRL's deterministic action)."""
        return torch.stack([part.logits.argmax(-1) for part in self.parts], -1)

    deterministic_sample = mode


def nvec_of(action_spec) -> tuple[int, ...]:
    """The sub-actions' sizes of a MultiDiscrete action spec (GymWrapper's BoundedDiscrete, from 0)."""
    return tuple(int(n) for n in (action_spec.space.high - action_spec.space.low + 1).reshape(-1))


# A Gaussian policy's two forms (algo.distribution): ``tanh_normal`` squashes the Gaussian into the
# bounds (every sample is a valid action; its log-probability carries the tanh correction), as
# TorchRL's continuous PPO examples do; ``normal`` is SB3's default: an unsquashed Gaussian whose
# samples are clipped to the bounds on their way to the env (make_envs), the unclipped sample
# being what the loss scores.
GAUSSIANS = ("tanh_normal", "normal")


def gaussian_form(algo: DictConfig) -> str:
    """``algo.distribution`` on continuous actions, where ``log_std=gsde`` makes auto SB3's unsquashed ``normal``."""
    return "normal" if algo.get("log_std") == "gsde" else algo.get("distribution", "auto")


def _gaussian(name: str, action_spec, device) -> tuple[type, dict]:
    """(distribution class, its keyword arguments) of the continuous policy over ``action_spec``."""
    if name in ("categorical", "one_hot_categorical"):
        raise ConfigError(f"algo.distribution: {name!r} needs discrete actions; this env's are continuous "
                          f"({type(action_spec).__name__} of shape {list(action_spec.shape)}): use auto, tanh_normal "
                          "or normal")
    if name == "normal":
        return IndependentNormal, {"tanh_loc": False}
    low, high = action_bounds(action_spec)
    return TanhNormal, {"low": low.to(device), "high": high.to(device), "tanh_loc": False}


def action_bounds(action_spec) -> tuple[torch.Tensor, torch.Tensor]:
    """(low, high) of a bounded continuous action spec; one line for an unbounded one."""
    space = getattr(action_spec, "space", None)
    if not hasattr(space, "low"):
        raise ConfigError(f"env: a Gaussian policy here needs bounded actions; this env's are "
                          f"{type(action_spec).__name__} without bounds")
    return space.low, space.high


def _scale_module(algo: DictConfig, action_dim: int) -> tuple[list[nn.Module], int]:
    """(the modules that turn the network's output into (loc, scale), the network's outputs).

    ``state_independent``: the network gives the mean, and a learned vector gives log std (TorchRL's
    AddStateIndependentNormalScale; ``log_std_init`` 0: exp(0) = 1 at the start, as in SB3 and CleanRL).
    ``state_dependent``: the network gives the mean, then log std (NormalParamExtractor, exp).
    ``gsde``: none here; :func:`split_last_layer` splits the network for :class:`StateDependentNoise`."""
    if algo.log_std == "state_independent":
        return [AddStateIndependentNormalScale(action_dim, scale_mapping="exp", scale_lb=1e-6,
                                               init_value=algo.log_std_init)], action_dim
    if algo.log_std == "gsde":
        return [], action_dim
    return [NormalParamExtractor(scale_mapping="exp", scale_lb=1e-6)], 2 * action_dim


class StateDependentNoise(nn.Module):
    """gSDE's Gaussian (Raffin et al., 2022, "Smooth exploration for robotic reinforcement learning";
    SB3's ``use_sde``), from the policy network's last hidden features phi(s): the mean through the
    network's own last layer, the std through a learned matrix of log stds, one per (feature, action):

        mu(s) = W_mu phi(s) + b,    sigma_k(s)^2 = sum_j phi_j(s)^2 exp(log_std_jk)^2

    phi is detached in sigma, as SB3's default (learn_features=False): the std does not move the features.
    Returns (loc, scale, phi); :class:`StateDependentExploration` draws the actions from phi while collecting."""

    def __init__(self, head: nn.Linear, log_std_init: float):
        super().__init__()
        self.head = head  # phi -> mu, one output per action
        self.log_std = nn.Parameter(torch.full((head.in_features, head.out_features), float(log_std_init)))

    def forward(self, phi: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        features = phi.detach()
        variance = features.pow(2) @ self.log_std.exp().pow(2)
        return self.head(phi), (variance + 1e-6).sqrt(), features  # SB3's epsilon under the root


class StateDependentExploration(nn.Module):
    """gSDE's exploration while collecting: a = mu(s) + phi(s) E, with a noise matrix E_jk ~ N(0,
    exp(log_std_jk)^2) per env copy, drawn at the first step after each :meth:`redraw` (the algorithm
    redraws between rollouts: SB3's default sde_sample_freq of -1). Within a rollout the noise is a
    smooth function of the state, not a fresh draw at every step, so the car of MountainCarContinuous
    pushes one way for as long as it moves one way. Given phi(s), a is Normal(mu(s), sigma(s)): its
    log-probability is that Gaussian's, what PPO's ratio compares. (TorchRL's gSDEModule draws its
    noise at each reset, from a primer transform, not per rollout.)"""

    def __init__(self, noise: StateDependentNoise):
        super().__init__()
        self.noise, self.matrix = noise, None

    def redraw(self) -> None:
        self.matrix = None

    def forward(self, loc: torch.Tensor, scale: torch.Tensor, phi: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        if self.matrix is None or self.matrix.shape[:-2] != phi.shape[:-1]:
            std = self.noise.log_std.detach().exp()
            self.matrix = torch.randn((*phi.shape[:-1], *std.shape), device=std.device) * std
        action = loc + (phi.unsqueeze(-2) @ self.matrix).squeeze(-2)
        return action, IndependentNormal(loc, scale, tanh_loc=False).log_prob(action)


class _AsFloat(nn.Module):
    """The default MLP's cast of its input (an integer observation), kept when its last layer is split off."""

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return obs.float()


def split_last_layer(net: nn.Module, action_dim: int) -> tuple[nn.Module, nn.Linear]:
    """(the network up to its last layer, that last layer): gSDE's features phi and the mean's head.
    The default MLP, an ``nn.Sequential`` ending in ``nn.Linear`` and a shared torso's head split; any
    other network is refused in one line (where its features are is not knowable from outside)."""
    if isinstance(net, MLP):
        layers = list(net.layers)
        return nn.Sequential(_AsFloat(), *layers[:-1]), layers[-1]
    if isinstance(net, _Head):
        return nn.Sequential(net.torso, net.act), net.head
    if isinstance(net, nn.Sequential) and isinstance(net[-1], nn.Linear) and net[-1].out_features == action_dim:
        return net[:-1], net[-1]
    raise ConfigError(f"algo.log_std: gsde reads the policy network's last hidden features; expected deeprl's MLP or an "
                      f"nn.Sequential ending in nn.Linear, got {type(net).__name__}")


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


def network_specs(cfg: DictConfig, network) -> tuple[Any, Any]:
    """(actor spec, critic spec): a dict {"actor": ..., "critic": ...}, one spec for both, or the config."""
    if isinstance(network, dict) and ("actor" in network or "critic" in network):
        return role_spec(cfg, network, "actor"), role_spec(cfg, network, "critic")
    spec = cfg.network if network is None else network
    if isinstance(spec, nn.Module):
        raise ConfigError("network: an actor-critic needs two networks; pass a class or factory, or "
                          "{'actor': module, 'critic': module}")
    return spec, spec


def policy_parts(cfg: DictConfig, action_spec, device, mask: bool = False) -> tuple[int, list[nn.Module], list[str], type, dict]:
    """What the policy network feeds: (its outputs, modules after it, the keys they write, the
    distribution class, its keyword arguments), for a discrete or a continuous ``action_spec``
    (``mask``: a discrete one's env gives an action mask)."""
    algo = cfg.algo
    if action_spec.domain == "discrete" and not hasattr(action_spec.space, "n"):  # MultiDiscrete: a BoundedDiscrete
        if algo.distribution != "auto" or mask:
            raise ConfigError(f"algo.distribution: a MultiDiscrete action space takes auto (a factorised categorical) "
                              f"without an action mask, got {algo.distribution!r}{' with a mask' if mask else ''}")
        nvec = nvec_of(action_spec)
        return sum(nvec), [], ["logits"], FactorisedCategorical, {"nvec": nvec}
    if action_spec.domain == "discrete":
        return action_spec.space.n, [], ["logits"], categorical(algo.distribution, action_spec, mask), {}
    dist, kwargs = _gaussian(gaussian_form(algo), action_spec, device)
    after, outputs = _scale_module(algo, action_spec.shape[-1])
    return outputs, after, ["loc", "scale"], dist, kwargs


def _torsos(cfg: DictConfig, network, obs_shape, policy_outputs: int) -> tuple[nn.Module, nn.Module]:
    """(policy network, value network): separate torsos, or one shared torso with two heads."""
    algo = cfg.algo
    actor_spec, critic_spec = network_specs(cfg, network)
    if not algo.shared_torso:
        return (build_network(actor_spec, obs_shape, policy_outputs, "actor network"),
                build_network(critic_spec, obs_shape, 1, "critic network"))
    torso = build_network(actor_spec, obs_shape, algo.torso_features, "shared torso")
    activation = cfg.network.get("activation", "tanh") if isinstance(cfg.network, DictConfig) else "tanh"
    return (_Head(torso, algo.torso_features, policy_outputs, activation),
            _Head(torso, algo.torso_features, 1, activation))


def make_actor_critic(cfg: DictConfig, env, network=None) -> tuple[ProbabilisticActor, ValueOperator]:
    """The stochastic policy and the state-value critic.

    Discrete actions: the network's logits -> a categorical distribution. Continuous actions: the
    network's mean (and log std with ``algo.log_std=state_dependent``) -> a Gaussian, squashed into
    the bounds (``tanh_normal``, what ``auto`` picks) or not (``normal``).
    Separate torsos by default (``network`` built twice: ``num_outputs`` = the policy's outputs,
    then 1); with ``algo.shared_torso`` one torso with ``algo.torso_features`` outputs feeds two heads.
    """
    device = resolve_device(cfg.device)
    obs_shape = env.observation_spec["observation"].shape[env.batch_dims:]
    action_spec = env.action_spec_unbatched
    mask = has_action_mask(env)
    outputs, after, param_keys, distribution, distribution_kwargs = policy_parts(cfg, action_spec, device, mask)
    policy_net, value_net = _torsos(cfg, network, obs_shape, outputs)
    if cfg.algo.init == "orthogonal":
        for net, gain in ((value_net, 1.0), (policy_net, 0.01)):
            orthogonal_init(net, gain)
    if action_spec.domain == "continuous" and cfg.algo.log_std == "gsde":  # the mean's layer on phi, and the std's matrix
        features, head = split_last_layer(policy_net, action_spec.shape[-1])
        policy_net = nn.Sequential(OneBatchDim(features, len(obs_shape)), StateDependentNoise(head, cfg.algo.log_std_init))
        written = [*param_keys, GSDE_FEATURES]
    else:
        policy_net, written = nn.Sequential(OneBatchDim(policy_net, len(obs_shape)), *after), param_keys
    value_net = OneBatchDim(value_net, len(obs_shape))
    actor = ProbabilisticActor(
        TensorDictModule(policy_net, in_keys=["observation"], out_keys=written),
        in_keys={**{k: k for k in param_keys}, **({"mask": MASK} if mask else {})},  # the distribution's arguments
        distribution_class=distribution,
        distribution_kwargs=distribution_kwargs,
        return_log_prob=True,  # the behaviour log-probabilities PPO's ratio needs
        spec=action_spec,
    ).to(device)
    critic = ValueOperator(value_net, in_keys=["observation"]).to(device)
    if action_spec.domain == "continuous":
        check_finite_actions(actor, env)
    return actor, critic


def exploring_policy(actor: ProbabilisticActor) -> TensorDictSequential:
    """What the collector runs with ``log_std=gsde``: the actor's parameters, then gSDE's exploration
    (:class:`StateDependentExploration`, the last module)."""
    params = actor[0]
    explore = StateDependentExploration(params.module[-1])
    return TensorDictSequential(params, TensorDictModule(explore, in_keys=["loc", "scale", GSDE_FEATURES],
                                                         out_keys=["action", "action_log_prob"]))


def greedy_policy(actor: ProbabilisticActor, action_spec) -> TensorDictSequential:
    """The policy's deterministic action, computed from the distribution's parameters without
    building the distribution (what ``ProbabilisticActor`` returns in deterministic mode, at a
    fraction of the cost): the evaluation loop's policy, where each step's overhead is the price.

    Discrete: the most probable action. ``tanh_normal``: the squashed mean. ``normal``: the mean,
    clipped to the bounds (what the env would receive)."""
    params = actor[0]  # observation -> logits, or loc and scale
    if action_spec.domain == "continuous":
        low, high = (bound.to(next(actor.parameters()).device) for bound in action_bounds(action_spec))
        if actor[-1].distribution_class is TanhNormal:
            def deterministic(loc: torch.Tensor) -> torch.Tensor:
                return low + (high - low) * (torch.tanh(loc) + 1) / 2
        else:
            def deterministic(loc: torch.Tensor) -> torch.Tensor:
                return torch.maximum(torch.minimum(loc, high), low)
        return TensorDictSequential(params, TensorDictModule(deterministic, in_keys=["loc"], out_keys=["action"]))
    if not hasattr(action_spec.space, "n"):  # MultiDiscrete: each sub-action's most probable value
        nvec = nvec_of(action_spec)

        def each_most_probable(logits: torch.Tensor) -> torch.Tensor:
            return torch.stack([part.argmax(-1) for part in logits.split(nvec, -1)], -1).to(action_spec.dtype)

        return TensorDictSequential(params, TensorDictModule(each_most_probable, in_keys=["logits"], out_keys=["action"]))
    one_hot = not isinstance(action_spec, CategoricalSpec)

    def most_probable(logits: torch.Tensor, mask: torch.Tensor | None = None) -> torch.Tensor:
        best = masked(logits, mask).argmax(-1)  # the most probable valid action, where the env masks them
        action = nn.functional.one_hot(best, logits.shape[-1]) if one_hot else best
        return action.to(action_spec.dtype)

    reads = ["logits", MASK] if MASK in actor.in_keys else ["logits"]  # the actor reads the env's mask
    return TensorDictSequential(params, TensorDictModule(most_probable, in_keys=reads, out_keys=["action"]))
