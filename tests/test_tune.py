"""python -m deeprl.tune: Optuna over a configs/sweep/ search space, each trial real deeprl runs."""

import csv
import os
import signal
import subprocess
import sys
import time

import pytest
from conftest import REPO, read_summary, require, run_cli
from omegaconf import OmegaConf

from deeprl.config import ConfigError
from deeprl.tune import SWEEP_DIR, check_space, load_space, run_score, split_arguments

require("tune")

PPO_TINY = ["algo=ppo", "total_frames=1024", "env.num_envs=2", "algo.frames_per_batch=512", "algo.minibatch_size=128",
            "algo.epochs=2", "eval.episodes=2",
            "eval.interval_frames=512", "eval.video=false", "progress=off", "logger=none"]


def _trials(out):
    with open(out / "trials.csv") as handle:
        return list(csv.DictReader(handle))


@pytest.mark.slow
@pytest.mark.parametrize("space", sorted(SWEEP_DIR.glob("*.yaml")), ids=lambda p: p.stem)
def test_every_shipped_search_space_names_real_keys_with_values_they_accept(space):
    algo, env = space.stem.split("-", 1)
    check_space(load_space(space), [f"algo={algo}", f"env={env}"], space)  # every bound and choice composed


@pytest.mark.slow
def test_a_two_trial_study_runs_real_trials_and_writes_the_best_keys(tmp_path):
    space = tmp_path / "space.yaml"
    space.write_text("params:\n  algo.lr: tag(log, interval(1e-4, 1e-2))\n  algo.minibatch_size: choice(64, 128)\n")
    out = tmp_path / "study"
    proc = run_cli("deeprl.tune", *PPO_TINY, "tune.trials=2", f"tune.space={space}", f"tune.dir={out}")
    assert proc.returncode == 0, proc.stderr
    trials = _trials(out)
    assert [t["state"] for t in trials] == ["COMPLETE", "COMPLETE"]
    for t in trials:  # each trial's value is its run's final return, and the run used the trial's keys
        run_dir = out / f"trial-{int(t['trial']):03d}-s0"
        assert float(t["eval_return"]) == pytest.approx(read_summary(run_dir)["eval_return_mean"])
        config = OmegaConf.load(run_dir / "config.yaml")
        assert config.algo.lr == pytest.approx(float(t["algo.lr"])) and 1e-4 <= config.algo.lr <= 1e-2
        assert config.algo.minibatch_size == int(t["algo.minibatch_size"])
    best = max(trials, key=lambda t: float(t["eval_return"]))
    chosen = OmegaConf.load(out / "best.yaml")
    assert chosen.algo.lr == pytest.approx(float(best["algo.lr"]))
    assert f"best trial {best['trial']}" in proc.stdout


@pytest.mark.slow
def test_a_stored_study_goes_on_where_it_stopped_with_new_points(tmp_path):
    storage, out = f"sqlite:///{tmp_path / 'study.db'}", tmp_path / "study"
    args = [*PPO_TINY, f"tune.space={SWEEP_DIR / 'ppo-cartpole.yaml'}", f"tune.storage={storage}", f"tune.dir={out}"]
    assert run_cli("deeprl.tune", *args, "tune.trials=1").returncode == 0
    again = run_cli("deeprl.tune", *args, "tune.trials=2")
    assert again.returncode == 0, again.stderr
    trials = _trials(out)
    assert [t["trial"] for t in trials] == ["0", "1"]  # one new trial, not two
    assert trials[0]["algo.lr"] != trials[1]["algo.lr"]  # the second process did not redraw the first point
    done = run_cli("deeprl.tune", *args, "tune.trials=2")  # nothing left to do
    assert done.returncode == 0 and len(_trials(out)) == 2


@pytest.mark.slow
def test_an_interrupted_study_stops_in_one_line_and_goes_on_without_counting_the_interrupted_trial(tmp_path):
    storage, out = f"sqlite:///{tmp_path / 'study.db'}", tmp_path / "study"
    args = [*PPO_TINY, f"tune.space={SWEEP_DIR / 'ppo-cartpole.yaml'}", f"tune.storage={storage}", f"tune.dir={out}",
            "tune.trials=1", "checkpoint.interval_frames=512"]
    env = {**os.environ, "OMP_NUM_THREADS": "1", "PYTHONPATH": f"{REPO}:{REPO / 'tests'}"}
    study = subprocess.Popen([sys.executable, "-m", "deeprl.tune", *args, "total_frames=10000000"], env=env,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while not list(out.glob("trial-000-s0/checkpoints/checkpoint-*")) and time.monotonic() < deadline:
            time.sleep(0.5)
        study.send_signal(signal.SIGINT)
        _, stderr = study.communicate(timeout=120)
    finally:
        study.kill()
    assert study.returncode == 130
    assert [line for line in stderr.splitlines() if line.startswith("deeprl")] == [
        line for line in stderr.splitlines() if line.startswith("deeprl.tune: interrupted at ")]
    again = run_cli("deeprl.tune", *args)
    assert again.returncode == 0, again.stderr
    assert [t["state"] for t in _trials(out)] == ["FAIL", "COMPLETE"]  # the interrupted trial did not count


@pytest.mark.parametrize("argument, message", [
    ("tune.objective=fastest", "tune.objective: expected one of eval_return, solve_seconds, solve_frames, got 'fastest'"),
    ("tune.trails=3", "tune.trails: unknown tune key; known: tune.dir,"),
    ("tune.trials=0", "tune.trials: expected an integer >= 1, got 0"),
])
def test_bad_tune_keys_are_refused_in_one_line(argument, message):
    with pytest.raises(ConfigError, match=f"^{message}"):
        split_arguments(["algo=ppo", argument])


@pytest.mark.slow
def test_a_search_space_naming_a_missing_key_is_refused_before_any_trial(tmp_path):
    space = tmp_path / "space.yaml"
    space.write_text("params:\n  algo.lr: interval(1e-4, 1e-2)\n  algo.learning_rate: interval(1e-4, 1e-2)\n")
    out = tmp_path / "study"
    proc = run_cli("deeprl.tune", *PPO_TINY, f"tune.space={space}", f"tune.dir={out}")
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [f"deeprl: error: {space}: algo.learning_rate: unknown config key; "
                                               "did you mean algo.lr?"]
    assert not out.exists()  # no trial ran


def test_a_bound_the_key_does_not_accept_is_refused_in_one_line(tmp_path):
    space = tmp_path / "space.yaml"
    space.write_text("params:\n  algo.clip_epsilon: interval(0.1, 1.5)\n")
    with pytest.raises(ConfigError, match=r"algo.clip_epsilon: expected a number in \(0, 1\], got 1.5"):
        check_space(load_space(space), ["algo=ppo"], space)


def test_solve_objectives_rank_an_unsolved_run_behind_every_solved_one():
    solved = {"solve_seconds": 30.0, "solve_frames": 90_000, "wall_seconds": 31.0, "eval_return_mean": 500.0}
    unsolved = {"solve_seconds": None, "solve_frames": None, "wall_seconds": 20.0, "eval_return_mean": 120.0}
    assert run_score(solved, "solve_seconds", 2.0, 100_000) == 30.0
    assert run_score(unsolved, "solve_seconds", 2.0, 100_000) == 40.0
    assert run_score(solved, "solve_frames", 2.0, 100_000) == 90_000
    assert run_score(unsolved, "solve_frames", 2.0, 100_000) == 200_000  # twice the budget
    assert run_score(unsolved, "eval_return", 2.0, 100_000) == 120.0


def test_the_hydra_optuna_sweeper_points_to_deeprl_tune():
    proc = run_cli("deeprl.train", "-m", "hydra/sweeper=optuna", "algo=ppo")
    assert proc.returncode == 2 and "python -m deeprl.tune" in proc.stderr and "Traceback" not in proc.stderr


@pytest.mark.slow
def test_a_missing_optuna_is_one_line_naming_the_extra(tmp_path):
    shadow = tmp_path / "optuna.py"
    shadow.write_text("raise ImportError('not installed')\n")
    env = {**os.environ, "PYTHONPATH": f"{tmp_path}:{REPO}"}
    proc = subprocess.run([sys.executable, "-m", "deeprl.tune", "algo=ppo"], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert proc.stderr.strip() == "deeprl: error: tune: python -m deeprl.tune needs optuna: pip install 'deeprl[tune]'"
