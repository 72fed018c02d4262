"""Compose and validate a run's config: every user error becomes one clear line.

The config is composed by Hydra from ``configs/`` (groups ``algo``, ``env``, ``network``,
``logger`` and the automatic ``tuned/<algo>-<env>``). ``validate`` then checks every key's
type and range, and the cross-key rules (batch vs buffer, budget vs warm-up), before
anything is built. A failure raises :class:`ConfigError`, which the CLI prints as one line
``deeprl: error: <key>: expected ..., got ...`` and exits with status 2.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Iterable

from omegaconf import DictConfig, OmegaConf

if TYPE_CHECKING:
    import torch

# No torch, torchrl or env import at module level: a config error, --help and `import deeprl` answer
# without them (torch alone takes ~2 s to import, torchrl ~1.5 s more).

CONFIG_DIR = Path(__file__).resolve().parent.parent / "configs"
CONFIG_FILE = "config.yaml"  # the resolved config in a run directory
GROUPS = ("algo", "env", "network", "logger")


class ConfigError(ValueError):
    """A user-facing configuration error: the message is one line naming key, expected and actual."""


def group_options(group: str) -> list[str]:
    if group == "algo":  # each algorithm's keys are its Config dataclass, registered by register_algorithms()
        from deeprl.algos import algorithms

        return sorted(algorithms())
    return sorted(p.stem for p in (CONFIG_DIR / group).glob("*.yaml"))


def register_algorithms() -> None:
    """Put every algorithm's keys into Hydra's ConfigStore as the ``algo`` group's options
    (``algo=<name>``): the defaults of its Config dataclass, with ``name`` first."""
    from hydra.core.config_store import ConfigStore

    from deeprl.algos import algorithms

    store = ConfigStore.instance()
    for name, cls in algorithms().items():
        store.store(group="algo", name=name, node={"name": name, **key_defaults(cls.Config)})


def algorithm(name: Any):
    """The algorithm class of ``algo.name``, or a ConfigError naming the known ones."""
    from deeprl.algos import algorithms

    found = algorithms()
    if name not in found:
        raise ConfigError(f"algo.name: expected one of {', '.join(found)}, got {_show(name)}")
    return found[name]


def _check_group_choices(overrides: Iterable[str]) -> None:
    for item in overrides:
        key, sep, value = item.lstrip("+~").partition("=")
        if sep and key in GROUPS:
            allowed = group_options(key)
            if value not in allowed:
                raise ConfigError(f"{key}: unknown {key} {value!r}; allowed: {', '.join(allowed)}")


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


# Pixel games default to MinAtar's CNN (configs/network/minatar_cnn.yaml), Atari to the Nature CNN,
# unless network= is given. Env families by name, here so validation needs no env import
# (tests/test_course_envs.py checks them against deeprl.envs' GAMES and COURSE_MDPS).
PIXEL_ENVS = ("catch", "breakout", "freeway", "space_invaders")
COURSE_ENVS = ("gridworld", "chain", "five_state", "recycling", "bandit10", "frozenlake", "cliffwalking", "taxi")


def _default_choice(group: str) -> str | None:
    """The option ``configs/config.yaml``'s defaults list picks for ``group``."""
    for item in OmegaConf.load(CONFIG_DIR / "config.yaml").defaults:
        if isinstance(item, DictConfig) and group in item:
            return item[group]
    return None


def default_network(overrides: list[str]) -> list[str]:
    """The network when the command line names none: MinAtar's CNN for DQN on the pixel games, the
    Nature CNN for Atari, and the MLP (the group default) otherwise. The policy-gradient family keeps
    the MLP on the pixel games because it learns faster there: with the CNN PPO sat near 6 on
    Breakout for a million frames or more where the MLP passed 10 (README, "Pixel games")."""
    choice = {o.split("=", 1)[0].lstrip("+~"): o.split("=", 1)[1] for o in overrides if "=" in o}
    if "network" in choice:
        return overrides
    from deeprl.algos import algorithms

    env, algo = choice.get("env"), algorithms().get(choice.get("algo") or _default_choice("algo"))
    if env in PIXEL_ENVS and algo is not None and algo.pixel_network is not None:
        overrides.append(f"network={algo.pixel_network}")
    if env == "atari":
        overrides.append("network=nature_cnn")
    return overrides


def compose(overrides: list[str]) -> DictConfig:
    """Compose ``configs/config.yaml`` with command-line style ``overrides`` (no ``hydra.*`` keys)."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    _check_group_choices(overrides)
    overrides = default_network(list(overrides))
    register_algorithms()
    GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(str(CONFIG_DIR), version_base="1.3", job_name="deeprl"):
            return hydra_compose("config", overrides=list(overrides))
    except ConfigError:
        raise
    except Exception as err:  # Hydra's override/composition errors are multi-line; keep the gist
        raise ConfigError(one_line(err)) from None
    finally:
        GlobalHydra.instance().clear()


# --------------------------------------------------------------------------------------------
# Rules: one per key. The composed YAML is the schema of which keys exist; these say what
# values are allowed. A key that a user adds with +key=... but no rule knows is refused.


@dataclass(frozen=True)
class Rule:
    kind: str  # int | float | bool | str | choice | int_list | str_or_null | float_or_null | int_or_auto | any
    low: float | None = None
    high: float | None = None
    low_open: bool = False  # True: value must be > low (not >=)
    choices: tuple[str, ...] = ()

    def describe(self) -> str:
        if self.kind == "choice":
            return f"one of {', '.join(self.choices)}"
        what = {"int": "an integer", "float": "a number", "bool": "true or false", "str": "a string",
                "int_list": "a non-empty list of positive integers", "str_or_null": "a path or null",
                "float_or_null": "a number or null", "int_or_auto": "auto or an integer", "any": "a value"}[self.kind]
        if self.low is not None and self.high is not None:
            left = "(" if self.low_open else "["
            return f"{what} in {left}{self.low:g}, {self.high:g}]"
        if self.low is not None:
            return f"{what} {'>' if self.low_open else '>='} {self.low:g}"
        return what

    def ok(self, value: Any) -> bool:
        if self.kind == "any":
            return True
        if self.kind in ("str_or_null", "float_or_null") and value is None:
            return True
        if self.kind == "int_or_auto" and value == "auto":
            return True
        if self.kind == "choice":
            return value in self.choices
        if self.kind == "bool":
            return isinstance(value, bool)
        if self.kind in ("str", "str_or_null"):
            return isinstance(value, str)
        if self.kind == "int_list":
            return isinstance(value, (list, tuple)) and len(value) > 0 and all(
                isinstance(v, int) and not isinstance(v, bool) and v > 0 for v in value
            )
        if self.kind in ("int", "int_or_auto") and (not isinstance(value, int) or isinstance(value, bool)):
            return False
        if self.kind in ("float", "float_or_null") and (
            not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value)
        ):
            return False  # nan passes every comparison and inf every lower bound: neither is a setting
        if self.low is not None and (value <= self.low if self.low_open else value < self.low):
            return False
        return self.high is None or value <= self.high


def INT(low=None, high=None, low_open=False):
    return Rule("int", low, high, low_open)


def FLOAT(low=None, high=None, low_open=False):
    return Rule("float", low, high, low_open)


def CHOICE(*choices):
    return Rule("choice", choices=choices)


BOOL = Rule("bool")
UNIT = FLOAT(0.0, 1.0)  # probabilities, discounts
MAYBE_FLOAT = Rule("float_or_null")


def key(default: Any, rule: Rule, doc: str):
    """One config key of a dataclass: its default, its allowed values and what it does (the field's
    metadata holds the rule and the doc; :func:`key_rules` reads them for validation)."""
    if isinstance(default, (list, dict)):
        return field(default_factory=lambda: copy.deepcopy(default), metadata={"rule": rule, "doc": doc})
    return field(default=default, metadata={"rule": rule, "doc": doc})


def key_rules(config: type, prefix: str) -> dict[str, Rule]:
    """``{prefix + name: rule}`` of a :func:`key` dataclass."""
    return {f"{prefix}{f.name}": f.metadata["rule"] for f in dataclasses.fields(config)}


def key_defaults(config: type) -> dict[str, Any]:
    """The defaults of a :func:`key` dataclass as a plain dict (what Hydra composes)."""
    return {f.name: f.default_factory() if f.default_factory is not dataclasses.MISSING else f.default
            for f in dataclasses.fields(config)}


def key_docs(config: type) -> dict[str, str]:
    return {f.name: f.metadata["doc"] for f in dataclasses.fields(config)}

COMMON_RULES: dict[str, Rule] = {
    "seed": INT(0),
    "device": CHOICE("cpu", "cuda", "auto"),
    "threads": Rule("int_or_auto", 1),
    "total_frames": INT(1),
    "resume": Rule("str_or_null"),
    "progress": CHOICE("auto", "bar", "lines", "off"),
    "compile": BOOL,
    "cudagraphs": BOOL,
    "eval.episodes": INT(1),
    "eval.interval_frames": INT(1),
    "eval.seed_offset": INT(0),
    "eval.stop_on_solve": BOOL,
    "eval.video": BOOL,
    "eval.video_every": INT(0),
    "checkpoint.interval_frames": INT(1),
    "checkpoint.keep_last": INT(1),
    "checkpoint.replay_buffer": BOOL,
    "logger.name": CHOICE("tensorboard", "none"),
    "env.name": Rule("str"),
    "env.num_envs": INT(1),
    "env.solved_return": FLOAT(),
}

ENV_RULES: dict[str, dict[str, Rule]] = {
    "cartpole": {"env.max_episode_steps": INT(1)},
    "cartpole_gym": {"env.max_episode_steps": INT(1)},
    **{game: {"env.max_episode_steps": INT(1), "env.sticky": UNIT, "env.frame_stack": INT(1),
              "env.solved_return": Rule("float_or_null")}
       for game in PIXEL_ENVS},
    "atari": {"env.id": Rule("str"), "env.max_episode_steps": INT(1), "env.frame_skip": INT(1), "env.noop_max": INT(0),
              "env.frame_stack": INT(1), "env.screen_size": INT(36), "env.sticky": UNIT, "env.life_loss_terminal": BOOL,
              "env.solved_return": Rule("float_or_null")},
}


ENV_SHARED_KEYS = ("name", "num_envs", "solved_return")


def env_defaults(name: str) -> dict[str, Any]:
    """The env's own parameters from ``configs/env/<name>.yaml``: the one definition of an env's
    defaults, read by ``make_env`` and composed by the CLI (``env=<name>``) alike. Excludes the
    keys every env shares (``name``, ``num_envs``, ``solved_return``)."""
    path = CONFIG_DIR / "env" / f"{name}.yaml"
    if not path.is_file():
        return {}
    node = OmegaConf.load(path)
    return {k: OmegaConf.to_object(v) if OmegaConf.is_config(v) else v
            for k, v in node.items() if k not in ENV_SHARED_KEYS}


def _course_env_rules() -> dict[str, dict[str, Rule]]:
    """Rules for the course envs' MDP parameters, typed by their values in ``configs/env/<env>.yaml``
    (the one definition of an env's defaults; the MDP builders check ranges themselves, and
    validate() builds the MDP once)."""
    kinds = {bool: BOOL, int: INT(), float: FLOAT(), str: Rule("str")}
    rules = {}
    for env in COURSE_ENVS:
        env_rules = {"env.max_episode_steps": INT(1), "env.solved_return": Rule("float_or_null")}
        for key, value in env_defaults(env).items():
            env_rules.setdefault(f"env.{key}", kinds.get(type(value), Rule("any")))
        rules[env] = env_rules
    return rules


ENV_RULES.update(_course_env_rules())

def _flat(cfg: DictConfig, prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key in cfg:
        value = cfg[key]
        path = f"{prefix}{key}"
        if isinstance(value, DictConfig):
            out.update(_flat(value, path + "."))
        else:
            out[path] = OmegaConf.to_object(value) if OmegaConf.is_config(value) else value
    return out


def _show(value: Any) -> str:
    return f"{value!r} ({type(value).__name__})" if isinstance(value, str) else repr(value)


def validate(cfg: DictConfig) -> None:
    """Raise ConfigError on the first bad key, naming the key, the allowed values and the value."""
    algo, env = algorithm(cfg.algo.get("name")), cfg.env.get("name")
    rules = {**COMMON_RULES, **ENV_RULES.get(env, {}), "algo.name": CHOICE(algo.name), **key_rules(algo.Config, "algo.")}
    values = {k: v for k, v in _flat(cfg).items() if not k.startswith(("network.", "hydra."))}
    for key, value in values.items():
        rule = rules.get(key)
        if rule is None:
            group = key.split(".")[0] if "." in key else None
            known = sorted(k for k in rules if (k.split(".")[0] == group if group else "." not in k))
            raise ConfigError(f"{key}: unknown config key; known keys here: {', '.join(known)}")
        if not rule.ok(value):
            raise ConfigError(f"{key}: expected {rule.describe()}, got {_show(value)}")
    for key in rules:
        if key not in values:
            raise ConfigError(f"{key}: missing from the config")
    _check_default_network(cfg)
    _cross_checks(cfg)


# deeprl's MLP's keys, checked before anything is built (other networks check their own keys when built)
MLP_RULES = {"network.hidden_sizes": Rule("int_list"), "network.activation": CHOICE("relu", "tanh", "elu", "gelu", "silu")}


def _check_default_network(cfg: DictConfig) -> None:
    network = cfg.get("network")
    if not isinstance(network, DictConfig) or network.get("_target_") != "deeprl.nets.MLP":
        return
    for key, rule in MLP_RULES.items():
        value = OmegaConf.select(cfg, key)
        value = OmegaConf.to_object(value) if OmegaConf.is_config(value) else value
        if not rule.ok(value):
            raise ConfigError(f"{key}: expected {rule.describe()}, got {_show(value)}")


def _check_course_env(cfg: DictConfig) -> None:
    """Build the course MDP once, so its builder's range checks become one-line config errors."""
    from deeprl.envs import env_kwargs, make_mdp

    params = {k: v for k, v in env_kwargs(cfg.env).items() if k != "max_episode_steps"}
    try:  # make_mdp turns the YAML's lists into the builders' tuples
        make_mdp(cfg.env.name, **params)
    except (ValueError, KeyError) as err:
        message = str(err.args[0]) if err.args else type(err).__name__  # a KeyError's str() is quoted
        raise ConfigError(message if message.startswith("env.") else f"env.{message}") from None


def _cross_checks(cfg: DictConfig) -> None:
    a, e = algorithm(cfg.algo.name), cfg.env
    if (cfg.compile or cfg.cudagraphs) and a.family == "tabular":
        raise ConfigError(f"compile: the tabular algo {a.name!r} has no network to compile")
    if a.family == "tabular" and e.name not in COURSE_ENVS:
        raise ConfigError(f"env: {a.name} needs a tabular course env ({', '.join(COURSE_ENVS)}), got {e.name!r}")
    a.check(cfg)
    # Last, the checks that import torch (and build a course MDP): every other error answers without it.
    if cfg.device == "cuda" or cfg.cudagraphs:
        import torch

        if cfg.device == "cuda" and not torch.cuda.is_available():
            raise ConfigError("device: expected cpu or auto on this machine (torch.cuda.is_available() is False), got 'cuda'")
        if cfg.cudagraphs and resolve_device(cfg.device).type != "cuda":
            raise ConfigError(f"cudagraphs: CUDA graphs need device=cuda, got device={cfg.device}")
    if e.name in COURSE_ENVS:
        _check_course_env(cfg)


def policy_acceleration(cfg: DictConfig) -> dict:
    """The collector's ``compile_policy`` / ``cudagraph_policy`` from the ``compile`` and
    ``cudagraphs`` switches (both off by default: on 2 CPU cores compiling the small policies costs
    more than it saves)."""
    return {"compile_policy": True if cfg.compile else None, "cudagraph_policy": True if cfg.cudagraphs else None}


def resolve_device(name: str) -> torch.device:
    import torch

    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    return torch.device(name)


def resolve_threads(threads: int | str) -> int:
    """Torch's intra-op threads for one run. ``auto`` is 1: the networks here are small, and on 2 cores
    a second busy process beside a 2-thread run makes both several times slower (OpenMP's spinning
    threads oversubscribe the cores), while a second thread for a run alone gained at most a quarter
    (README, "Threads")."""
    return 1 if threads == "auto" else int(threads)


def apply_threads(threads: int | str) -> int:
    """Set torch's intra-op thread count (before the run does any torch work); returns it."""
    import torch

    n = resolve_threads(threads)
    torch.set_num_threads(n)
    return n




def load_run_config(run_dir: str | Path, key: str = "resume") -> DictConfig:
    """A run directory's resolved config; ``key`` names the argument in the error (resume, run_dir)."""
    path = Path(run_dir) / CONFIG_FILE
    if not path.is_file():
        raise ConfigError(f"{key}: expected a run directory holding {CONFIG_FILE}, got {str(run_dir)!r}")
    return OmegaConf.load(path)
