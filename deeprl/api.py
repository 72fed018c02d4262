"""The Python API: ``learn`` trains like the CLI does (``deeprl.evaluate_run`` replays a run)."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

from omegaconf import OmegaConf, open_dict


def learn(
    algo: str = "dqn",
    env: str = "cartpole",
    *,
    overrides: Sequence[str] = (),
    network=None,
    run_dir: str | Path | None = None,
    trust_run_code: bool = False,
    load_unverified: bool = False,
) -> dict:
    """Train ``algo`` on ``env`` and return the run's summary (also written to summary.json).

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
    if not isinstance(env, str):  # an env object would reach Hydra as its repr
        raise TypeError(f"env: expected a registered env's name (cartpole, pendulum, gridworld, ...: deeprl.envs.env_names()), "
                        f"got a {type(env).__name__}; an env of your own is registered once under a name "
                        "(docs/extending.md, 'Adding an environment')")
    if isinstance(overrides, str) or not all(isinstance(o, str) for o in overrides):
        raise TypeError(f"overrides: expected a list of 'key=value' strings, got {overrides!r}")
    check_network_spec(network)  # before anything is written
    trust = Trust(run_code=trust_run_code, unverified=load_unverified)
    cfg = resolve_config([f"algo={algo}", f"env={env}", *overrides], trust, networks_given=network is not None)
    if network is not None:
        with open_dict(cfg):  # record what was used; the roles a dict leaves out keep the composed network
            cfg.network = network_config(network, composed=OmegaConf.to_container(cfg.network))
    target = run_dir or cfg.get("resume") or default_run_dir(cfg)
    return run_training(cfg, target, network=network, trust=trust)
