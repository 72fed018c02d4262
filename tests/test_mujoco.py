"""MuJoCo through Gymnasium (the mujoco extra): specs, observation normalisation whose statistics
live in the checkpoint, reward scaling that leaves the logged returns alone, and a SAC smoke run."""

import pytest
import torch
from conftest import read_summary, require, run_cli, scalars

require("mujoco")

from torchrl.envs.utils import check_env_specs  # noqa: E402

from deeprl.envs import make_env  # noqa: E402
from deeprl.envs.normalisation import observation_normalizer  # noqa: E402
from deeprl.train import resolve_config  # noqa: E402

TINY = ["env=mujoco", "env.id=HalfCheetah-v5", "env.max_episode_steps=50", "total_frames=512", "algo.warmup_frames=128",
        "algo.frames_per_batch=64", "algo.updates_per_batch=2", "algo.batch_size=32", "eval.episodes=2",
        "eval.interval_frames=256", "checkpoint.interval_frames=256", "network.hidden_sizes=[32,32]"]


def _random_actions(env, steps: int) -> torch.Tensor:
    torch.manual_seed(0)
    return env.full_action_spec.rand((steps,)).get("action")  # [time, envs, action_dim]


def _step_through(env, actions) -> list:
    """Each step's ("next", ...) entries for the given [time, envs, ...] actions, from a reset."""
    out, td = [], env.reset()
    for action in actions:
        td["action"] = action
        td = env.step(td)
        out.append(td["next"].clone())
        td = td["next"].exclude("reward", "done", "terminated", "truncated")
    return out


@pytest.mark.parametrize("name", ["mujoco", "pendulum", "pendulum_gym"])
def test_the_continuous_envs_pass_torchrl_check_env_specs(name):
    env = make_env(name, 2, seed=0, **({"normalize_observations": True, "reward_scale": 0.1} if name == "mujoco" else {}))
    check_env_specs(env)
    assert env.observation_spec["observation"].dtype == torch.float32
    assert env.action_spec.domain == "continuous"


def test_the_reward_scale_scales_what_the_learner_sees_and_not_the_logged_return():
    plain = make_env("mujoco", 2, seed=0, max_episode_steps=20)
    scaled = make_env("mujoco", 2, seed=0, max_episode_steps=20, reward_scale=0.1)
    actions = _random_actions(plain, 20)
    ours, theirs = _step_through(plain, actions), _step_through(scaled, actions)
    torch.testing.assert_close(theirs[5]["reward"], 0.1 * ours[5]["reward"])
    torch.testing.assert_close(theirs[-1]["episode_reward"], ours[-1]["episode_reward"])  # in the task's units
    assert ours[-1]["truncated"].all() and not ours[-1]["terminated"].any()  # the 20-step TimeLimit


def test_the_evaluation_env_normalises_with_the_training_envs_statistics_frozen():
    from deeprl.envs.from_config import seeded_envs

    cfg = resolve_config(["algo=sac", *TINY, "env.normalize_observations=true", "env.reward_scale=0.5"])
    env, eval_env = seeded_envs(cfg)
    train_norm, eval_norm = observation_normalizer(env), observation_normalizer(eval_env)
    env.rollout(30, break_when_any_done=False)
    loc = train_norm.loc["observation"].clone()
    assert loc.abs().sum() > 0  # the training env learnt statistics...
    torch.testing.assert_close(eval_norm.loc["observation"], loc)  # ...that the evaluation env uses
    rollout = eval_env.rollout(30, break_when_any_done=False)
    torch.testing.assert_close(train_norm.loc["observation"], loc)  # and does not move
    assert rollout["observation"].abs().mean() < 5  # standardised observations
    assert not any(type(t).__name__ == "RewardScaling" for t in eval_env.transform)


@pytest.mark.slow
def test_a_normalising_sac_run_checkpoints_its_statistics_and_evaluates_with_them(tmp_path):
    run_dir = tmp_path / "run"
    proc = run_cli("deeprl.train", "algo=sac", f"hydra.run.dir={run_dir}", *TINY, "env.normalize_observations=true",
                   "env.reward_scale=5")
    assert proc.returncode == 0, proc.stderr
    summary = read_summary(run_dir)
    assert (summary["env"], summary["frames"], summary["eval_episodes"]) == ("mujoco", 512, 2)
    assert {"loss/actor", "loss/qvalue", "train/alpha", "eval/episode_return"} <= set(scalars(run_dir))

    from torchrl.checkpoint import Checkpoint

    from deeprl.envs import env_checkpoint_components

    checkpoint = max((run_dir / "checkpoints").glob("checkpoint-*"))
    fresh = make_env("mujoco", 1, seed=0, normalize_observations=True)
    components = env_checkpoint_components(fresh)
    assert set(components) == {"observation_statistics"}
    Checkpoint(**components).load(checkpoint, components=set(components))
    # 512 frames' statistics, not a fresh normaliser's zeros
    count = next(v for k, v in observation_normalizer(fresh).get_extra_state().items() if k.startswith("count"))
    assert count.item() >= 512

    evaluated = run_cli("deeprl.evaluate", str(run_dir), "--episodes", "2")
    assert evaluated.returncode == 0, evaluated.stderr
    resumed = run_cli("deeprl.train", f"resume={run_dir}", "total_frames=640")
    assert resumed.returncode == 0, resumed.stderr
    assert read_summary(run_dir)["frames"] == 640


@pytest.mark.slow
def test_an_unknown_mujoco_id_is_refused_in_one_line(tmp_path):
    proc = run_cli("deeprl.train", "algo=sac", "env=mujoco", "env.id=HalfCheeta-v5", f"hydra.run.dir={tmp_path / 'run'}")
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(
        "deeprl: error: env.id: expected a Gymnasium MuJoCo id such as HalfCheetah-v5, got 'HalfCheeta-v5'"), proc.stderr
    assert not (tmp_path / "run").exists()


@pytest.mark.slow
def test_td3_trains_on_mujoco_with_its_tuned_config_through_the_cli(tmp_path):
    run_dir = tmp_path / "run"
    proc = run_cli("deeprl.train", "algo=td3", f"hydra.run.dir={run_dir}", *TINY)
    assert proc.returncode == 0, proc.stderr
    config = (run_dir / "config.yaml").read_text()
    assert "buffer_size: 1000000" in config and "lr: 0.0003" in config  # configs/tuned/td3-mujoco.yaml
    assert read_summary(run_dir)["frames"] == 512


@pytest.mark.slow
def test_an_evaluation_frame_draws_the_state_behind_a_normalised_observation():
    import numpy as np

    from deeprl.envs.mujoco import frame_function

    cfg = resolve_config(["algo=sac", *TINY])
    raw_env = make_env("mujoco", 1, seed=0, max_episode_steps=50)
    normalising = make_env("mujoco", 1, seed=0, max_episode_steps=50, normalize_observations=True)
    actions = _random_actions(raw_env, 12)
    raw, normalised = _step_through(raw_env, actions), _step_through(normalising, actions)
    draw_raw, draw_normalised = frame_function(cfg.env, raw_env, size=64), frame_function(cfg.env, normalising, size=64)
    if draw_raw is None:
        pytest.skip("MuJoCo cannot render on this machine (no OpenGL backend)")
    assert not torch.allclose(normalised[-1]["observation"][0], raw[-1]["observation"][0])
    ours, theirs = draw_normalised(normalised[-1]["observation"][0]), draw_raw(raw[-1]["observation"][0])
    assert ours.shape == (64, 64, 3) and ours.dtype == np.uint8
    assert np.abs(ours.astype(int) - theirs.astype(int)).mean() < 1.0  # the same state, drawn the same
    assert np.abs(theirs.astype(int) - draw_raw(raw[0]["observation"][0]).astype(int)).mean() > 1.0  # another state
