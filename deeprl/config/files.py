"""Where configs live: the ``configs/`` directory Hydra composes from, and a run directory's resolved config."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf

from deeprl.config.keys import ConfigError

CONFIG_DIR = Path(__file__).resolve().parent.parent.parent / "configs"
CONFIG_FILE = "config.yaml"  # the resolved config in a run directory
LOG_FILE = "train.log"  # what the run printed, its traceback if it crashed
SUMMARY_FILE = "summary.json"  # how the run ended
CHECKPOINT_DIR = "checkpoints"
LOCK_FILE = "run.lock"  # held (flock) by the process running in the directory
GROUPS = ("algo", "env", "network", "logger")


def in_use(run_dir: Path, holder: str) -> ConfigError:
    return ConfigError(f"run directory: {run_dir} is in use by {holder}; give this run another "
                       "hydra.run.dir (or resume= once that one has stopped)")


def run_dir_holder(run_dir: Path) -> str | None:
    """Who holds ``run_dir``'s ``run.lock`` (``process <pid>``), or None when no live process does; the
    lock file is only read (taking the lock here and closing it releases it again)."""
    import fcntl  # POSIX; deeprl's runs are on Linux and macOS

    if not (run_dir / LOCK_FILE).is_file():
        return None
    with open(run_dir / LOCK_FILE, encoding="utf-8") as handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            return handle.read().strip() or "another process"
    return None


def check_run_dir(run_dir: str | Path, resume: str | Path | None) -> None:
    """A directory that holds a run (its config, log, summary or checkpoints) is only ever continued
    by ``resume=`` of that directory: a fresh run there would mix its curves, config and checkpoints
    with the old run's, and a resume elsewhere would put one run's checkpoint under another's config.
    Raises ConfigError naming the directory and what to do."""
    if not str(run_dir).strip():
        raise ConfigError("hydra.run.dir: expected a run directory, got '' (the working directory is not one)")
    path = Path(run_dir)
    if resume:
        if path.absolute().resolve() != Path(resume).absolute().resolve():
            raise ConfigError(f"hydra.run.dir: a resumed run goes on in its own directory ({resume}), got {run_dir}")
        return
    held = [name for name in (CONFIG_FILE, LOG_FILE, SUMMARY_FILE, CHECKPOINT_DIR) if (path / name).exists()]
    holder = run_dir_holder(path)
    if holder is not None:
        raise in_use(path, holder)
    if held:
        raise ConfigError(f"run directory: {run_dir} holds a run already ({held[0]}); continue it with "
                          f"resume={run_dir}, or give this run another hydra.run.dir")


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
