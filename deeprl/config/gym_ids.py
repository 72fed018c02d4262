"""``env=gym``'s keys against Gymnasium: the id in its registry (with the closest ids when it is not
there), the modules that register more ids, the user's own env factory, and the keys its spec fills.

Here, in the config layer, so that a bad id is one line before torch is imported. Gymnasium itself
is imported on the first call (a quarter of a second), not with the config layer."""

from __future__ import annotations

import difflib
import importlib
import importlib.util
from typing import Any, Callable

from omegaconf import DictConfig, open_dict

from deeprl.config.keys import ConfigError, error_line

# The envs deeprl.learn was given as Python objects (a class, a factory, an instance), by the env.make
# path recorded for them: a run built in this process finds them here before importing anything.
PYTHON_ENVS: dict[str, Callable[..., Any]] = {}


def import_modules(imports: str | None) -> None:
    """Import each module of ``env.imports`` (comma-separated): each registers its envs with Gymnasium."""
    for module in (m.strip() for m in (imports or "").split(",") if m.strip()):
        try:
            importlib.import_module(module)
        except Exception as err:  # ModuleNotFoundError, or the module's own error as it registers
            raise ConfigError(f"env.imports: cannot import {module!r} ({error_line(err)}); is its package installed?") from None


def factory(path: str, key: str = "env.make", what: str = "function, a factory that returns a gymnasium.Env") -> Callable[..., Any]:
    """The callable ``env.make`` (or ``key``) names: ``module:function`` or ``module:Class`` (a dotted
    name after the colon reaches a nested one), or an env :func:`deeprl.learn` was given in this process."""
    if path in PYTHON_ENVS:
        return PYTHON_ENVS[path]
    module, sep, name = path.partition(":")
    if not sep or not module or not name:
        raise ConfigError(f"{key}: expected module:{what}, got {path!r}")
    try:
        target = importlib.import_module(module)
    except Exception as err:
        raise ConfigError(f"{key}: cannot import {module!r} ({error_line(err)})") from None
    for part in name.split("."):
        if not hasattr(target, part):
            raise ConfigError(f"{key}: {module!r} has no {name!r}")
        target = getattr(target, part)
    if not callable(target):
        raise ConfigError(f"{key}: expected module:{what}, got {path!r}, a {type(target).__name__}")
    return target


def wrapper_classes(wrappers: str | None) -> list[Callable[..., Any]]:
    """The classes ``env.wrappers`` names (comma-separated ``module:Class``), innermost first."""
    paths = [w.strip() for w in (wrappers or "").split(",") if w.strip()]
    return [factory(path, "env.wrappers", "Class, a Gymnasium wrapper") for path in paths]


def is_image_space(space) -> bool:
    """Whether a Gymnasium space is an image as Gymnasium's envs draw them: H x W x C ``uint8`` (C: 1, 3 or 4)."""
    import gymnasium as gym
    import numpy as np

    return (isinstance(space, gym.spaces.Box) and len(space.shape) == 3 and space.dtype == np.uint8
            and space.shape[-1] in (1, 3, 4))


def spec_of(env_id: str):
    """Gymnasium's spec of ``env_id``, or one line naming the closest registered ids."""
    import gymnasium as gym

    try:
        return gym.spec(env_id)
    except gym.error.Error as err:
        ids = {registered.lower(): registered for registered in gym.registry}  # acrobot-v1 finds Acrobot-v1
        close = [ids[match] for match in difflib.get_close_matches(env_id.lower(), list(ids), n=3, cutoff=0.7)]
        hint = f"; the closest: {', '.join(close)}" if close else ""
        namespace = "; an id another package registers needs it imported first: env.imports=<module>"
        raise ConfigError(f"env.id: expected a registered Gymnasium id, got {env_id!r} ({error_line(err)}){hint}"
                          f"{namespace if not close else ''}") from None


def check_gym_env(env: DictConfig) -> None:
    """``env=gym``: one of ``env.id`` and ``env.make``, each found (nothing built)."""
    if (env.id is None) == (env.make is None):
        raise ConfigError(f"env.id: env=gym needs either env.id (a registered Gymnasium id, such as Acrobot-v1) or "
                          f"env.make (module:function of your own env), got env.id={env.id!r} and env.make={env.make!r}")
    if env.image_size is not None and importlib.util.find_spec("torchvision") is None:
        raise ConfigError("env.image_size: TorchRL's Resize needs torchvision, which is not installed: pip install the "
                          "torchvision of your torch, or leave env.image_size null")
    import_modules(env.imports)
    if env.id is not None:
        spec_of(env.id)
    else:
        factory(env.make)
    wrapper_classes(env.wrappers)


def made_env(env_id: str | None, make: str | None, kwargs: dict, max_episode_steps: int | None,
             wrappers: str | None = None):
    """One copy of the env: ``gym.make(env_id, **kwargs)``, or ``make``'s factory called with
    ``kwargs`` (a TimeLimit of ``max_episode_steps`` around it, where given), inside ``wrappers``
    (``env.wrappers``); a factory or a wrapper that raises is one line."""
    import gymnasium as gym

    kwargs = dict(kwargs)
    if env_id is not None:
        if max_episode_steps is not None:
            kwargs["max_episode_steps"] = max_episode_steps
        try:
            made = gym.make(env_id, **kwargs)
        except Exception as err:  # a missing extra (box2d), a keyword the env does not take, ...
            extra = "; pip install 'deeprl[box2d]'" if "box2d" in str(err).lower() else ""
            raise ConfigError(f"env.id: gym.make({env_id!r}) raised {error_line(err)}{extra}") from None
    else:
        try:
            made = factory(make)(**kwargs)
        except ConfigError:
            raise
        except Exception as err:
            raise ConfigError(f"env.make: {make}(...) raised {error_line(err)}") from None
        if max_episode_steps is not None and isinstance(made, gym.Env):
            made = gym.wrappers.TimeLimit(made, max_episode_steps)
    for wrapper in wrapper_classes(wrappers):
        try:
            made = wrapper(made)
        except Exception as err:  # a wrapper for another kind of env (a space it does not take)
            raise ConfigError(f"env.wrappers: {wrapper.__module__}:{wrapper.__qualname__}(env) raised {error_line(err)}") from None
    return made


def image_network(env: DictConfig) -> list[str]:
    """The network ``env=gym`` defaults to where its env draws images (H x W x C uint8), as overrides:
    the Nature CNN from 36 pixels a side on (its strides need them), MinAtar's CNN below, and for a
    ``Dict`` observation with an image part ``network=image_and_vector`` with that part's shape; none
    for any other observation (the MLP, the group default). One copy of the env is made to read its space."""
    import gymnasium as gym

    if (env.id is None) == (env.make is None):
        return []  # validation names what is missing
    check_gym_env(env)  # an id not registered is named as such, before a copy is made
    made = made_env(env.id, env.make, env.kwargs, env.max_episode_steps, env.wrappers)
    space = getattr(made, "observation_space", None)
    if hasattr(made, "close"):
        made.close()
    if isinstance(space, gym.spaces.Dict):
        images = [part for part in space.spaces.values() if is_image_space(part)]
        return ["network=image_and_vector", f"network.image_shape=[{','.join(map(str, images[0].shape))}]"] if images else []
    if not is_image_space(space):
        return []
    side = env.image_size or min(space.shape[:2])
    return ["network=nature_cnn" if side >= 36 else "network=minatar_cnn"]


def complete_gym_keys(cfg: DictConfig) -> None:
    """Fill what ``env=gym`` leaves null from the env's spec: ``max_episode_steps`` (Gymnasium's
    TimeLimit; an env with none needs the key, or an evaluation could never end) and
    ``solved_return`` (the spec's ``reward_threshold``). The run's config.yaml records the values."""
    env = cfg.env
    if env.name != "gym" or (env.max_episode_steps is not None and env.solved_return is not None):
        return
    check_gym_env(env)
    if env.id is not None:
        spec = spec_of(env.id)
    else:  # the user's factory: its env's spec, where it made the env with gym.make
        made = made_env(None, env.make, env.kwargs, env.max_episode_steps)
        spec = getattr(made, "spec", None)
        if hasattr(made, "close"):
            made.close()
    limit, threshold = getattr(spec, "max_episode_steps", None), getattr(spec, "reward_threshold", None)
    if env.max_episode_steps is None and limit is None:
        what = env.id or f"the env {env.make} makes"
        raise ConfigError(f"env.max_episode_steps: {what} has no time limit in its spec; expected an integer >= 1 "
                          "(the truncation of its episodes), got null")
    with open_dict(cfg):
        if env.max_episode_steps is None:
            env.max_episode_steps = int(limit)
        if env.solved_return is None and threshold is not None:
            env.solved_return = float(threshold)


__all__ = ["PYTHON_ENVS", "check_gym_env", "complete_gym_keys", "factory", "import_modules", "is_image_space", "made_env",
           "spec_of", "wrapper_classes"]
