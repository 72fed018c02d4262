"""The runs below the directories given: each run directory read as deeprl wrote it (through
``deeprl/untrusted.py``), grouped by its config minus the seed, and its logged curves."""

from __future__ import annotations

import json
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from deeprl.config import ConfigError, flat_keys, load_run_config
from deeprl.config.files import SUMMARY_FILE, run_dir_holder
from deeprl.config.loggers import CSV_DIR, TB_DIR
from deeprl.untrusted import read_scalars, read_summary

IGNORED_KEYS = ("seed", "resume", "progress", "threads", "checkpoint.", "eval.video", "hydra.", "logger.")


@dataclass
class RunRecord:
    """One run directory: its resolved config (flattened), summary (None until it finishes) and status."""

    path: Path
    config: dict[str, Any]
    summary: dict | None
    status: str  # finished | diverged | running | crashed
    curve: list[tuple[int, float]] = field(default_factory=list)

    @property
    def seed(self) -> int:
        return int(self.config.get("seed", 0))


def find_runs(dirs: list[Path], skipped: list[str] | None = None) -> list[RunRecord]:
    """Every deeprl run directory at or below ``dirs`` (one holding ``config.yaml`` and ``train.log``).
    A run whose config or summary deeprl did not write as it stands (:func:`deeprl.untrusted.read_summary`)
    is left out, and why (naming the file and the key) appended to ``skipped``."""
    skipped = [] if skipped is None else skipped
    seen, runs = set(), []
    for root in dirs:
        for config_file in sorted(Path(root).rglob("config.yaml")):
            run_dir = config_file.parent.resolve()
            if run_dir in seen or not (run_dir / "train.log").is_file():
                continue
            seen.add(run_dir)
            try:
                runs.append(_read_run(run_dir))
            except ConfigError as err:
                skipped.append(f"{run_dir}: {str(err).removeprefix('directories: ')}")
    return runs


def _read_run(run_dir: Path) -> RunRecord:
    from omegaconf import OmegaConf

    # compare reads a run directory's files and runs none of its code: its config is only labels,
    # read as written (resolve=False: an interpolation is a string here, never expanded)
    loaded = load_run_config(run_dir, key="directories", trust_run_code=True)
    config = {k: tuple(v) if isinstance(v, list) else v  # hashable: groups are keyed by config
              for k, v in flat_keys(OmegaConf.to_container(loaded, resolve=False)).items()}
    seed = config.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int):
        raise ConfigError(f"directories: {run_dir / 'config.yaml'}: seed: expected an integer, got {show_value_of(seed)}")
    summary = read_summary(run_dir / SUMMARY_FILE, "directories") if (run_dir / SUMMARY_FILE).exists() else None
    if summary is not None:
        status = "crashed" if summary.get("crashed") else "diverged" if summary.get("diverged") else "finished"
    else:
        status = "running" if run_dir_holder(run_dir) is not None else "crashed"
    return RunRecord(run_dir, config, summary, status)


def _group_key(config: dict[str, Any]) -> tuple:
    return tuple(sorted((k, v) for k, v in config.items() if not k.startswith(IGNORED_KEYS)))


def group_runs(runs: list[RunRecord]) -> dict[str, list[RunRecord]]:
    """Runs grouped by config minus the seed, in a stable order, each group labelled by its algo
    (``ppo``), its env when the groups span several (``ppo gridworld``), and the keys whose values
    differ between groups of the same algo and env as ``key=value`` (what a sweep varied; not an
    algorithm's own defaults): ``ppo algo.lr=0.01``."""
    groups: dict[tuple, list[RunRecord]] = {}
    for run in runs:
        groups.setdefault(_group_key(run.config), []).append(run)
    configs = {key: dict(key) for key in groups}
    several_envs = len({c.get("env.name") for c in configs.values()}) > 1
    labelled: dict[str, list[RunRecord]] = {}
    for key, config in configs.items():
        peers = [c for c in configs.values() if same_task(c, config)]
        varied = [k for k in sorted(config) if k not in NAMES and len({show_value_of(c.get(k)) for c in peers}) > 1]
        names = [show_value_of(config.get(k)) for k in (NAMES if several_envs else NAMES[:1])]
        label = " ".join([*names, *(f"{k}={show_value_of(config.get(k))}" for k in varied)])
        labelled[label] = sorted(groups[key], key=lambda r: (r.seed, str(r.path)))
    return dict(sorted(labelled.items()))


def method_label(label: str, env: Any) -> str:
    """A group's label without its env: the method, compared across envs."""
    return " ".join(part for part in label.split(" ") if part != show_value_of(env))


NAMES = ("algo.name", "env.name")


def same_task(a: dict, b: dict) -> bool:
    return all(a.get(k) == b.get(k) for k in NAMES)


def show_value_of(value: Any) -> str:
    return "[" + ",".join(map(str, value)) + "]" if isinstance(value, tuple) else str(value)


def _logged_scalars(run_dir: Path) -> dict[str, list[tuple[int, float]]]:
    """A run's scalars by tag: from its TensorBoard events (``tb/``) or its CSV files
    (``csv/scalars/<tag>.csv``, logger=csv). W&B and MLflow keep theirs outside the run directory."""
    scalars_dir = run_dir / CSV_DIR / "scalars"
    if scalars_dir.is_dir():
        return {str(path.relative_to(scalars_dir).with_suffix("")): [(step, value) for step, value, _ in
                                                                     read_scalars(path, "directories")]
                for path in sorted(scalars_dir.rglob("*.csv"))}
    if not (run_dir / TB_DIR).is_dir():
        return {}
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    accumulator = EventAccumulator(str(run_dir / TB_DIR), size_guidance={"scalars": 0})
    accumulator.Reload()
    return {tag: [(e.step, e.value) for e in accumulator.Scalars(tag)] for tag in accumulator.Tags().get("scalars", [])}


def read_curves(runs: list[RunRecord], tag: str, skipped: list[str] | None = None) -> bool:
    """Each run's ``tag`` as (frames, value) pairs; one line if no run logged it. False (and a
    warning) when no run has scalars here at all (logger=none, wandb or mlflow): scores only. A run
    whose scalars are not numbers is dropped from ``runs``, and why appended to ``skipped``."""
    tags: set[str] = set()
    for run in list(runs):
        try:
            logged = _logged_scalars(run.path)
        except ConfigError as err:
            (skipped if skipped is not None else []).append(f"{run.path}: {str(err).removeprefix('directories: ')}")
            runs.remove(run)
            continue
        tags.update(logged)
        run.curve = logged.get(tag, [])
    if not tags:
        print("deeprl.compare: warning: no run kept its scalars in its directory (logger=none, wandb or mlflow): "
              "final scores only, no curves", file=sys.stderr)
        return False
    if not any(run.curve for run in runs):
        raise ConfigError(f"--tag: no run logged {tag!r}; the runs logged: {', '.join(sorted(tags)) or 'nothing'}")
    return True


NORMALIZATIONS = ("random,optimal",)


RETURN_TAGS = ("eval/episode_return", "train/episode_return")  # the curves --normalize rescales


def _env_keys(config: dict[str, Any]) -> dict[str, Any]:
    return {k[len("env."):]: list(v) if isinstance(v, tuple) else v for k, v in config.items() if k.startswith("env.")}


def normalize_runs(runs: list[RunRecord], tag: str) -> dict[str, dict]:
    """Rescale each run's final return (and its curve, for a return tag) to ``(R - random) /
    (optimal - random)`` with its env's references (:mod:`deeprl.references`); the raw return stays
    in the summary as ``eval_return_raw``. Returns the references by env name."""
    from deeprl.references import reference_scores

    found: dict[str, dict] = {}
    by_keys: dict[str, dict] = {}
    for run in runs:
        keys = _env_keys(run.config)
        cache = json.dumps(keys, sort_keys=True, default=str)
        if cache not in by_keys:
            try:
                by_keys[cache] = reference_scores(keys)
            except ValueError as err:
                raise ConfigError(f"--normalize: {err}") from None
        ref = by_keys[cache]
        low, span = ref["random"], ref["optimal"] - ref["random"]
        if abs(span) <= 1e-6 * max(1.0, abs(ref["optimal"])):
            raise ConfigError(f"--normalize: on {keys['name']} random play and the reference score coincide "
                              f"({low:.6g}): normalised scores would divide by zero")
        found.setdefault(str(keys["name"]), ref)
        if run.summary is not None and run.summary.get("eval_return_mean") is not None:
            raw = run.summary["eval_return_mean"]
            run.summary = {**run.summary, "eval_return_raw": raw, "eval_return_mean": (raw - low) / span}
        if tag in RETURN_TAGS:
            run.curve = [(step, (value - low) / span) for step, value in run.curve]
    return found


def latest_sweep(root: Path = Path("multirun")) -> Path:
    """The newest Hydra sweep directory (``multirun/<date>/<time>``)."""
    sweeps = sorted(p for p in root.glob("*/*") if p.is_dir())
    if not sweeps:
        raise ConfigError(f"--latest: expected a sweep under {root}/ (python -m deeprl.train -m ...), found none")
    return sweeps[-1]
