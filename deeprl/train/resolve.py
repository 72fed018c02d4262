"""The run's config from the command's overrides: composed with Hydra's compose API, a resumed run's
saved config merged in, validated; a bad key or value is one :class:`~deeprl.config.ConfigError`."""

from __future__ import annotations

from typing import Iterable

from hydra.core.override_parser.overrides_parser import OverridesParser
from omegaconf import DictConfig, OmegaConf, open_dict
from omegaconf.errors import OmegaConfBaseException

from deeprl.algos import catalogue
from deeprl.config import CONFIG_DIR, GROUPS, ConfigError, load_run_config
from deeprl.config.composition import compose, one_line
from deeprl.config.files import Trust
from deeprl.config.gym_ids import complete_gym_keys
from deeprl.config.validation import validate


def split_override(item: str) -> tuple[str, str]:
    """``(key, value)`` of one ``key=value`` override, its ``+``/``~`` prefix dropped."""
    key, _, value = item.partition("=")
    return key.lstrip("+~"), value


def resume_config(run_dir: str, overrides: Iterable[str], composed: DictConfig, trust: Trust = Trust(),
                  networks_given: bool = False) -> DictConfig:
    """The saved config of ``run_dir`` with this command's value overrides applied on top.

    Group choices (algo=, env=, ...) cannot change on resume; value overrides (e.g. a larger
    ``total_frames``) can. ``composed`` is this command's freshly composed config, which holds
    the override values already parsed to their types. The saved config runs only the code deeprl
    ships unless ``trust.run_code`` (:func:`deeprl.config.files.check_run_code`).
    """
    cfg = load_run_config(run_dir, trust_run_code=trust.run_code, networks_given=networks_given)
    _add_keys_it_predates(cfg)
    for item in overrides:
        key, value = split_override(item)
        if key == "resume" or key.startswith("hydra."):
            continue
        if key == "network":  # the network group has no name key: compare what it builds
            saved = cfg.network.get("_target_")
            if OmegaConf.load(CONFIG_DIR / "network" / f"{value}.yaml").get("_target_") != saved:
                raise ConfigError(f"network: a resumed run keeps its network ({saved}), got network={value}")
            continue
        if key in GROUPS:
            if value != cfg[key].get("name", value):
                raise ConfigError(f"{key}: a resumed run keeps its {key} ({cfg[key].name}), got {value!r}")
            continue
        if key.startswith("network."):  # the checkpoint's tensors have the saved network's shapes
            saved, asked = (_plain(OmegaConf.select(c, key)) for c in (cfg, composed))
            if asked != saved:
                raise ConfigError(f"{key}: a resumed run keeps its network ({key}={saved}), got {asked}")
            continue
        with open_dict(cfg):
            OmegaConf.update(cfg, key, OmegaConf.select(composed, key), merge=False)
    with open_dict(cfg):
        cfg.resume = str(run_dir)
    return cfg


def _add_keys_it_predates(cfg: DictConfig) -> None:
    """The keys a run from before them lacks, at the values it ran with."""
    with open_dict(cfg):
        cfg.setdefault("threads", "auto")
        cfg.eval.setdefault("epsilon", 0.0)
        if cfg.env.get("name") == "atari":
            cfg.env.setdefault("fire_reset", False)
        if cfg.algo.get("name") == "dagger":
            cfg.algo.setdefault("refit", False)


def _plain(value):
    return OmegaConf.to_object(value) if OmegaConf.is_config(value) else value


def _override_value(override: str):
    """The value of one ``key=value`` override as Hydra parses it (``resume=null`` is None)."""
    return OverridesParser.create().parse_override(override).value()


def resolve_config(overrides: list[str], trust: Trust = Trust(), networks_given: bool = False) -> DictConfig:
    """Compose, apply resume, validate. Raises ConfigError with a one-line message."""
    given = dict(map(split_override, overrides))
    # a resumed run's command composes with the run's own groups, so that its algo.* and env.* keys exist
    # (``resume=RUN algo.iterations=70``, not the default algorithm's keys)
    resume = _override_value(f"resume={given['resume']}") if "resume" in given else None
    saved = load_run_config(resume, trust_run_code=trust.run_code, networks_given=networks_given) if resume else None
    groups = [f"{group}={saved[group].name}" for group in ("algo", "env", "logger")
              if saved is not None and group not in given and OmegaConf.select(saved, f"{group}.name")]
    composed = compose([*groups, *(o for o in overrides if not split_override(o)[0].startswith("hydra."))], catalogue())
    if "resume" in given and not composed.resume:  # resume= (empty, or null) is no run to continue
        raise ConfigError(f"resume: expected a run directory, got {given['resume']!r}")
    cfg = resume_config(composed.resume, overrides, composed, trust, networks_given) if composed.resume else composed
    try:
        OmegaConf.to_container(cfg, resolve=True)  # an interpolation that fails (${oc.env:UNSET}) fails here, once
    except OmegaConfBaseException as err:
        raise ConfigError(f"{err.full_key}: cannot resolve its value ({one_line(err)})") from None
    validate(cfg, catalogue())
    complete_gym_keys(cfg)  # env=gym's time limit and solved return, from its spec
    return cfg
