"""Where configs live: the ``configs/`` directory Hydra composes from, and a run directory's resolved config."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf

from deeprl.config.keys import ConfigError
from deeprl.config.loggers import CSV_DIR, TB_DIR
from deeprl.untrusted import TRUST_FLAG, UNVERIFIED_FLAG, check_no_interpolations, links_under, read_yaml

CONFIG_DIR = Path(__file__).resolve().parent.parent.parent / "configs"
CONFIG_FILE = "config.yaml"  # the resolved config in a run directory
LOG_FILE = "train.log"  # what the run printed, its traceback if it crashed
SUMMARY_FILE = "summary.json"  # how the run ended
CHECKPOINT_DIR = "checkpoints"
LOCK_FILE = "run.lock"  # held (flock) by the process running in the directory
VIDEO_DIR = "videos"  # evaluation episodes as GIFs
LOGGER_ID_FILE = "logger.json"  # the W&B or MLflow run a resumed run continues
WANDB_DIR = "wandb"  # W&B's files (offline runs to sync)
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


# What a run writes into its directory (and its figures, *.png): what a fresh run clears of a run that
# stopped before its first checkpoint (nothing else in the directory is touched).
RUN_OUTPUTS = (CONFIG_FILE, LOG_FILE, SUMMARY_FILE, CHECKPOINT_DIR, TB_DIR, CSV_DIR, VIDEO_DIR, WANDB_DIR, LOGGER_ID_FILE)


def stopped_before_first_checkpoint(run_dir: Path) -> bool:
    """Whether ``run_dir`` holds a run that can neither be resumed nor was finished: its config and
    logs, no ``summary.json`` and no checkpoint (a signal or a kill in its first minutes). Starting
    it over is the only way on, so a fresh run may take the directory (:func:`clear_stopped_run`)."""
    checkpoints = run_dir / CHECKPOINT_DIR
    return ((run_dir / CONFIG_FILE).is_file() and not (run_dir / SUMMARY_FILE).exists()
            and not (checkpoints.is_dir() and any(p.name.lstrip(".").startswith(("checkpoint-", "rejected-"))
                                                  and ".stage-" not in p.name for p in checkpoints.iterdir())))


def clear_stopped_run(run_dir: Path) -> list[str]:
    """Remove what a run that stopped before its first checkpoint wrote (:data:`RUN_OUTPUTS`, its
    figures), so that a fresh run in ``run_dir`` starts its curves, log and config anew instead of
    mixing them with the stopped one's. Call while holding ``run.lock``, after :func:`check_no_links`.
    Returns the names removed."""
    import shutil

    removed = []
    for path in sorted([*(run_dir / name for name in RUN_OUTPUTS), *run_dir.glob("*.png")]):
        if path.is_dir():
            shutil.rmtree(path)
        elif path.exists():
            path.unlink()
        else:
            continue
        removed.append(path.name)
    return removed


def check_run_dir(run_dir: str | Path, resume: str | Path | None) -> None:
    """A directory that holds a run (its config, log, summary or checkpoints) is only ever continued
    by ``resume=`` of that directory: a fresh run there would mix its curves, config and checkpoints
    with the old run's, and a resume elsewhere would put one run's checkpoint under another's config.
    The one exception is a run that stopped before its first checkpoint, which a fresh run replaces
    (:func:`stopped_before_first_checkpoint`). Raises ConfigError naming the directory and what to do."""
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
    if held and not stopped_before_first_checkpoint(path):
        raise ConfigError(f"run directory: {run_dir} holds a run already ({held[0]}); continue it with "
                          f"resume={run_dir}, or give this run another hydra.run.dir")


def check_no_links(root: Path, key: str, others: tuple[str, ...] = ()) -> None:
    """Refuse a symbolic link, or a file with a second hard link, anywhere under ``root`` (a
    directory a deeprl command writes into and prunes): ``tb/hparams`` linked elsewhere would have
    its target emptied, a linked ``compare/`` written into, a hard-linked ``train.log`` appended to
    under its other name. ``root`` itself may be a link (a run directory on another disk); what it
    holds may not, except in ``others``: its entries that another program writes and deeprl never
    writes into (W&B's ``wandb/`` holds W&B's own links). Raises ConfigError for ``key`` naming the link."""
    linked = links_under(root, skip=others)
    if linked:
        raise ConfigError(f"{key}: {linked}; deeprl writes and deletes only inside {root}, never through a link: "
                          "remove it")


# A run directory may come from someone else: what its config.yaml names is code (a network's
# ``_target_`` is imported and called, Gymnasium imports the module of an ``env.id`` like
# ``pkg:Env-v0``), so a loaded config runs only what deeprl ships unless the user trusts it.
# ``--load-unverified``: a checkpoint or demonstrations without file digests load only with it.


@dataclass(frozen=True)
class Trust:
    """What the user lets a run directory do beyond deeprl's rules, by a flag of this command (never
    by a key: the directory's own config must not grant it): run the code its config names
    (``--trust-run-code``), load a checkpoint without digests (``--load-unverified``)."""

    run_code: bool = False
    unverified: bool = False

    FLAGS = {TRUST_FLAG: "run_code", UNVERIFIED_FLAG: "unverified"}

    @classmethod
    def from_argv(cls, argv: list[str]) -> tuple["Trust", list[str]]:
        """(the trust the flags grant, ``argv`` without them)."""
        given = {cls.FLAGS[arg] for arg in argv if arg in cls.FLAGS}
        return cls(**dict.fromkeys(given, True)), [arg for arg in argv if arg not in cls.FLAGS]


def shipped_networks() -> set[str]:
    """The ``_target_`` of each network deeprl ships (``configs/network/*.yaml``)."""
    return {OmegaConf.load(path).get("_target_") for path in (CONFIG_DIR / "network").glob("*.yaml")}


def check_run_code(cfg: DictConfig, run_dir: str | Path, key: str, networks_given: bool = False) -> None:
    """Refuse a run directory's config that names code deeprl does not ship: any ``_target_``
    outside :func:`shipped_networks`, an ``env.id`` naming a module. With ``networks_given`` (the
    caller passes its own network, as ``learn`` and ``evaluate_run`` take one), the records of
    Python-API networks are not built from the config and are let through."""
    check_no_interpolations(cfg, Path(run_dir) / CONFIG_FILE, key)  # the config is then used as it is checked
    flat = flat_keys(OmegaConf.to_container(cfg, resolve=False))
    shipped = shipped_networks()
    for name, value in flat.items():
        node = name.rpartition(".")[0]
        if not name.endswith("_target_") or value in shipped:
            continue
        if networks_given and flat.get(f"{node}._python_api_") is True:
            continue
        raise ConfigError(f"{name}: {Path(run_dir) / CONFIG_FILE} names code that deeprl does not ship ({value!r}); "
                          f"a run directory's config runs it only if you trust the directory: {TRUST_FLAG}")
    env_id = flat.get("env.id")
    if isinstance(env_id, str) and ":" in env_id:
        raise ConfigError(f"env.id: {Path(run_dir) / CONFIG_FILE} names a module to import ({env_id!r}); a run "
                          f"directory's config runs it only if you trust the directory: {TRUST_FLAG}")
    for name in ("env.make", "env.imports", "env.wrappers"):  # env=gym: the user's env factory, the modules that
        # register envs, the wrappers around each copy
        if flat.get(name) is not None:
            raise ConfigError(f"{name}: {Path(run_dir) / CONFIG_FILE} names code to import ({flat[name]!r}); a run "
                              f"directory's config runs it only if you trust the directory: {TRUST_FLAG}")


def load_run_config(run_dir: str | Path, key: str = "resume", trust_run_code: bool = False,
                    networks_given: bool = False) -> DictConfig:
    """A run directory's resolved config; ``key`` names the argument in the error (resume, run_dir).
    It is read by :func:`deeprl.untrusted.read_yaml` (no aliases, no file beyond a config's size);
    unless ``trust_run_code``, one holding an interpolation, or naming code deeprl does not ship, is
    refused (:func:`check_run_code`)."""
    path = Path(run_dir) / CONFIG_FILE
    if not path.is_file():
        raise ConfigError(f"{key}: expected a run directory holding {CONFIG_FILE}, got {str(run_dir)!r}")
    cfg = read_yaml(path, key)
    if not isinstance(cfg, DictConfig) or not all(not OmegaConf.is_interpolation(cfg, group)
                                                  and isinstance(cfg.get(group), DictConfig) for group in ("algo", "env")):
        got = f"keys {', '.join(map(str, list(cfg)[:4])) or 'none'}" if isinstance(cfg, DictConfig) else "a list"
        raise ConfigError(f"{key}: {path} is not a run's config (expected a mapping with algo and env, got {got})")
    if not trust_run_code:
        check_run_code(cfg, run_dir, key, networks_given)
    return upgraded(cfg)


RECURRENT_KEYS = ("recurrent", "recurrent_size", "recurrent_layers")


def upgraded(cfg: DictConfig) -> DictConfig:
    """A run's config as the algorithms read it now. Recurrent PPO was ``algo=ppo algo.recurrent=lstm|gru``
    before it had its own module (``algo=recurrent_ppo``), and PPO, GAIL and RLHF runs of then carry
    ``algo.recurrent: none``: such a run directory still evaluates, resumes and exports."""
    algo = cfg.algo
    if algo.get("name") != "recurrent_ppo" and "recurrent" in algo:
        if algo.recurrent == "none":
            for name in RECURRENT_KEYS:
                algo.pop(name, None)
        elif algo.get("name") == "ppo":
            algo.name = "recurrent_ppo"
    return cfg


def run_config(run_dir: str | Path, network=None, trust_run_code: bool = False, key: str = "run_dir") -> DictConfig:
    """A finished run's config, checked before anything is built from it: it runs only the networks and
    envs deeprl ships unless ``trust_run_code``, and a Python-API network must be given (``network``).
    ``key`` is the config key or argument an error names."""
    cfg = load_run_config(run_dir, key=key, trust_run_code=True)  # read only: checked below
    if cfg.network.get("_python_api_") and network is None:
        raise ConfigError(f"network: this run used a Python-API network ({cfg.network._target_}); "
                          "evaluate it with deeprl.evaluate_run(run_dir, network=...)")
    if not trust_run_code:
        check_run_code(cfg, run_dir, key, networks_given=network is not None)
    return cfg


def flat_keys(node: Any, prefix: str = "") -> dict[str, Any]:
    """A config container's leaves under dotted keys (``{"algo": {"lr": 1e-3}}`` -> ``{"algo.lr": 1e-3}``)."""
    if not isinstance(node, dict):
        return {prefix[:-1]: node}
    out: dict[str, Any] = {}
    for k, v in node.items():
        out.update(flat_keys(v, f"{prefix}{k}."))
    return out
