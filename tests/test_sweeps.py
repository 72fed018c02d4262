"""Sweeps (python -m deeprl.train -m ...): a failed run fails alone and the exit status counts the
failures, with Hydra's basic launcher, its joblib launcher (2 jobs on 2 cores) and its Ray launcher
(a local Ray instance of 2 CPUs); Slurm's launcher config composes."""

import importlib.util
import re
import sys

import pytest
from conftest import TINY, read_summary, require, run_cli

from deeprl.train import main

# lr 1e30 makes DQN's TD loss non-finite within TINY's budget: that run diverges (exit 3 alone)
DIVERGING = "algo.lr=1e30,1e-3"


def _sweep(tmp_path, *extra):
    return run_cli("deeprl.train", "-m", DIVERGING, *TINY, "logger=none", "eval.video=false",
                   f"hydra.sweep.dir={tmp_path / 'sweep'}", *extra)


# Ray forwards its tasks' output to the sweep's stderr asynchronously, each line prefixed with the task's name
# and pid (in colour): such a line may come after the sweep's own last line
RAY_TASK_LINE = re.compile(r"^(\x1b\[[0-9;]*m)?\(\w+ pid=\d+\)")


def _check_one_failed(proc, sweep):
    assert proc.returncode == 1, proc.stderr  # one failed run
    assert read_summary(sweep / "0")["diverged"] is True
    assert read_summary(sweep / "1")["diverged"] is False and read_summary(sweep / "1")["frames"] == 512
    own = [line for line in proc.stderr.strip().splitlines() if not RAY_TASK_LINE.match(line)]
    assert own[-1] == f"deeprl: 1 of 2 runs of the sweep failed: {sweep / '0'}"


@pytest.mark.slow
def test_a_failed_run_fails_alone_and_the_exit_status_counts_it(tmp_path):
    _check_one_failed(_sweep(tmp_path), tmp_path / "sweep")


@pytest.mark.slow
def test_the_joblib_launcher_runs_two_jobs_at_once_and_counts_failures_the_same(tmp_path):
    require("joblib")
    _check_one_failed(_sweep(tmp_path, "hydra/launcher=joblib", "hydra.launcher.n_jobs=2"), tmp_path / "sweep")


@pytest.mark.slow
def test_the_ray_launcher_runs_the_jobs_as_ray_tasks_and_counts_failures_the_same(tmp_path):
    require("ray-launcher")
    # the launcher starts a Ray instance limited to this machine's 2 CPUs, and stops it when the sweep ends
    proc = _sweep(tmp_path, "hydra/launcher=ray", "+hydra.launcher.ray.init.num_cpus=2",
                  "+hydra.launcher.ray.init.include_dashboard=false")
    _check_one_failed(proc, tmp_path / "sweep")
    # the launcher is read from the sweep's record, not from Ray's asynchronous output
    assert "hydra_ray_launcher.ray_launcher.RayLauncher" in (tmp_path / "sweep" / "multirun.yaml").read_text()


@pytest.mark.slow
def test_the_slurm_launcher_config_composes():
    require("submitit")
    proc = run_cli("deeprl.train", "hydra/launcher=submitit_slurm", "hydra.launcher.partition=gpu",
                   "hydra.launcher.timeout_min=60", "--cfg", "hydra")
    assert proc.returncode == 0, proc.stderr
    assert "SlurmLauncher" in proc.stdout and "partition: gpu" in proc.stdout and "timeout_min: 60" in proc.stdout


def _no_hydra_plugins_package(monkeypatch):
    """As in an install without any launcher extra: no ``hydra_plugins`` package at all, so
    ``find_spec("hydra_plugins.<plugin>")`` raises ModuleNotFoundError importing the parent."""
    for name in [m for m in sys.modules if m == "hydra_plugins" or m.startswith("hydra_plugins.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "hydra_plugins", None)  # an import of it now raises ModuleNotFoundError


def _only_this_plugin_missing(monkeypatch):
    """As with another launcher's extra installed: the package is there, this plugin is not."""
    monkeypatch.setattr(importlib.util, "find_spec", lambda name: None)


@pytest.mark.parametrize("missing", [_no_hydra_plugins_package, _only_this_plugin_missing])
def test_a_launcher_whose_plugin_is_missing_is_one_line_naming_the_extra(monkeypatch, capsys, missing):
    missing(monkeypatch)
    with pytest.raises(SystemExit) as exit_:
        main(["-m", "hydra/launcher=joblib", "seed=0,1"])
    assert exit_.value.code == 2
    assert capsys.readouterr().err == "deeprl: error: hydra/launcher: joblib needs Hydra's plugin: pip install 'deeprl[joblib]'\n"
