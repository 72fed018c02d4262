"""collector.workers=N: TorchRL's multi-process collectors, each worker stepping its share of the
copies; a killed worker stops the run in one line and leaves its last checkpoint loadable."""

import subprocess

import pytest
import torch
from conftest import TINY, kill_a_worker_at_the_first_checkpoint, read_summary, resume_past_the_last_checkpoint, run_cli, scalars

from deeprl.config import ConfigError
from deeprl.envs.from_config import training_env
from deeprl.loops import WorkerEnv
from deeprl.train import resolve_config

WORKERS = [*TINY, "env=cartpole_gym", "collector.workers=2", "eval.video=false"]


@pytest.mark.slow
@pytest.mark.parametrize("sync", ["true", "false"])
def test_dqn_trains_with_two_collection_workers(tmp_path, sync):
    proc = run_cli("deeprl.train", f"hydra.run.dir={tmp_path / 'run'}", *WORKERS, f"collector.sync={sync}")
    assert proc.returncode == 0, proc.stderr
    summary = read_summary(tmp_path / "run")
    assert summary["frames"] == 512 and summary["updates"] > 0
    assert [s for s, _ in scalars(tmp_path / "run")["eval/episode_return"]][-1] == 512


@pytest.mark.slow
def test_a_run_with_synchronous_workers_repeats_itself_under_one_seed(tmp_path):
    # each worker seeds its own generators (exploration, warm-up actions); a fresh process draws them from the OS
    curves = []
    for name in ("first", "second"):
        proc = run_cli("deeprl.train", f"hydra.run.dir={tmp_path / name}", *WORKERS)
        assert proc.returncode == 0, proc.stderr
        curves.append({tag: points for tag, points in scalars(tmp_path / name).items() if tag != "train/fps"})
    assert curves[0] == curves[1] and len(curves[0]["loss/td"]) > 2


@pytest.mark.slow
def test_ppo_trains_with_two_synchronous_workers(tmp_path):
    proc = run_cli("deeprl.train", f"hydra.run.dir={tmp_path / 'run'}", "algo=ppo", "env=cartpole_gym", "env.num_envs=4",
                   "collector.workers=2", "total_frames=1024", "algo.frames_per_batch=256", "algo.minibatch_size=64",
                   "eval.episodes=2", "eval.video=false", "progress=lines")
    assert proc.returncode == 0, proc.stderr
    assert read_summary(tmp_path / "run")["frames"] == 1024


def test_each_worker_steps_the_copies_the_one_process_env_would():
    cfg = resolve_config(["env=cartpole_gym", "env.num_envs=4", "collector.workers=2"])
    whole = training_env(cfg).reset()["observation"]
    from deeprl.algos import algorithms

    shares = [WorkerEnv(algorithms()["dqn"].make_train_env, cfg, i, cfg.seed)().reset()["observation"] for i in range(2)]
    assert torch.equal(torch.cat(shares), whole)  # copy j of worker i is seeded seed + 2 i + j


@pytest.mark.parametrize("overrides, message", [
    (["collector.workers=0"], "collector.workers: expected an integer >= 1, got 0"),
    (["env.num_envs=8", "collector.workers=3"], "collector.workers: expected a divisor of env.num_envs (8)"),
    (["env.num_envs=2", "collector.workers=4"], "collector.workers: expected a divisor of env.num_envs (2)"),
    (["algo=ppo", "collector.workers=2", "collector.sync=false"], "collector.sync: ppo learns from batches its current"),
    (["algo=qlearning", "env=gridworld", "collector.workers=2"], "collector.workers: the tabular algo 'qlearning' has no"),
    (["env=atari", "env.parallel=true", "collector.workers=2"], "env.parallel: collection workers already step their copies"),
    (["env=atari", "env.backend=envpool", "env.parallel=true"], "env.parallel: EnvPool steps its copies in threads"),
])
def test_bad_worker_settings_are_refused_in_one_line(overrides, message):
    with pytest.raises(ConfigError) as err:
        resolve_config(overrides)
    assert str(err.value).startswith(message) and "\n" not in str(err.value)


@pytest.mark.slow
def test_a_killed_worker_stops_the_run_in_one_line_and_the_last_checkpoint_resumes(tmp_path):
    def workers(run):
        found = subprocess.run(["pgrep", "-P", str(run.pid), "-f", "spawn_main"], capture_output=True, text=True)
        return [int(pid) for pid in found.stdout.split()]

    line = kill_a_worker_at_the_first_checkpoint(tmp_path / "run", workers, "collector.workers=2")
    assert line.startswith("deeprl: error: collection worker ")
    resume_past_the_last_checkpoint(tmp_path / "run")
