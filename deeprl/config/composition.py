"""Compose a run's config with Hydra from ``configs/`` and the registered dataclasses: the run's
keys (:mod:`deeprl.config.run_keys`), each algorithm's (``deeprl/algos/``) and the deep envs'
(:mod:`deeprl.config.envs`) and the loggers' (:mod:`deeprl.config.loggers`) go into Hydra's ConfigStore
as OmegaConf structured configs, so each value is checked against its field's type as it merges;
the YAML groups (course envs, networks, ``tuned/<algo>-<env>``) stay files. Hydra's multi-line errors
become one line, a value of the wrong type the line its key's rule writes (``<key>: expected ..., got ...``);
ranges and the rules between keys are :mod:`deeprl.config.validation`'s.

The algorithms come in as a :class:`~deeprl.config.catalogue.Catalogue` from the caller (the CLI reads
the registry): this module imports none, as the rest of ``deeprl.config``.
"""

from __future__ import annotations

import dataclasses
import difflib
import re
import typing
from typing import Any, Iterable

from hydra import compose as hydra_compose
from hydra import initialize_config_dir
from hydra.core.config_store import ConfigStore
from hydra.core.global_hydra import GlobalHydra
from omegaconf import MISSING, DictConfig, OmegaConf
from omegaconf.errors import ValidationError

from deeprl.config.catalogue import Catalogue
from deeprl.config.envs import BROKEN_ENVS, ENV_KEYS, env_family
from deeprl.config.files import CONFIG_DIR, GROUPS
from deeprl.config.gym_ids import image_network
from deeprl.config.keys import ConfigError, show_value
from deeprl.config.loggers import LOGGER_KEYS
from deeprl.config.run_keys import RunKeys

RUN_KEYS_NODE = "deeprl_run_keys"  # configs/config.yaml's first default



@dataclasses.dataclass
class RunNode(RunKeys):
    """The root the groups compose into: the run's own keys, typed, and one node per group (each
    group's option brings its own types)."""

    algo: Any = MISSING
    env: Any = MISSING
    network: Any = MISSING
    logger: Any = MISSING


def group_options(group: str, catalogue: Catalogue) -> list[str]:
    files = {p.stem for p in (CONFIG_DIR / group).glob("*.yaml")}
    if group == "algo":
        return sorted(catalogue.found)
    return sorted(files | set({"env": ENV_KEYS, "logger": LOGGER_KEYS}.get(group, ())))


def register_configs(catalogue: Catalogue) -> None:
    """Put the dataclass-defined keys into Hydra's ConfigStore: the run's keys, every algorithm as an
    ``algo`` option (its Config's defaults, ``name`` first), every deep env as an ``env`` option and
    every logger as a ``logger`` option."""
    store = ConfigStore.instance()
    store.store(name=RUN_KEYS_NODE, node=RunNode)
    for name, cls in catalogue.found.items():
        store.store(group="algo", name=name, node=named(cls.Config, name))
    for name, cls in ENV_KEYS.items():
        store.store(group="env", name=name, node=cls)
    for name, cls in LOGGER_KEYS.items():
        store.store(group="logger", name=name, node=cls)


def named(keys: type, name: str) -> type:
    """An algorithm's Config dataclass with its ``name`` key first: the ``algo`` option's node."""
    hints = typing.get_type_hints(keys)  # the fields' types (their annotations are strings here)
    fields = [(f.name, hints[f.name], dataclasses.field(default=f.default, default_factory=f.default_factory,
                                                        metadata=f.metadata)) for f in dataclasses.fields(keys)]
    return dataclasses.make_dataclass(keys.__name__, [("name", str, dataclasses.field(default=name)), *fields])


def _check_group_choices(overrides: Iterable[str], catalogue: Catalogue) -> None:
    for item in overrides:
        key, sep, value = item.lstrip("+~").partition("=")
        if sep and key in GROUPS:
            allowed = group_options(key, catalogue)
            broken = {"algo": catalogue.broken, "env": BROKEN_ENVS}.get(key, {})
            if value in broken and value not in allowed:  # a package declares it, and it does not load
                raise ConfigError(f"{key}: {broken[value]}")
            if value not in allowed:
                close = [a for a in allowed if a == value.lower()] or difflib.get_close_matches(value, allowed, n=3)
                case = " (names are lower case)" if value.lower() in close else ""
                hint = f"did you mean {' or '.join(close)}?{case} " if close else ""
                raise ConfigError(f"{key}: unknown {key} {value!r}; {hint}allowed: {', '.join(allowed)}")


def one_line(err: BaseException) -> str:
    text = str(err)
    unknown = re.search(r"Could not override '([^']+)'", text) or re.search(r"Key '([^']+)' is not in struct", text)
    if unknown:
        return f"{unknown.group(1)}: unknown config key (add new keys with +key=value only where a config allows it)"
    parse = re.search(r"Error parsing override '([^'=]+)=([^']*)'", text)
    if parse:  # Hydra's grammar error names neither what it expects nor where
        return (f"{parse.group(1)}: cannot parse {parse.group(2)!r} as a value (lists are written [1,2], "
                "strings with special characters quoted)")
    first = next((line.strip() for line in text.splitlines() if line.strip()), type(err).__name__)
    return first


def _given(overrides: Iterable[str]) -> dict[str, str]:
    """``{key: value}`` of command-line style overrides (``+``/``~`` prefixes dropped)."""
    return {o.split("=", 1)[0].lstrip("+~"): o.split("=", 1)[1] for o in overrides if "=" in o}


def _default_choice(group: str) -> str | None:
    """The option ``configs/config.yaml``'s defaults list picks for ``group``."""
    for item in OmegaConf.load(CONFIG_DIR / "config.yaml").defaults:
        if isinstance(item, DictConfig) and group in item:
            return item[group]
    return None


def default_network(overrides: list[str], catalogue: Catalogue) -> list[str]:
    """The network when the command line names none: on the pixel games the algorithm's
    ``pixel_network`` (MinAtar's CNN for DQN; the policy-gradient family keeps the MLP, which learns
    faster there: benchmarks/results/minatar-2026-12-14.md), the Nature CNN for Atari, and the MLP (the group default)
    otherwise."""
    choice = _given(overrides)
    if "network" in choice:
        return overrides
    env, algo = choice.get("env"), catalogue.found.get(choice.get("algo") or _default_choice("algo"))
    if env_family(env) == "pixel" and algo is not None and algo.pixel_network is not None:
        overrides.append(f"network={algo.pixel_network}")
    if env == "atari":
        overrides.append("network=nature_cnn")
    return overrides


def check_overrides(overrides: list[str], once: bool = False) -> None:
    """Each override parses (Hydra's grammar error names no key) and, with ``once`` (a command line,
    where a key typed twice is a slip: Hydra would silently keep the last value), names its key once.
    A program's override list (``deeprl.learn``) is built by concatenation: there the last one wins."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    parser, seen = OverridesParser.create(), {}
    for item in overrides:
        key, _, value = item.partition("=")
        try:
            parser.parse_override(item)
        except Exception:  # Hydra's OverrideParseException: "no viable alternative at input ..."
            raise ConfigError(f"{key.lstrip('+~') or item}: cannot parse {value!r} as a value (lists are written [1,2], "
                              "strings with special characters quoted)") from None
        name = key.lstrip("+~")
        if once and name in seen:
            raise ConfigError(f"{name}: given twice ({seen[name]!r}, then {value!r}); give it once")
        seen[name] = value


def compose(overrides: list[str], catalogue: Catalogue) -> DictConfig:
    """Compose ``configs/config.yaml`` with command-line style ``overrides`` (no ``hydra.*`` keys)."""
    check_overrides(overrides)
    _check_group_choices(overrides, catalogue)
    overrides = default_network(open_mappings(whole_numbers(list(overrides), catalogue), catalogue), catalogue)
    register_configs(catalogue)
    GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(str(CONFIG_DIR), version_base="1.3", job_name="deeprl"):
            cfg = hydra_compose("config", overrides=list(overrides))
            tuned = id_choices(cfg, overrides, network=False)
            if tuned:  # its keys first (env.imports may register the id the network's choice reads)
                cfg = hydra_compose("config", overrides=[*overrides, *tuned])
            network = id_choices(cfg, overrides, tuned=False)
            return hydra_compose("config", overrides=[*overrides, *tuned, *network]) if network else cfg
    except ConfigError:
        raise
    except Exception as err:  # Hydra's override/composition errors are multi-line; keep the gist
        raise ConfigError(_wrong_type(err, overrides, catalogue) or _unknown(err, overrides, catalogue) or one_line(err)) from None
    finally:
        GlobalHydra.instance().clear()


def id_choices(cfg: DictConfig, overrides: list[str], tuned: bool = True, network: bool = True) -> list[str]:
    """The group choices env=gym's env makes, read off ``cfg`` (composed from ``overrides``, with its
    tuned config for the network's choice) and not given in them: its ``tuned`` config, keyed by the
    Gymnasium id (:func:`tuned_for_id`), and a CNN ``network`` where the env draws images, as the pixel
    games get theirs."""
    if cfg.env.get("name") != "gym":
        return []
    given, more = _given(overrides), []
    tuned_name = tuned_for_id(cfg.algo.name, cfg.env.id) if tuned and "tuned" not in given else None
    if tuned_name is not None:
        more.append(f"tuned={tuned_name}")
    if network and "network" not in given:
        more += image_network(cfg.env)
    return more


def tuned_for_id(algo: str, env_id: str | None) -> str | None:
    """``tuned/<algo>-<env.id>``'s option name where that file exists: env=gym's tuned configs are keyed by
    the Gymnasium id (``tuned/dqn-Acrobot-v1.yaml``; a namespace's ``/`` as ``-``), which the defaults
    list's ``${algo}-${env}`` (the group's option, ``gym``) cannot name."""
    if not env_id:
        return None
    name = f"{algo}-{env_id.replace('/', '-')}"
    return name if (CONFIG_DIR / "tuned" / f"{name}.yaml").is_file() else None


def whole_numbers(overrides: list[str], catalogue: Catalogue) -> list[str]:
    """``total_frames=1e5`` as ``total_frames=100000``: an integer key given a float that is a whole number, as
    Hydra users write budgets (Hydra parses ``1e5`` as a float, which an integer key refuses)."""
    rules = _rules_of(overrides, catalogue)
    out = []
    for item in overrides:
        key, sep, value = item.partition("=")
        rule = rules.get(key.lstrip("+~"))
        if sep and rule is not None and rule.kind in ("int", "int_or_auto") and re.fullmatch(r"[+-]?\d+(\.\d*)?[eE][+-]?\d+|[+-]?\d+\.0*", value):
            if float(value).is_integer():
                item = f"{key}={int(float(value))}"
        out.append(item)
    return out


def open_mappings(overrides: list[str], catalogue: Catalogue) -> list[str]:
    """``env.kwargs.continuous=true`` (and ``env.kwargs={...}``) as ``++env.kwargs.continuous=true``: a
    mapping of keyword arguments takes names no config declares, which Hydra's struct mode refuses
    without a ``+``; ``++`` adds a new name and overrides one already there."""
    mappings = [k for k, rule in _rules_of(overrides, catalogue).items() if rule.kind == "mapping"]
    out = []
    for item in overrides:
        key = item.partition("=")[0]
        if any(key == m or key.startswith(f"{m}.") for m in mappings):  # as typed: a + or ~ prefix is the user's
            item = f"++{item}"
        out.append(item)
    return out


def _rules_of(overrides: list[str], catalogue: Catalogue) -> dict:
    """The rules of every key in the run ``overrides`` compose (the network's aside)."""
    from deeprl.config.validation import config_rules

    choice = _given(overrides)
    algo = catalogue.found.get(choice.get("algo") or _default_choice("algo"))
    if algo is None:  # an unknown algorithm, which the group check names
        return {}
    return config_rules(algo, choice.get("env") or _default_choice("env"), choice.get("logger") or _default_choice("logger"))


def _unknown(err: BaseException, overrides: list[str], catalogue: Catalogue) -> str | None:
    """A key no config has, with the keys it was probably meant to be; None for any other error. Only the
    network's keys are open to new ones (``+network.hidden=128``: a custom network's own arguments)."""
    from deeprl.config.validation import unknown_key

    text = str(err)
    found = re.search(r"Could not override '([^']+)'", text) or re.search(r"Key '([^']+)' is not in struct", text)
    if found is None or found.group(1).startswith("network."):
        return None
    return unknown_key(found.group(1), list(_rules_of(overrides, catalogue)))


def _wrong_type(err: BaseException, overrides: list[str], catalogue: Catalogue) -> str | None:
    """A value a structured config's typed field refused as it merged (OmegaConf's ValidationError,
    inside Hydra's composition error), as the line the key's rule writes; None for any other error."""
    cause = err
    while cause is not None and not isinstance(cause, ValidationError):
        cause = cause.__cause__ or cause.__context__
    if cause is None or not cause.full_key:
        return None
    rule = _rules_of(overrides, catalogue).get(cause.full_key)
    expected = rule.describe() if rule is not None else f"a {getattr(cause.ref_type, '__name__', cause.ref_type)}"
    return f"{cause.full_key}: expected {expected}, got {show_value(cause.value)}"
