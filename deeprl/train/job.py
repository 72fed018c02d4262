"""One run: its envs and modules built, trained in its run directory, and ended any way but success
in one line with its exit status. The run directories this command made are passed along, so that
a refused run removes them again.

torch, TorchRL and the run's bookkeeping (``deeprl/run/``) are imported inside :func:`run_training`
and the job's endings, not at the top: the command answers a config error before them (well under a
second)."""

from __future__ import annotations

import contextlib
import functools
import io
import logging
import signal
import sys
import time
from pathlib import Path

from hydra.core.utils import setup_globals
from omegaconf import DictConfig, OmegaConf, open_dict
from omegaconf.errors import OmegaConfBaseException

from deeprl.algos import algorithms, catalogue
from deeprl.config import ConfigError, apply_threads, error_line
from deeprl.config.composition import one_line
from deeprl.config.devices import keep_local_ray_local
from deeprl.config.envs import action_kind
from deeprl.config.files import CHECKPOINT_DIR, CONFIG_FILE, LOG_FILE, Trust, check_run_dir
from deeprl.config.gym_ids import complete_gym_keys
from deeprl.config.validation import algorithm, validate
from deeprl.run.signals import Signalled, signalled_in
from deeprl.train.resolve import resume_config
from deeprl.train.sweeps import record, record_failure


def default_run_dir(cfg: DictConfig) -> Path:
    stamp = time.strftime("%Y-%m-%d_%H-%M-%S")
    return Path("runs") / f"{cfg.algo.name}-{cfg.env.name}" / f"{stamp}-s{cfg.seed}"


def run_training(cfg: DictConfig, run_dir: str | Path, network=None, command: str | None = None,
                 trust: Trust = Trust()) -> dict:
    """Train ``cfg.algo`` in ``run_dir``; returns the summary dict (also in summary.json). ``trust``
    is what the user's flags let a resumed run's directory do (a checkpoint without digests).

    The envs and the algorithm's modules are built, and what the config names from outside the run
    read (:meth:`~deeprl.algos.contract.Algorithm.read_inputs`), before the run directory is touched:
    a network or demonstrations that do not fit the env are refused in one line and leave nothing behind."""
    validate(cfg, catalogue())
    complete_gym_keys(cfg)  # env=gym's time limit and solved return, from its spec (resolve_config's already)
    asked = cfg.threads
    with open_dict(cfg):
        cfg.threads = apply_threads(asked)  # before any torch work; config.yaml records the number used
    keep_local_ray_local(cfg)  # before torchrl imports Ray (the Python API's path)
    from deeprl.envs.spaces import check_spaces
    from deeprl.loops import train
    from deeprl.run.directory import Run, StopAtBatchEnd
    from deeprl.tabular.runs import course_scorer

    algo = algorithm(cfg.algo.name, catalogue()).load()  # its module imports torch and TorchRL
    notes = io.StringIO()  # what building prints (notes on ignored network keys) goes to train.log too
    try:
        with contextlib.redirect_stdout(notes):
            env, eval_env = algo.make_envs(cfg)
            if action_kind(cfg.env.name) is None:  # an env that declares no action kind (env=gym): its spaces
                check_spaces(env, env_title(cfg.env), cfg.algo.name, algo.actions, deep_algorithms_actions(),
                             tuple(name for name, cls in algorithms().items() if cls.masks_actions))
            agent = algo(cfg, env, network)
            agent.read_inputs(env, trust)  # an expert, demonstrations: read and checked before the run directory
    except BaseException:
        print(notes.getvalue(), end="", flush=True)
        raise
    run = Run(cfg, run_dir, trust)
    with contextlib.closing(run), run.printing_to_log():
        print(
            f"deeprl: {cfg.algo.name} on {env_title(cfg.env)}, seed {cfg.seed}, {algo.budget(cfg)}, "
            f"device {cfg.device}, threads {cfg.threads}{' (auto)' if asked == 'auto' else ''}",
            flush=True,
        )
        print(f"run directory: {run.dir}", flush=True)
        print(notes.getvalue(), end="", flush=True)
        if command is not None:
            run.log_file.write(f"command: {command}\n")
        run.log_file.write("config:\n" + OmegaConf.to_yaml(cfg, resolve=True))  # the console gets the header only
        if algo.own_loop:  # the tabular methods and policy search: seconds long, most with no batch boundary to stop at
            summary = agent.learn(run, env, eval_env)
        else:
            # The first SIGINT/SIGTERM asks the loop to finish its batch and checkpoint; a second one interrupts.
            with StopAtBatchEnd() as run.stop:
                summary = train(agent, run, env, eval_env, scorer=course_scorer(cfg))  # a course MDP's scores
        print(f"run directory: {run.dir}")
        print(
            f"final evaluation: mean return {summary['eval_return_mean']:.2f} "
            f"± {summary['eval_return_std']:.2f} over {summary['eval_episodes']} episodes "
            f"({summary['frames']} frames, {summary['wall_seconds']:.1f} s)",
            flush=True,
        )
    return summary


def env_title(env_cfg) -> str:
    """The env as a run's header names it: ``gym (Acrobot-v1)``, ``mujoco (Hopper-v5)``, ``cartpole``."""
    detail = env_cfg.get("id") or env_cfg.get("make")
    return f"{env_cfg.name} ({detail})" if detail else env_cfg.name


def deep_algorithms_actions() -> dict[str, tuple[str, ...]]:
    """Each deep (or own-loop) algorithm's action kinds, by name: those an env's spaces may point to."""
    return {name: entry.actions for name, entry in catalogue().found.items() if entry.family != "tabular"}


def fail(err: Exception | str, status: int = 2) -> None:
    """One line on stderr and exit: 1 for a run that crashed (its traceback in train.log), 2 for bad
    input, 3 for a run that diverged, 4 for a full disk, 5 for a collection worker that died."""
    print(f"deeprl: error: {err}", file=sys.stderr, flush=True)
    sys.exit(status)


def run_job(cfg: DictConfig, run_dir: Path, trust: Trust, overrides: list[str], sweep: bool,
            resume_applied: bool, made: list[Path]) -> None:
    """One run (a sweep runs several): train, and end any way but success in one line. ``overrides``
    are the command's own (no ``hydra.*``); ``resume_applied``: ``cfg`` is a resumed run's already;
    ``made``: the directories this command made for the run (:func:`missing_dirs`; empty: the run
    directory alone)."""
    try:
        _train_job(cfg, run_dir, trust, overrides, sweep, resume_applied, made)
    except Signalled as err:  # no batch to finish: before the loop (torch's imports too), a tabular run, twice
        remove_made_dirs(made, run_dir)  # what this command made, while still empty
        print(f"deeprl: {interrupted_at_once(err, run_dir)}", file=sys.stderr, flush=True)
        # torch stopped mid-import never quiets its loggers: its exit hook's INFO lines would reach Hydra's log
        logging.getLogger("torch").setLevel(logging.WARNING)
        sys.exit(err.status)


def _train_job(cfg: DictConfig, run_dir: Path, trust: Trust, overrides: list[str], sweep: bool,
               resume_applied: bool, made: list[Path]) -> None:
    from deeprl.run.checkpoints import NoSpace
    from deeprl.run.directory import Diverged, Interrupted, WorkerDied

    # in a sweep, a run that fails fails alone: its line is printed and counted, the sweep goes on
    stop = functools.partial(record_failure, str(run_dir)) if sweep else fail
    try:
        if cfg.resume and not resume_applied:
            cfg = resume_config(cfg.resume, overrides, cfg, trust)
        run_training(cfg, run_dir, command=" ".join(["python -m deeprl.train", *overrides]), trust=trust)
        record(str(run_dir), 0)
    except ConfigError as err:
        remove_made_dirs(made, run_dir)  # the directory made for the run: a refused run leaves nothing behind
        stop(err)
    except Diverged as err:
        stop(err, status=3)
    except NoSpace as err:
        remove_made_dirs(made, run_dir)  # a run that could not start on a full disk: what Hydra made, while empty
        stop(err, status=4)
    except WorkerDied as err:
        stop(err, status=5)
    except Interrupted as err:  # a signal stops the whole sweep
        print(f"deeprl: {err}", file=sys.stderr, flush=True)
        sys.exit(128 + getattr(signal, err.signal_name))  # the shell's convention: 130 SIGINT, 143 SIGTERM
    except Exception as err:
        signalled = signalled_in(err)
        if signalled is not None:  # a signal that a library's clean-up turned into another error
            raise signalled from None
        log = run_dir / LOG_FILE
        if not log.is_file():  # before the run directory was taken (building the envs): Python's traceback
            remove_made_dirs(made, run_dir)
            raise
        # the run's Run wrote the traceback into train.log and the crash into summary.json
        stop(f"the run crashed ({error_line(err)}); the traceback is in {log}", status=1)


def interrupted_at_once(err: Signalled, run_dir: Path | None) -> str:
    """What a signal that stopped the run at once (no batch to finish) left in ``run_dir`` (None:
    before there was one)."""
    how = f"interrupted ({err})"
    if run_dir is not None and any((run_dir / CHECKPOINT_DIR).glob("checkpoint-*")):
        when = "before this batch's checkpoint" if err.twice else "before training went on"
        return f"{how} {when}; resume from its last checkpoint with: python -m deeprl.train resume={run_dir}"
    if run_dir is not None and (run_dir / CONFIG_FILE).is_file():
        return f"{how} before the run's first checkpoint: nothing to resume; the same command starts it over in {run_dir}"
    return f"{how} before the run began; nothing was written"


def checked_run_dir(asked: str | None, cfg: DictConfig, resolve: bool) -> tuple[str, list[Path]]:
    """The run directory this command asks for (``asked``: its ``hydra.run.dir``, else the resumed
    run's, else :func:`default_run_dir`), resolved if ``resolve`` and checked free, and the
    directories the run will make (:func:`missing_dirs`), which a refused run removes again. A
    ConfigError if it is not free."""
    run_dir = asked if asked is not None else str(cfg.resume or default_run_dir(cfg))  # resume: the same directory
    run_dir = resolved_run_dir(run_dir, cfg) if resolve else run_dir
    if "${" in run_dir:  # an interpolation left for Hydra's app (Run checks what it resolved to)
        return run_dir, []
    check_run_dir(run_dir, cfg.resume)
    return run_dir, missing_dirs(Path(run_dir))


def resolved_run_dir(run_dir: str, cfg: DictConfig) -> str:
    """``hydra.run.dir`` with its interpolations resolved as Hydra's app would: against the run's
    config, and Hydra's ``${now:...}``."""
    if "${" not in run_dir:
        return run_dir
    setup_globals()  # Hydra's resolvers (now), registered as its app registers them
    holder = OmegaConf.create(OmegaConf.to_container(cfg))
    with open_dict(holder):
        holder.hydra = {"run": {"dir": run_dir}}
    try:
        return str(holder.hydra.run.dir)
    except OmegaConfBaseException as err:
        raise ConfigError(f"hydra.run.dir: cannot resolve {run_dir!r} ({one_line(err)})") from None


def missing_dirs(path: Path) -> list[Path]:
    """The run directory and those of its parents that do not exist yet (deepest first): Hydra makes
    them all before its app starts, and a refused run removes them again."""
    missing = []
    for candidate in [path, *path.parents]:
        if candidate.exists():
            break
        missing.append(candidate.absolute())
    return missing


def remove_made_dirs(made: list[Path], run_dir: Path) -> None:
    """Remove the directories this command made (``made``; none noted: ``run_dir``), while they are empty."""
    for path in made or [run_dir.absolute()]:
        try:
            path.rmdir()
        except OSError:  # not empty (or not ours): what is above it stays too
            break
