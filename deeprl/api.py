"""The Python API: ``learn`` trains like the CLI does (``deeprl.evaluate_run`` replays a run)."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Sequence

from omegaconf import OmegaConf, open_dict


def learn(
    algo: str = "dqn",
    env="cartpole",
    *,
    overrides: Sequence[str] = (),
    network=None,
    run_dir: str | Path | None = None,
    trust_run_code: bool = False,
    load_unverified: bool = False,
) -> dict:
    """Train ``algo`` on ``env`` and return the run's summary (also written to summary.json).

    ``env`` is one of deeprl's envs by name (``"cartpole"``), a Gymnasium id (``"Acrobot-v1"``), or
    your own env: a ``gymnasium.Env`` class, a factory returning one, or an instance (deep-copied
    for each of ``env.num_envs`` copies); see :func:`env_overrides`.

    ``overrides`` are CLI-style ``key=value`` strings. ``network`` is your own network: a
    ``torch.nn.Module``, or a factory called as ``network(obs_shape=..., num_outputs=...)``
    (see the contract in :mod:`deeprl.nets`). ``run_dir`` defaults to the CLI's layout
    ``runs/<algo>-<env>/<date>_<time>-s<seed>``; pass ``overrides=["resume=<dir>"]`` to resume. A
    resumed directory's config builds only deeprl's own networks (or the ``network`` you pass) unless
    ``trust_run_code`` (the CLI's ``--trust-run-code``), and a checkpoint without file digests loads
    only with ``load_unverified`` (``--load-unverified``).
    """
    from deeprl.config.files import Trust
    from deeprl.nets import check_network_spec, network_config
    from deeprl.train import default_run_dir, resolve_config, run_training

    if not isinstance(algo, str):
        raise TypeError(f"algo: expected an algorithm's name (dqn, ppo, ...: deeprl.algos.algorithms()), got a {type(algo).__name__}")
    if isinstance(overrides, str) or not all(isinstance(o, str) for o in overrides):
        raise TypeError(f"overrides: expected a list of 'key=value' strings, got {overrides!r}")
    check_network_spec(network)  # before anything is written
    trust = Trust(run_code=trust_run_code, unverified=load_unverified)
    cfg = resolve_config([f"algo={algo}", *env_overrides(env), *overrides], trust, networks_given=network is not None)
    if network is not None:
        with open_dict(cfg):  # record what was used; the roles a dict leaves out keep the composed network
            cfg.network = network_config(network, composed=OmegaConf.to_container(cfg.network))
    target = run_dir or cfg.get("resume") or default_run_dir(cfg)
    return run_training(cfg, target, network=network, trust=trust)


def env_overrides(env) -> list[str]:
    """The ``env`` overrides of what :func:`learn` was given: one of deeprl's envs by name, a
    Gymnasium id (``env=gym env.id=...``), or the user's env as a Python object (``env=gym
    env.make=...``): a ``gymnasium.Env`` class or a factory (called with ``env.kwargs``), or an env
    instance, deep-copied for each copy. The object is recorded in ``env.make`` by its import path
    (an instance by its class's), which a later ``deeprl.evaluate`` imports (``--trust-run-code``)."""
    import gymnasium as gym

    from deeprl.config.envs import ENVS
    from deeprl.config.gym_ids import PYTHON_ENVS

    if isinstance(env, str):
        return [f"env={env}"] if env in ENVS else ["env=gym", f"env.id={env}"]
    if isinstance(env, gym.Env):
        instance, cls = env, type(env)
        path = f"{cls.__module__}:{cls.__qualname__}"
        PYTHON_ENVS[path] = lambda: copy.deepcopy(instance)  # an instance takes no env.kwargs: it is made already
    elif callable(env):
        path = f"{getattr(env, '__module__', None) or 'python'}:{getattr(env, '__qualname__', type(env).__name__)}"
        PYTHON_ENVS[path] = env
    else:
        raise TypeError(f"env: expected an env's name (cartpole, ...: deeprl.envs.env_names()), a Gymnasium id, or your "
                        f"gymnasium.Env (its class, a factory or an instance), got a {type(env).__name__}")
    return ["env=gym", f"env.make='{path}'"]
