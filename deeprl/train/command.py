"""The command line of ``python -m deeprl.train``: deeprl's flags and Hydra's, checked in one line
each; the overrides composed and validated once (every point of a sweep); then the one run, or
Hydra's app for what only Hydra does (a sweep and its launchers, ``--cfg``, ``--help``, ``hydra.*``
keys), which composes again. Hydra parses the overrides (its grammar, its sweeps); what is checked
here is only what Hydra would answer with its usage block or a traceback."""

from __future__ import annotations

import sys
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from omegaconf import DictConfig

from deeprl.algos import catalogue
from deeprl.config import CONFIG_DIR, ConfigError
from deeprl.config.composition import (
    check_overrides,
    default_network,
    id_choices,
    open_mappings,
    register_configs,
    whole_numbers,
)
from deeprl.config.devices import keep_local_ray_local
from deeprl.config.files import Trust
from deeprl.run.signals import Signalled, raising_on_signals, signalled_in
from deeprl.train.job import checked_run_dir, fail, interrupted_at_once, run_job
from deeprl.train.resolve import resolve_config, split_override
from deeprl.train.sweeps import check_launcher, sweep, sweep_points

# Hydra's flags that take a value (`--cfg job`), and those that answer without running anything.
VALUE_FLAGS = {"--cfg", "-c", "--package", "-p", "--config-path", "-cp", "--config-name", "-cn", "--config-dir", "-cd",
               "--experimental-rerun"}
ANSWERS_ITSELF = {"--help", "-h", "--hydra-help", "--version", "--info", "-i", "--shell-completion", "-sc"}
RUN_FLAGS = {"-m", "--multirun", "-r", "--run", "--resolve"}
CFG_VALUES = ("job", "hydra", "all")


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


def _main(argv: list[str] | None) -> None:
    argv = list(sys.argv[1:] if argv is None else argv)
    trust, argv = Trust.from_argv(argv)
    flags, overrides = split_argv(argv)
    try:
        check_flags(flags)
        _check_command_line(overrides)
    except ConfigError as err:
        fail(err)
    overrides = default_network(open_mappings(whole_numbers(overrides, catalogue()), catalogue()), catalogue())  # as Hydra's app composes
    made: list[Path] = []  # the directories this command makes for its one run
    if not ANSWERS_ITSELF & set(flags):  # --help and the like print and exit; everything else is validated
        multirun = bool({"-m", "--multirun"} & set(flags))
        try:
            cfg, choices = _validated(overrides, multirun, trust)
        except ConfigError as err:
            fail(err)
        if multirun and {"--cfg", "-c"} & set(flags):  # Hydra takes one of -m and --cfg: every value was validated
            flags = [f for f in flags if f not in ("-m", "--multirun")]  # above; show the sweep's first run's config
            overrides, multirun = sweep_points(overrides)[0], False
        if multirun:
            return sweep(flags, [*overrides, *choices], lambda: hydra_app(trust, []))
        asked = next((value for key, value in reversed(list(map(split_override, overrides))) if key == "hydra.run.dir"), None)
        one_composition = not _needs_hydras_app(flags, overrides)  # then the one composition is the run's
        try:
            run_dir, made = checked_run_dir(asked, cfg, resolve=one_composition)
        except ConfigError as err:
            fail(err)
        if one_composition:
            task = [o for o in overrides if not split_override(o)[0].startswith("hydra.")]
            return run_job(cfg, Path(run_dir), trust, task, sweep=False, resume_applied=True, made=made)
        if f"hydra.run.dir={run_dir}" not in overrides:
            overrides.append(f"hydra.run.dir={run_dir}")
        overrides += choices
    sys.argv = [sys.argv[0], *flags, *overrides]
    hydra_app(trust, made)


def _validated(overrides: list[str], multirun: bool, trust: Trust) -> tuple[DictConfig, list[str]]:
    """Every run's config resolved and validated (a sweep's every point), the last one, and the group
    choices compose() adds for env=gym (:func:`deeprl.config.composition.id_choices`), which Hydra's
    app, composing again from the command line, needs given."""
    check_overrides(overrides, once=True)  # the hydra.* ones too, which compose() does not see
    choices = set()
    for point in sweep_points(overrides) if multirun else [overrides]:
        cfg = resolve_config(point, trust)
        keep_local_ray_local(cfg)  # before Hydra's app imports torchrl, which imports Ray
        choices.add(tuple(id_choices(cfg, point)))
    if len(choices) > 1:  # Hydra's app composes every point with the same group choices
        raise ConfigError(f"env.id: a sweep's env=gym ids take different tuned configs or networks "
                          f"({' and '.join(' '.join(c) or 'none' for c in sorted(choices))}); sweep one id at a time")
    return cfg, list(next(iter(choices)))


def hydra_app(trust: Trust, made: list[Path]) -> None:
    """Hydra's app, for what only Hydra does: a sweep and its launchers, Hydra's answering flags
    (``--cfg``, ``--help``) and its own ``hydra.*`` keys. It composes the config again, from
    ``sys.argv``; ``made``: the directories this command noted for a single run."""
    register_configs(catalogue())  # the dataclass-defined groups' options, before Hydra composes

    @hydra.main(config_path=str(CONFIG_DIR), config_name="config", version_base="1.3")
    def app(cfg: DictConfig) -> None:
        hc = HydraConfig.get()
        run_job(cfg, Path(hc.runtime.output_dir), trust, list(hc.overrides.task), sweep=hc.mode == RunMode.MULTIRUN,
                resume_applied=False, made=made)

    app()


def _needs_hydras_app(flags: list[str], overrides: list[str]) -> bool:
    """Whether a single run needs Hydra's app: Hydra's flags but ``--run``, and Hydra's keys but a
    ``hydra.run.dir`` that needs no Hydra resolver."""
    keys = dict(map(split_override, overrides))
    return (not set(flags) <= {"-r", "--run"} or "${hydra:" in keys.get("hydra.run.dir", "")
            or any(key.startswith("hydra.") and key != "hydra.run.dir" for key in keys))


def _check_command_line(overrides: list[str]) -> None:
    """What the command line gets wrong before any config is composed: a ConfigError each."""
    if any(split_override(o) == ("hydra/sweeper", "optuna") for o in overrides):
        raise ConfigError("hydra/sweeper: Hydra's Optuna sweeper pins optuna<3, which conflicts with deeprl's "
                          "dependencies; run python -m deeprl.tune with the same keys (it reads configs/sweep/<algo>-<env>.yaml)")
    check_launcher(overrides)


def check_flags(flags: list[str]) -> None:
    """Hydra's flags that deeprl refuses, or that Hydra would answer with its usage block: a ConfigError each."""
    known = VALUE_FLAGS | ANSWERS_ITSELF | RUN_FLAGS
    args = iter(flags)
    for flag in args:
        value = next(args, "") if flag in VALUE_FLAGS else None
        if flag == "--experimental-rerun":
            raise ConfigError("--experimental-rerun: refused: Hydra unpickles the file it is given, which can run any "
                              "code; continue a run with resume=<run dir>, or repeat the command its train.log records")
        if flag in ("--cfg", "-c") and value not in CFG_VALUES:
            raise ConfigError(f"{flag}: expected one of {', '.join(CFG_VALUES)}, got {value!r}")
        if flag not in known:
            shown = sorted(f for f in known | set(Trust.FLAGS) if f.startswith("--") and f != "--experimental-rerun")
            raise ConfigError(f"{flag}: not a flag of python -m deeprl.train (expected key=value overrides or one of "
                              f"{', '.join(shown)})")


def split_argv(argv: list[str]) -> tuple[list[str], list[str]]:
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
