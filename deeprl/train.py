"""``python -m deeprl.train [key=value ...]``: compose the config -> validate -> train.

The overrides are composed with Hydra's compose API and validated once, so a bad key or value
fails with one line and exit status 2, before any run directory exists; a single run then trains
on that composition. Hydra's app runs only for what Hydra alone does, and composes again there:
a sweep (``-m``, each run composed by its launcher), Hydra's answering flags (``--cfg job``,
``--help``) and Hydra's own ``hydra.*`` keys other than ``hydra.run.dir``.

    python -m deeprl.train algo=dqn env=cartpole seed=1 algo.lr=5e-4
    python -m deeprl.train hydra.run.dir=runs/mine total_frames=20000
    python -m deeprl.train resume=runs/dqn-cartpole/2026-12-13_09-00-00-s0 total_frames=80000

Besides Hydra's flags, two of deeprl's own say what a resumed run's directory may do:
``--trust-run-code`` (build the networks its config names though deeprl does not ship them) and
``--load-unverified`` (load a checkpoint without file digests). They are flags, not keys, so that
the directory's own config can never grant them.
"""

from __future__ import annotations

import contextlib
import functools
import io
import logging
import os
import signal
import sys
import tempfile
import time
from pathlib import Path
from typing import Iterable

from omegaconf import DictConfig, OmegaConf, open_dict
from omegaconf.errors import OmegaConfBaseException

from deeprl.algos import catalogue
from deeprl.config import CONFIG_DIR, GROUPS, ConfigError, apply_threads, error_line, load_run_config
from deeprl.config.composition import check_overrides, compose, default_network, one_line, register_configs, whole_numbers
from deeprl.config.devices import keep_local_ray_local
from deeprl.config.files import CHECKPOINT_DIR, CONFIG_FILE, LOG_FILE, Trust, check_run_dir
from deeprl.config.validation import algorithm, validate
from deeprl.run.signals import Signalled, raising_on_signals, signalled_in


def _split(item: str) -> tuple[str, str]:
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
        key, value = _split(item)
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
    from hydra.core.override_parser.overrides_parser import OverridesParser

    return OverridesParser.create().parse_override(override).value()


def resolve_config(overrides: list[str], trust: Trust = Trust(), networks_given: bool = False) -> DictConfig:
    """Compose, apply resume, validate. Raises ConfigError with a one-line message."""
    given = dict(map(_split, overrides))
    # a resumed run's command composes with the run's own groups, so that its algo.* and env.* keys exist
    # (``resume=RUN algo.iterations=70``, not the default algorithm's keys)
    resume = _override_value(f"resume={given['resume']}") if "resume" in given else None
    saved = load_run_config(resume, trust_run_code=trust.run_code, networks_given=networks_given) if resume else None
    groups = [f"{group}={saved[group].name}" for group in ("algo", "env", "logger")
              if saved is not None and group not in given and OmegaConf.select(saved, f"{group}.name")]
    composed = compose([*groups, *(o for o in overrides if not _split(o)[0].startswith("hydra."))], catalogue())
    if "resume" in given and not composed.resume:  # resume= (empty, or null) is no run to continue
        raise ConfigError(f"resume: expected a run directory, got {given['resume']!r}")
    cfg = resume_config(composed.resume, overrides, composed, trust, networks_given) if composed.resume else composed
    try:
        OmegaConf.to_container(cfg, resolve=True)  # an interpolation that fails (${oc.env:UNSET}) fails here, once
    except OmegaConfBaseException as err:
        raise ConfigError(f"{err.full_key}: cannot resolve its value ({one_line(err)})") from None
    validate(cfg, catalogue())
    return cfg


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
    asked = cfg.threads
    with open_dict(cfg):
        cfg.threads = apply_threads(asked)  # before any torch work; config.yaml records the number used
    keep_local_ray_local(cfg)  # before torchrl imports Ray (the Python API's path)
    from deeprl.loops import train
    from deeprl.run.directory import Run
    from deeprl.tabular.runs import course_scorer

    algo = algorithm(cfg.algo.name, catalogue()).load()  # its module imports torch and TorchRL
    notes = io.StringIO()  # what building prints (notes on ignored network keys) goes to train.log too
    try:
        with contextlib.redirect_stdout(notes):
            env, eval_env = algo.make_envs(cfg)
            agent = algo(cfg, env, network)
            agent.read_inputs(env, trust)  # an expert, demonstrations: read and checked before the run directory
    except BaseException:
        print(notes.getvalue(), end="", flush=True)
        raise
    run = Run(cfg, run_dir, trust)
    with contextlib.closing(run), run.printing_to_log():
        print(
            f"deeprl: {cfg.algo.name} on {cfg.env.name}, seed {cfg.seed}, {algo.budget(cfg)}, "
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
            from deeprl.run.directory import StopAtBatchEnd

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


def fail(err: Exception | str, status: int = 2) -> None:
    """One line on stderr and exit: 1 for a run that crashed (its traceback in train.log), 2 for bad
    input, 3 for a run that diverged, 4 for a full disk, 5 for a collection worker that died."""
    print(f"deeprl: error: {err}", file=sys.stderr, flush=True)
    sys.exit(status)


def _hydra_app(trust: Trust = Trust()) -> None:
    """Hydra's app, for what only Hydra does: a sweep and its launchers, Hydra's answering flags
    (``--cfg``, ``--help``) and its own ``hydra.*`` keys. It composes the config again."""
    import hydra

    register_configs(catalogue())  # the dataclass-defined groups' options, before Hydra composes

    @hydra.main(config_path=str(CONFIG_DIR), config_name="config", version_base="1.3")
    def app(cfg: DictConfig) -> None:
        from hydra.core.hydra_config import HydraConfig
        from hydra.types import RunMode

        hc = HydraConfig.get()
        _run_job(cfg, Path(hc.runtime.output_dir), trust, list(hc.overrides.task),
                 sweep=hc.mode == RunMode.MULTIRUN, resume_applied=False)

    app()


def _run_job(cfg: DictConfig, run_dir: Path, trust: Trust, overrides: list[str], sweep: bool,
             resume_applied: bool) -> None:
    """One run (a sweep runs several): train, and end any way but success in one line. ``overrides``
    are the command's own (no ``hydra.*``); ``resume_applied``: ``cfg`` is a resumed run's already."""
    try:
        _train_job(cfg, run_dir, trust, overrides, sweep, resume_applied)
    except Signalled as err:  # no batch to finish: before the loop (torch's imports too), a tabular run, twice
        _remove_made_dirs(run_dir)  # what this command made, while still empty
        print(f"deeprl: {interrupted_at_once(err, run_dir)}", file=sys.stderr, flush=True)
        # torch stopped mid-import never quiets its loggers: its exit hook's INFO lines would reach Hydra's log
        logging.getLogger("torch").setLevel(logging.WARNING)
        sys.exit(err.status)


def _train_job(cfg: DictConfig, run_dir: Path, trust: Trust, overrides: list[str], sweep: bool,
               resume_applied: bool) -> None:
    from deeprl.run.checkpoints import NoSpace
    from deeprl.run.directory import Diverged, Interrupted, WorkerDied

    # in a sweep, a run that fails fails alone: its line is printed and counted, the sweep goes on
    stop = functools.partial(_record_failure, str(run_dir)) if sweep else fail
    try:
        if cfg.resume and not resume_applied:
            cfg = resume_config(cfg.resume, overrides, cfg, trust)
        run_training(cfg, run_dir, command=" ".join(["python -m deeprl.train", *overrides]), trust=trust)
        _record(str(run_dir), 0)
    except ConfigError as err:
        _remove_made_dirs(run_dir)  # the directory made for the run: a refused run leaves nothing behind
        stop(err)
    except Diverged as err:
        stop(err, status=3)
    except NoSpace as err:
        _remove_made_dirs(run_dir)  # a run that could not start on a full disk: what Hydra made, while empty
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
            _remove_made_dirs(run_dir)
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


# hydra/launcher=<name> -> (the Hydra plugin's module, the deeprl extra that installs it)
LAUNCHERS = {"joblib": ("hydra_plugins.hydra_joblib_launcher", "joblib"),
             "ray": ("hydra_plugins.hydra_ray_launcher", "ray-launcher"),
             "submitit_local": ("hydra_plugins.hydra_submitit_launcher", "submitit"),
             "submitit_slurm": ("hydra_plugins.hydra_submitit_launcher", "submitit")}


def _check_launcher(overrides: list[str]) -> None:
    """A Hydra launcher whose plugin is not installed: one line naming the extra (Hydra's own error is many)."""
    import importlib.util

    for item in overrides:
        key, value = _split(item)
        if key == "hydra/launcher" and value in LAUNCHERS:
            module, extra = LAUNCHERS[value]
            try:
                found = importlib.util.find_spec(module) is not None
            except ModuleNotFoundError:  # find_spec imports the parent first: no hydra_plugins at all without the extras
                found = False
            if not found:
                fail(ConfigError(f"hydra/launcher: {value} needs Hydra's plugin: pip install 'deeprl[{extra}]'"))


# Hydra's launchers hand each job's result back to Hydra, but hydra.main returns nothing to its caller, so a
# sweep's runs (in this process or in a launcher's workers) append their exit statuses to this file instead
SWEEP_STATUS = "DEEPRL_SWEEP_STATUS"


def _record(run_dir: str, status: int) -> None:
    path = os.environ.get(SWEEP_STATUS)
    if path and os.path.isdir(os.path.dirname(path)):  # not on another machine (hydra/launcher=ray on a cluster)
        with open(path, "a", encoding="utf-8") as handle:  # one short line per write: appends do not interleave
            handle.write(f"{status} {run_dir}\n")


def _record_failure(run_dir: str, err: Exception | str, status: int = 2) -> None:
    print(f"deeprl: error: {err}", file=sys.stderr, flush=True)
    _record(run_dir, status)


def _sweep(flags: list[str], overrides: list[str], trust: Trust) -> None:
    """Run a sweep; exit with the number of its runs that failed (0: all finished), after one line
    naming them."""
    with tempfile.TemporaryDirectory() as tmp:
        status = Path(tmp) / "status"
        os.environ[SWEEP_STATUS] = str(status)
        sys.argv = [sys.argv[0], *flags, *overrides]
        try:
            _hydra_app(trust)
        finally:
            del os.environ[SWEEP_STATUS]
        lines = status.read_text().splitlines() if status.exists() else []
    failed = [line.split(" ", 1)[1] for line in lines if not line.startswith("0 ")]
    if failed:
        print(f"deeprl: {len(failed)} of {len(lines)} runs of the sweep failed: {', '.join(failed)}", file=sys.stderr)
        sys.exit(min(len(failed), 125))


def main(argv: list[str] | None = None) -> None:
    with raising_on_signals():  # before torch is imported: a signal from here on is one line
        try:
            _main(argv)
        except Signalled as err:  # before Hydra's app made the run directory
            _interrupted_before_the_run(err)
        except Exception as err:
            signalled = signalled_in(err)
            if signalled is None:
                raise
            _interrupted_before_the_run(signalled)  # a signal that a library turned into its own error (OmegaConf's)


def _interrupted_before_the_run(err: Signalled) -> None:
    print(f"deeprl: {interrupted_at_once(err, None)}", file=sys.stderr, flush=True)
    sys.exit(err.status)


def _check_command_line(overrides: list[str]) -> None:
    """What the command line gets wrong before any config is composed: one line each."""
    if any(_split(o) == ("hydra/sweeper", "optuna") for o in overrides):
        fail(ConfigError("hydra/sweeper: Hydra's Optuna sweeper pins optuna<3, which conflicts with deeprl's "
                         "dependencies; run python -m deeprl.tune with the same keys (it reads configs/sweep/<algo>-<env>.yaml)"))
    _check_launcher(overrides)


def _main(argv: list[str] | None) -> None:
    argv = list(sys.argv[1:] if argv is None else argv)
    trust, argv = Trust.from_argv(argv)
    flags, overrides = _split_argv(argv)
    _check_flags(flags)
    _check_command_line(overrides)
    overrides = default_network(whole_numbers(overrides, catalogue()), catalogue())  # the same composition Hydra's app sees
    if not ANSWERS_ITSELF & set(flags):  # --help and the like print and exit; everything else is validated
        multirun = bool({"-m", "--multirun"} & set(flags))
        try:
            check_overrides(overrides, once=True)  # the hydra.* ones too, which compose() does not see
            for point in sweep_points(overrides) if multirun else [overrides]:
                cfg = resolve_config(point, trust)
                keep_local_ray_local(cfg)  # before Hydra's app imports torchrl, which imports Ray
        except ConfigError as err:
            fail(err)
        if multirun and {"--cfg", "-c"} & set(flags):  # Hydra takes one of -m and --cfg: every value was validated
            flags = [f for f in flags if f not in ("-m", "--multirun")]  # above; show the sweep's first run's config
            overrides, multirun = sweep_points(overrides)[0], False
        if multirun:
            return _sweep(flags, overrides, trust)
        if not _needs_hydras_app(flags, overrides):  # the one composition is the run's
            run_dir = _checked_run_dir(overrides, cfg, resolve=True)
            task = [o for o in overrides if not _split(o)[0].startswith("hydra.")]
            return _run_job(cfg, Path(run_dir), trust, task, sweep=False, resume_applied=True)
        run_dir = _checked_run_dir(overrides, cfg, resolve=False)
        if f"hydra.run.dir={run_dir}" not in overrides:
            overrides.append(f"hydra.run.dir={run_dir}")
    sys.argv = [sys.argv[0], *flags, *overrides]
    _hydra_app(trust)


def _needs_hydras_app(flags: list[str], overrides: list[str]) -> bool:
    """Whether a single run needs Hydra's app: Hydra's flags but ``--run``, and Hydra's keys but a
    ``hydra.run.dir`` that needs no Hydra resolver."""
    keys = dict(map(_split, overrides))
    return (not set(flags) <= {"-r", "--run"} or "${hydra:" in keys.get("hydra.run.dir", "")
            or any(key.startswith("hydra.") and key != "hydra.run.dir" for key in keys))


def _checked_run_dir(overrides: list[str], cfg: DictConfig, resolve: bool) -> str:
    """The run directory this command asks for (``hydra.run.dir``, else the resumed run's, else
    :func:`default_run_dir`), resolved if ``resolve`` and checked free; the directories it will
    make are noted so that a refused run removes them again."""
    asked = [value for key, value in map(_split, overrides) if key == "hydra.run.dir"]
    run_dir = asked[-1] if asked else str(cfg.resume or default_run_dir(cfg))  # resume: the same directory
    try:
        run_dir = resolved_run_dir(run_dir, cfg) if resolve else run_dir
        if "${" not in run_dir:  # an interpolation left for Hydra's app (Run checks what it resolved to)
            check_run_dir(run_dir, cfg.resume)
    except ConfigError as err:
        fail(err)
    if "${" not in run_dir:
        _MADE_DIRS[:] = _missing_dirs(Path(run_dir))
    return run_dir


def resolved_run_dir(run_dir: str, cfg: DictConfig) -> str:
    """``hydra.run.dir`` with its interpolations resolved as Hydra's app would: against the run's
    config, and Hydra's ``${now:...}``."""
    if "${" not in run_dir:
        return run_dir
    from hydra.core.utils import setup_globals

    setup_globals()  # Hydra's resolvers (now), registered as its app registers them
    holder = OmegaConf.create(OmegaConf.to_container(cfg))
    with open_dict(holder):
        holder.hydra = {"run": {"dir": run_dir}}
    try:
        return str(holder.hydra.run.dir)
    except OmegaConfBaseException as err:
        raise ConfigError(f"hydra.run.dir: cannot resolve {run_dir!r} ({one_line(err)})") from None


# The run directory and those of its parents that did not exist before this command (deepest first):
# Hydra makes them all before the app starts, and a refused run removes them again.
_MADE_DIRS: list[Path] = []


def _missing_dirs(path: Path) -> list[Path]:
    missing = []
    for candidate in [path, *path.parents]:
        if candidate.exists():
            break
        missing.append(candidate.absolute())
    return missing


def _remove_made_dirs(run_dir: Path) -> None:
    """Remove the run directory, and the parents this command made for it, while they are empty."""
    for path in _MADE_DIRS or [run_dir.absolute()]:
        try:
            path.rmdir()
        except OSError:  # not empty (or not ours): what is above it stays too
            break


# Hydra's flags that take a value (`--cfg job`), and those that answer without running anything.
VALUE_FLAGS = {"--cfg", "-c", "--package", "-p", "--config-path", "-cp", "--config-name", "-cn", "--config-dir", "-cd",
               "--experimental-rerun"}
ANSWERS_ITSELF = {"--help", "-h", "--hydra-help", "--version", "--info", "-i", "--shell-completion", "-sc"}


RUN_FLAGS = {"-m", "--multirun", "-r", "--run", "--resolve"}
CFG_VALUES = ("job", "hydra", "all")


def _check_flags(flags: list[str]) -> None:
    """Hydra's flags that deeprl refuses, or that Hydra would answer with its usage block: one line each."""
    known = VALUE_FLAGS | ANSWERS_ITSELF | RUN_FLAGS
    args = iter(flags)
    for flag in args:
        value = next(args, "") if flag in VALUE_FLAGS else None
        if flag == "--experimental-rerun":
            fail(ConfigError("--experimental-rerun: refused: Hydra unpickles the file it is given, which can run any "
                             "code; continue a run with resume=<run dir>, or repeat the command its train.log records"))
        if flag in ("--cfg", "-c") and value not in CFG_VALUES:
            fail(ConfigError(f"{flag}: expected one of {', '.join(CFG_VALUES)}, got {value!r}"))
        if flag not in known:
            shown = sorted(f for f in known | set(Trust.FLAGS) if f.startswith("--") and f != "--experimental-rerun")
            fail(ConfigError(f"{flag}: not a flag of python -m deeprl.train (expected key=value overrides or one of "
                             f"{', '.join(shown)})"))


def _split_argv(argv: list[str]) -> tuple[list[str], list[str]]:
    """(Hydra's flags with their values, the key=value overrides)."""
    flags, overrides, args = [], [], iter(argv)
    for arg in args:
        if arg.startswith("-"):
            flags.append(arg)
            if arg in VALUE_FLAGS:
                flags.append(next(args, ""))
        else:
            overrides.append(arg)
    return flags, overrides


def sweep_points(overrides: list[str]) -> list[list[str]]:
    """The override lists to validate a multirun by: every value of every sweep (``seed=0,1``,
    ``algo=dqn,ppo``, ``range(...)``) at least once, the other sweeps at their first value. Not the
    whole product (it can be large); each value is checked against the others' first."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    try:
        parsed = OverridesParser.create().parse_overrides(overrides)
    except Exception as err:  # Hydra's grammar errors: one line, as compose() makes them
        raise ConfigError(one_line(err)) from None
    choices = [[f"{o.get_key_element()}={v}" for v in o.sweep_string_iterator()] if o.is_sweep_override() else [item]
               for item, o in zip(overrides, parsed)]
    firsts = [values[0] for values in choices]
    points = [firsts]
    for i, values in enumerate(choices):
        points += [firsts[:i] + [value] + firsts[i + 1:] for value in values[1:]]
    return points


if __name__ == "__main__":
    main()
