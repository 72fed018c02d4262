"""Experts and their demonstrations: what imitation learns from (``deeprl/algos/imitation.py``), and
what ``python -m deeprl.evaluate RUN_DIR --record N`` writes.

An expert is a policy that acts greedily: value iteration's on a course MDP, or a finished deeprl
run's (its newest verified checkpoint, loaded as ``deeprl.evaluate`` loads it).

**The demonstrations' format.** A directory written by TensorDict's ``memmap`` (plain tensors and a
JSON index), with the size and SHA-256 of each file (``deeprl-digests.json``). It is read as every
directory from outside is (:func:`deeprl.untrusted.load_tensors`): tensors and JSON only, nothing
unpickled, no link, every file as recorded; one recorded before deeprl wrote digests loads with
``--load-unverified``. Each row is one step of one expert episode, rows in order, ``[steps]``:

- ``observation``: what the expert saw; ``state`` and ``("next", "state")`` too on a course MDP (the
  states' indices);
- ``action``: what it did, as the env takes it (an index, or one-hot);
- ``episode``: which episode the step belongs to (0, 1, ...);
- ``("next", "reward")``, ``("next", "terminated")``, ``("next", "truncated")``: what followed.

Each env copy contributes its first episode only, so that short episodes are not favoured.
"""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import TYPE_CHECKING

import torch
from omegaconf import OmegaConf, open_dict
from torchrl.checkpoint import Checkpoint

from deeprl.algos import catalogue
from deeprl.config import ConfigError
from deeprl.config.envs import env_family
from deeprl.config.files import CHECKPOINT_DIR, Trust, run_config
from deeprl.config.validation import algorithm
from deeprl.envs import env_checkpoint_components
from deeprl.run.checkpoints import load_verified, newest_verified
from deeprl.run.evaluator import first_episodes
from deeprl.tabular import value_iteration
from deeprl.tabular.runs import run_mdp, table_policy
from deeprl.untrusted import load_tensors, write_digests

if TYPE_CHECKING:
    from omegaconf import DictConfig
    from tensordict import TensorDictBase

DEMONSTRATIONS = "demonstrations"  # the directory --record writes in a run directory


def absolute_path(cfg: DictConfig, key: str) -> str:
    """The path ``cfg``'s ``key`` (``algo.expert``) names, made absolute in ``cfg`` too: the run's
    config.yaml then names it from any working directory (a resume, an evaluation from elsewhere)."""
    given = OmegaConf.select(cfg, key)
    if not isinstance(given, str) or not given:
        return given  # the loader's own line names what is wrong with it
    path = str(Path(given).absolute())
    with open_dict(cfg):
        OmegaConf.update(cfg, key, path)
    return path


def run_policy(run_dir: str | Path, env, network=None, trust_run_code: bool = False, load_unverified: bool = False,
               key: str = "run_dir"):
    """``(greedy policy, run config)`` of the finished run ``run_dir``, built on ``env`` (the run's env,
    built by the caller) from its newest verified checkpoint (:func:`run_config` says what is checked
    first); a checkpoint without digests loads only with ``load_unverified``."""
    cfg = run_config(run_dir, network, trust_run_code, key)
    agent = algorithm(cfg.algo.name, catalogue()).load()(cfg, env, network)
    # the env's own state too: a normalising env's observation statistics
    policy, components = agent.eval_policy(), {**agent.eval_components(), **env_checkpoint_components(env)}
    path = newest_verified(Path(run_dir) / CHECKPOINT_DIR, key, load_unverified=load_unverified, required=set(components))
    load_verified(Checkpoint(**components), path, key, components=set(components), map_location=env.device)
    return policy, cfg


def carries_a_hidden_state(cfg: DictConfig) -> bool:
    """Whether the policy of a run of ``cfg`` acts from a hidden state carried between steps: its
    class learns from sequences (recurrent PPO's), read off the class, not off a key."""
    return getattr(algorithm(cfg.algo.name, catalogue()).load(), "sequences", False)  # a tabular class has none


def expert_policy(cfg: DictConfig, env, expert: str, trust: Trust = Trust()):
    """The expert ``algo.expert`` names, on ``env``: ``optimal`` (value iteration's policy, on a course
    MDP) or a finished run's directory (trained on the same env; kept absolute in ``cfg``), loaded as
    ``trust`` lets a run directory load."""
    if expert == "optimal":
        if env_family(cfg.env.name) != "course":
            raise ConfigError(f"algo.expert: 'optimal' is value iteration's policy, on a course MDP; {cfg.env.name} is "
                              "not one: expected a finished run's directory")
        return table_policy(value_iteration(run_mdp(cfg), cfg.algo.gamma)[1])
    expert = absolute_path(cfg, "algo.expert")
    expert_cfg = run_config(expert, trust_run_code=trust.run_code, key="algo.expert")  # checked before it is built
    if expert_cfg.env.name != cfg.env.name:
        raise ConfigError(f"algo.expert: expected a run on env={cfg.env.name}, got a run on env={expert_cfg.env.name} "
                          f"({expert})")
    if carries_a_hidden_state(expert_cfg):
        raise ConfigError(f"algo.expert: expected a run with a feed-forward policy; {expert}'s is recurrent (algo.recurrent="
                          f"{expert_cfg.algo.recurrent}), and the expert here labels observations one by one")
    return run_policy(expert, env, trust_run_code=trust.run_code, load_unverified=trust.unverified, key="algo.expert")[0]


def record(env, policy, max_steps: int) -> TensorDictBase:
    """The first episode of each of ``env``'s copies under the greedy ``policy``, as demonstrations
    (the format above)."""
    rollout, _, steps = first_episodes(env, policy, max_steps)
    rollout["episode"] = torch.arange(rollout.shape[0], device=rollout.device)[:, None].expand(rollout.shape)
    keys = ["observation", "action", "episode", ("next", "reward"), ("next", "terminated"), ("next", "truncated")]
    if "state" in rollout.keys():
        keys += ["state", ("next", "state")]
    return rollout.select(*keys)[steps].cpu()


def save_demonstrations(demonstrations: TensorDictBase, path: str | Path) -> Path:
    """Write ``demonstrations`` to the directory ``path`` (replacing one there), with its files' digests."""
    path = Path(path)
    if path.exists():
        shutil.rmtree(path)
    demonstrations.memmap(prefix=path)
    write_digests(path)
    return path


def load_demonstrations(path: str | Path, env=None, key: str = "algo.demonstrations",
                        load_unverified: bool = False) -> TensorDictBase:
    """Read demonstrations written by :func:`save_demonstrations` through the one loader of data from
    outside (:func:`deeprl.untrusted.load_tensors`), and check that they are ``env``'s (when given): its
    observations' shape, its actions' shape and range. Anything else is one line for ``key``."""
    if not isinstance(path, (str, Path)) or not str(path):
        raise ConfigError(f"{key}: expected a directory of demonstrations (deeprl.evaluate --record), got {path!r}")
    demonstrations = load_tensors(path, key, load_unverified)
    missing = [k for k in ("observation", "action", "episode") if k not in demonstrations.keys()]
    if missing or demonstrations.batch_dims != 1 or not demonstrations.shape[0]:
        raise ConfigError(f"{key}: expected demonstrations with observation, action and episode per step, got "
                          f"{str(path)!r} (keys {sorted(map(str, demonstrations.keys()))}, shape {tuple(demonstrations.shape)})")
    if env is None:
        return demonstrations
    for name, spec in (("observation", env.observation_spec["observation"]), ("action", env.action_spec)):
        want, got = tuple(spec.shape[env.batch_dims:]), tuple(demonstrations[name].shape[1:])
        if want != got:
            raise ConfigError(f"{key}: expected {name}s of shape {want} (this run's env), got {got} in {path}")
    action = demonstrations["action"]
    space = getattr(env.action_spec, "space", None)
    n = getattr(space, "n", None)
    if n is not None and not action.is_floating_point() and action.ndim == 1 and ((action < 0) | (action >= n)).any():
        raise ConfigError(f"{key}: expected action indices in [0, {n}) (this run's env), got {int(action.min())}.."
                          f"{int(action.max())} in {path}")
    return demonstrations
