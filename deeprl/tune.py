"""``python -m deeprl.tune algo=ppo env=cartpole [tune.*=...] [key=value ...]``: tune an algorithm's
keys with Optuna over a search-space file, ``configs/sweep/<algo>-<env>.yaml`` by default.

The search space is written as Hydra's Optuna sweeper writes it (``params:`` of override-grammar
sweeps: ``interval(a, b)``, ``tag(log, interval(a, b))``, ``tag(int, interval(a, b))``,
``range(a, b, step)``, ``choice(x, y)``). That plugin (hydra-optuna-sweeper, 1.2 and 1.3) pins
``optuna<3``, which needs SQLAlchemy 1.x, and its 1.1 release pins ``alembic<1.7``, which does not
import beside SQLAlchemy 2 (MLflow's and Optuna's own storage need it). So deeprl drives current
Optuna itself: ``study.optimize`` (Optuna's ask/tell loop, with its heartbeats) calls one deeprl run
per seed of a trial, in this process, and the trial's value is the mean of the runs' objective.

Each trial's runs are ordinary run directories (``<tune.dir>/trial-<n>-s<seed>``): TensorBoard,
``deeprl.compare`` and resume read them as any other. ``tune.storage=sqlite:///path.db`` keeps the
study on disk, so an interrupted study goes on where it stopped and several processes can share it
(``tune.trials`` counts the study's finished trials, whoever ran them). At the end:
``<tune.dir>/best.yaml`` (the best trial's keys, as a ``configs/tuned/`` file) and ``trials.csv``.
"""

from __future__ import annotations

import csv
import math
import os
import signal
import sys
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from omegaconf import OmegaConf

from deeprl.config import CONFIG_DIR, ConfigError
from deeprl.config.files import check_no_links
from deeprl.config.keys import CHOICE, FLOAT, INT, Rule, error_line, key, key_rules, show_value

SWEEP_DIR = CONFIG_DIR / "sweep"
# objective -> the study's direction: the final evaluation's mean return, or the wall-clock seconds or
# frames to the first solving evaluation
OBJECTIVES = {"eval_return": "maximize", "solve_seconds": "minimize", "solve_frames": "minimize"}


@dataclass
class TuneKeys:
    """``tune.*``: the study. Every other key is a run's, as ``deeprl.train`` takes it."""

    objective: str = key("eval_return", CHOICE(*OBJECTIVES),
                         "eval_return (maximised), solve_seconds or solve_frames (minimised; an unsolved run "
                         "scores unsolved_penalty x its wall-clock or total_frames)")
    trials: int = key(20, INT(1), "finished trials the study should hold (all processes sharing its storage together)")
    seeds: int = key(1, INT(1), "runs per trial, seeds seed .. seed+seeds-1; the trial's value is their mean")
    space: str | None = key(None, Rule("str_or_null"), "the search-space file (null: configs/sweep/<algo>-<env>.yaml)")
    storage: str | None = key(None, Rule("str_or_null"),
                              "an Optuna storage URL, e.g. sqlite:///runs/tune/ppo-cartpole.db: resumable and "
                              "shareable between processes (null: in memory, this process only)")
    study: str | None = key(None, Rule("str_or_null"), "the study's name in its storage (null: <algo>-<env>)")
    sampler: str = key("tpe", CHOICE("tpe", "random"), "Optuna's TPESampler or RandomSampler, seeded by seed")
    dir: str | None = key(None, Rule("str_or_null"), "where the trials' run directories go (null: runs/tune/<study>)")
    unsolved_penalty: float = key(2.0, FLOAT(1.0), "solve objectives: an unsolved run's score, times its budget")


# ---- the command line ---------------------------------------------------------------------------


def split_arguments(argv: list[str]) -> tuple[dict[str, Any], list[str]]:
    """(``tune.*`` keys, checked against :class:`TuneKeys`, with defaults filled in; the run's overrides)."""
    from deeprl.config.keys import key_defaults

    rules, values, overrides = key_rules(TuneKeys, "tune."), key_defaults(TuneKeys), []
    for item in argv:
        name, sep, text = item.partition("=")
        if not name.startswith("tune."):
            overrides.append(item)
            continue
        if name not in rules or not sep:
            raise ConfigError(f"{name}: unknown tune key; known: {', '.join(sorted(rules))}")
        value = _parse_value(text)
        if not rules[name].ok(value):
            raise ConfigError(f"{name}: expected {rules[name].describe()}, got {show_value(value)}")
        values[name[len("tune."):]] = value
    return values, overrides


def _parse_value(text: str) -> Any:
    """A command-line value typed as Hydra types it (``20`` an int, ``null`` None, ``tpe`` a string)."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    try:
        return OverridesParser.create().parse_override(f"v={text}").value()
    except Exception:
        return text


# ---- the search space -----------------------------------------------------------------------------


def load_space(path: Path) -> dict[str, Any]:
    """``{key: Hydra sweep}`` from a search-space file's ``params`` (one line if missing or malformed)."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    if not path.is_file():
        known = sorted(p.stem for p in SWEEP_DIR.glob("*.yaml"))
        raise ConfigError(f"tune.space: expected a search-space file, got {str(path)!r} (configs/sweep/ has: "
                          f"{', '.join(known) or 'none'})")
    try:
        loaded = OmegaConf.to_container(OmegaConf.load(path))
    except Exception as err:  # YAML's and OmegaConf's errors are many lines
        raise ConfigError(f"tune.space: {path} is not a search-space file ({error_line(err)})") from None
    params = loaded.get("params") if isinstance(loaded, dict) else None
    if not isinstance(params, dict) or not params:
        raise ConfigError(f"tune.space: {path} has no 'params:' mapping of key: sweep")
    parser, space = OverridesParser.create(), {}
    for name, text in params.items():
        try:
            space[name] = parser.parse_override(f"{name}={text}").value()
        except Exception:  # Hydra's grammar error is many lines
            raise ConfigError(f"{path}: {name}: cannot parse {text!r} as a sweep (interval(a, b), tag(log, "
                              f"interval(a, b)), range(a, b, step), choice(x, y))") from None
    return space


def _choice_text(value: Any) -> Any:
    """A categorical choice as Optuna stores it: a number, bool or string (a list becomes its override text)."""
    if isinstance(value, (bool, int, float, str)) or value is None:
        return value
    return "[" + ",".join(str(v) for v in value) + "]" if isinstance(value, list) else str(value)


def suggest(trial, name: str, sweep: Any) -> Any:
    """The trial's value for ``name`` from its sweep, as the Optuna sweeper maps them: a choice is
    categorical, a range an int (or a stepped float) with Hydra's exclusive stop, an interval a
    float (``log``: log-uniform; ``int``: an integer)."""
    from hydra.core.override_parser.types import ChoiceSweep, IntervalSweep, RangeSweep

    if isinstance(sweep, ChoiceSweep):
        return trial.suggest_categorical(name, [_choice_text(v) for v in sweep.list])
    if isinstance(sweep, RangeSweep):
        low, high = range_bounds(sweep)
        if all(isinstance(v, int) for v in (sweep.start, sweep.stop, sweep.step)):
            return trial.suggest_int(name, low, high, step=sweep.step)
        return trial.suggest_float(name, low, high, step=sweep.step)
    if isinstance(sweep, IntervalSweep):
        log = "log" in sweep.tags
        if "int" in sweep.tags:
            return trial.suggest_int(name, int(sweep.start), int(sweep.end), log=log)
        return trial.suggest_float(name, sweep.start, sweep.end, log=log)
    return sweep  # a plain value: fixed for every trial


def range_bounds(sweep) -> tuple[float, float]:
    """A Hydra ``range(start, stop, step)``'s first and last values (``stop`` is exclusive)."""
    count = math.ceil((sweep.stop - sweep.start) / sweep.step)
    if count < 1:
        raise ConfigError(f"tune.space: {sweep} holds no value")
    return sweep.start, sweep.start + (count - 1) * sweep.step


def _space_corners(space: dict[str, Any]) -> list[dict[str, Any]]:
    """A few points that together touch every bound and every choice of the space."""
    from hydra.core.override_parser.types import ChoiceSweep, IntervalSweep, RangeSweep

    values = {}
    for name, sweep in space.items():
        if isinstance(sweep, ChoiceSweep):
            values[name] = [_choice_text(v) for v in sweep.list]
        elif isinstance(sweep, RangeSweep):
            values[name] = list(range_bounds(sweep))
        elif isinstance(sweep, IntervalSweep):
            cast = int if "int" in sweep.tags else float
            values[name] = [cast(sweep.start), cast(sweep.end)]
        else:
            values[name] = [sweep]
    width = max(len(v) for v in values.values())
    return [{name: v[min(i, len(v) - 1)] for name, v in values.items()} for i in range(width)]


def check_space(space: dict[str, Any], overrides: list[str], path: Path) -> None:
    """Every key of the space names a key of the run's config, and its bounds and choices are values
    that key accepts: refused in one line before any trial."""
    from deeprl.train import resolve_config

    for point in _space_corners(space):
        try:
            resolve_config([*overrides, *(f"{k}={_override_text(v)}" for k, v in point.items())])
        except ConfigError as err:
            raise ConfigError(f"{path}: {err}") from None


def _override_text(value: Any) -> str:
    return str(value).lower() if isinstance(value, bool) else str(value)


# ---- the study ----------------------------------------------------------------------------------------


def run_score(summary: dict, objective: str, penalty: float, total_frames: int) -> float:
    """One run's objective: its final mean return, or its time or frames to solve, an unsolved run
    counting ``penalty`` times its whole budget (so it ranks behind every run that solved)."""
    if objective == "eval_return":
        return float(summary["eval_return_mean"])
    if objective == "solve_seconds":
        solved = summary.get("solve_seconds")
        return float(solved) if solved is not None else penalty * float(summary["wall_seconds"])
    solved = summary.get("solve_frames")
    return float(solved) if solved is not None else penalty * float(total_frames)


def make_study(tune: dict[str, Any], name: str, seed: int):
    """The study, in memory or in ``tune.storage`` (created, or loaded to go on), its sampler seeded."""
    import optuna

    storage = None
    if tune["storage"] is not None:
        if tune["storage"].startswith("sqlite:///"):
            Path(tune["storage"][len("sqlite:///"):]).parent.mkdir(parents=True, exist_ok=True)
        # Heartbeats: a trial whose process died (killed, a lost machine) is marked failed after the grace
        # period and run again once, instead of staying RUNNING in the study forever.
        storage = optuna.storages.RDBStorage(
            tune["storage"], heartbeat_interval=60, grace_period=180,
            heartbeat_stale_trial_callback=optuna.storages.RetryHeartbeatStaleTrialCallback(max_retry=1))
    study = optuna.create_study(study_name=name, storage=storage, load_if_exists=True,
                                direction=OBJECTIVES[tune["objective"]])
    if storage is not None:  # a stored study is resumed or shared: each process samples its own points
        seed = hash((seed, len(study.get_trials(deepcopy=False)), os.getpid())) % 2**32
    study.sampler = (optuna.samplers.TPESampler if tune["sampler"] == "tpe" else optuna.samplers.RandomSampler)(seed=seed)
    return study


def tune(argv: list[str]) -> dict[str, Any]:
    """Run the study the arguments describe; returns its best trial's number, value and keys."""
    try:
        import optuna
    except ImportError:
        raise ConfigError("tune: python -m deeprl.tune needs optuna: pip install 'deeprl[tune]'") from None
    from deeprl.train import resolve_config

    settings, overrides = split_arguments(argv)
    base = resolve_config(overrides)  # the run's own keys, checked first
    name = settings["study"] or f"{base.algo.name}-{base.env.name}"
    space_path = Path(settings["space"]) if settings["space"] else SWEEP_DIR / f"{base.algo.name}-{base.env.name}.yaml"
    space = load_space(space_path)
    check_space(space, overrides, space_path)
    out = Path(settings["dir"] or Path("runs") / "tune" / name)
    if out.is_dir():  # the trials' run directories and the results are written, and rewritten, in it
        check_no_links(out, "tune.dir")
    optuna.logging.set_verbosity(optuna.logging.WARNING)  # deeprl prints each trial's result itself
    # heartbeats and their retry callback are marked experimental since Optuna 2.8; they are what makes
    # a shared study survive a killed process, so they are used, without a warning on every start
    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
    study = make_study(settings, name, int(base.seed))
    finished = (optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.PRUNED, optuna.trial.TrialState.FAIL)

    interrupted: list = []
    objective = trial_objective(settings, overrides, space, out, int(base.seed), study, interrupted)

    def counted() -> int:  # the finished trials, but those a signal stopped
        return sum(not t.user_attrs.get("interrupted") for t in study.get_trials(deepcopy=False, states=finished))

    def stop_when_done(study, trial) -> None:
        if counted() >= settings["trials"]:
            study.stop()

    if counted() < settings["trials"]:
        study.optimize(objective, callbacks=[_report(settings["objective"]), stop_when_done])
    if interrupted:
        raise interrupted[0]
    return write_results(study, out, settings["objective"])


def trial_objective(settings: dict, overrides: list[str], space: dict, out: Path, seed: int, study, interrupted: list):
    """Optuna's objective: a trial's ``tune.seeds`` runs at its point of the space, their mean score.
    A signal stops the study after the run checkpointed (the error goes to ``interrupted``); the
    trial is marked so that it does not count toward ``tune.trials``."""
    from deeprl.run.directory import Diverged, Interrupted
    from deeprl.train import resolve_config, run_training

    def objective(trial) -> float:
        point = [f"{k}={_override_text(suggest(trial, k, sweep))}" for k, sweep in space.items()]
        scores = []
        for run_seed in range(seed, seed + settings["seeds"]):
            try:
                cfg = resolve_config([*overrides, *point, f"seed={run_seed}"])
                summary = run_training(cfg, out / f"trial-{trial.number:03d}-s{run_seed}",
                                       command=" ".join(["python -m deeprl.train", *overrides, *point, f"seed={run_seed}"]))
            except (ConfigError, Diverged) as err:  # keys that do not go together, or a run that diverged
                print(f"deeprl.tune: trial {trial.number} failed: {err}", flush=True)
                return float("nan")  # Optuna marks the trial failed (one warning line, no traceback)
            except Interrupted as err:  # SIGINT/SIGTERM: the run checkpointed; the study stops
                trial.set_user_attr("interrupted", True)
                interrupted.append(err)
                study.stop()
                return float("nan")
            scores.append(run_score(summary, settings["objective"], settings["unsolved_penalty"], cfg.total_frames))
            trial.set_user_attr(f"seed{run_seed}", scores[-1])
        return sum(scores) / len(scores)

    return objective


def _report(objective: str):
    def callback(study, trial) -> None:
        value = ("interrupted" if trial.user_attrs.get("interrupted") else "failed") if trial.value is None else \
            f"{objective} {trial.value:.4g}"
        best = study.best_trial.number if any(t.value is not None for t in study.trials) else None
        print(f"deeprl.tune: trial {trial.number} {value} {trial.params} (best: trial {best})", flush=True)
    return callback


def write_results(study, out: Path, objective: str) -> dict[str, Any]:
    """``best.yaml`` (the best trial's keys, nested as a configs/tuned/ file) and ``trials.csv``."""
    out.mkdir(parents=True, exist_ok=True)
    check_no_links(out, "tune.dir")  # again: a study can run for hours
    trials = study.get_trials(deepcopy=False)
    names = sorted({k for t in trials for k in t.params})
    with open(out / "trials.csv", "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["trial", "state", objective, *names])
        for t in trials:
            writer.writerow([t.number, t.state.name, t.value, *(t.params.get(k) for k in names)])
    if not any(t.value is not None for t in trials):
        raise ConfigError(f"tune: no trial of study {study.study_name!r} finished; see {out}")
    best = study.best_trial
    nested = OmegaConf.create()
    for k, v in best.params.items():
        OmegaConf.update(nested, k, OmegaConf.create(f"v: {v}").v if isinstance(v, str) else v, force_add=True)
    header = f"# deeprl.tune study {study.study_name!r}: trial {best.number}, {objective} {best.value:.6g}\n"
    (out / "best.yaml").write_text(header + OmegaConf.to_yaml(nested))
    return {"trial": best.number, "value": best.value, "params": dict(best.params), "dir": str(out)}


def main(argv: list[str] | None = None) -> None:
    from deeprl.train import fail

    argv = list(sys.argv[1:] if argv is None else argv)
    if {"-h", "--help"} & set(argv):
        print(__doc__)
        return
    from deeprl.run.directory import Interrupted

    try:
        best = tune(argv)
    except ConfigError as err:
        fail(err)
    except Interrupted as err:
        print(f"deeprl.tune: {err}; the study stopped (with tune.storage, the same command goes on)", file=sys.stderr)
        sys.exit(128 + getattr(signal, err.signal_name))
    params = " ".join(f"{k}={v}" for k, v in best["params"].items())
    print(f"deeprl.tune: best trial {best['trial']}: {best['value']:.6g} with {params}\n"
          f"  {best['dir']}/best.yaml holds these keys (copy it to configs/tuned/<algo>-<env>.yaml to make them "
          f"the defaults); report on other seeds than the ones tuned on")


if __name__ == "__main__":
    main()
