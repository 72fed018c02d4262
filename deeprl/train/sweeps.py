"""A multirun (``python -m deeprl.train -m seed=0,1,2``): the points every value of it is validated at
before anything runs, its launcher's plugin, and its runs' exit statuses, which come back through a
file (what Hydra lacks: ``hydra.main`` returns nothing to its caller)."""

from __future__ import annotations

import importlib.util
import os
import sys
import tempfile
from pathlib import Path
from typing import Callable

from hydra.core.override_parser.overrides_parser import OverridesParser

from deeprl.config import ConfigError
from deeprl.config.composition import one_line
from deeprl.train.resolve import split_override

# hydra/launcher=<name> -> (the Hydra plugin's module, the deeprl extra that installs it)
LAUNCHERS = {"joblib": ("hydra_plugins.hydra_joblib_launcher", "joblib"),
             "ray": ("hydra_plugins.hydra_ray_launcher", "ray-launcher"),
             "submitit_local": ("hydra_plugins.hydra_submitit_launcher", "submitit"),
             "submitit_slurm": ("hydra_plugins.hydra_submitit_launcher", "submitit")}


def check_launcher(overrides: list[str]) -> None:
    """A Hydra launcher whose plugin is not installed: one ConfigError naming the extra (Hydra's own error is many lines)."""
    for item in overrides:
        key, value = split_override(item)
        if key == "hydra/launcher" and value in LAUNCHERS:
            module, extra = LAUNCHERS[value]
            try:
                found = importlib.util.find_spec(module) is not None
            except ModuleNotFoundError:  # find_spec imports the parent first: no hydra_plugins at all without the extras
                found = False
            if not found:
                raise ConfigError(f"hydra/launcher: {value} needs Hydra's plugin: pip install 'deeprl[{extra}]'")


def sweep_points(overrides: list[str]) -> list[list[str]]:
    """The override lists to validate a multirun by: every value of every sweep (``seed=0,1``,
    ``algo=dqn,ppo``, ``range(...)``) at least once, the other sweeps at their first value. Not the
    whole product (it can be large); each value is checked against the others' first."""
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


# Hydra's launchers hand each job's result back to Hydra, but hydra.main returns nothing to its caller, so a
# sweep's runs (in this process or in a launcher's workers) append their exit statuses to this file instead
SWEEP_STATUS = "DEEPRL_SWEEP_STATUS"


def record(run_dir: str, status: int) -> None:
    """A run of the sweep ended with exit status ``status``."""
    path = os.environ.get(SWEEP_STATUS)
    if path and os.path.isdir(os.path.dirname(path)):  # not on another machine (hydra/launcher=ray on a cluster)
        with open(path, "a", encoding="utf-8") as handle:  # one short line per write: appends do not interleave
            handle.write(f"{status} {run_dir}\n")


def record_failure(run_dir: str, err: Exception | str, status: int = 2) -> None:
    """A run of the sweep failed: its line, and its status recorded (the sweep goes on)."""
    print(f"deeprl: error: {err}", file=sys.stderr, flush=True)
    record(run_dir, status)


def sweep(flags: list[str], overrides: list[str], hydra_app: Callable[[], None]) -> None:
    """Run a sweep through ``hydra_app`` (Hydra reads ``sys.argv``); exit with the number of its runs
    that failed (0: all finished), after one line naming them."""
    with tempfile.TemporaryDirectory() as tmp:
        status = Path(tmp) / "status"
        os.environ[SWEEP_STATUS] = str(status)
        sys.argv = [sys.argv[0], *flags, *overrides]
        try:
            hydra_app()
        finally:
            del os.environ[SWEEP_STATUS]
        lines = status.read_text().splitlines() if status.exists() else []
    failed = [line.split(" ", 1)[1] for line in lines if not line.startswith("0 ")]
    if failed:
        print(f"deeprl: {len(failed)} of {len(lines)} runs of the sweep failed: {', '.join(failed)}", file=sys.stderr)
        sys.exit(min(len(failed), 125))
