"""What an env's spaces let each algorithm do, read off the TorchRL specs of an env built from outside
deeprl's registry (``env=gym``): the kind of its actions and the shape of its observations, or one
line naming the space and the algorithms that take it.

deeprl's own envs declare their action kind in their registration (``deeprl.config.envs``), and
validation refuses a mismatch before anything is built; an env that declares none is checked here,
as it is built and before the run directory is taken."""

from __future__ import annotations

import torch
from torchrl.data import Binary, Bounded, Categorical, MultiCategorical, MultiOneHot, OneHot

from deeprl.config import ConfigError
from deeprl.nets.masking import MASK


def described(spec) -> str:
    """A TorchRL spec as Gymnasium names the space it came from."""
    shape = tuple(spec.shape[1:])  # less the copies' axis
    if isinstance(spec, (MultiOneHot, MultiCategorical)):
        return f"MultiDiscrete({list(getattr(spec, 'nvec', shape))})"
    if isinstance(spec, Binary):
        return f"MultiBinary({shape[-1]})"
    if isinstance(spec, (OneHot, Categorical)):
        return f"Discrete({spec.space.n})"
    if isinstance(spec, Bounded) and spec.domain == "discrete":  # GymWrapper's MultiDiscrete: integers in [0, n)
        return f"MultiDiscrete({(spec.space.high[0] - spec.space.low[0] + 1).tolist()})"
    if isinstance(spec, Bounded):
        low, high = spec.space.low.flatten()[0].item(), spec.space.high.flatten()[0].item()
        return f"Box({low:g}, {high:g}, {shape}, {str(spec.dtype).removeprefix('torch.')})"
    return f"Box(-inf, inf, {shape}, {str(spec.dtype).removeprefix('torch.')})"


def action_kind_of(spec) -> str | None:
    """``"discrete"`` (Discrete), ``"continuous"`` (a Box with finite bounds), ``"multi_discrete"``
    (MultiDiscrete, as GymWrapper gives it: integers from 0), or None: a space no algorithm here takes."""
    if isinstance(spec, (MultiOneHot, MultiCategorical, Binary)):
        return None
    if isinstance(spec, Bounded) and spec.domain == "discrete":
        return "multi_discrete" if bool((spec.space.low == 0).all()) else None
    if isinstance(spec, (OneHot, Categorical)):
        return "discrete"
    if isinstance(spec, Bounded) and spec.domain == "continuous":
        bounds = torch.cat([spec.space.low.flatten(), spec.space.high.flatten()])
        return "continuous" if bool(torch.isfinite(bounds).all()) else None
    return None


def check_spaces(env, what: str, algo: str, takes: tuple[str, ...], others: dict[str, tuple[str, ...]],
                 maskers: tuple[str, ...] = ()) -> None:
    """Refuse, in one line, an env (``what``: its name in the line) whose action space ``algo`` (taking
    ``takes``: "discrete", "continuous") does not take, naming the algorithms that do (``others``: each
    deep algorithm's kinds), whose observation is not one array (a Dict that reached here), or that
    masks its actions where ``algo`` is not one of the ``maskers``. The shape of the observation is
    the network's to take (an MLP flattens it; a CNN takes C x H x W and says so otherwise)."""
    observation = env.observation_spec.get("observation", None)
    if observation is None:
        keys = ", ".join(str(k) for k in env.observation_spec.keys() if k not in ("episode_reward", "step_count"))
        raise ConfigError(f"env: {what}'s observation is a Dict ({keys}); deeprl's networks take one vector observation "
                          "here: flatten it in env.make's factory (gymnasium.wrappers.FlattenObservation)")
    space = described(env.action_spec)
    kind = action_kind_of(env.action_spec)
    if kind is None:
        bounded = "bound it in env.make's factory (gymnasium.wrappers.ClipAction, RescaleAction)"
        raise ConfigError(f"env: {what}'s action space is {space}, which no algorithm here takes"
                          f"{'; ' + bounded if space.startswith('Box(-inf') else ''}")
    if kind not in takes:
        fits = sorted(name for name, kinds in others.items() if kind in kinds)
        raise ConfigError(f"env: {algo} needs {' or '.join(k.replace('_', ' ') for k in takes)} actions; {what}'s "
                          f"action space is {space}: use {', '.join(fits)}")
    if MASK in env.observation_spec.keys() and algo not in maskers:
        raise ConfigError(f"env: {what} masks its actions (action_mask), and {algo} would take masked ones: use "
                          f"{', '.join(sorted(maskers))}")


__all__ = ["action_kind_of", "check_spaces", "described"]
