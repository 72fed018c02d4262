"""Real Atari through ale-py (the atari extra): the DQN preprocessing and a smoke run."""

import pytest
import torch

ale_py = pytest.importorskip("ale_py")

from conftest import read_summary, run_cli  # noqa: E402
from torchrl.envs.utils import check_env_specs  # noqa: E402

from deeprl.envs import make_env  # noqa: E402


def test_preprocessing_gives_stacked_84x84_frames_clipped_rewards_and_life_loss_terminals():
    env = make_env("atari", 2, seed=0, id="ALE/Breakout-v5", life_loss_terminal=True)
    check_env_specs(env)
    rollout = env.rollout(200, break_when_any_done=False)
    obs = rollout["observation"]
    assert obs.shape == (2, 200, 4, 84, 84) and obs.dtype == torch.uint8
    assert set(rollout["next", "reward"].unique().tolist()) <= {-1.0, 0.0, 1.0}
    # a stack is the previous stack shifted by one frame, plus the new frame
    alive = ~rollout["next", "done"][0, :-1].squeeze(-1)
    assert torch.equal(rollout["observation"][0, 1:][alive][:, :3], rollout["observation"][0, :-1][alive][:, 1:])
    # random Breakout loses lives quickly: each lost life ends a training episode
    assert rollout["next", "terminated"].sum() >= 4
    eval_env = make_env("atari", 1, seed=0, id="ALE/Breakout-v5", life_loss_terminal=False)
    assert eval_env.rollout(200, break_when_any_done=False)["next", "terminated"].sum() <= 1  # five lives, one game


def test_dqn_smoke_on_atari_with_the_nature_cnn(tmp_path):
    run_dir = tmp_path / "run"
    proc = run_cli("deeprl.train", "algo=dqn", "env=atari", "env.id=ALE/Pong-v5", "env.num_envs=2",
                   "env.max_episode_steps=40", "total_frames=256", "algo.frames_per_batch=64", "algo.warmup_frames=64",
                   "algo.batch_size=16", "algo.updates_per_batch=1", "algo.buffer_size=1000", "eval.episodes=1",
                   "eval.interval_frames=128", "eval.video=true", f"hydra.run.dir={run_dir}", "progress=off")
    assert proc.returncode == 0, proc.stderr
    summary = read_summary(run_dir)
    assert summary["frames"] == 256 and summary["updates"] > 0
    assert (run_dir / "config.yaml").read_text().count("NatureCNN") == 1
    assert any((run_dir / "videos").glob("*.gif"))


def test_a_parallel_env_gives_the_serial_pipeline_s_specs_and_repeats_itself():
    serial = make_env("atari", 2, seed=0, id="ALE/Breakout-v5", life_loss_terminal=True)
    runs = []
    for _ in range(2):
        parallel = make_env("atari", 2, seed=0, id="ALE/Breakout-v5", life_loss_terminal=True, parallel=True)
        assert parallel.full_observation_spec == serial.full_observation_spec
        assert parallel.full_done_spec == serial.full_done_spec and parallel.full_action_spec == serial.full_action_spec
        torch.manual_seed(0)
        runs.append(parallel.rollout(120, break_when_any_done=False))
        parallel.close()
    assert torch.equal(runs[0]["observation"], runs[1]["observation"])  # seeded: the same episodes again
    assert torch.equal(runs[0]["next", "terminated"], runs[1]["next", "terminated"])
    assert runs[0]["next", "terminated"].sum() >= 2  # life loss still ends training episodes in the workers
    # each copy's no-op starts draw from its own process's generator, so the episodes are not the serial env's


def test_dqn_smoke_on_atari_with_parallel_copies(tmp_path):
    run_dir = tmp_path / "run"
    proc = run_cli("deeprl.train", "algo=dqn", "env=atari", "env.id=ALE/Pong-v5", "env.num_envs=2", "env.parallel=true",
                   "env.max_episode_steps=40", "total_frames=256", "algo.frames_per_batch=64",
                   "algo.warmup_frames=64", "algo.batch_size=16", "algo.updates_per_batch=1", "algo.buffer_size=1000",
                   "eval.episodes=1", "eval.interval_frames=128", "eval.video=false", f"hydra.run.dir={run_dir}",
                   "progress=off")
    assert proc.returncode == 0, proc.stderr
    assert read_summary(run_dir)["frames"] == 256
