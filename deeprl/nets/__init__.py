"""Networks and the custom-network contract.

The contract (the one seam for custom networks, see docs/extending.md, "Custom networks"):

* construction: ``Net(obs_shape=tuple_of_ints, num_outputs=int, **your_kwargs)``;
  for DQN ``num_outputs`` is the number of actions.
* ``forward(obs)`` takes a float tensor ``[batch, *obs_shape]`` and returns
  ``[batch, num_outputs]`` (for DQN: one Q-value per action).

You can hand deeprl a ``torch.nn.Module`` instance, a factory called as above (a class
or any callable), or from the CLI a Hydra ``network._target_=pkg.module.Class``.
"""

from __future__ import annotations

import inspect
import logging
import math
from typing import Any, Callable, Sequence

import torch
from hydra.utils import get_object
from torch import nn

from deeprl.config import ConfigError, Rule

POSITIVE_INTS = Rule("int_list")

ACTIVATIONS: dict[str, type[nn.Module]] = {  # deeprl.config.MLP_RULES lists the same names
    "relu": nn.ReLU,
    "tanh": nn.Tanh,
    "elu": nn.ELU,
    "gelu": nn.GELU,
    "silu": nn.SiLU,
}


class MLP(nn.Module):
    """Flatten the observation, then ``hidden_sizes`` fully connected layers, then a linear head;
    with ``layer_norm``, each hidden layer's pre-activations are layer-normalised (PQN's network)."""

    def __init__(
        self,
        obs_shape: Sequence[int],
        num_outputs: int,
        hidden_sizes: Sequence[int] = (256, 256),
        activation: str = "relu",
        layer_norm: bool = False,
    ):
        super().__init__()
        if not POSITIVE_INTS.ok(list(hidden_sizes)):
            raise ConfigError(f"network.hidden_sizes: expected {POSITIVE_INTS.describe()}, got {list(hidden_sizes)}")
        if activation not in ACTIVATIONS:
            raise ConfigError(
                f"network.activation: expected one of {sorted(ACTIVATIONS)}, got {activation!r}"
            )
        layers: list[nn.Module] = [nn.Flatten(start_dim=-len(obs_shape))] if obs_shape else []
        width = math.prod(obs_shape)
        for hidden in hidden_sizes:
            layers += [nn.Linear(width, int(hidden)), *([nn.LayerNorm(int(hidden))] if layer_norm else []),
                       ACTIVATIONS[activation]()]
            width = int(hidden)
        layers.append(nn.Linear(width, num_outputs))
        self.layers = nn.Sequential(*layers)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.layers(obs.float())


class MinAtarCNN(nn.Module):
    """MinAtar's network (Young & Tian, 2019): one 3x3 convolution with 16 channels, then a
    hidden layer of 128 units, for ``[C, 10, 10]`` grids of 0/1 channels; with ``layer_norm``, the
    convolution's and the hidden layer's outputs are layer-normalised before their ReLU (PQN's network)."""

    def __init__(self, obs_shape: Sequence[int], num_outputs: int, channels: int = 16, hidden: int = 128,
                 layer_norm: bool = False):
        super().__init__()
        if len(obs_shape) != 3:
            raise ConfigError(f"network: minatar_cnn needs [channels, height, width] observations, got {list(obs_shape)}")
        C, H, W = obs_shape
        norm = (lambda *shape: [nn.LayerNorm(list(shape))]) if layer_norm else (lambda *shape: [])  # noqa: E731
        self.conv = nn.Sequential(nn.Conv2d(C, channels, 3, stride=1), *norm(channels, H - 2, W - 2), nn.ReLU(), nn.Flatten())
        self.head = nn.Sequential(nn.Linear(channels * (H - 2) * (W - 2), hidden), *norm(hidden), nn.ReLU(),
                                  nn.Linear(hidden, num_outputs))

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.head(self.conv(obs.float()))


def nature_convolutions(channels: int) -> nn.Sequential:
    """The Nature DQN network's convolutions (Mnih et al., 2015), flattened: 32 8x8/4, 64 4x4/2, 64 3x3/1."""
    return nn.Sequential(nn.Conv2d(channels, 32, 8, stride=4), nn.ReLU(), nn.Conv2d(32, 64, 4, stride=2), nn.ReLU(),
                         nn.Conv2d(64, 64, 3, stride=1), nn.ReLU(), nn.Flatten())


class NatureCNN(nn.Module):
    """The Nature DQN network (Mnih et al., 2015): 32 8x8/4, 64 4x4/2, 64 3x3/1 convolutions, 512
    hidden units; for stacked 84x84 frames (uint8 0-255 scaled to [0, 1])."""

    def __init__(self, obs_shape: Sequence[int], num_outputs: int, hidden: int = 512, scale: float = 1 / 255):
        super().__init__()
        if len(obs_shape) != 3:
            raise ConfigError(f"network: nature_cnn needs [channels, height, width] observations, got {list(obs_shape)}")
        C, H, W = obs_shape
        if H < 36 or W < 36:  # the three convolutions need at least 36x36 pixels
            raise ConfigError(f"network: nature_cnn needs frames of at least 36x36 pixels (e.g. 84x84 Atari), "
                              f"got {H}x{W}; use network=minatar_cnn")
        self.scale = scale
        self.conv = nature_convolutions(C)
        with torch.no_grad():
            width = self.conv(torch.zeros(1, C, H, W)).shape[-1]
        self.head = nn.Sequential(nn.Linear(width, hidden), nn.ReLU(), nn.Linear(hidden, num_outputs))

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        x = obs.float() * self.scale if obs.dtype == torch.uint8 else obs.float()
        return self.head(self.conv(x))


class ImageAndVector(nn.Module):
    """A ``Dict`` observation's image part through a CNN and its other parts beside it, as SB3's
    MultiInputPolicy reads them. The observation comes as one vector
    (:class:`deeprl.envs.gym_env.VectorAndMask`): the image's H x W x C numbers first, in Gymnasium's
    order, then the other parts flattened. The image, scaled from 0-255 to [0, 1], goes through the
    Nature CNN's three convolutions from 36 pixels a side on (their strides need them) and MinAtar's
    one 3x3 convolution below; its features and the other parts, concatenated, through ``hidden``
    ReLU units to the head."""

    def __init__(self, obs_shape: Sequence[int], num_outputs: int, image_shape: Sequence[int] | None = None,
                 hidden: int = 256, scale: float = 1 / 255):
        super().__init__()
        if image_shape is None or len(image_shape) != 3 or not all(int(n) >= 1 for n in image_shape):
            raise ConfigError(f"network.image_shape: expected the image part's [height, width, channels], got "
                              f"{None if image_shape is None else list(image_shape)}")
        H, W, C = (int(n) for n in image_shape)
        if len(obs_shape) != 1 or obs_shape[0] < H * W * C:
            raise ConfigError(f"network: image_and_vector needs one vector observation holding the {H}x{W}x{C} image "
                              f"first, got {list(obs_shape)}")
        if min(H, W) < 3:  # MinAtar's 3x3 convolution needs 3 pixels a side
            raise ConfigError(f"network.image_shape: expected an image of at least 3x3 pixels, got {H}x{W}")
        self.image_shape, self.pixels, self.scale = (H, W, C), H * W * C, scale
        if min(H, W) >= 36:
            self.conv = nature_convolutions(C)
        else:
            self.conv = nn.Sequential(nn.Conv2d(C, 16, 3, stride=1), nn.ReLU(), nn.Flatten())
        with torch.no_grad():
            width = self.conv(torch.zeros(1, C, H, W)).shape[-1]
        self.head = nn.Sequential(nn.Linear(width + obs_shape[0] - self.pixels, hidden), nn.ReLU(), nn.Linear(hidden, num_outputs))

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        obs = obs.float()
        image = obs[:, : self.pixels].reshape(-1, *self.image_shape).permute(0, 3, 1, 2) * self.scale  # N, C, H, W
        return self.head(torch.cat([self.conv(image), obs[:, self.pixels:]], dim=-1))


class OneBatchDim(nn.Module):
    """Holds a network to the contract's ``[batch, *obs_shape]`` input whatever leading dims the
    caller has (TorchRL's value estimators feed ``[envs, time, *obs_shape]``)."""

    def __init__(self, net: nn.Module, obs_ndim: int):
        super().__init__()
        self.net, self.obs_ndim = net, obs_ndim

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        lead = obs.shape[: obs.ndim - self.obs_ndim]
        if len(lead) == 1:
            return self.net(obs)
        out = self.net(obs.reshape(-1, *obs.shape[obs.ndim - self.obs_ndim:]))
        return out.reshape(*lead, *out.shape[1:])


NetworkSpec = nn.Module | Callable[..., nn.Module] | dict | None


def role_spec(cfg, network, role: str):
    """The spec of ``role`` ("actor", "critic"): the user's ``{"actor": ..., "critic": ...}`` entry,
    else the run's config (for a Python-API dict, the composed network it recorded for that role)."""
    if isinstance(network, dict) and role in network:
        return network[role]
    recorded = cfg.network.get(role) if cfg.network.get("_python_api_") else None
    return cfg.network if recorded is None else recorded


def check_network_spec(spec: Any) -> None:
    """Refuse, with a TypeError naming ``network``, what is not a network spec: a module, a class or
    factory, a config node, or ``{"actor": ..., "critic": ...}`` of those (or None)."""
    parts = spec.values() if isinstance(spec, dict) and spec.keys() <= {"actor", "critic"} else [spec]
    for part in parts:
        if not (part is None or isinstance(part, (nn.Module, dict)) or callable(part)):
            raise TypeError(
                "network: expected a torch.nn.Module, a class or factory called as (obs_shape=..., num_outputs=...), "
                f"or {{'actor': ..., 'critic': ...}} of those, got {part!r} ({type(part).__name__})"
            )


def _accepted(factory: Callable, kwargs: dict) -> tuple[dict, list[str]]:
    """Split kwargs into those ``factory`` accepts and those it does not (unless it takes **kwargs)."""
    try:
        params = inspect.signature(factory).parameters
    except (TypeError, ValueError):
        return kwargs, []
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values()):
        return kwargs, []
    keep = {k: v for k, v in kwargs.items() if k in params}
    return keep, sorted(set(kwargs) - set(keep))


def build_network(spec: NetworkSpec, obs_shape: Sequence[int], num_outputs: int, role: str) -> nn.Module:
    """Build the network for ``role`` (e.g. "Q-network") from a module, a factory or a config node.

    A config node is ``{"_target_": "pkg.Class", **kwargs}``. Keys the target does not take
    (such as the default MLP's ``hidden_sizes`` after ``network._target_=...`` on the CLI)
    are dropped with a note rather than crashing the constructor.
    """
    obs_shape = tuple(int(s) for s in obs_shape)
    if isinstance(spec, nn.Module):
        net = spec
    else:
        factory, kwargs = _factory(spec)
        try:
            net = factory(obs_shape=obs_shape, num_outputs=num_outputs, **kwargs)
        except ConfigError:
            raise
        except TypeError as err:
            raise ConfigError(
                f"network: {getattr(factory, '__name__', factory)} must accept "
                f"(obs_shape, num_outputs, ...): {err}"
            ) from None
        if not isinstance(net, nn.Module):
            raise ConfigError(f"network: the factory must return a torch.nn.Module, got {type(net).__name__}")
    check_output_shape(net, obs_shape, num_outputs, role)
    return net


def _factory(spec) -> tuple[Callable, dict]:
    """(the callable that builds the network, its keyword arguments) from a factory or a config node."""
    if spec is None:
        return MLP, {}
    if callable(spec):
        return spec, {}
    kwargs = dict(spec)
    target = kwargs.pop("_target_", None)
    if not target:
        raise ConfigError("network._target_: expected a class or function path, got nothing")
    hydra_log = logging.getLogger("hydra.utils")  # get_object logs its failure (three lines) before raising it
    quiet, hydra_log.disabled = hydra_log.disabled, True
    try:
        factory = get_object(target)
    except Exception as err:  # Hydra wraps import errors in its own types
        cause = _root_cause(err)
        where = ("; the module must be importable from here (the current directory or PYTHONPATH: examples/ "
                 "imports from the repository root)") if cause.startswith("ModuleNotFoundError") else ""
        raise ConfigError(f"network._target_: cannot import {target!r} ({cause}){where}") from None
    finally:
        hydra_log.disabled = quiet
    if not callable(factory):
        raise ConfigError(f"network._target_: {target!r} is not a class or function")
    kwargs, dropped = _accepted(factory, kwargs)
    # What network._target_=... leaves behind of the default network's keys is dropped with a
    # note; any other key the target does not take is a mistake (a typo), refused.
    leftover = {p for net in (MLP, MinAtarCNN, NatureCNN) for p in inspect.signature(net).parameters}
    unknown = [k for k in dropped if k not in leftover]
    if unknown:
        takes = [p for p in inspect.signature(factory).parameters if p not in ("obs_shape", "num_outputs")]
        raise ConfigError(f"network.{unknown[0]}: {target} takes no {unknown[0]!r}; it takes {', '.join(takes) or 'nothing'}")
    if dropped:
        print(f"deeprl: note: network: {target} takes no {', '.join(dropped)}; ignored")
    return factory, kwargs


def check_output_shape(net: nn.Module, obs_shape: Sequence[int], num_outputs: int, role: str) -> None:
    """Refuse a network whose output is not ``[batch, num_outputs]`` before any training happens."""
    batch = 2
    device = next((p.device for p in net.parameters()), torch.device("cpu"))
    probe = torch.zeros(batch, *obs_shape, device=device)
    with torch.no_grad():
        try:
            out = net(probe)
        except Exception as err:
            raise ConfigError(
                f"network: {role} failed on an observation batch of shape {list(probe.shape)}: {err}"
            ) from None
    expected = [batch, num_outputs]
    actual = list(out.shape) if isinstance(out, torch.Tensor) else type(out).__name__
    if actual != expected:
        raise ConfigError(
            f"network: {role} output shape: expected {expected} (batch, {num_outputs} outputs) "
            f"for observations {list(probe.shape)}, got {actual}"
        )


def _root_cause(err: BaseException) -> str:
    while err.__cause__ is not None:
        err = err.__cause__
    return f"{type(err).__name__}: {err}"


def network_config(spec: Any, composed: dict | None = None) -> dict | None:
    """A config node describing a Python-API network, so a run's config says what was used; of
    ``{"actor": ..., "critic": ...}`` the role left out is the ``composed`` config's network."""
    if spec is None:
        return None
    if isinstance(spec, dict):  # {"actor": ..., "critic": ...} for the actor-critic agents
        roles = {role: composed for role in ("actor", "critic") if composed is not None}
        return {"_python_api_": True, **roles, **{role: network_config(part) for role, part in spec.items()}}
    obj = type(spec) if isinstance(spec, nn.Module) else spec
    name = f"{getattr(obj, '__module__', '?')}.{getattr(obj, '__qualname__', repr(obj))}"
    return {"_target_": name, "_python_api_": True}


__all__ = ["ImageAndVector", "MLP", "MinAtarCNN", "NatureCNN", "OneBatchDim", "build_network", "check_network_spec", "check_output_shape",
           "network_config", "role_spec", "ACTIVATIONS"]
