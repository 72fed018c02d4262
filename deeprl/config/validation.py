"""Validate a composed config before anything is built: every key's type and range (each key's
:func:`~deeprl.config.keys.key` rule), then the rules between keys (the algorithm's ``check``).
A failure raises :class:`ConfigError`, which the CLI prints as one line ``deeprl: error: <key>:
expected ..., got ...`` and exits with status 2. Nothing is built and torch is not imported,
except for the device checks, which come last: an env's kind of actions is known from its name
(:func:`~deeprl.config.envs.action_kind`), a course MDP's ranges from its builder's own checks
(:mod:`deeprl.config.course`)."""

from __future__ import annotations

import difflib
import importlib.util
from typing import Any

from omegaconf import DictConfig, OmegaConf

from deeprl.config.catalogue import Catalogue
from deeprl.config.course import check_course_env
from deeprl.config.devices import resolve_device
from deeprl.config.envs import BROKEN_ENVS, COURSE_ENVS, ENVS, action_kind, env_rules
from deeprl.config.gym_ids import check_gym_env
from deeprl.config.keys import CHOICE, MLP_RULES, ConfigError, Rule, error_line, key_rules, show_value
from deeprl.config.loggers import check_logger_installed, logger_rules
from deeprl.config.run_keys import RunKeys


def algorithm(name: Any, catalogue: Catalogue):
    """The algorithm class of ``algo.name`` in ``catalogue``, or a ConfigError naming the known ones."""
    found = catalogue.found
    if name not in found and name in catalogue.broken:  # a package declares it, and it does not load
        raise ConfigError(f"algo.name: {catalogue.broken[name]}")
    if name not in found:
        raise ConfigError(f"algo.name: expected one of {', '.join(found)}, got {show_value(name)}")
    return found[name]


def _flat(cfg: DictConfig, prefix: str = "", leaves: frozenset = frozenset()) -> dict[str, Any]:
    """``cfg``'s values under dotted keys; a key in ``leaves`` (a mapping of keyword arguments) is one value."""
    out: dict[str, Any] = {}
    for key in cfg:
        value = cfg[key]
        path = f"{prefix}{key}"
        if isinstance(value, DictConfig) and path not in leaves:
            out.update(_flat(value, path + ".", leaves))
        else:
            out[path] = OmegaConf.to_object(value) if OmegaConf.is_config(value) else value
    return out


def config_rules(algo, env: Any, logger: Any) -> dict[str, Rule]:
    """Every key's rule in a run of algorithm class ``algo`` on env ``env`` with logger ``logger``
    (the network's aside: :data:`~deeprl.config.keys.MLP_RULES`)."""
    return {**key_rules(RunKeys), **logger_rules(logger), "env.name": Rule("str"), **env_rules(env),
            "algo.name": CHOICE(algo.name), **key_rules(algo.Config, "algo.")}


# The names other libraries give deeprl's keys (Stable-Baselines3's, CleanRL's, Gymnasium's), for "did you mean"
KEY_ALIASES = {"learning_rate": "lr", "n_envs": "num_envs", "total_timesteps": "total_frames", "max_steps": "max_episode_steps",
               "ent_coef": "entropy_coef", "vf_coef": "value_coef", "clip_range": "clip_epsilon", "n_epochs": "epochs"}


def closest_keys(key: str, known: list[str]) -> list[str]:
    """The known keys ``key`` was probably meant to be: those of the same name in another group (``lr``:
    ``algo.lr``) or of its alias (``algo.learning_rate``: ``algo.lr``), else the closest spellings."""
    leaf = key.rpartition(".")[2]
    leaves: dict[str, list[str]] = {}
    for k in known:
        leaves.setdefault(k.rpartition(".")[2], []).append(k)
    named = leaves.get(KEY_ALIASES.get(leaf, leaf))
    if named:
        return named
    return difflib.get_close_matches(key, known, n=3, cutoff=0.75) or [
        k for close in difflib.get_close_matches(leaf, list(leaves), n=2, cutoff=0.75) for k in leaves[close]]


def unknown_key(key: str, known: list[str]) -> str:
    """The line for ``key``, which no rule has: the keys it was probably meant to be, or its group's."""
    close = closest_keys(key, known)
    if close:
        return f"{key}: unknown config key; did you mean {' or '.join(close)}?"
    group = key.split(".")[0] if "." in key else None
    here = sorted(k for k in known if (k.split(".")[0] == group if group else "." not in k))
    return f"{key}: unknown config key; the {f'{group}.*' if group and here else 'top-level'} keys here: " \
           f"{', '.join(here or sorted(k for k in known if '.' not in k))}"


def check_env_registered(name: Any, key: str = "env.name") -> None:
    """An env name no module has registered (a run's env registered by the program that trained it, a typo)."""
    known = sorted(ENVS)
    if name in ENVS:
        return
    if name in BROKEN_ENVS:  # an installed package's env that does not load
        raise ConfigError(f"{key.partition('.')[0]}: {BROKEN_ENVS[name]}")
    close = difflib.get_close_matches(str(name), known, n=3) or [k for k in known if k == str(name).lower()]
    hint = f"; did you mean {' or '.join(close)}?" if close else ""
    raise ConfigError(f"{key}: expected a registered env ({', '.join(known)}; env=NAME picks one), got {name!r}{hint}")


def validate(cfg: DictConfig, catalogue: Catalogue) -> None:
    """Raise ConfigError on the first bad key, naming the key, the allowed values and the value."""
    algo = algorithm(cfg.algo.get("name"), catalogue)
    check_env_registered(cfg.env.get("name"))  # before its keys: an unknown env has none
    rules = config_rules(algo, cfg.env.get("name"), cfg.logger.get("name"))
    mappings = frozenset(k for k, rule in rules.items() if rule.kind == "mapping")
    values = {k: v for k, v in _flat(cfg, leaves=mappings).items() if not k.startswith(("network.", "hydra."))}
    for key, value in values.items():
        rule = rules.get(key)
        if rule is None:
            raise ConfigError(unknown_key(key, list(rules)))
        if not rule.ok(value):
            raise ConfigError(f"{key}: expected {rule.describe()}, got {show_value(value, rule)}")
    for key in rules:
        if key not in values:
            raise ConfigError(f"{key}: missing from the config")
    _check_default_network(cfg)
    _cross_checks(cfg, catalogue)


def _check_default_network(cfg: DictConfig) -> None:
    network = cfg.get("network")
    if not isinstance(network, DictConfig) or network.get("_target_") != "deeprl.nets.MLP":
        return
    for key, rule in MLP_RULES.items():
        value = OmegaConf.select(cfg, key)
        value = OmegaConf.to_object(value) if OmegaConf.is_config(value) else value
        if not rule.ok(value):
            raise ConfigError(f"{key}: expected {rule.describe()}, got {show_value(value, rule)}")


def _check_course_env(cfg: DictConfig) -> None:
    """The course MDP's builder's range checks (the same functions, without building it), as one-line config errors."""
    params = {k: OmegaConf.to_object(v) if OmegaConf.is_config(v) else v for k, v in cfg.env.items()}
    try:
        check_course_env(cfg.env.name, params)
    except ValueError as err:
        raise ConfigError(f"env.{err}") from None


def _check_atari_id(cfg: DictConfig) -> None:
    """``env.id`` against ALE's ids (Gymnasium's registry with ale-py's games: no torch, a quarter of a
    second), which both backends play; without ale-py the ale_py backend's builder names the extra."""
    if importlib.util.find_spec("ale_py") is None:
        return
    import ale_py
    import gymnasium as gym

    gym.register_envs(ale_py)
    try:
        gym.spec(cfg.env.id)
    except gym.error.Error as err:
        raise ConfigError(f"env.id: expected an ALE id such as ALE/Pong-v5, got {cfg.env.id!r} ({error_line(err)})") from None


# Gymnasium's own ids that a deeprl env group other than env=mujoco runs, by the module of their entry point
GYM_ID_GROUPS = {"gymnasium.envs.classic_control.cartpole": "env=cartpole_gym runs it (env=cartpole: the same task in torch)",
                 "gymnasium.envs.classic_control.pendulum": "env=pendulum_gym runs it (env=pendulum: the same task in torch)",
                 "ale_py": "env=atari runs it"}


def _check_mujoco_id(cfg: DictConfig) -> None:
    """``env.id`` against Gymnasium's registry (no torch, no MuJoCo: the ids are registered by name): a
    MuJoCo task's entry point lies in ``gymnasium.envs.mujoco``. Another task is refused, naming the
    env group that runs it, rather than trained with the MuJoCo group's keys (its 1,000-step limit)."""
    import gymnasium as gym

    expected = f"env.id: expected a Gymnasium MuJoCo id such as HalfCheetah-v5, got {cfg.env.id!r}"
    try:
        spec = gym.spec(cfg.env.id)
    except gym.error.Error as err:
        raise ConfigError(f"{expected} ({error_line(err)})") from None
    module = str(spec.entry_point).partition(":")[0]
    if module.startswith("gymnasium.envs.mujoco"):
        return
    family = module.removeprefix("gymnasium.envs.").split(".")[0]
    group = next((g for prefix, g in GYM_ID_GROUPS.items() if module.startswith(prefix)),
                 f"no deeprl env group runs {family}'s tasks yet")
    raise ConfigError(f"{expected}, a {family} task: {group}")


def _check_actions(cfg: DictConfig, a, catalogue: Catalogue) -> None:
    """An algorithm whose actions the env does not have, from the env's name (nothing built)."""
    kind = action_kind(cfg.env.name)
    if kind is None or kind in a.actions or a.family == "tabular":  # tabular: the course envs only (checked before)
        return
    fits = sorted(name for name, other in catalogue.found.items() if kind in other.actions and other.family != "tabular")
    raise ConfigError(f"env: {a.name} needs {' or '.join(a.actions)} actions; {cfg.env.name}'s are {kind}: "
                      f"use {', '.join(fits)}")


def _check_ray(cfg: DictConfig) -> None:
    if importlib.util.find_spec("ray") is None:
        raise ConfigError("collector.backend: ray needs Ray, which is not installed: pip install -e '.[ray]'")
    address = cfg.ray.address
    host, _, port = (address or "").rpartition(":")
    if address not in (None, "auto") and not (host and port.isdigit()):
        raise ConfigError(f"ray.address: expected null (a Ray instance here), auto or <host>:<port>, got {address!r}")


def _check_preallocated(cfg: DictConfig, a) -> None:
    """collector.backend=preallocated steps one of deeprl's torch envs in the training process (deeprl.loops.preallocated)."""
    if a.own_loop:
        raise ConfigError(f"collector.backend: the {a.family} algo {a.name!r} has no collector; expected local, got preallocated")
    if cfg.collector.workers != 1:
        raise ConfigError("collector.workers: preallocated steps every copy in the training process; "
                          f"expected 1, got {cfg.collector.workers}")
    entry = ENVS.get(cfg.env.name)
    if entry is None or not entry.batched:
        torch_envs = ", ".join(sorted(name for name, e in ENVS.items() if e.batched and e.family != "course"))
        raise ConfigError(f"collector.backend: preallocated steps deeprl's torch envs ({torch_envs} and the course "
                          f"MDPs); expected local for env={cfg.env.name}, got preallocated")
    if cfg.env.get("frame_stack", 1) > 1:
        raise ConfigError("env.frame_stack: collector.backend=preallocated steps the game with no transform after it "
                          f"(frames are stacked by TorchRL's CatFrames); expected 1, got {cfg.env.frame_stack}")


def _check_workers(cfg: DictConfig, a) -> None:
    """Collection workers split the training env's copies between them."""
    workers, copies = cfg.collector.workers, cfg.env.get("num_envs", 1)
    if workers == 1 and cfg.collector.backend == "local":
        return
    if cfg.collector.backend == "preallocated":
        _check_preallocated(cfg, a)
        return
    if cfg.collector.backend == "ray":
        _check_ray(cfg)
    if a.own_loop:
        raise ConfigError(f"collector.workers: the {a.family} algo {a.name!r} has no collector; expected 1, got {workers}")
    if workers > copies or copies % workers:
        raise ConfigError(f"collector.workers: expected a divisor of env.num_envs ({copies}): each worker steps an "
                          f"equal share of the copies, got {workers}")
    if cfg.env.get("parallel"):  # measured: the run finishes, then a worker's ParallelEnv never lets it exit
        raise ConfigError("env.parallel: collection workers already step their copies in processes of their own; "
                          f"expected false with collector.workers={workers} collector.backend={cfg.collector.backend}, got true")
    for normalises in ("normalize_observations", "normalize_rewards"):
        if cfg.env.get(normalises):
            raise ConfigError(f"collector.workers: env.{normalises} keeps one set of running statistics, in the "
                              f"training process; expected 1 worker with it, got {workers}")
    if not cfg.collector.sync and a.family == "on_policy":
        raise ConfigError(f"collector.sync: {a.name} learns from batches its current policy collected; expected true "
                          "(false suits the off-policy algorithms: dqn, sac, td3), got false")


def _check_env_id(cfg: DictConfig) -> None:
    """The Gymnasium id (or factory) an env group takes, before the actions."""
    if cfg.env.name == "mujoco":  # an id of another group's is named as such
        _check_mujoco_id(cfg)
    if cfg.env.name == "gym":  # its actions are read off its spaces as it is built (deeprl.envs.spaces)
        check_gym_env(cfg.env)


def _cross_checks(cfg: DictConfig, catalogue: Catalogue) -> None:
    a, e = algorithm(cfg.algo.name, catalogue), cfg.env
    if (cfg.compile or cfg.cudagraphs) and a.own_loop:
        raise ConfigError(f"compile: the {a.family} algo {a.name!r} has no network to compile")
    if a.family == "tabular" and e.name not in COURSE_ENVS:
        raise ConfigError(f"env: {a.name} needs a tabular course env ({', '.join(COURSE_ENVS)}), got {e.name!r}")
    _check_env_id(cfg)
    _check_actions(cfg, a, catalogue)
    a.check(cfg)
    if e.get("backend") == "envpool" and e.get("parallel"):
        raise ConfigError("env.parallel: EnvPool steps its copies in threads of its own; expected false with "
                          "env.backend=envpool, got true")
    _check_workers(cfg, a)
    check_logger_installed(cfg.logger.name)
    if e.name in COURSE_ENVS:
        _check_course_env(cfg)
    if e.name == "atari":
        _check_atari_id(cfg)
    # Last, the checks that import torch: every other error answers without it.
    if cfg.device == "cuda" or cfg.cudagraphs:
        import torch

        if cfg.device == "cuda" and not torch.cuda.is_available():
            raise ConfigError("device: expected cpu or auto on this machine (torch.cuda.is_available() is False), got 'cuda'")
        if cfg.cudagraphs and resolve_device(cfg.device).type != "cuda":
            raise ConfigError(f"cudagraphs: CUDA graphs need device=cuda, got device={cfg.device}")


