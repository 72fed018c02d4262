"""A run's config: its keys (each defined once, :mod:`deeprl.config.keys`), where configs live, the
envs' and the run's keys, devices and threads: the layer below everything (no torch, no
algorithms). Composing with Hydra (:mod:`deeprl.config.composition`) and validating
(:mod:`deeprl.config.validation`) take the algorithms from their caller, as a
:class:`~deeprl.config.catalogue.Catalogue`, and are imported from their modules."""

from deeprl.config.devices import apply_threads, policy_acceleration, resolve_device, resolve_threads
from deeprl.config.envs import COURSE_ENVS, ENV_SHARED_KEYS, PIXEL_ENVS, env_defaults
from deeprl.config.files import CONFIG_DIR, CONFIG_FILE, GROUPS, flat_keys, load_run_config
from deeprl.config.keys import (
    BOOL,
    CHOICE,
    FLOAT,
    INT,
    MAYBE_FLOAT,
    MLP_RULES,
    UNIT,
    ConfigError,
    Rule,
    error_line,
    key,
    key_defaults,
    key_docs,
    key_rules,
    show_value,
)

__all__ = ["BOOL", "CHOICE", "CONFIG_DIR", "CONFIG_FILE", "COURSE_ENVS", "ENV_SHARED_KEYS", "FLOAT", "GROUPS", "INT", "flat_keys",
           "MAYBE_FLOAT", "MLP_RULES", "PIXEL_ENVS", "UNIT", "ConfigError", "Rule", "apply_threads", "env_defaults", "error_line",
           "key", "key_defaults", "key_docs", "key_rules", "load_run_config", "policy_acceleration", "resolve_device",
           "resolve_threads", "show_value"]
