"""Where configs live: the ``configs/`` directory Hydra composes from, and a run directory's resolved config."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf

from deeprl.config.keys import ConfigError

CONFIG_DIR = Path(__file__).resolve().parent.parent.parent / "configs"
CONFIG_FILE = "config.yaml"  # the resolved config in a run directory
GROUPS = ("algo", "env", "network", "logger")


def load_run_config(run_dir: str | Path, key: str = "resume") -> DictConfig:
    """A run directory's resolved config; ``key`` names the argument in the error (resume, run_dir)."""
    path = Path(run_dir) / CONFIG_FILE
    if not path.is_file():
        raise ConfigError(f"{key}: expected a run directory holding {CONFIG_FILE}, got {str(run_dir)!r}")
    return OmegaConf.load(path)


def flat_keys(node: Any, prefix: str = "") -> dict[str, Any]:
    """A config container's leaves under dotted keys (``{"algo": {"lr": 1e-3}}`` -> ``{"algo.lr": 1e-3}``)."""
    if not isinstance(node, dict):
        return {prefix[:-1]: node}
    out: dict[str, Any] = {}
    for k, v in node.items():
        out.update(flat_keys(v, f"{prefix}{k}."))
    return out
